"""The parity gate every skill import and export passes, and the atomic writer behind it.

Owns what makes a converted network trustworthy (the lesson of NNV's unsound ONNX import): a
conversion is written only after skillweave's Rust evaluation of the skill and the reference
implementation (``onnxruntime`` for ONNX, torch for ``nn.Sequential``) agree on at least
:data:`MIN_STATES` states sampled uniformly over the scenario's workspace (headings in [-π, π)),
within :data:`TOLERANCE` on every action component. The tolerance, the measured maximum and the
worst state are recorded in the skill's metadata (``training.parity``); a failure raises
:class:`ParityError` naming the worst state, and nothing is written. Files are written atomically
(a temporary file in the same folder, then ``os.replace``), so a failure never leaves a
half-written file.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from skillweave._core import ObservationTransform, Scenario, Skill
from skillweave._types import F64, Precision
from skillweave.outputs import write_atomic as write_atomic  # the importers and exporters use it

TOLERANCE: float = 1e-6
"""Largest accepted |skillweave − reference| on any action component."""

MIN_STATES: int = 10_000
"""Fewest states the gate compares on."""


class InteropError(ValueError):
    """A model cannot be imported or exported (unsupported or malformed graph, module or skill);
    the message names the node, tensor, field or state."""


class ParityError(InteropError):
    """The converted network disagrees with the reference beyond the tolerance; nothing written.

    ``max_error`` is the measured maximum, ``worst_state`` the state (x, y, θ) where it occurs,
    ``tolerance`` the bound it exceeds."""

    def __init__(
        self, what: str, max_error: float, worst_state: F64, tolerance: float, reference: str
    ) -> None:
        self.max_error = float(max_error)
        self.worst_state = np.asarray(worst_state, dtype=np.float64)
        self.tolerance = float(tolerance)
        x, y, th = (float(v) for v in self.worst_state)
        super().__init__(
            f"{what}: skillweave and {reference} differ by {self.max_error:.3e} > tolerance "
            f"{tolerance:.0e} at state (x={x:.6g}, y={y:.6g}, θ={th:.6g}); nothing written"
        )


@dataclass(frozen=True)
class ParityReport:
    """What the gate measured (recorded as ``training.parity`` in the skill metadata)."""

    reference: str
    states: int
    seed: int
    tolerance: float
    max_abs_error: float
    worst_state: tuple[float, float, float]
    precision: str

    def to_json(self) -> dict[str, Any]:
        return {
            "reference": self.reference,
            "states": self.states,
            "seed": self.seed,
            "tolerance": self.tolerance,
            "max_abs_error": self.max_abs_error,
            "worst_state": list(self.worst_state),
            "precision": self.precision,
            "sampling": "uniform over the workspace box, heading in [-pi, pi)",
        }


def gate_states(scenario: Scenario, goal: str, n: int, seed: int) -> tuple[F64, F64]:
    """``n`` workspace states and their observations, rounded to float32 (what a float32 network
    reads), through the Rust transform of the skill's goal."""
    if n < MIN_STATES:
        raise InteropError(f"the parity gate needs at least {MIN_STATES:,} states, got {n:,}")
    from agents.parity import random_states

    states = random_states(scenario, n, seed)
    obs = ObservationTransform(scenario, goal)(states)
    return states, obs.astype(np.float32).astype(np.float64)


def check_parity(
    what: str,
    got: F64,
    want: F64,
    states: F64,
    *,
    reference: str,
    seed: int,
    precision: str,
    tolerance: float = TOLERANCE,
) -> ParityReport:
    """Compares (M, 2) actions; raises :class:`ParityError` at the worst state, else reports."""
    got = np.asarray(got, dtype=np.float64)
    want = np.asarray(want, dtype=np.float64)
    if got.shape != want.shape:
        raise InteropError(f"{what}: skillweave gives {got.shape}, {reference} gives {want.shape}")
    err = np.abs(got - want).max(axis=1)
    bad = ~np.isfinite(want).all(axis=1)
    err[bad] = np.inf
    worst = int(np.argmax(err))
    report = ParityReport(
        reference=reference,
        states=int(len(states)),
        seed=int(seed),
        tolerance=float(tolerance),
        max_abs_error=float(err[worst]),
        worst_state=(float(states[worst, 0]), float(states[worst, 1]), float(states[worst, 2])),
        precision=precision,
    )
    if not err[worst] <= tolerance:
        raise ParityError(what, err[worst], states[worst], tolerance, reference)
    return report


def skill_actions(skill: Skill, obs: F64, precision: Precision = "f64") -> F64:
    """The skill's actions on observations (Rust, GIL released)."""
    return np.asarray(skill.evaluate(obs, precision=precision))
