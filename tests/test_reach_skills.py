"""``skillweave.reach`` driven by trained skills: a loaded ``Skill``, the composer's
``ComposeSkill`` and a skill file path give the same result; the sets contain rollouts of the
skill; a skill that does not fit the robot or workspace raises ``SkillError`` (a ``ValueError``)
before computing."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from skillweave._core import (
    ComposeSkill,
    Scenario,
    SkillError,
    load_skill,
    reach,
    step,
)
from skillweave.chain import initial_box

SKILLS = Path(__file__).resolve().parents[1] / "agents" / "skills" / "paper"
L3 = SKILLS / "l3.safetensors"
STAY0 = [([], ["l1", "l4", "l5"])]
REACH0 = [(["l3"], ["l1", "l4", "l5"])]

pytestmark = pytest.mark.skipif(not L3.exists(), reason="shipped skills not in this checkout")


@pytest.fixture(scope="module")
def paper() -> Scenario:
    return Scenario.builtin("paper")


def run(sc: Scenario, law: object, m: int = 5000, mode: str = "segment"):  # noqa: ANN201
    return reach(
        sc,
        law,  # type: ignore[arg-type]
        initial_box(sc, "sec5"),
        REACH0,
        STAY0,
        num_samples=m,
        horizon=12,
        mode=mode,
        seed=3,
    )


def test_skill_compose_skill_and_path_are_the_same_law(paper: Scenario) -> None:
    skill = load_skill(L3)
    by_skill = run(paper, skill)
    by_compose = run(paper, ComposeSkill.from_file(L3, paper))
    by_path = run(paper, str(L3))
    by_pathlike = run(paper, L3)
    assert by_skill.verified and by_skill.horizon is not None and 5 <= by_skill.horizon <= 10
    for other in (by_compose, by_path, by_pathlike):
        assert other.verdict == by_skill.verdict
        for a, b in zip(other.steps, by_skill.steps, strict=True):
            np.testing.assert_array_equal(a.vertices, b.vertices)
    assert by_skill.timings["network"] > 0.0


def test_sets_contain_noise_free_rollouts_of_the_skill(paper: Scenario) -> None:
    skill = load_skill(L3)
    res = run(paper, skill, m=20_000, mode="step")
    robot = paper.robot
    init = paper.initial_sets["sec5"]
    rng = np.random.default_rng(5)
    x = rng.uniform(init.lower, init.upper, size=(300, 3))
    for rec in res.steps:
        u = skill.skill_action(x, (robot.u1_max, robot.u2_max))
        x = step(x, u, None, robot)
        assert rec.set.contains(x).all(), f"step {rec.step}"
    # The probability statement uses the skill's sound Lipschitz bound.
    assert res.probability["kind"] == "theorem"


def small_scenario(xmin: float = 0.0, target: str = "l3", u1_max: float = 0.22) -> Scenario:
    return Scenario.from_toml(
        f"""
