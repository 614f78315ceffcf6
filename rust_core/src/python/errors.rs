//! Typed Python exceptions for every core error family. All subclass `SkillweaveError`, which
//! subclasses `ValueError`, so `except ValueError` keeps working for callers that do not care.
//!
//! Two errors are the same whatever the entry point (`reach`, `Verifier.verify`,
//! `skillweave.verify`, `load_skill`, `ComposeSkill.from_file`, the CLI): a bad parameter value
//! (ε, M, H̄, mode, precision, ...) raises [`parameter_error`] (`ParameterError`) and a skill
//! file that does not load [`skill_file_error`] (`SkillFileError`). Each subclasses every class
//! those entry points raised before (`ParameterError`: `ReachError`, `VerificationError`,
//! `SkillError`; `SkillFileError`: `SkillError`, `VerificationError`), so existing `except`
//! clauses keep working.

use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyTuple, PyType};

create_exception!(
    _core,
    SkillweaveError,
    PyValueError,
    "Base class of every error raised by the skillweave core."
);
create_exception!(
    _core,
    ScenarioError,
    SkillweaveError,
    "A scenario file or value is malformed; the message names the file, field and value."
);
create_exception!(
    _core,
    FormulaError,
    SkillweaveError,
    "An LTL formula does not parse, is not co-safe, or names an unknown proposition."
);
create_exception!(
    _core,
    AutomatonError,
    SkillweaveError,
    "An automaton file (HOA v1) does not parse or is not a deterministic reachability automaton; \
     the message names the line."
);
create_exception!(
    _core,
    ShapeError,
    SkillweaveError,
    "An array argument has the wrong shape or contains non-finite values."
);
create_exception!(
    _core,
    GeometryError,
    SkillweaveError,
    "A region or set is geometrically invalid (empty, inverted, non-convex, ...)."
);

create_exception!(
    _core,
    SkillError,
    SkillweaveError,
    "A skill file is malformed or does not fit (tensor shapes, metadata fields, scenario hash)."
);
create_exception!(
    _core,
    ReachError,
    SkillweaveError,
    "A reachability computation was given bad parameters, a bad start, or was cancelled."
);

create_exception!(
    _core,
    VerificationError,
    SkillweaveError,
    "A verification could not run (bad task, parameters, skills or initial set); not a verdict."
);

create_exception!(
    _core,
    ProofUnsupportedError,
    VerificationError,
    "Proven mode: a skill uses a map the proof engine has no sound relaxation for (an activation, \
     action kind, observation transform, or a hand-written law); the message names the skill \
     and the map."
);

create_exception!(
    _core,
    CertificateError,
    SkillweaveError,
    "A certificate is malformed or cannot be used (the message names the field)."
);

create_exception!(
    _core,
    CertificateFormatError,
    CertificateError,
    "A certificate is unreadable: not JSON, another format or version, or a field missing or of \
     the wrong type (the message names the field)."
);

const PARAMETER_DOC: &str =
    "A parameter value is out of its range or unknown (epsilon, num_samples, \
horizon, mode, search, precision, ...); the message names the parameter and the value. Raised the \
same by every entry point.";
const SKILL_FILE_DOC: &str =
    "A skill file does not load or does not fit the scenario (unreadable, \
malformed, another scenario's hash); the message names the file. Raised the same by every entry \
point.";

static PARAMETER_ERROR: PyOnceLock<Py<PyType>> = PyOnceLock::new();
static SKILL_FILE_ERROR: PyOnceLock<Py<PyType>> = PyOnceLock::new();

/// A class `name(*bases)` of the extension module, made once.
fn derived<'py>(
    py: Python<'py>,
    cell: &'static PyOnceLock<Py<PyType>>,
    name: &str,
    doc: &str,
    bases: Vec<Bound<'py, PyType>>,
) -> PyResult<Bound<'py, PyType>> {
    let ty = cell.get_or_try_init(py, || -> PyResult<Py<PyType>> {
        let dict = PyDict::new(py);
        dict.set_item("__doc__", doc)?;
        dict.set_item("__module__", "skillweave._core")?;
        let t = py.import("builtins")?.getattr("type")?.call1((
            name,
            PyTuple::new(py, bases)?,
            dict,
        ))?;
        Ok(t.cast_into::<PyType>()?.unbind())
    })?;
    Ok(ty.bind(py).clone())
}

fn parameter_type(py: Python<'_>) -> PyResult<Bound<'_, PyType>> {
    derived(
        py,
        &PARAMETER_ERROR,
        "ParameterError",
        PARAMETER_DOC,
        vec![
            py.get_type::<ReachError>(),
            py.get_type::<VerificationError>(),
            py.get_type::<SkillError>(),
        ],
    )
}

fn skill_file_type(py: Python<'_>) -> PyResult<Bound<'_, PyType>> {
    derived(
        py,
        &SKILL_FILE_ERROR,
        "SkillFileError",
        SKILL_FILE_DOC,
        vec![
            py.get_type::<SkillError>(),
            py.get_type::<VerificationError>(),
        ],
    )
}

fn raise(make: fn(Python<'_>) -> PyResult<Bound<'_, PyType>>, message: String) -> PyErr {
    Python::attach(|py| match make(py) {
        Ok(t) => PyErr::from_type(t, message),
        Err(e) => e,
    })
}

/// `ParameterError(message)`: a bad parameter value, whatever the entry point.
pub(crate) fn parameter_error(message: impl Into<String>) -> PyErr {
    raise(parameter_type, message.into())
}

/// `SkillFileError(message)`: a skill file that does not load, whatever the entry point.
pub(crate) fn skill_file_error(message: impl Into<String>) -> PyErr {
    raise(skill_file_type, message.into())
}

/// Adds the exception classes to the extension module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("ParameterError", parameter_type(py)?)?;
    m.add("SkillFileError", skill_file_type(py)?)?;
    m.add("SkillweaveError", py.get_type::<SkillweaveError>())?;
    m.add("ScenarioError", py.get_type::<ScenarioError>())?;
    m.add("FormulaError", py.get_type::<FormulaError>())?;
    m.add("AutomatonError", py.get_type::<AutomatonError>())?;
    m.add("ShapeError", py.get_type::<ShapeError>())?;
    m.add("GeometryError", py.get_type::<GeometryError>())?;
    m.add("SkillError", py.get_type::<SkillError>())?;
    m.add("ReachError", py.get_type::<ReachError>())?;
    m.add("VerificationError", py.get_type::<VerificationError>())?;
    m.add(
        "ProofUnsupportedError",
        py.get_type::<ProofUnsupportedError>(),
    )?;
    m.add("CertificateError", py.get_type::<CertificateError>())?;
    m.add(
        "CertificateFormatError",
        py.get_type::<CertificateFormatError>(),
    )?;
    Ok(())
}
