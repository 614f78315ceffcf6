//! Python bindings for [`crate::policy`]: `Skill` (load, evaluate, physical inputs, Lipschitz
//! bounds, metadata) and `load_skill`. Batches cross as float64 numpy arrays; every computation runs
//! with the GIL released. Skill errors raise `SkillError`, bad arrays or arguments `ShapeError`.

use std::path::PathBuf;
use std::sync::Arc;

use numpy::{PyArray1, PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{IntoPyDict, PyBytes, PyDict};

use super::errors::{parameter_error, ShapeError, SkillError};
use crate::policy::{self, PolicyError, PositionBox};

fn to_py(e: PolicyError) -> PyErr {
    let simd_setting = match &e {
        PolicyError::UnsupportedSimd { .. } => true,
        PolicyError::BadArgument { argument, .. } => argument == policy::SIMD_ENV,
        _ => false,
    };
    if simd_setting {
        parameter_error(e.to_string())
    } else if e.is_input_error() {
        ShapeError::new_err(e.to_string())
    } else {
        SkillError::new_err(e.to_string())
    }
}

impl From<PolicyError> for PyErr {
    fn from(e: PolicyError) -> Self {
        to_py(e)
    }
}

use super::options::precision_of;

/// Reads a 2-D array-like with `cols` columns as a row-major float64 buffer and its row count.
fn matrix(obj: &Bound<'_, PyAny>, name: &str, cols: usize) -> PyResult<(Vec<f64>, usize)> {
    let py = obj.py();
    let np = py.import("numpy")?;
    let kwargs = [("dtype", "float64")].into_py_dict(py)?;
    let arr = np
        .getattr("ascontiguousarray")?
        .call((obj,), Some(&kwargs))
        .map_err(|e| ShapeError::new_err(format!("`{name}` is not a numeric array: {e}")))?;
    let arr = arr.cast::<PyArrayDyn<f64>>()?;
    let shape = arr.shape().to_vec();
    if shape.len() != 2 || shape[1] != cols {
        return Err(ShapeError::new_err(format!(
            "`{name}` has shape {shape:?}, expected (M, {cols})"
        )));
    }
    let ro = arr.readonly();
    let data = ro
        .as_slice()
        .map_err(|e| ShapeError::new_err(format!("`{name}`: {e}")))?
        .to_vec();
    Ok((data, shape[0]))
}

/// A float array-like of rank `ndim` as a float32 tensor (values rounded to binary32, as the file
/// stores them); `ShapeError` naming `name` otherwise.
fn f32_tensor(
    obj: &Bound<'_, PyAny>,
    name: &str,
    ndim: usize,
) -> PyResult<policy::container::RawTensor> {
    let py = obj.py();
    let kwargs = [("dtype", "float64")].into_py_dict(py)?;
    let arr = py
        .import("numpy")?
        .getattr("ascontiguousarray")?
        .call((obj,), Some(&kwargs))
        .map_err(|e| ShapeError::new_err(format!("`{name}` is not a numeric array: {e}")))?;
    let arr = arr.cast::<PyArrayDyn<f64>>()?;
    let shape = arr.shape().to_vec();
    if shape.len() != ndim {
        return Err(ShapeError::new_err(format!(
            "`{name}` has shape {shape:?}, expected {ndim} dimension(s)"
        )));
    }
    let ro = arr.readonly();
    let values = ro
        .as_slice()
        .map_err(|e| ShapeError::new_err(format!("`{name}`: {e}")))?
        .iter()
        .map(|&v| v as f32 as f64)
        .collect();
    Ok(policy::container::RawTensor {
        dtype: policy::container::Dtype::F32,
        shape,
        values,
    })
}

fn rows_to_array<'py>(
    py: Python<'py>,
    data: Vec<f64>,
    rows: usize,
    cols: usize,
) -> PyResult<Bound<'py, PyAny>> {
    Ok(PyArray1::from_vec(py, data)
        .reshape([rows, cols])?
        .into_any())
}

fn position_box(b: (f64, f64, f64, f64)) -> PyResult<PositionBox> {
    PositionBox::new(b.0, b.1, b.2, b.3).map_err(to_py)
}

/// A validated skill (network + observation normalisation + action post-processing).
#[pyclass(frozen, name = "Skill", module = "skillweave._core")]
pub struct PySkill {
    inner: Arc<policy::Skill>,
}