name = "small"
description = "test"
[workspace]
xmin = {xmin}
xmax = 5.0
ymin = 0.0
ymax = 5.0
outside_is_collision = true
[robot]
u1_max = {u1_max}
u2_max = 0.15
tau = 1.0
noise_bound = 0.002
radius = 0.1
[[regions]]
name = "l1"
kind = "target"
rect = [3.0, 3.5, 4.0, 4.5]
[[regions]]
name = "{target}"
kind = "target"
rect = [3.0, 3.6, 1.4, 2.2]
[[regions]]
name = "l4"
kind = "obstacle"
rect = [4.0, 4.5, 0.5, 1.0]
[[regions]]
name = "l5"
kind = "obstacle"
rect = [4.0, 4.5, 2.4, 2.9]
[initial_sets.sec5]
lower = [3.2, 3.2, 4.24]
upper = [3.3, 3.3, 4.26]
"""
    )


def test_a_skill_that_does_not_match_the_scenario_is_a_typed_error(paper: Scenario) -> None:
    calls: list[int] = []

    def progress(step: int, horizon: int, elapsed: float) -> None:
        calls.append(step)

    def attempt(sc: Scenario, law: object, stay: list | None = STAY0) -> None:  # type: ignore[type-arg]
        reach(
            sc,
            law,  # type: ignore[arg-type]
            initial_box(sc, "sec5"),
            REACH0 if stay is not None else [(["l7"], [])],
            stay,
            num_samples=1000,
            horizon=3,
            progress=progress,
        )

    skill = load_skill(L3)
    # The observation's goal point (2.6, 1.8) lies outside a workspace starting at x = 2.8.
    with pytest.raises(SkillError, match=r"observation\.params \(goal_x, goal_y\).*2\.6") as e:
        attempt(small_scenario(xmin=2.8), skill)
    assert isinstance(e.value, ValueError)
    # The skill's goal region is not in the layout.
    with pytest.raises(SkillError, match=r"its goal is \"l3\""):
        attempt(small_scenario(target="l7"), skill, stay=None)
    # The composer's skill was set up for the paper robot (u1_max 0.22), not for u1_max 0.3.
    with pytest.raises(SkillError, match=r"input scaling \(u1_max, u2_max\) is \[0\.22, 0\.15\]"):
        attempt(small_scenario(u1_max=0.3), ComposeSkill.from_file(L3, paper))
    # A skill file trained in another scenario (hash mismatch).
    with pytest.raises(SkillError, match="scenario"):
        attempt(small_scenario(), str(L3))
    with pytest.raises(SkillError, match="cannot|No such|not found|read"):
        attempt(paper, str(SKILLS / "missing.safetensors"))
    assert calls == [], "the engine computed before rejecting the skill"


def test_step_mode_with_local_lipschitz_constants(paper: Scenario) -> None:
    """``lipschitz="local"``: δ_t of each set from a sound local constant over that set, listed
    beside the global one; each local constant is at most the global bound (and at least what a
    pair of nearby rollouts shows), and the verdict and sets are those of the global run (same
    seed: only the probability differs). A bad source is a ``ParameterError`` naming it."""
    from skillweave import ParameterError

    skill = load_skill(L3)
    kw = dict(mode="step", num_samples=3000, horizon=3, seed=5)
    box = initial_box(paper, "sec5")
    loc = reach(paper, skill, box, REACH0, STAY0, lipschitz="local", **kw)
    glob = reach(paper, skill, box, REACH0, STAY0, **kw)
    assert "local" not in glob.probability
    local = loc.probability["local"]
    steps = local["per_step"]
    assert [s["step"] for s in steps] == [s["step"] for s in glob.probability["per_step"]]
    assert local["global_per_step"] == glob.probability["per_step"]
    g = glob.probability["lipschitz"]
    for s in steps:
        assert 0.0 < s["lipschitz"] <= g and s["pieces"] >= 1
    assert max(s["lipschitz"] for s in steps) < g / 5, "local constants far below the global one"
    for a, b in zip(loc.steps, glob.steps, strict=True):
        np.testing.assert_array_equal(a.set.vertices, b.set.vertices)
    # Nearby starts in X0 (the set step 1 samples): their one-step images are no further apart
    # than the local constant allows.
    robot = paper.robot
    init = paper.initial_sets["sec5"]
    x0 = np.random.default_rng(11).uniform(init.lower, init.upper, size=(20, 3))
    x1 = x0[:10] + 1e-3 * (x0[10:] - x0[:10])
    y0 = step(x0[:10], skill.skill_action(x0[:10], (robot.u1_max, robot.u2_max)), None, robot)
    y1 = step(x1, skill.skill_action(x1, (robot.u1_max, robot.u2_max)), None, robot)
    ratios = np.linalg.norm(y0 - y1, axis=1) / np.linalg.norm(x0[:10] - x1, axis=1)
    assert (ratios <= steps[0]["lipschitz"] * (1 + 1e-9)).all() and ratios.max() > 0.5
    with pytest.raises(ParameterError, match="lipschitz"):
        reach(paper, skill, box, REACH0, STAY0, lipschitz="tight", **kw)
