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
    ProofUnsupportedError,
    ReachAvoidEdge,
    ScenarioError,
    ShapeError,
    Skill,
    SkillError,
    SkillweaveError,
    Unrolled,
    VerificationError,
    Verifier,
    get_limits,
    load_skill,
    read_input,
    set_limits,
)
from skillweave.verify import Certificate, CheckResult, Diagnosis, check, validate, verify

__version__: str = _core.__version__

__all__ = [
    "AutomatonError",
    "Certificate",
    "CertificateError",
    "CertificateFormatError",
    "CheckResult",
    "ComposeSkill",
    "Dfa",
    "Diagnosis",
    "Formula",
    "FormulaError",
    "GeometryError",
    "Guard",
    "InputFileError",
    "LimitError",
    "ProofUnsupportedError",
    "ReachAvoidEdge",
    "ScenarioError",
    "ShapeError",
    "Skill",
    "SkillError",
    "SkillweaveError",
    "Unrolled",
    "VerificationError",
    "Verifier",
    "__version__",
    "check",
    "get_limits",
    "load_skill",
    "read_input",
    "set_limits",
    "validate",
    "verify",
]
