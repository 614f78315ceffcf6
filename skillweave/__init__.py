"""skillweave: certified temporal composition of neural-network skills for co-safe LTL tasks.

This package is the Python face of the Rust core (``skillweave._core``): it re-exports the core's
classes, functions and typed exceptions. The Gymnasium environments live in :mod:`envs` and skill
training/export in :mod:`agents`.
"""

from __future__ import annotations

from skillweave import _core
from skillweave._core import (
    Dfa,
    Formula,
    FormulaError,
    GeometryError,
    Guard,
    ReachAvoidEdge,
    ScenarioError,
    ShapeError,
    Skill,
    SkillError,
    SkillweaveError,
    Unrolled,
    load_skill,
)

__version__: str = _core.__version__

__all__ = [
    "Dfa",
    "Formula",
    "FormulaError",
    "GeometryError",
    "Guard",
    "ReachAvoidEdge",
    "ScenarioError",
    "ShapeError",
    "Skill",
    "SkillError",
    "SkillweaveError",
    "Unrolled",
    "__version__",
    "load_skill",
]