impl PySkill {
    /// The core skill (for other binding modules).
    pub fn inner(&self) -> &Arc<policy::Skill> {
        &self.inner
    }
}

#[pymethods]
impl PySkill {
    /// Reads and validates a skill file; with `scenario_hash`, rejects a skill trained elsewhere.
    #[staticmethod]
    #[pyo3(signature = (path, scenario_hash=None))]
    fn load(py: Python<'_>, path: PathBuf, scenario_hash: Option<String>) -> PyResult<Self> {
        let skill = py
            .detach(|| policy::load_skill(&path, scenario_hash.as_deref()))
            .map_err(|e| {
                super::errors::skill_file_error(format!("skill file {}: {e}", path.display()))
            })?;
        Ok(PySkill {
            inner: Arc::new(skill),
        })
    }

    /// Validates a skill from the bytes of a `.safetensors` file.
    #[staticmethod]
    #[pyo3(signature = (data, scenario_hash=None))]
    fn from_bytes(py: Python<'_>, data: Vec<u8>, scenario_hash: Option<String>) -> PyResult<Self> {
        let skill = py.detach(|| policy::skill_from_bytes(&data, scenario_hash.as_deref()))?;
        Ok(PySkill {
            inner: Arc::new(skill),
        })
    }

    /// Builds and validates a skill from its affine layers (`weights[i]` of shape `(out, in)`,
    /// `biases[i]` of shape `(out,)`, any float dtype, stored as float32) and its metadata document
    /// (a dict; schema `rust_core/src/policy/format.rs`). The format's only writer: `save` and
    /// `to_bytes` write what this validated. A layer of the wrong rank is a `ShapeError` naming it;
    /// a document or layer the format refuses is the loader's error (`SkillFileError`).
    #[staticmethod]
    #[pyo3(signature = (weights, biases, metadata, scenario_hash=None))]
    fn from_arrays(
        py: Python<'_>,
        weights: Vec<Bound<'_, PyAny>>,
        biases: Vec<Bound<'_, PyAny>>,
        metadata: &Bound<'_, PyAny>,
        scenario_hash: Option<String>,
    ) -> PyResult<Self> {
        if weights.len() != biases.len() {
            return Err(ShapeError::new_err(format!(
                "{} weight matrices but {} bias vectors",
                weights.len(),
                biases.len()
            )));
        }
        let mut c = policy::container::Container::default();
        for (i, (w, b)) in weights.iter().zip(&biases).enumerate() {
            let (name_w, name_b) = (
                policy::SkillMetadata::weight_name(i),
                policy::SkillMetadata::bias_name(i),
            );
            c.tensors.insert(name_w.clone(), f32_tensor(w, &name_w, 2)?);
            c.tensors.insert(name_b.clone(), f32_tensor(b, &name_b, 1)?);
        }
        let doc = super::convert::from_py(metadata, "metadata")?;
        c.metadata
            .insert(policy::METADATA_KEY.into(), doc.to_string());
        let skill = py
            .detach(|| policy::skill_from_container(c, scenario_hash.as_deref()))
            .map_err(|e| super::errors::skill_file_error(format!("skill from arrays: {e}")))?;
        Ok(PySkill {
            inner: Arc::new(skill),
        })
    }

