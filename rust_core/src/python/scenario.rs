//! Python bindings for [`crate::scenario`]: `Scenario`, `InitialSet`, `Task`.

use std::path::PathBuf;

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyFrozenSet};

use super::arrays::{bool_matrix, bools, from_rows, rows};
use super::dynamics::PyRobotParams;
use super::errors::{ScenarioError as PyScenarioError, SkillweaveError};
use super::geometry::{finite, to_py as geometry_err, PyRegion};
use crate::dynamics::noise::seeded_rng;
use crate::geometry::{realisable_labels, Label, LabelRule};
use crate::scenario::{InitialSet, Scenario, ScenarioError, Task};

/// Maps a scenario error to `ScenarioError`.
pub(crate) fn to_py(e: ScenarioError) -> PyErr {
    PyScenarioError::new_err(e.to_string())
}

impl From<ScenarioError> for PyErr {
    fn from(e: ScenarioError) -> Self {
        to_py(e)
    }
}

fn rule(text: &str) -> PyResult<LabelRule> {
    LabelRule::parse(text).ok_or_else(|| {
        SkillweaveError::new_err(format!(
            "rule must be \"exact\", \"reach\" or \"avoid\", got {text:?}"
        ))
    })
}

/// A box of initial states.
#[pyclass(name = "InitialSet", module = "skillweave._core")]
#[derive(Clone)]
pub struct PyInitialSet {
    inner: InitialSet,
}

#[pymethods]
impl PyInitialSet {
    #[getter]
    fn name(&self) -> &str {
        &self.inner.name
    }

    #[getter]
    fn lower<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray1<f64>> {
        super::arrays::from_vector(py, self.inner.lower)
    }

    #[getter]
    fn upper<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray1<f64>> {
        super::arrays::from_vector(py, self.inner.upper)
    }

    /// (n, 3) states uniform in the box.
    fn sample<'py>(
        &self,
        py: Python<'py>,
        n: usize,
        seed: u64,
    ) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        let s = &self.inner;
        let xs = py.detach(|| s.sample(n, seed));
        from_rows(py, &xs)
    }

    fn __repr__(&self) -> String {
        format!(
            "InitialSet(name={:?}, lower={:?}, upper={:?})",
            self.inner.name, self.inner.lower, self.inner.upper
        )
    }
}

/// A named task.
#[pyclass(name = "Task", module = "skillweave._core")]
#[derive(Clone)]
pub struct PyTask {
    inner: Task,
}

#[pymethods]
impl PyTask {
    #[getter]
    fn name(&self) -> &str {
        &self.inner.name
    }
    #[getter]
    fn formula(&self) -> &str {
        &self.inner.formula
    }
    #[getter]
    fn init(&self) -> &str {
        &self.inner.init
    }
    #[getter]
    fn description(&self) -> &str {
        &self.inner.description
    }
    fn __repr__(&self) -> String {
        format!(
            "Task(name={:?}, formula={:?}, init={:?})",
            self.inner.name, self.inner.formula, self.inner.init
        )
    }
}

/// A validated scenario.
#[pyclass(name = "Scenario", module = "skillweave._core")]
#[derive(Clone)]
pub struct PyScenario {
    pub(crate) inner: Scenario,
}

impl PyScenario {
    fn names<'py>(&self, py: Python<'py>, label: Label) -> PyResult<Bound<'py, PyFrozenSet>> {
        PyFrozenSet::new(py, self.inner.layout().names_of(label))
    }

    fn mask(&self, names: Option<Vec<String>>) -> PyResult<Label> {
        match names {
            None => Ok(self.inner.obstacle_mask()),
            Some(n) => self.inner.mask_of(&n).map_err(to_py),
        }
    }

    fn positions(obj: &Bound<'_, PyAny>) -> PyResult<Vec<[f64; 2]>> {
        rows::<2>(obj, "positions")
    }
}

#[pymethods]
impl PyScenario {
    #[staticmethod]
    fn builtin(name: &str) -> PyResult<Self> {
        Ok(Self {
            inner: Scenario::builtin(name)?,
        })
    }

