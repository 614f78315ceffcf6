"""The provable skill set (agents/skills/provable): its manifest lists a complete set bound to the
built-in scenario, and every skill trained for it keeps Table 1's success floor (issue 15: the
provable skills keep Table-1 success >= 95 %), measured here on the 1,200 test starts rather than
read from the files."""

from __future__ import annotations

from pathlib import Path

import pytest

import skillweave
from agents import evaluate
from agents.manifest import read_manifest
from skillweave._core import Scenario

SET = Path(__file__).resolve().parents[1] / "agents" / "skills" / "provable"
SUCCESS_FLOOR = 0.95
OWN = ["l1", "l1_hardware"]
"""The skills trained for the set (the others are the paper's l2 and l3)."""


@pytest.fixture(scope="module")
def paper() -> Scenario:
    return Scenario.builtin("paper")


def test_manifest_lists_both_l1_skills_first_and_the_papers_others(paper: Scenario) -> None:
    m = read_manifest(SET)
    assert m.scenario == "paper" and m.scenario_hash == paper.hash
    stems = [e.path.stem for e in m.skills.values()]
    # The order is the searches' order: the first l1 proves Sec. V and Appendix B, the second
    # the hardware leg (docs/proven.md).
    assert stems == [*OWN, "l2", "l3"], stems
    assert [e.goal for e in m.skills.values()] == ["l1", "l1", "l2", "l3"]
    for e in m.skills.values():
        assert e.path.is_file(), e.path


@pytest.mark.parametrize("name", OWN)
def test_every_own_skill_keeps_the_table_1_floor(name: str, paper: Scenario) -> None:
    skill = skillweave.load_skill(SET / f"{name}.safetensors", paper.hash)
    assert skill.goal == "l1" and skill.layer_sizes == [6, 40, 40, 2]
    assert skill.metadata["training"]["algorithm"] == "provable_distillation"
    x0 = evaluate.test_states(paper, "l1", 1200, evaluate.TEST_SEED)
    r = evaluate.rollout(skill, paper, x0, 200)
    success = float(r.success.mean())
    print(f"{name}: Table-1 success {success:.4f}, collisions {float(r.collided.mean()):.4f}")
    assert success >= SUCCESS_FLOOR, (name, success)
    assert not (r.success & r.collided).any()