    /// Writes the skill as a `.safetensors` file (whole or not at all: a temporary file in the
    /// same folder, renamed); creates missing parent folders. Returns the path.
    fn save(&self, py: Python<'_>, path: PathBuf) -> PyResult<PathBuf> {
        py.detach(|| -> std::io::Result<()> {
            if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
                std::fs::create_dir_all(parent)?;
            }
            crate::limits::write_atomic(&path, &self.inner.to_bytes())
        })
        .map_err(|e| {
            pyo3::exceptions::PyOSError::new_err(format!(
                "cannot write skill file {}: {e}",
                path.display()
            ))
        })?;
        Ok(path)
    }

    /// The skill re-encoded as a `.safetensors` file.
    fn to_bytes<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        let bytes = py.detach(|| self.inner.to_bytes());
        PyBytes::new(py, &bytes)
    }

    /// Pickling support: a skill travels as its file bytes (`Skill.from_bytes`).
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyAny>, (Bound<'py, PyBytes>,))> {
        let ctor = slf.get_type().getattr("from_bytes")?;
        Ok((ctor, (slf.get().to_bytes(slf.py()),)))
    }

    /// The metadata document as a dict.
    #[getter]
    fn metadata<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let text = self.inner.metadata().to_json().to_string();
        let v = py.import("json")?.call_method1("loads", (text,))?;
        Ok(v.cast_into::<PyDict>()?)
    }

    /// Observation size.
    #[getter]
    fn obs_dim(&self) -> usize {
        self.inner.obs_dim()
    }

    /// Action size (2).
    #[getter]
    fn action_dim(&self) -> usize {
        self.inner.action_dim()
    }

    /// `[input, hidden..., output]`.
    #[getter]
    fn layer_sizes(&self) -> Vec<usize> {
        self.inner.mlp().layer_sizes()
    }

    /// `"relu"` or `"tanh"`.
    #[getter]
    fn activation(&self) -> &'static str {
        self.inner.mlp().activation().name()
    }

    /// `"clip"` or `"tanh_squash"`.
    #[getter]
    fn action_kind(&self) -> &'static str {
        self.inner.metadata().action.kind.name()
    }

    /// The observation transform id.
    #[getter]
    fn observation_id(&self) -> String {
        self.inner.metadata().observation.id.clone()
    }

    /// Name of the goal region.
    #[getter]
    fn goal(&self) -> String {
        self.inner.metadata().goal.clone()
    }

    /// Hash of the scenario the skill was trained in.
    #[getter]
    fn scenario_hash(&self) -> String {
        self.inner.metadata().scenario_hash.clone()
    }

    /// Actions in the action box for raw (M, obs_dim) observations (as SB3's deterministic
    /// `predict` on the VecNormalize-normalised observations); the network in `precision`
    /// (`"f64"` or `"f32"`).
    #[pyo3(signature = (observations, *, precision="f64"))]
    fn evaluate<'py>(
        &self,
        py: Python<'py>,
        observations: &Bound<'py, PyAny>,
        precision: &str,
    ) -> PyResult<Bound<'py, PyAny>> {
        let precision = precision_of(precision)?;
        let (data, rows) = matrix(observations, "observations", self.inner.obs_dim())?;
        let out = py.detach(|| self.inner.evaluate_in(&data, precision))?;
        rows_to_array(py, out, rows, self.inner.action_dim())
    }

    /// Physical inputs u = a * (u1_max, u2_max) for (M, 3) states through the skill's
    /// observation transform; the network in `precision` (`"f64"` or `"f32"`).
    #[pyo3(signature = (states, u_max, *, precision="f64"))]
    fn skill_action<'py>(
        &self,
        py: Python<'py>,
        states: &Bound<'py, PyAny>,
        u_max: (f64, f64),
        precision: &str,
    ) -> PyResult<Bound<'py, PyAny>> {
        let precision = precision_of(precision)?;
        let (data, rows) = matrix(states, "states", 3)?;
        let out = py.detach(|| {
            self.inner
                .skill_action_in(&data, [u_max.0, u_max.1], precision)
        })?;
        rows_to_array(py, out, rows, 2)
    }

    /// A sound Lipschitz upper bound (Euclidean norms). Domain: observations, or with `workspace`
    /// = (xmin, xmax, ymin, ymax) states whose position lies in that box. Codomain: actions, or
    /// with `u_max` = (u1_max, u2_max) physical inputs.
    #[pyo3(signature = (workspace=None, u_max=None))]
    fn lipschitz_bound(
        &self,
        py: Python<'_>,
        workspace: Option<(f64, f64, f64, f64)>,
        u_max: Option<(f64, f64)>,
    ) -> PyResult<f64> {
        Ok(py.detach(|| self.bound(workspace, u_max))?.total)
    }

    /// The factors of `lipschitz_bound`: `observation` (1 without a workspace), `layers`
    /// (per-layer norm bounds with the scalings folded in), `network` (their product) and `total`.
    #[pyo3(signature = (workspace=None, u_max=None))]
    fn lipschitz_report<'py>(
        &self,
        py: Python<'py>,
        workspace: Option<(f64, f64, f64, f64)>,
        u_max: Option<(f64, f64)>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let b = py.detach(|| self.bound(workspace, u_max))?;
        let d = PyDict::new(py);
        d.set_item("observation", b.observation)?;
        d.set_item("layers", b.network.layer_norms)?;
        d.set_item("network", b.network.product)?;
        d.set_item("total", b.total)?;
        Ok(d)
    }

    fn __repr__(&self) -> String {
        let m = self.inner.metadata();
        format!(
            "Skill(goal={:?}, layer_sizes={:?}, activation={:?}, action={:?}, algorithm={:?})",
            m.goal,
            m.layer_sizes,
            m.activation.name(),
            m.action.kind.name(),
            m.training.algorithm
        )
    }
}

