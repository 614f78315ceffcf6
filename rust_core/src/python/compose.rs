//! Python bindings for [`crate::compose`]: `ComposeSkill` (a trained skill file or a hand-written
//! go-to law, with its hash), `Verifier` (the session with its cache; `verify` returns the
//! certificate or diagnosis document as a Python object tree, with the GIL released during the
//! search and reacquired only for the progress callback) and `rollout_certificate` (batch
//! Monte-Carlo rollouts). Composer errors raise `VerificationError` (a skill without a
//! relaxation in `proven` mode its subclass `ProofUnsupportedError`, a bad parameter
//! `ParameterError`, a skill file that does not load `SkillFileError`), certificate errors
//! `CertificateError`.

use std::path::PathBuf;
use std::sync::{Arc, Mutex};

use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::errors::{
    parameter_error, skill_file_error, CertificateError as PyCertificateError,
    CertificateFormatError, ProofUnsupportedError, ShapeError, VerificationError,
};
use super::options::{apply_verify, precision_of, PyVerifyOptions};
use super::progress::Callback;
use super::scenario::PyScenario;
use crate::certificate::{Certificate, CertificateError, Tube};
use crate::compose::rollout::{rollout_reporting, RolloutConfig};
use crate::compose::rollout_noise::NoiseKind;
use crate::compose::{ComposeError, ComposeSkill, Verifier};
use crate::reach::{Progress, ReachError};
use crate::scenario::InitialSet;

impl From<ComposeError> for PyErr {
    fn from(e: ComposeError) -> Self {
        to_py(e)
    }
}

/// Maps a composer error to `VerificationError` (a skill the proof engine has no relaxation
/// for to its subclass `ProofUnsupportedError`).
pub(crate) fn to_py(e: ComposeError) -> PyErr {
    if let ComposeError::Proof(p @ crate::proof::ProofError::NoRelaxation { .. }) = &e {
        return ProofUnsupportedError::new_err(format!("proven mode: {p}"));
    }
    if let Some(p) = Python::attach(|py| super::limits::special(py, &e)) {
        return p;
    }
    match &e {
        ComposeError::Param { .. }
        | ComposeError::Proof(crate::proof::ProofError::Param { .. })
        | ComposeError::Reach {
            source: ReachError::InvalidParam { .. },
            ..
        } => parameter_error(e.to_string()),
        _ => VerificationError::new_err(e.to_string()),
    }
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
                .map_err(|e| skill_file_error(e.to_string()))?;
        let skill = crate::policy::skill_from_bytes(&bytes, Some(&scenario.inner.hash()))
            .map_err(|e| skill_file_error(format!("skill file {}: {e}", path.display())))?;
        let name = name.unwrap_or_else(|| {
            path.file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "skill".into())
        });
        let inner = ComposeSkill::from_skill(&name, Arc::new(skill), &bytes, &scenario.inner)?;
        Ok(Self { inner })
    }

    /// A hand-written go-to-point law toward the centroid of `region` (a stand-in skill).
    #[staticmethod]
    fn go_to(scenario: &PyScenario, region: &str) -> PyResult<Self> {
        Ok(Self {
            inner: ComposeSkill::go_to(&scenario.inner, region)?,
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
            inner: Mutex::new(Verifier::new(scenario.inner.clone(), skills_of(&skills))?),
        })
    }

    /// Verifies `task` (a scenario task name or LTL text); returns the certificate (or the
    /// diagnosis, `verified = false`) document as a Python object tree. The options are
    /// `options` (a `VerifyOptions`; default: the core's) with the keyword `overrides` (the
    /// `VerifyOptions` fields), built and checked as `VerifyOptions(...)` does
    /// (`ParameterError`). `progress(what, step, horizon)`: the one contract of
    /// `python::progress`. `skills_folder` is recorded in the document (where the skills came
    /// from).
    #[pyo3(signature = (task, init=None, *, options=None, progress=None, skills_folder=None, **overrides))]
    #[allow(clippy::too_many_arguments)]
    fn verify<'py>(
        &self,
        py: Python<'py>,
        task: &str,
        init: Option<&str>,
        options: Option<PyRef<'_, PyVerifyOptions>>,
        progress: Option<Py<PyAny>>,
        skills_folder: Option<String>,
        overrides: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let base = options.map(|o| o.inner.clone()).unwrap_or_default();
        let options = apply_verify(base, overrides, "Verifier.verify()")?;
        let inner = &self.inner;
        let callback = Callback::new(progress);
        let doc = super::limits::interruptible(py, || {
            let mut verifier = inner.lock().unwrap_or_else(|p| p.into_inner());
            let spec = verifier.resolve(task, init)?;
            let mut cb =
                |what: &str, p: Progress| callback.call((what.to_string(), p.step, p.horizon));
            let run = verifier.verify(&spec, &options, &mut cb)?;
            let mut doc = Certificate::build(verifier.scenario(), verifier.skills(), &run);
            doc.skills_folder = skills_folder;
            Ok::<_, ComposeError>(doc)
        });
        let doc = callback.finish(doc)??;
        super::convert::to_py(py, &doc)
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
        Ok(verifier.graph(&formula)?.dfa.to_dot())
    }
}

