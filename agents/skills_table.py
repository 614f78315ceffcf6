"""Table 1 of a folder of skills: success, collisions and steps to the goal, per skill.

Owns the Table-1-style evaluation shared by ``skillweave train``, ``skillweave evaluate-skills``
and :mod:`skillweave.paper.table1`: loading the skills a manifest lists (each checked against the
scenario's hash), evaluating each with :func:`agents.evaluate.success_report` (batched Rust
rollouts, noise on, from test states uniform over the free workspace outside its goal) and
rendering the Markdown table.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from agents.evaluate import NOISE_SEED, TEST_SEED, SuccessReport, success_report
from agents.manifest import Manifest
from skillweave._core import Scenario, Skill, load_skill

DEFAULT_EPISODES = 1200
"""Test episodes per skill (the paper's Table 1 test-set size used for the shipped skills)."""

DEFAULT_HORIZON = 200
"""Steps per test episode."""


@dataclass(frozen=True)
class EvalSettings:
    """How the skills are evaluated: ``episodes`` test starts per skill, ``horizon`` steps each;
    ``seed`` None: the fixed Table 1 seeds (:data:`~agents.evaluate.TEST_SEED` for the starts,
    :data:`~agents.evaluate.NOISE_SEED` for the noise), else ``seed`` and ``seed + 1``."""

    episodes: int = DEFAULT_EPISODES
    horizon: int = DEFAULT_HORIZON
    seed: int | None = None

    def __post_init__(self) -> None:
        if self.episodes < 1 or self.horizon < 1:
            raise ValueError(
                f"episodes and horizon must be positive, got {self.episodes} and {self.horizon}"
            )

    @property
    def test_seed(self) -> int:
        """Seed of the test start states."""
        return TEST_SEED if self.seed is None else int(self.seed)

    @property
    def noise_seed(self) -> int:
        """Seed of the rollouts' process noise."""
        return NOISE_SEED if self.seed is None else int(self.seed) + 1


def load_manifest_skills(manifest: Manifest, scenario: Scenario) -> dict[str, Skill]:
    """The skills ``manifest`` lists (name -> skill), ordered by goal, each loaded with
    ``scenario``'s hash (a skill trained for another scenario raises ``SkillError``)."""
    entries = sorted(manifest.skills.values(), key=lambda e: (e.goal, e.name))
    return {e.name: load_skill(e.path, scenario.hash) for e in entries}


def evaluate_skills(
    skills: Mapping[str, Skill], scenario: Scenario, settings: EvalSettings = EvalSettings()
) -> dict[str, SuccessReport]:
    """The Table 1 figures of each skill (name -> report)."""
    return {
        name: success_report(
            skill,
            scenario,
            settings.episodes,
            settings.horizon,
            seed=settings.test_seed,
            noise_seed=settings.noise_seed,
        )
        for name, skill in skills.items()
    }


def _steps(x: float) -> str:
    return "—" if not np.isfinite(x) else f"{x:.1f}"


def training_steps(skill: Skill) -> str:
    """The env steps recorded in the skill's training metadata (``—`` when it has none)."""
    meta: dict[str, Any] = skill.metadata
    steps = meta.get("training", {}).get("steps")
    return "—" if steps is None else f"{int(steps):,}"


def skills_table(
    skills: Mapping[str, Skill],
    scenario: Scenario,
    settings: EvalSettings = EvalSettings(),
    reference: Mapping[str, float] | None = None,
    reference_label: str = "paper (MPC imitation)",
) -> str:
    """The Markdown table of :func:`evaluate_skills`; ``reference`` (goal -> success in %) adds a
    column of published figures."""
    reports = evaluate_skills(skills, scenario, settings)
    seeds = (
        f"test seed {settings.test_seed:#x}"
        if settings.seed is None
        else f"seed {settings.seed} (starts), {settings.noise_seed} (noise)"
    )
    head = (
        "| skill | goal | training set (env steps) | test episodes | success | collisions "
        "| mean steps to goal | median steps to goal | inside at horizon |"
    )
    rule = "|---|---|---:|---:|---:|---:|---:|---:|---:|"
    if reference is not None:
        head += f" {reference_label} |"
        rule += "---:|"
    lines = [
        f"Table 1 (scenario `{scenario.name}`, {settings.episodes:,} test episodes per skill, "
        f"horizon {settings.horizon} steps, noise on, {seeds})",
        "",
        head,
        rule,
    ]
    for name, skill in skills.items():
        r = reports[name]
        row = (
            f"| {name} | {r.goal} | {training_steps(skill)} | {r.n_test:,} "
            f"| {100 * r.success_rate:.1f}% | {100 * r.collision_rate:.1f}% "
            f"| {_steps(r.mean_steps)} | {_steps(r.median_steps)} | {100 * r.inside_at_end:.1f}% |"
        )
        if reference is not None:
            ref = reference.get(r.goal)
            row += f" {'' if ref is None else f'{ref}%'} |"
        lines.append(row)
    return "\n".join(lines)