impl PySkill {
    fn bound(
        &self,
        workspace: Option<(f64, f64, f64, f64)>,
        u_max: Option<(f64, f64)>,
    ) -> PyResult<policy::SkillLipschitz> {
        let u = u_max.map_or([1.0, 1.0], |u| [u.0, u.1]);
        match workspace {
            Some(b) => self
                .inner
                .lipschitz_state_to_input(&position_box(b)?, u)
                .map_err(to_py),
            None => {
                let network = self.inner.lipschitz_observation_to_input(u)?;
                Ok(policy::SkillLipschitz {
                    observation: 1.0,
                    total: network.product,
                    network,
                })
            }
        }
    }
}

/// Reads and validates a skill file (`Skill.load`).
#[pyfunction]
#[pyo3(signature = (path, scenario_hash=None))]
fn load_skill(py: Python<'_>, path: PathBuf, scenario_hash: Option<String>) -> PyResult<PySkill> {
    PySkill::load(py, path, scenario_hash)
}

/// The SIMD path the network kernel runs on (`"scalar"`, `"avx2"` or `"avx512"`: the one
/// `SKILLWEAVE_SIMD` names, else the widest the CPU has); `ParameterError` where the setting is
/// not a path name or names one the CPU lacks.
#[pyfunction]
fn simd_path() -> PyResult<&'static str> {
    policy::SimdPath::active()
        .map(policy::SimdPath::as_str)
        .map_err(|e| parameter_error(e.to_string()))
}

/// The SIMD paths this CPU has, narrowest first.
#[pyfunction]
fn simd_paths() -> Vec<&'static str> {
    policy::SimdPath::supported()
        .into_iter()
        .map(policy::SimdPath::as_str)
        .collect()
}

/// The machine's fused multiply–add rate on the network kernel's path, measured now
/// (`policy::madd_peak`): independent register-resident chains in `precision` on `threads`
/// threads for about `seconds`, with the GIL released. A dict: `path`, `precision`, `threads`,
/// `seconds`, `per_second` (all threads) and `per_thread`. `ParameterError` naming `threads`,
/// `seconds`, `precision` or the SIMD setting when one is invalid.
#[pyfunction]
#[pyo3(signature = (precision="f64", threads=1, seconds=0.2))]
fn madd_peak<'py>(
    py: Python<'py>,
    precision: &str,
    threads: i64,
    seconds: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let precision = precision_of(precision)?;
    let threads = usize::try_from(threads).map_err(|_| {
        parameter_error(format!(
            "threads: found {threads}, expected an integer in 1..={}",
            policy::peak::MAX_THREADS
        ))
    })?;
    let p = py
        .detach(|| policy::madd_peak(precision, threads, seconds))
        .map_err(|e| parameter_error(e.to_string()))?;
    let d = PyDict::new(py);
    d.set_item("path", p.path.as_str())?;
    d.set_item("precision", p.precision.as_str())?;
    d.set_item("threads", p.threads)?;
    d.set_item("seconds", p.seconds)?;
    d.set_item("per_second", p.per_second)?;
    d.set_item("per_thread", p.per_thread)?;
    Ok(d)
}

/// Adds this module's classes and functions to the extension module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(simd_path, m)?)?;
    m.add_function(wrap_pyfunction!(simd_paths, m)?)?;
    m.add_function(wrap_pyfunction!(madd_peak, m)?)?;
    m.add("SIMD_ENV", policy::SIMD_ENV)?;
    m.add_class::<PySkill>()?;
    m.add_function(wrap_pyfunction!(load_skill, m)?)?;
    m.add("SKILL_FORMAT_VERSION", policy::FORMAT_VERSION)?;
    m.add("SKILL_METADATA_KEY", policy::METADATA_KEY)?;
    let dims = PyDict::new(m.py());
    dims.set_item(
        crate::observation::GOAL_RELATIVE_V1,
        crate::observation::ObservationTransform::DIM,
    )?;
    m.add("OBSERVATION_DIMS", dims)?;
    Ok(())
}