/// The noise process named by `noise`: a kind's name, or a bool (`True`: `iid`, `False`: `none`).
fn noise_kind(noise: &Bound<'_, PyAny>) -> PyResult<NoiseKind> {
    if let Ok(b) = noise.extract::<bool>() {
        return Ok(if b { NoiseKind::Iid } else { NoiseKind::None });
    }
    let name: String = noise.extract().map_err(|_| {
        parameter_error(format!(
            "noise must be one of none, iid, corners, switching, adversarial, got {noise}"
        ))
    })?;
    NoiseKind::parse(&name).map_err(|e| parameter_error(e.to_string()))
}

/// Monte-Carlo rollouts of a certificate's strategy (a document dict or JSON text) in the batch
/// simulator, the skills' networks in the certified precision, under the noise process `noise`,
/// measured against the sets of `tube` (`certified`, the default, or `search`: the search's own
/// legs re-run from their recorded seeds, `certificate::tube`); returns the statistics as a dict
/// (see `compose::rollout::RolloutStats`, with the key `tube` added). `progress(what, step,
/// horizon)` is called during the re-run of the search's legs and, under `adversarial` noise,
/// while the adversary plans (`what` names the phase, `step`/`horizon` are robots planned /
/// robots): the one contract of `python::progress`.
#[pyfunction]
#[pyo3(signature = (certificate, scenario, skills, robots=10_000, seed=0, noise=None, keep=0, tube=None, progress=None))]
#[allow(clippy::too_many_arguments)]
fn rollout_certificate<'py>(
    py: Python<'py>,
    certificate: &Bound<'py, PyAny>,
    scenario: &PyScenario,
    skills: Vec<PyRef<'_, PyComposeSkill>>,
    robots: usize,
    seed: u64,
    noise: Option<&Bound<'_, PyAny>>,
    keep: usize,
    tube: Option<&str>,
    progress: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let noise = noise.map_or(Ok(NoiseKind::Iid), noise_kind)?;
    let tube = tube
        .map_or(Ok(Tube::Certified), Tube::parse)
        .map_err(|e| parameter_error(e.to_string()))?;
    let cert = super::certificate::document(certificate)?;
    let precision = cert.parameters.precision;
    let skills: Vec<ComposeSkill> = skills_of(&skills)
        .iter()
        .map(|s| s.at_precision(precision))
        .collect();
    let sc = scenario.inner.clone();
    let callback = Callback::new(progress);
    let stats = super::limits::interruptible(py, || {
        cert.inputs_match(&sc, &skills)
            .map_err(Detached::Certificate)?;
        let mut cb = |what: &str, p: Progress| callback.call((what.to_string(), p.step, p.horizon));
        let plan = cert
            .validation_plan(tube, &sc, &skills, &mut cb)
            .map_err(Detached::Certificate)?;
        let v = Verifier::new(sc.clone(), skills.clone()).map_err(Detached::Compose)?;
        let graph = v.graph(&cert.task.formula).map_err(Detached::Compose)?;
        let init = cert.task.initial_set();
        let cfg = RolloutConfig {
            robots,
            seed,
            noise,
            keep,
        };
        rollout_reporting(&sc, &skills, &graph.dfa, &plan, &init, &cfg, &mut cb)
            .map_err(Detached::Compose)
    });
    let stats = callback.finish(stats)?.map_err(|e: Detached| match e {
        Detached::Compose(c) => to_py(c),
        Detached::Certificate(c) => cert_to_py(c),
    })?;
    let d = super::convert::to_py(py, &stats)?;
    d.set_item("tube", tube.as_str())?;
    Ok(d)
}

/// Errors carried out of a GIL-free section.
enum Detached {
    Compose(ComposeError),
    Certificate(CertificateError),
}

/// Adds the composer's classes and functions.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyComposeSkill>()?;
    m.add_class::<PyVerifier>()?;
    m.add_function(wrap_pyfunction!(rollout_certificate, m)?)?;
    Ok(())
}
