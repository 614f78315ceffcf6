//! Python bindings for [`crate::certificate`]. Documents cross as Python object trees
//! ([`super::convert`]), never as JSON text; the text is read and written only by
//! `certificate_from_json` / `certificate_to_json` (what `Certificate.load`/`save` use).
//! `check_certificate` (regenerate a certificate from its recorded inputs and compare; the report
//! names the first differing field, malformed documents raise `CertificateFormatError` naming
//! the field), `parse_certificate` (validate the format, version and schema of a document),
//! `certificate_scenario` (the scenario a document carries) and `certificate_admitted_states`
//! (the DFA states the document admits at every step).

use pyo3::prelude::*;
use serde_json::Value;

use super::compose::{cert_to_py, PyComposeSkill};
use super::progress::Callback;
use super::scenario::PyScenario;
use crate::certificate::{check, Certificate, CertificateError};

impl From<CertificateError> for PyErr {
    fn from(e: CertificateError) -> Self {
        cert_to_py(e)
    }
}

/// The document `obj` as a JSON value: a Python object tree (a dict), or JSON text.
pub(crate) fn document_value(obj: &Bound<'_, PyAny>) -> PyResult<Value> {
    if let Ok(text) = obj.extract::<String>() {
        return Ok(Certificate::json_value(&text)?);
    }
    super::convert::from_py(obj, "certificate")
}

/// The document `obj` (a dict or JSON text), parsed and validated by the schema.
pub(crate) fn document(obj: &Bound<'_, PyAny>) -> PyResult<Certificate> {
    Ok(Certificate::from_value(&document_value(obj)?)?)
}

/// Checks a certificate (a document dict, or JSON text as read) with the skills by regenerating
/// it, against `scenario` when given (else the one the document carries); returns the check
/// report (`checks`, the first `mismatch`, ...). `seed`: also re-run the strategy with that
/// session seed's certifying seeds (reported as `reseeded`). `progress(what, step, horizon)`:
/// the one contract of `python::progress`.
#[pyfunction]
#[pyo3(signature = (certificate, scenario, skills, seed=None, progress=None))]
fn check_certificate<'py>(
    py: Python<'py>,
    certificate: &Bound<'py, PyAny>,
    scenario: Option<PyRef<'_, PyScenario>>,
    skills: Vec<PyRef<'_, PyComposeSkill>>,
    seed: Option<u64>,
    progress: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let value = document_value(certificate)?;
    let skills: Vec<_> = skills.iter().map(|s| s.inner.clone()).collect();
    let sc = scenario.map(|s| s.inner.clone());
    let callback = Callback::new(progress);
    let report = super::limits::interruptible(py, || {
        let mut cb = |what: &str, p: crate::reach::Progress| {
            callback.call((what.to_string(), p.step, p.horizon))
        };
        check(&value, sc.as_ref(), &skills, seed, &mut cb)
    });
    let report = callback.finish(report)??;
    super::convert::to_py(py, &report)
}

/// The scenario a certificate (a document dict or JSON text) carries: its `scenario.toml`,
/// checked against the recorded hash, or for a version-2 document the built-in scenario it
/// names; `CertificateError` naming the field otherwise (a name is never opened as a path).
#[pyfunction]
fn certificate_scenario(certificate: &Bound<'_, PyAny>) -> PyResult<PyScenario> {
    Ok(PyScenario {
        inner: document(certificate)?.scenario()?,
    })
}

/// Validates a document (a dict or JSON text: format, version, every field by the schema;
/// `CertificateFormatError` naming the field) and returns it as the core reads it (a dict).
#[pyfunction]
fn parse_certificate<'py>(
    py: Python<'py>,
    certificate: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    super::convert::to_py(py, &document(certificate)?)
}

/// Reads a document from JSON text (`parse_certificate` of the text): what `load` uses.
#[pyfunction]
fn certificate_from_json<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyAny>> {
    super::convert::to_py(py, &Certificate::from_json(text)?)
}

/// A document (a dict) as the core writes it (pretty JSON text): what `save` uses.
#[pyfunction]
fn certificate_to_json(certificate: &Bound<'_, PyAny>) -> PyResult<String> {
    Ok(document(certificate)?.to_json())
}

/// The DFA states a certificate (a document dict or JSON text) admits after reading
/// `L(x_0..x_t)`, `t = 0..F`: per step `(state, early)`, `early` being the target a settling leg
/// may enter before its last step.
#[pyfunction]
fn certificate_admitted_states(
    certificate: &Bound<'_, PyAny>,
) -> PyResult<Vec<(usize, Option<usize>)>> {
    Ok(document(certificate)?
        .admitted_states()
        .into_iter()
        .map(|a| (a.state, a.early))
        .collect())
}

/// Adds the certificate functions.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(check_certificate, m)?)?;
    m.add_function(wrap_pyfunction!(parse_certificate, m)?)?;
    m.add_function(wrap_pyfunction!(certificate_from_json, m)?)?;
    m.add_function(wrap_pyfunction!(certificate_to_json, m)?)?;
    m.add_function(wrap_pyfunction!(certificate_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(certificate_admitted_states, m)?)?;
    Ok(())
}
