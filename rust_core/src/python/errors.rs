//! Typed Python exceptions for every core error family. All subclass `SkillweaveError`, which
//! subclasses `ValueError`, so `except ValueError` keeps working for callers that do not care.

use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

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

/// Adds the exception classes to the extension module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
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
