"""Chaining reach-avoid transitions, and the initial box of a scenario, over the ε-RandUP engine.

The engine itself is :func:`skillweave._core.reach` (one DFA transition); this module adds the
initial box of a scenario and the chaining of transitions as the paper does it (the next
transition starts from the previous one's final set, or from its particles in trajectory mode).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from os import PathLike

from skillweave._core import (
    ComposeSkill,
    ConstantInput,
    GoToPoint,
    ReachResult,
    ReachSet,
    Scenario,
    Skill,
    reach,
)

GuardSpec = Sequence[tuple[Sequence[str], Sequence[str]]]
Law = GoToPoint | ConstantInput | Skill | ComposeSkill | str | PathLike[str]
"""What drives a leg: a hand-written law, a loaded skill, the composer's skill, or a skill file."""


def initial_box(scenario: Scenario, name: str) -> ReachSet:
    """The scenario's initial set ``name`` as a box :class:`ReachSet`."""
    init = scenario.initial_sets[name]
    return ReachSet.box(init.lower, init.upper)


@dataclass(frozen=True)
class Leg:
    """One DFA transition of a strategy: the law (see :data:`Law`) and the two guards
    (``stay=None``: no self-loop)."""

    law: Law
    reach: GuardSpec
    stay: GuardSpec | None = None


def run_chain(
    scenario: Scenario,
    start: ReachSet,
    legs: Sequence[Leg],
    *,
    mode: str = "segment",
    seed: int = 0,
    progress: Callable[[int, int, float], bool | None] | None = None,
    **params: float | int | bool | str | tuple[float, float],
) -> list[ReachResult]:
    """Runs ``legs`` in order, each from the previous leg's final set (or particles in
    trajectory mode), stopping after the first leg that is not verified. Leg ``k`` uses seed
    ``seed + k`` so the legs' random streams differ. ``params`` go to :func:`reach`."""
    results: list[ReachResult] = []
    current: object = start
    for k, leg in enumerate(legs):
        res = reach(
            scenario,
            leg.law,
            current,  # type: ignore[arg-type]
            leg.reach,
            leg.stay,
            mode=mode,
            seed=seed + k,
            progress=progress,
            **params,  # type: ignore[arg-type]
        )
        results.append(res)
        if not res.verified:
            break
        nxt = res.particles if mode == "trajectory" else res.final_set
        if nxt is None:
            break
        current = nxt
    return results
