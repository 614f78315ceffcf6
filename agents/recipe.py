"""The training recipe of the shipped skills, as the defaults of ``skillweave train``.

Owns the one place where the options that produced ``agents/skills/paper`` are written down (its
``skills.toml`` records the command line; every skill's metadata records the resulting
:meth:`~agents.train.TrainConfig.summary`, which ``tests/test_train_cli.py`` compares with
:func:`recipe_config`): PPO, seed 0, 3,000,000 env steps per skill of which the first two thirds
are the warm-up phase, a start curriculum (30 % of the episodes within 0.15 m of an obstacle or a
wall, 15 % from the states where the current policy fails), collision penalty 30 and the
clearance shaping k = 20 with a 0.25 m band in both reward phases.

One option of the recipe is per goal: ξ1 of the built-in ``paper`` scenario was trained with a
0.05 m clearance band (:data:`GOAL_MARGINS`); it applies to that scenario (same content hash) only.
"""

from __future__ import annotations

from dataclasses import replace
from typing import TYPE_CHECKING

from skillweave._core import Scenario

if TYPE_CHECKING:  # agents.train imports stable-baselines3: only recipe_config needs it
    from agents.train import RewardSpec, TrainConfig

RECIPE_STEPS = 3_000_000
"""Env steps per skill."""

WARMUP_SHARE = 2 / 3
"""Share of the steps in the warm-up phase (2,000,000 of 3,000,000)."""

SHAPING = {"collision_penalty": 30.0, "clearance": 20.0, "clearance_margin": 0.25}
"""The reward terms the recipe sets in both phases."""

GOAL_MARGINS: dict[str, dict[str, float]] = {"paper": {"l1": 0.05}}
"""Per built-in scenario, the goals trained with another clearance band (m)."""


def warmup_steps(steps: int) -> int:
    """The warm-up phase's share of ``steps`` (0 below 3 steps: one phase only)."""
    return int(steps * WARMUP_SHARE) if steps >= 3 else 0


def recipe_config(
    steps: int = RECIPE_STEPS, *, seed: int = 0, threads: int = 1, eval_states: int = 1200
) -> TrainConfig:
    """The recipe's :class:`~agents.train.TrainConfig` for a budget of ``steps`` per skill."""
    from agents.train import TrainConfig

    base = TrainConfig()
    return TrainConfig(
        steps=int(steps),
        seed=int(seed),
        threads=int(threads),
        eval_states=int(eval_states),
        warmup_steps=warmup_steps(steps),
        near_fraction=0.3,
        near_margin=0.15,
        hard_fraction=0.15,
        reward=_shaped(base.reward),
        warmup_reward=_shaped(base.warmup_reward),
    )


def _shaped(spec: RewardSpec) -> RewardSpec:
    """``spec`` with the recipe's reward terms (:data:`SHAPING`)."""
    return replace(
        spec,
        collision_penalty=SHAPING["collision_penalty"],
        clearance=SHAPING["clearance"],
        clearance_margin=SHAPING["clearance_margin"],
    )


def goal_margins(scenario: Scenario) -> dict[str, float]:
    """The per-goal clearance bands of the recipe for ``scenario`` (empty for any scenario other
    than a built-in one with an entry in :data:`GOAL_MARGINS`, compared by content hash)."""
    margins = GOAL_MARGINS.get(scenario.name)
    if margins is None or scenario.name not in Scenario.builtin_names():
        return {}
    if Scenario.builtin(scenario.name).hash != scenario.hash:
        return {}
    return dict(margins)
