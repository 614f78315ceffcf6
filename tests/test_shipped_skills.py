"""The shipped ``paper`` skills (agents/skills/paper): registered in the manifest, bound to the
built-in scenario, and equal to the SB3 models they were exported from (action parity on 10,000
random states, closed-loop parity over full noise-free episodes)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import skillweave
from agents.manifest import read_manifest
from agents.parity import action_parity, closed_loop_parity, load_trained
from skillweave._core import Scenario

SKILLS = Path(__file__).resolve().parents[1] / "agents" / "skills" / "paper"
GOALS = ["l1", "l2", "l3"]
SUCCESS_FLOOR = 0.95


@pytest.fixture(scope="module")
def paper() -> Scenario:
    return Scenario.builtin("paper")


def test_manifest_registers_one_skill_per_target(paper: Scenario) -> None:
    m = read_manifest(SKILLS)
    assert m.scenario == "paper" and m.scenario_hash == paper.hash
    assert sorted(e.goal for e in m.skills.values()) == GOALS
    assert m.command.startswith("python -m agents.train")
    for e in m.skills.values():
        assert e.path.exists() and e.path.parent == SKILLS


@pytest.mark.parametrize("goal", GOALS)
def test_metadata(goal: str, paper: Scenario) -> None:
    skill = skillweave.load_skill(SKILLS / f"{goal}.safetensors", paper.hash)
    meta = skill.metadata
    assert skill.goal == goal and skill.scenario_hash == paper.hash
    assert meta["observation"]["params"] == dict(
        zip(("goal_x", "goal_y"), paper.region(goal).centroid, strict=True)
    )
    assert skill.layer_sizes == [6, 40, 40, 2] and skill.activation == "relu"
    t = meta["training"]
    assert t["algorithm"] in ("PPO", "SAC") and t["steps"] > 0 and t["wall_time_s"] > 0
    assert t["evaluation"]["test_states"] >= 1200
    # Issue 4's aim as a regression floor: >= 95% for every skill (the shipped skills reach
    # 95.7-97.6%, agents/skills/paper/README.md). The recorded rate is the Table 1 figure.
    assert t["success_rate"] >= SUCCESS_FLOOR
    assert t["evaluation"]["horizon"] == 200
    with pytest.raises(skillweave.SkillError):
        skillweave.load_skill(SKILLS / f"{goal}.safetensors", "0" * 64)


@pytest.mark.parametrize("goal", GOALS)
def test_action_parity(goal: str, paper: Scenario) -> None:
    skill = skillweave.load_skill(SKILLS / f"{goal}.safetensors", paper.hash)
    trained = load_trained(SKILLS / f"{goal}.zip", paper, goal)
    err = action_parity(trained, skill, paper, 10_000, seed=11)
    print(f"{goal}: max |rust - torch| = {err:.3g}")
    assert err <= 1e-5


@pytest.mark.parametrize("goal", GOALS)
def test_closed_loop_parity(goal: str, paper: Scenario) -> None:
    skill = skillweave.load_skill(SKILLS / f"{goal}.safetensors", paper.hash)
    trained = load_trained(SKILLS / f"{goal}.zip", paper, goal)
    starts = paper.sample_free(3, 5, exclude=[goal])
    for x0 in starts:
        loop = closed_loop_parity(trained, skill, paper, x0, steps=200)
        # torch runs the actor in float32, Rust in f64: each action differs by up to ~1e-7
        # relative, and a closed loop whose heading keeps turning (xi3 creeps in its goal)
        # integrates those differences in theta; 20 starts per shipped skill gave 1.5e-7 to
        # 4.7e-6 (median 1-4e-7). An observation or dynamics mismatch shows as >= 1e-3.
        assert loop.max_diff <= 1e-5, (x0, loop.max_diff)
        assert np.all(np.isfinite(loop.rust))
