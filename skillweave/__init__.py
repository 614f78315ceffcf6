"""skillweave: certified temporal composition of neural-network skills for co-safe LTL tasks.

This package is the Python face of the Rust core (``skillweave._core``): it re-exports the core's
classes, functions and typed exceptions. The Gymnasium environments live in :mod:`envs` and skill
training/export in :mod:`agents`.
"""

from __future__ import annotations

from skillweave import _core
from skillweave._core import (
    AutomatonError,
    CertificateError,
    CertificateFormatError,
    ComposeSkill,
    Dfa,
    Formula,
    FormulaError,
    GeometryError,
    Guard,
    InputFileError,
    LimitError,
    ParameterError,
    ProofUnsupportedError,
    ReachAvoidEdge,
    ReachError,
    ReachParams,
    ScenarioError,
    ShapeError,
    Skill,
    SkillError,
    SkillFileError,
    SkillweaveError,
    Unrolled,
    VerificationError,
    Verifier,
    VerifyOptions,
    get_limits,
    load_skill,
    read_input,
    set_limits,
)
from skillweave.certificate import (
    Bound,
    BoundKind,
    Certificate,
    CheckReport,
    CheckResult,
    Diagnosis,
    Document,
    RolloutStats,
    VerdictKind,
)
from skillweave.verification import check, validate, verify

__version__: str = _core.__version__

__all__ = [
    "AutomatonError",
    "Bound",
    "BoundKind",
    "Certificate",
    "CertificateError",
    "CertificateFormatError",
    "CheckReport",
    "CheckResult",
    "ComposeSkill",
    "Dfa",
    "Diagnosis",
    "Document",
    "Formula",
    "FormulaError",
    "GeometryError",
    "Guard",
    "InputFileError",
    "LimitError",
    "ParameterError",
    "ProofUnsupportedError",
    "ReachAvoidEdge",
    "ReachError",
    "ReachParams",
    "RolloutStats",
    "ScenarioError",
    "ShapeError",
    "Skill",
    "SkillError",
    "SkillFileError",
    "SkillweaveError",
    "Unrolled",
    "VerificationError",
    "VerdictKind",
    "Verifier",
    "VerifyOptions",
    "__version__",
    "check",
    "get_limits",
    "load_skill",
    "read_input",
    "set_limits",
    "validate",
    "verify",
]