    #[staticmethod]
    fn builtin_names() -> Vec<&'static str> {
        crate::scenario::builtin::names()
    }

    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        Ok(Self {
            inner: Scenario::load(&path)?,
        })
    }

    #[staticmethod]
    #[pyo3(signature = (text, source="<string>"))]
    fn from_toml(text: &str, source: &str) -> PyResult<Self> {
        Ok(Self {
            inner: Scenario::from_toml(text, source)?,
        })
    }

    fn to_toml(&self) -> String {
        self.inner.to_toml()
    }

    /// The first physical difference from `other` in words (`None`: the same hash).
    fn difference(&self, other: &PyScenario) -> Option<String> {
        self.inner.difference(&other.inner)
    }

    /// Where it was read from (a path, `builtin:NAME` or `<string>`).
    #[getter]
    fn source(&self) -> &str {
        self.inner.source()
    }

    #[getter]
    fn name(&self) -> &str {
        self.inner.name()
    }

    #[getter]
    fn description(&self) -> &str {
        self.inner.description()
    }

    /// Hex digest of the canonical scenario content.
    #[getter]
    fn hash(&self) -> String {
        self.inner.hash()
    }

    #[getter]
    fn bounds(&self) -> (f64, f64, f64, f64) {
        let [a, b, c, d] = self.inner.layout().workspace().bounds();
        (a, b, c, d)
    }

    #[getter]
    fn robot(&self) -> PyRobotParams {
        PyRobotParams {
            inner: *self.inner.robot(),
        }
    }

    #[getter]
    fn outside_is_collision(&self) -> bool {
        self.inner.layout().outside_is_collision()
    }

    #[getter]
    fn regions(&self) -> Vec<PyRegion> {
        self.inner
            .regions()
            .iter()
            .map(|r| PyRegion { inner: r.clone() })
            .collect()
    }

    #[getter]
    fn region_names(&self) -> Vec<String> {
        self.inner.layout().region_names()
    }

    fn region(&self, name: &str) -> PyResult<PyRegion> {
        Ok(PyRegion {
            inner: self.inner.region(name)?.clone(),
        })
    }

    #[getter]
    fn initial_sets<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (k, v) in self.inner.initial_sets() {
            d.set_item(k, PyInitialSet { inner: v.clone() })?;
        }
        Ok(d)
    }

    #[getter]
    fn tasks<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (k, v) in self.inner.tasks() {
            d.set_item(k, PyTask { inner: v.clone() })?;
        }
        Ok(d)
    }

    /// Skill name -> resolved path of its weights.
    #[getter]
    fn skills<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (k, v) in self.inner.skills() {
            d.set_item(k, v.resolved.to_string_lossy().into_owned())?;
        }
        Ok(d)
    }

    /// L(x): the regions containing the point under `rule`.
    #[pyo3(signature = (x, y, rule="exact"))]
    fn label<'py>(
        &self,
        py: Python<'py>,
        x: f64,
        y: f64,
        rule: &str,
    ) -> PyResult<Bound<'py, PyFrozenSet>> {
        let r = self::rule(rule)?;
        let l = self.inner.label([finite("x", x)?, finite("y", y)?], r);
        self.names(py, l)
    }

    /// (N, 2) positions -> (N, R) membership, columns in `region_names` order.
    #[pyo3(signature = (positions, rule="exact"))]
    fn label_matrix<'py>(
        &self,
        py: Python<'py>,
        positions: &Bound<'py, PyAny>,
        rule: &str,
    ) -> PyResult<Bound<'py, numpy::PyArray2<bool>>> {
        let r = self::rule(rule)?;
        let p = Self::positions(positions)?;
        let k = self.inner.regions().len();
        let s = &self.inner;
        let data = py.detach(|| {
            let mut out = Vec::with_capacity(p.len() * k);
            for q in &p {
                let l = s.label(*q, r);
                out.extend((0..k).map(|i| l >> i & 1 == 1));
            }
            out
        });
        bool_matrix(py, data, p.len(), k)
    }

    /// (N,) collision flags with the avoided regions (default: the obstacles).
    #[pyo3(signature = (positions, avoid=None))]
    fn in_collision<'py>(
        &self,
        py: Python<'py>,
        positions: &Bound<'py, PyAny>,
        avoid: Option<Vec<String>>,
    ) -> PyResult<Bound<'py, numpy::PyArray1<bool>>> {
        let mask = self.mask(avoid)?;
        let p = Self::positions(positions)?;
        let s = &self.inner;
        let data = py.detach(|| p.iter().map(|q| s.in_collision(*q, mask)).collect());
        Ok(bools(py, data))
    }

    /// (n, 3) states uniform over the free workspace.
    #[pyo3(signature = (n, seed, avoid=None, exclude=Vec::new()))]
    fn sample_free<'py>(
        &self,
        py: Python<'py>,
        n: usize,
        seed: u64,
        avoid: Option<Vec<String>>,
        exclude: Vec<String>,
    ) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        let mask = self.mask(avoid)?;
        let ex = self.inner.mask_of(&exclude)?;
        let s = &self.inner;
        let r = s.robot().radius;
        let xs = py
            .detach(|| {
                s.layout()
                    .sample_free(&mut seeded_rng(seed, 0), n, mask, ex, r)
            })
            .map_err(geometry_err)?;
        from_rows(py, &xs)
    }

    /// Every set of regions for which some point of the workspace lies in exactly those.
    fn realisable_labels<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyFrozenSet>>> {
        let s = &self.inner;
        let labels = py.detach(|| realisable_labels(s.layout()));
        labels.into_iter().map(|l| self.names(py, l)).collect()
    }

    /// Pickling: rebuilt from its canonical TOML and source.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, (String, String))> {
        let f = py.get_type::<PyScenario>().getattr("from_toml")?;
        Ok((f, (self.inner.to_toml(), self.inner.source().to_string())))
    }

    fn __repr__(&self) -> String {
        format!(
            "Scenario(name={:?}, regions={:?}, source={:?})",
            self.inner.name(),
            self.inner.layout().region_names(),
            self.inner.source()
        )
    }
}

/// Adds this module's classes and functions to the extension module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyScenario>()?;
    m.add_class::<PyInitialSet>()?;
    m.add_class::<PyTask>()?;
    Ok(())
}
