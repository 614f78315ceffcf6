//! Python bindings for [`crate::compose`]: `ComposeSkill` (a trained skill file or a hand-written
//! go-to law, with its hash), `Verifier` (the session with its cache; `verify` returns the
//! certificate or diagnosis as JSON text, with the GIL released during the search and reacquired
//! only for the progress callback) and `rollout_certificate` (batch Monte-Carlo rollouts).
//! Composer errors raise `VerificationError` (a skill without a relaxation in `proven` mode its
//! subclass `ProofUnsupportedError`), certificate errors `CertificateError`.

use std::path::PathBuf;
use std::sync::{Arc, Mutex};

use pyo3::prelude::*;

use super::errors::{
    CertificateError as PyCertificateError, CertificateFormatError, ProofUnsupportedError,
    ShapeError, VerificationError,
};
use super::policy::precision_of;
use super::scenario::PyScenario;
use crate::certificate::{Certificate, CertificateError, Tube};
use crate::compose::proof_runner::ProofParams;
use crate::compose::rollout::{rollout_reporting, RolloutConfig};
use crate::compose::rollout_noise::NoiseKind;
use crate::compose::{
    ComposeError, ComposeSkill, SearchMode, SearchParams, Verifier, VerifyOptions,
};
use crate::policy::NetworkPrecision;
use crate::reach::{Mode, Progress, ReachParams, Scaling};
use crate::scenario::InitialSet;

/// Maps a composer error to `VerificationError` (a skill the proof engine has no relaxation
/// for to its subclass `ProofUnsupportedError`).
pub(crate) fn to_py(e: ComposeError) -> PyErr {
    if let ComposeError::Proof(p @ crate::proof::ProofError::NoRelaxation { .. }) = &e {
        return ProofUnsupportedError::new_err(format!("proven mode: {p}"));
    }
    Python::attach(|py| super::limits::special(py, &e))
        .unwrap_or_else(|| VerificationError::new_err(e.to_string()))
}

/// Maps a certificate error to `CertificateError` (composer errors inside it to
/// `VerificationError`).
pub(crate) fn cert_to_py(e: CertificateError) -> PyErr {
    if let Some(p) = Python::attach(|py| super::limits::special(py, &e)) {
        return p;
    }
    match e {
        CertificateError::Compose(c) => to_py(c),
        e @ (CertificateError::Json { .. } | CertificateError::Malformed { .. }) => {
            CertificateFormatError::new_err(e.to_string())
        }
        other => PyCertificateError::new_err(other.to_string()),
    }
}

/// A skill as the composer uses it.
#[pyclass(frozen, name = "ComposeSkill", module = "skillweave._core")]
#[derive(Clone)]
pub struct PyComposeSkill {
    pub(crate) inner: ComposeSkill,
}

