"""The composer from Python: searches on the hand-made corridor scenario (Remark 1 b.i), the
session cache, typed errors, validation rollouts, the UnicycleTask env's DFA hook under
CompositePolicy, and the paper tasks with the shipped skills (when they are shipped)."""

from __future__ import annotations

from pathlib import Path

import gymnasium
import pytest

import envs  # noqa: F401  (registers the envs)
from agents.composite import CompositePolicy, run_episode
from skillweave import (
    Certificate,
    ComposeSkill,
    Diagnosis,
    VerificationError,
    Verifier,
    validate,
    verify,
)
from skillweave._core import Scenario
from skillweave.certificate import Move, MoveKind
from skillweave.verification import SKILLS_ROOT

CORRIDOR = Path(__file__).resolve().parents[1] / "rust_core" / "scenarios" / "corridor.toml"
FAST = {"samples": 3000, "eps": 0.01, "horizon": 30, "progress": False}


@pytest.fixture(scope="module")
def corridor() -> Scenario:
    return Scenario.load(CORRIDOR)


@pytest.fixture(scope="module")
def session(corridor: Scenario) -> Verifier:
    return Verifier(corridor, [ComposeSkill.go_to(corridor, r) for r in ("a", "b")])


@pytest.fixture(scope="module")
def best(corridor: Scenario, session: Verifier) -> Certificate:
    doc = verify(corridor, "a_then_b", search="best", verifier=session, **FAST)
    assert isinstance(doc, Certificate)
    return doc


def test_paper_fails_complete_succeeds_best_no_worse(corridor: Scenario, session: Verifier) -> None:
    # From `low` the direct path to b meets o (Remark 1 b.i); a prefix through a clears it.
    paper = verify(corridor, "detour", search="paper", verifier=session, **FAST)
    assert isinstance(paper, Diagnosis)
    assert any("may be in o" in r for r in paper.reasons()), paper.reasons()
    complete = verify(corridor, "detour", search="complete", verifier=session, **FAST)
    assert isinstance(complete, Certificate)
    assert any(leg.is_prefix for leg in complete.strategy)
    best = verify(corridor, "detour", search="best", verifier=session, **FAST)
    assert isinstance(best, Certificate)
    assert best.bound.value is not None and complete.bound.value is not None
    assert best.bound.value >= complete.bound.value
    assert complete.timings.cache_hits > 0
    assert "detour" in complete.summary() or "q0" in complete.summary()


def test_no_skill_for_a_region_is_diagnosed(corridor: Scenario, session: Verifier) -> None:
    d = verify(corridor, "unreachable", search="complete", verifier=session, **FAST)
    assert isinstance(d, Diagnosis)
    assert any("far" in r and "no skill" in r for r in d.reasons())


def test_typed_errors(corridor: Scenario, session: Verifier) -> None:
    with pytest.raises(VerificationError, match="zz"):
        verify(corridor, "F zz", init="start", verifier=session, **FAST)
    with pytest.raises(VerificationError, match="search"):
        verify(corridor, "a_then_b", search="fastest", verifier=session, **FAST)
    with pytest.raises(ValueError, match="samples|num_samples"):
        verify(corridor, "a_then_b", verifier=session, **{**FAST, "samples": 0})


def test_rollouts_have_no_violations(corridor: Scenario, best: Certificate) -> None:
    stats = validate(best, rollouts=2000, seed=3, scenario=corridor, skills="goto", keep=4)
    assert stats.violations == 0 and stats.departures == 0 and stats.ok
    assert stats.accepted == 2000 and stats.outside_sets == 0
    assert len(stats.trajectories) == 4
    assert stats.trajectories[0].shape == (sum(best.horizons) + 1, 3)
    # Against the search's own tube (its legs re-run from the recorded seeds): the same strategy
    # and its steps, measured against other sets; unknown tubes name the allowed ones.
    search = validate(best, rollouts=500, seed=3, scenario=corridor, skills="goto", tube="search")
    assert search.tube == "search" and stats.tube == "certified"
    horizons = [leg.search_horizon or leg.horizon for leg in best.strategy]
    assert search.steps == sum(horizons) and search.violations == 0
    with pytest.raises(VerificationError, match="certified, search"):
        validate(best, rollouts=10, scenario=corridor, skills="goto", tube="audit")


def test_env_dfa_state_follows_the_certificate(corridor: Scenario, best: Certificate) -> None:
    policy = CompositePolicy.from_certificate(best, scenario=corridor, skills="goto")
    env = gymnasium.make("skillweave/UnicycleTask-v0", scenario=corridor, task="a_then_b")
    for seed in range(5):
        infos = run_episode(env, policy, seed=seed)
        states = [i["dfa_state"] for i in infos]
        assert policy.expected_states is not None
        assert len(states) == len(policy.expected_states), seed
        assert all(q in ok for q, ok in zip(states, policy.expected_states, strict=True)), seed
        assert infos[-1]["accepted"] and not any(i["collided"] for i in infos)
    env.close()


PAPER_SKILLS = sorted((SKILLS_ROOT / "paper").glob("*.safetensors"))


@pytest.mark.skipif(not PAPER_SKILLS, reason="the shipped paper skills are not in this checkout")
@pytest.mark.parametrize(
    ("task", "sequence"),
    [
        ("sec5", ["l3", "l1"]),
        ("hardware", ["l2", "l1"]),
        # `best` on appendix_b explores ~1,200 legs (~55 s): the slowest test, kept because the
        # issue's acceptance names its sequence.
        ("appendix_b", ["l3", "l2", "l1"]),
    ],
)
def test_paper_tasks_with_shipped_skills(task: str, sequence: list[str]) -> None:
    sc = Scenario.builtin("paper")
    session = Verifier(sc, [ComposeSkill.from_file(f, sc) for f in PAPER_SKILLS])
    goals = {s.name: s.goal for s in session.skills()}
    docs = {}
    for search in ("paper", "complete", "best"):
        doc = verify(sc, task, search=search, samples=5000, verifier=session, progress=False)
        assert isinstance(doc, Certificate), doc.summary()
        docs[search] = doc
    paper = docs["paper"]
    # The paper's task order is one verified order; the DFA allows others for sec5/hardware.
    assert sorted(goals[s] for s in paper.skill_names) == sorted(sequence)
    # `best`'s DFA transitions are the paper's; it may wait in q0 first with a self-loop prefix
    # (Remark 1 b.i) when that lowers F (sec5: 4 steps of l2's skill, F 32 against 33).
    best = docs["best"].strategy
    edges = [leg for leg in best if leg.move.kind is MoveKind.EDGE]
    assert [goals[leg.skill or ""] for leg in edges] == sequence
    assert all(
        leg.move == Move(MoveKind.PREFIX, state=0, steps=leg.horizon)
        for leg in best[: len(best) - len(edges)]
    )
    assert list(best[len(best) - len(edges) :]) == edges
    for other in ("paper", "complete"):
        assert (docs["best"].bound.value or 0.0) >= (docs[other].bound.value or 0.0) - 1e-12
    # Every edge into a state with a self-loop is checked by the settling rule.
    assert all(e.rule == "settling" for e in paper.dfa.edges)
    stats = validate(paper, rollouts=2000, seed=1, scenario=sc, skills=session.skills())
    assert stats.violations == 0 and stats.departures == 0, stats
    assert stats.accepted == 2000 and stats.collisions == 0
