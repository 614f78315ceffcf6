//! Python bindings for [`crate::certificate`]: `check_certificate` (regenerate a certificate from
//! its recorded inputs and compare; the report names the first differing field, malformed
//! documents raise `CertificateFormatError` naming the field) and
//! `parse_certificate` (validate the format and version, return normalised JSON),
//! `certificate_scenario` (the scenario a document carries) and
//! `certificate_admitted_states` (the DFA states the document admits at every step).

use pyo3::prelude::*;

use super::compose::{cert_to_py, PyComposeSkill};
use super::scenario::PyScenario;
use crate::certificate::{check_json, Certificate};

/// Checks a certificate (JSON text) with the skills by regenerating it, against `scenario` when
/// given (else the one the document carries); returns the check report as JSON text (`checks`,
/// the first `mismatch`). `seed`: also re-run the strategy with that session seed's certifying
/// seeds (reported as `reseeded`).
#[pyfunction]
#[pyo3(signature = (certificate, scenario, skills, seed=None, progress=None))]
fn check_certificate(
    py: Python<'_>,
    certificate: &str,
    scenario: Option<PyRef<'_, PyScenario>>,
    skills: Vec<PyRef<'_, PyComposeSkill>>,
    seed: Option<u64>,
    progress: Option<Py<PyAny>>,
) -> PyResult<String> {
    let skills: Vec<_> = skills.iter().map(|s| s.inner.clone()).collect();
    let sc = scenario.map(|s| s.inner.clone());
    let text = certificate.to_string();
    super::limits::interruptible(py, move || {
        let mut cb = |what: &str, p: crate::reach::Progress| match &progress {
            None => true,
            Some(f) => Python::attach(|py| f.call1(py, (what, p.step, p.horizon)).is_ok()),
        };
        check_json(&text, sc.as_ref(), &skills, seed, &mut cb)
            .map(|r| serde_json::to_string(&r).expect("report serialises"))
    })?
    .map_err(cert_to_py)
}

/// The scenario a certificate (JSON text) carries: its `scenario.toml`, checked against the
/// recorded hash, or for a version-2 document the built-in scenario it names;
/// `CertificateError` naming the field otherwise (a name is never opened as a path).
#[pyfunction]
fn certificate_scenario(text: &str) -> PyResult<PyScenario> {
    let cert = Certificate::from_json(text).map_err(cert_to_py)?;
    Ok(PyScenario {
        inner: cert.scenario().map_err(cert_to_py)?,
    })
}

/// Parses and validates a certificate; returns it re-serialised (pretty JSON).
#[pyfunction]
fn parse_certificate(text: &str) -> PyResult<String> {
    Ok(Certificate::from_json(text).map_err(cert_to_py)?.to_json())
}

/// The DFA states a certificate (JSON text) admits after reading `L(x_0..x_t)`, `t = 0..F`: per
/// step `(state, early)`, `early` being the target a settling leg may enter before its last step.
#[pyfunction]
fn certificate_admitted_states(text: &str) -> PyResult<Vec<(usize, Option<usize>)>> {
    let cert = Certificate::from_json(text).map_err(cert_to_py)?;
    Ok(cert
        .admitted_states()
        .into_iter()
        .map(|a| (a.state, a.early))
        .collect())
}

/// Adds the certificate functions.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(check_certificate, m)?)?;
    m.add_function(wrap_pyfunction!(parse_certificate, m)?)?;
    m.add_function(wrap_pyfunction!(certificate_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(certificate_admitted_states, m)?)?;
    Ok(())
}