#[pymethods]
impl PyComposeSkill {
    /// A trained skill file, checked against the scenario's hash; `name` defaults to the file
    /// stem.
    #[staticmethod]
    #[pyo3(signature = (path, scenario, name=None))]
    fn from_file(path: PathBuf, scenario: &PyScenario, name: Option<String>) -> PyResult<Self> {
        let bytes =
            crate::limits::read_regular(&path, "skill file", crate::limits::MAX_SKILL_BYTES)
                .map_err(|e| VerificationError::new_err(e.to_string()))?;
        let skill =
            crate::policy::skill_from_bytes(&bytes, Some(&scenario.inner.hash())).map_err(|e| {
                VerificationError::new_err(format!("skill file {}: {e}", path.display()))
            })?;
        let name = name.unwrap_or_else(|| {
            path.file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "skill".into())
        });
        let inner = ComposeSkill::from_skill(&name, Arc::new(skill), &bytes, &scenario.inner)
            .map_err(to_py)?;
        Ok(Self { inner })
    }

    /// A hand-written go-to-point law toward the centroid of `region` (a stand-in skill).
    #[staticmethod]
    fn go_to(scenario: &PyScenario, region: &str) -> PyResult<Self> {
        Ok(Self {
            inner: ComposeSkill::go_to(&scenario.inner, region).map_err(to_py)?,
        })
    }

    /// The name.
    #[getter]
    fn name(&self) -> &str {
        &self.inner.name
    }

    /// The goal region.
    #[getter]
    fn goal(&self) -> &str {
        &self.inner.goal
    }

    /// SHA-256 of the file (or of the law's description).
    #[getter]
    fn hash(&self) -> &str {
        &self.inner.hash
    }

    /// The law's Lipschitz bound, if known.
    #[getter]
    fn lipschitz(&self) -> Option<f64> {
        self.inner.law.lipschitz_bound()
    }

    /// Physical inputs (before `Proj_U`) for `(N, 3)` states, the network in `precision`
    /// (`"f64"` or `"f32"`; a hand-written law is the same in both); returns `(N, 2)`.
    #[pyo3(signature = (states, *, precision="f64"))]
    fn inputs<'py>(
        &self,
        py: Python<'py>,
        states: &Bound<'py, PyAny>,
        precision: &str,
    ) -> PyResult<Bound<'py, PyAny>> {
        let precision = precision_of(precision)?;
        let x = super::arrays::rows::<3>(states, "states")?;
        let law = self.inner.law_in(precision).clone();
        let u = py.detach(move || {
            let mut u = vec![[0.0; 2]; x.len()];
            law.inputs(&x, &mut u);
            u
        });
        if u.iter().flatten().any(|v| !v.is_finite()) {
            return Err(ShapeError::new_err("the skill produced non-finite inputs"));
        }
        Ok(super::arrays::from_rows(py, &u)?.into_any())
    }

    fn __repr__(&self) -> String {
        format!(
            "ComposeSkill(name={:?}, goal={:?})",
            self.inner.name, self.inner.goal
        )
    }
}

fn skills_of(skills: &[PyRef<'_, PyComposeSkill>]) -> Vec<ComposeSkill> {
    skills.iter().map(|s| s.inner.clone()).collect()
}

/// Calls the Python progress callback with (leg description, step, H̄); cancels on `False`.
fn progress_fn(callback: Option<Py<PyAny>>) -> impl FnMut(&str, Progress) -> bool {
    move |what: &str, p: Progress| match &callback {
        None => true,
        Some(cb) => Python::attach(|py| {
            cb.call1(py, (what, p.step, p.horizon))
                .map(|r| !r.is_truthy(py).is_ok_and(|t| !t) || r.is_none(py))
                .unwrap_or(false)
        }),
    }
}

/// A verification session over a scenario and skills, caching leg results across calls. It may
/// be shared by threads: calls on one session take turns (a lock taken with the GIL released),
/// so concurrent `verify` calls run one after the other and share the cache.
#[pyclass(name = "Verifier", module = "skillweave._core", frozen)]
pub struct PyVerifier {
    inner: Mutex<Verifier>,
}

impl PyVerifier {
    /// Runs `f` on the session, waiting for the lock with the GIL released.
    fn with<T: Send>(&self, py: Python<'_>, f: impl FnOnce(&mut Verifier) -> T + Send) -> T {
        py.detach(|| f(&mut self.inner.lock().unwrap_or_else(|p| p.into_inner())))
    }
}

#[pymethods]
impl PyVerifier {
    #[new]
    fn new(scenario: &PyScenario, skills: Vec<PyRef<'_, PyComposeSkill>>) -> PyResult<Self> {
        Ok(Self {
            inner: Mutex::new(
                Verifier::new(scenario.inner.clone(), skills_of(&skills)).map_err(to_py)?,
            ),
        })
    }

    /// Verifies `task` (a scenario task name or LTL text); returns the certificate (or the
    /// diagnosis, `verified = false`) as JSON text.
    #[pyo3(signature = (task, init=None, samples=600_000, eps=0.03, mode="segment", search="paper",
        seed=0, horizon=50, prefix_lengths=vec![2, 4, 8, 16], max_runs=2000, record_hulls=true,
        confidence=0.9996, scaling=(1.0, 1.0), progress=None, precision="f64",
        proof_grid=(5, 5, 1), proof_max_pieces=20_000, proof_max_errors=24))]
    #[allow(clippy::too_many_arguments)]
    fn verify(
        &self,
        py: Python<'_>,
        task: &str,
        init: Option<&str>,
        samples: usize,
        eps: f64,
        mode: &str,
        search: &str,
        seed: u64,
        horizon: usize,
        prefix_lengths: Vec<usize>,
        max_runs: usize,
        record_hulls: bool,
        confidence: f64,
        scaling: (f64, f64),
        progress: Option<Py<PyAny>>,
        precision: &str,
        proof_grid: (usize, usize, usize),
        proof_max_pieces: usize,
        proof_max_errors: usize,
    ) -> PyResult<String> {
        let mode = Mode::parse(mode).map_err(|e| VerificationError::new_err(e.to_string()))?;
        let precision = NetworkPrecision::parse(precision)
            .map_err(|e| VerificationError::new_err(e.to_string()))?;
        let search = SearchMode::parse(search).map_err(to_py)?;
        let options = VerifyOptions {
            reach: ReachParams {
                num_samples: samples,
                epsilon: eps,
                horizon,
                mode,
                seed,
                scaling: Scaling {
                    position: scaling.0,
                    heading: scaling.1,
                },
                check_initial: false,
                confidence,
            },
            search: SearchParams {
                mode: search,
                seed,
                prefix_lengths,
                max_runs,
            },
            record_hulls,
            precision,
            proof: ProofParams {
                grid: [proof_grid.0, proof_grid.1, proof_grid.2],
                max_pieces: proof_max_pieces,
                max_errors: proof_max_errors,
            },
        };
        options.validate().map_err(to_py)?;
        let inner = &self.inner;
        let text = super::limits::interruptible(py, move || {
            let mut verifier = inner.lock().unwrap_or_else(|p| p.into_inner());
            let spec = verifier.resolve(task, init)?;
            let mut cb = progress_fn(progress);
            let run = verifier.verify(&spec, &options, &mut cb)?;
            Ok::<_, ComposeError>(
                Certificate::build(verifier.scenario(), verifier.skills(), &run).to_json(),
            )
        })?;
        text.map_err(to_py)
    }

    /// The DOT text of the task's (pruned) automaton.
    fn dot(&self, py: Python<'_>, task: &str) -> PyResult<String> {
        self.with(py, |v| Self::dot_of(v, task))
    }

    /// Number of cached leg results.
    fn cache_len(&self, py: Python<'_>) -> usize {
        self.with(py, |v| v.cache_len())
    }

    /// Forgets the cache.
    fn clear_cache(&self, py: Python<'_>) {
        self.with(py, |v| v.clear_cache())
    }

    /// The skills.
    fn skills(&self, py: Python<'_>) -> Vec<PyComposeSkill> {
        self.with(py, |v| {
            v.skills()
                .iter()
                .map(|s| PyComposeSkill { inner: s.clone() })
                .collect()
        })
    }
}

impl PyVerifier {
    fn dot_of(verifier: &Verifier, task: &str) -> PyResult<String> {
        let spec = verifier.resolve(task, None).or_else(|_| {
            Ok::<_, ComposeError>(crate::compose::TaskSpec {
                name: None,
                formula: task.into(),
                init: InitialSet {
                    name: String::new(),
                    lower: [0.0; 3],
                    upper: [0.0; 3],
                },
            })
        });
        let formula = spec.map(|s| s.formula).unwrap_or_else(|_| task.into());
        Ok(verifier.graph(&formula).map_err(to_py)?.dfa.to_dot())
    }
}

/// The noise process named by `noise`: a kind's name, or a bool (`True`: `iid`, `False`: `none`).
fn noise_kind(noise: &Bound<'_, PyAny>) -> PyResult<NoiseKind> {
    if let Ok(b) = noise.extract::<bool>() {
        return Ok(if b { NoiseKind::Iid } else { NoiseKind::None });
    }
    let name: String = noise.extract().map_err(|_| {
        VerificationError::new_err(format!(
            "noise must be one of none, iid, corners, switching, adversarial, got {noise}"
        ))
    })?;
    NoiseKind::parse(&name).map_err(to_py)
}

/// Monte-Carlo rollouts of a certificate's strategy in the batch simulator, the skills' networks
/// in the certified precision, under the noise process `noise`, measured against the sets of
/// `tube` (`certified`, the default, or `search`: the search's own legs re-run from their
/// recorded seeds, `certificate::tube`); returns the statistics as JSON text (see
/// `compose::rollout::RolloutStats`, with the key `tube` added). `progress(what, step, horizon)`
/// is called during the re-run of the search's legs and, under `adversarial` noise, while the
/// adversary plans (`what` names the phase, `step`/`horizon` are robots planned / robots); an
/// exception from it stops the run.
#[pyfunction]
#[pyo3(signature = (certificate, scenario, skills, robots=10_000, seed=0, noise=None, keep=0, tube=None, progress=None))]
#[allow(clippy::too_many_arguments)]
fn rollout_certificate(
    py: Python<'_>,
    certificate: &str,
    scenario: &PyScenario,
    skills: Vec<PyRef<'_, PyComposeSkill>>,
    robots: usize,
    seed: u64,
    noise: Option<&Bound<'_, PyAny>>,
    keep: usize,
    tube: Option<&str>,
    progress: Option<Py<PyAny>>,
) -> PyResult<String> {
    let noise = noise.map_or(Ok(NoiseKind::Iid), noise_kind)?;
    let tube = tube
        .map_or(Ok(Tube::Certified), Tube::parse)
        .map_err(to_py)?;
    let cert = Certificate::from_json(certificate).map_err(cert_to_py)?;
    let precision = cert.parameters.precision;
    let skills: Vec<ComposeSkill> = skills_of(&skills)
        .iter()
        .map(|s| s.at_precision(precision))
        .collect();
    let sc = scenario.inner.clone();
    super::limits::interruptible(py, move || {
        cert.inputs_match(&sc, &skills)
            .map_err(cert_to_py_detached)?;
        let mut cb = |what: &str, p: Progress| match &progress {
            None => true,
            Some(f) => Python::attach(|py| f.call1(py, (what, p.step, p.horizon)).is_ok()),
        };
        let plan = cert
            .validation_plan(tube, &sc, &skills, &mut cb)
            .map_err(cert_to_py_detached)?;
        let v = Verifier::new(sc.clone(), skills.clone()).map_err(Detached::Compose)?;
        let graph = v.graph(&cert.task.formula).map_err(Detached::Compose)?;
        let init = cert.task.initial_set();
        let cfg = RolloutConfig {
            robots,
            seed,
            noise,
            keep,
        };
        let stats = rollout_reporting(&sc, &skills, &graph.dfa, &plan, &init, &cfg, &mut cb)
            .map_err(Detached::Compose)?;
        let mut json = serde_json::to_value(&stats).expect("stats serialise");
        json["tube"] = serde_json::Value::from(tube.as_str());
        Ok(json.to_string())
    })?
    .map_err(|e: Detached| match e {
        Detached::Compose(c) => to_py(c),
        Detached::Certificate(c) => cert_to_py(c),
    })
}

/// Errors carried out of a GIL-free section.
enum Detached {
    Compose(ComposeError),
    Certificate(CertificateError),
}

fn cert_to_py_detached(e: CertificateError) -> Detached {
    Detached::Certificate(e)
}

/// Adds the composer's classes and functions.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyComposeSkill>()?;
    m.add_class::<PyVerifier>()?;
    m.add_function(wrap_pyfunction!(rollout_certificate, m)?)?;
    Ok(())
}
