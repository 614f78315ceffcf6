"""`--mode proven` end to end (issue 15 item 4): the Sec. V leg-0 task verified in proven mode
with the paper's skills (bound kind `proven`, the proven sets and piece counts recorded), checked
(exit 0), validated under adversarial noise (0 set departures, 0 violations) and read by the
runtime monitor; the full Sec. V task not proven with a diagnosis naming leg 1 and its step; a
tampered proven certificate rejected naming the field; a skill without a relaxation a typed
error (Python) and `error: ...` exit 2 (CLI). Small piece budgets keep it fast."""

from __future__ import annotations

import copy
import json
from pathlib import Path
from typing import Any

import pytest

from skillweave import (
    BoundKind,
    Certificate,
    Diagnosis,
    ProofUnsupportedError,
    VerdictKind,
    check,
    validate,
    verify,
)
from skillweave._core import CertifiedTube, Scenario
from skillweave.cli import main
from skillweave.hints import HintKind, render

LEG0 = "F l3 & (!(l4 | l5) U l3)"


@pytest.fixture(scope="module")
def paper() -> Scenario:
    return Scenario.builtin("paper")


@pytest.fixture(scope="module")
def leg0(paper: Scenario) -> Certificate:
    doc = verify(paper, LEG0, init="sec5", mode="proven", progress=False)
    assert isinstance(doc, Certificate), doc.summary()
    return doc


def test_the_sec5_first_leg_is_proven_with_its_sets_and_pieces_recorded(leg0: Certificate) -> None:
    p = leg0.parameters
    assert p.mode == "proven"
    assert p.proof == {"grid": [5, 5, 1], "max_pieces": 20000, "max_errors": 256}
    b = leg0.bound
    assert (b.kind, b.value) == (BoundKind.PROVEN, 1.0)
    assert "probability 1 under the model" in b.note and "not about the robot" in b.note
    (leg,) = leg0.strategy
    # The horizon comes from the proof: the first step where every piece is inside l3.
    assert leg.skill == "l3" and leg.horizon == 7
    assert leg.search_seed is None and leg.certify_seed is None
    assert leg.probability["kind"] == "proven"
    steps = leg.steps
    assert [s.step for s in steps] == list(range(1, 8))
    assert all(s.pieces == 25 for s in steps)
    assert [s.status.value for s in steps] == ["outside"] * 6 + ["inside"]
    assert all(len(s.hull_vertices) >= 4 for s in steps)
    assert "proven" in leg0.summary() and "probability 1 under the model" in leg0.summary()


def test_a_proven_certificate_checks_and_no_adversarial_robot_leaves_its_sets(
    leg0: Certificate, paper: Scenario
) -> None:
    r = check(leg0)
    assert r.checks, r.message
    assert r.bound is not None and r.bound.kind is BoundKind.PROVEN
    assert "probability 1 under the model" in r.message
    s = validate(leg0, rollouts=60, seed=3, noise="adversarial")
    assert s["outside_sets"] == 0 and s["violations"] == 0, s
    assert s["accepted"] == 60
    # No certifying re-run in proven mode: the search's tube is the recorded one, and there is
    # no other seed to re-run with.
    s = validate(leg0, rollouts=20, seed=4, noise="corners", tube="search")
    assert (s["tube"], s["outside_sets"], s["violations"]) == ("search", 0, 0), s
    r = check(leg0, seed=5)
    assert r.checks and r.reseeded is None
    # The monitor reads the same sets: every recorded vertex is inside its own set, and a
    # point beyond the hull is outside it.
    tube = CertifiedTube.from_certificate(leg0.to_json())
    assert tube.last_step == 7
    v = leg0.strategy[0].steps[6].hull_vertices
    assert tube.contains(7, v[:1]).all()
    far = [[v[0][0] + 1.0, v[0][1], v[0][2]]]
    assert not tube.contains(7, far).any()


def test_the_full_sec5_task_is_not_proven_and_the_diagnosis_names_leg_1_and_its_step(
    paper: Scenario,
) -> None:
    doc = verify(paper, "sec5", mode="proven", progress=False, proof_max_pieces=60)
    assert isinstance(doc, Diagnosis)
    failed = [a for a in doc.attempts if a.verdict.kind is VerdictKind.FAILED]
    leg1 = [a for a in failed if "at leg 1 step" in (a.verdict.reason or "")]
    assert leg1, doc.summary()
    v = leg1[0].verdict
    assert v.condition in ("proof_budget", "proof_reach") and (v.step or 0) >= 1
    assert f"step {v.step}" in (v.reason or "")
    assert "NOT VERIFIED" in doc.summary() and "not proven" in doc.summary()
    # The hints name the proof's budgets, never samples or ε (they do not enter a proof).
    kinds = {h.kind: h for h in doc.hints}
    assert HintKind.PROOF in kinds and HintKind.RESOLUTION not in kinds, doc.hints
    proof = kinds[HintKind.PROOF]
    assert proof.values == {"max_pieces": 120, "max_errors": 512, "grid": [10, 10, 1]}
    assert "at leg 1 step" in proof.because or "at leg 0 step" in proof.because
    assert render(proof).startswith("try --proof-pieces 120 --proof-errors 512 --proof-grid 10,")
    assert not any("most probable" in h.because or "--samples" in render(h) for h in doc.hints)


def _tampered(doc: Certificate, edit: Any) -> dict[str, Any]:
    d = copy.deepcopy(doc.to_dict())
    edit(d)
    return d


def _set(path: list[Any], value: Any) -> Any:
    def edit(d: dict[str, Any]) -> None:
        node = d
        for key in path[:-1]:
            node = node[key]
        node[path[-1]] = value

    return edit


def _grown(d: dict[str, Any]) -> None:
    vs = d["strategy"][0]["steps"][3]["hull_vertices"]
    vs[0] = [vs[0][0] - 0.05, vs[0][1], vs[0][2]]


@pytest.mark.parametrize(
    ("edit", "field"),
    [
        (_set(["bound", "kind"], "paper_convention"), "bound.kind"),
        (_set(["bound", "value"], 0.99), "bound.value"),
        (_grown, "strategy[0].steps[3].hull_vertices"),
        (_set(["strategy", 0, "steps", 2, "pieces"], 24), "strategy[0].steps[2].pieces"),
        (_set(["strategy", 0, "horizon"], 6), "strategy[0].horizon"),
        (_set(["strategy", 0, "probability", "splits"], 3), "strategy[0].probability.splits"),
    ],
)
def test_a_tampered_proven_certificate_does_not_check(
    leg0: Certificate, edit: Any, field: str, tmp_path: Path
) -> None:
    d = _tampered(leg0, edit)
    r = check(d)
    assert not r.checks and r.field is not None and r.field.startswith(field), (r.field, field)
    path = tmp_path / "forged.json"
    path.write_text(json.dumps(d))
    assert main(["check", str(path)]) == 1


def test_a_skill_without_a_relaxation_is_a_typed_error_naming_it(
    paper: Scenario, capsys: pytest.CaptureFixture[str]
) -> None:
    unsupported = r"skill `go_to_l\d`: no relaxation for the feedback law"
    with pytest.raises(ProofUnsupportedError, match=unsupported):
        verify(paper, LEG0, init="sec5", mode="proven", skills="goto", progress=False)
    rc = main(
        ["verify", "--task", LEG0, "--init", "sec5", "--mode", "proven", "--skills", "goto"]
        + ["--quiet"]
    )
    err = capsys.readouterr().err
    assert rc == 2 and err.startswith("error: ") and "ProofUnsupportedError" in err
    assert "go_to_l" in err and "feedback law" in err
    with pytest.raises(SystemExit) as bad_grid:
        main(["verify", "--task", LEG0, "--mode", "proven", "--proof-grid", "5,0,1"])
    assert bad_grid.value.code == 2 and "--proof-grid" in capsys.readouterr().err


def test_the_cli_writes_a_proven_certificate_that_checks_and_validates(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "run"
    argv = ["verify", "--task", LEG0, "--init", "sec5", "--mode", "proven", "--quiet"]
    assert main([*argv, "--out", str(out), "--rollouts", "4"]) == 0
    text = capsys.readouterr().out
    assert "(proven)" in text and "probability 1 under the model" in text
    report = (out / "report.md").read_text()
    assert "proven enclosures" in report and "not about the robot" in report
    cert = str(out / "certificate.json")
    assert main(["check", cert]) == 0
    assert "proven" in capsys.readouterr().out
    assert main(["validate", cert, "--rollouts", "40", "--noise", "adversarial"]) == 0


@pytest.mark.parametrize("search", ["complete", "best"])
def test_every_search_certifies_only_proven_legs(paper: Scenario, search: str) -> None:
    doc = verify(
        paper, LEG0, init="sec5", mode="proven", search=search, progress=False, proof_max_pieces=200
    )
    assert isinstance(doc, Certificate), doc.summary()
    assert doc.parameters.search == search and doc.bound.kind is BoundKind.PROVEN
    assert all(leg.probability["kind"] == "proven" for leg in doc.strategy)
    # Each leg's recorded sets end inside its guard: the last step is the horizon.
    assert all(leg.steps[-1].step == leg.horizon for leg in doc.strategy)
    assert check(doc).checks


def test_the_whole_sec5_task_is_proven_with_the_provable_skill_set(paper: Scenario) -> None:
    """The provable set (agents/skills/provable: the provable l1, the paper's l2 and l3) proves
    the whole Sec. V task with the default 256 error symbols per piece: ξ3 into ℓ3, then the
    provable l1 into ℓ1, each leg ending where every piece is inside its goal; the certificate
    checks and no adversarial robot leaves its sets or violates the task."""
    skills = Path(__file__).resolve().parents[1] / "agents/skills/provable"
    doc = verify(paper, "sec5", mode="proven", skills=str(skills), progress=False)
    assert isinstance(doc, Certificate), doc.summary()
    assert (doc.bound.kind, doc.bound.value) == (BoundKind.PROVEN, 1.0)
    legs = [(leg.skill, leg.horizon) for leg in doc.strategy]
    assert [s for s, _ in legs] == ["l3", "l1"], legs
    assert all(h > 0 for _, h in legs)
    assert doc.parameters.proof is not None and doc.parameters.proof["max_errors"] == 256
    r = check(doc)
    assert r.checks, r.message
    s = validate(doc, rollouts=40, seed=2, noise="adversarial")
    assert s["outside_sets"] == 0 and s["violations"] == 0 and s["accepted"] == 40, s
    # With 24 error symbols the same skills do not prove it: a diagnosis, not a pass.
    weaker = verify(
        paper,
        "sec5",
        mode="proven",
        skills=str(skills),
        proof_max_pieces=200,
        proof_max_errors=24,
        progress=False,
    )
    assert isinstance(weaker, Diagnosis), weaker.summary()


def test_appendix_b_is_proven_with_the_provable_set(paper: Scenario) -> None:
    """Appendix B with the provable set: ξ3 into ℓ3 and ξ2 into ℓ2 (the paper's), then the leg
    into ℓ1 that starts in ℓ2 heading away from it, proven with the set's first l1 (the law in
    its tubes, docs/proven.md): the certificate is `proven`, names that skill, checks, and
    adversarial robots leave no set."""
    skills = Path(__file__).resolve().parents[1] / "agents/skills/provable"
    doc = verify(paper, "appendix_b", mode="proven", skills=str(skills), progress=False)
    assert isinstance(doc, Certificate), doc.summary()
    assert (doc.bound.kind, doc.bound.value) == (BoundKind.PROVEN, 1.0)
    assert [leg.skill for leg in doc.strategy] == ["l3", "l2", "l1"]
    assert all(leg.probability["kind"] == "proven" and leg.steps for leg in doc.strategy)
    r = check(doc)
    assert r.checks, r.message
    s = validate(doc, rollouts=40, seed=3, noise="adversarial")
    assert s["outside_sets"] == 0 and s["violations"] == 0 and s["accepted"] == 40, s


def test_hardware_is_proven_with_the_provable_set(paper: Scenario) -> None:
    """The hardware task (ℓ2, then ℓ1, avoiding ℓ4-ℓ6) with the provable set and the default
    256 error symbols per piece: ξ2 into ℓ2 (the paper's), then the set's second l1,
    `l1_hardware` (the law in tubes widened on this leg), from ℓ2. The set's first l1 is tried
    first with the search's 200-piece first try, which it exhausts (its proof needs more splits
    than that, and fails with the full budget too: docs/proven.md), so `l1_hardware`'s proof,
    which needs no split, is found without the first skill's full
    20,000-piece run. The certificate records the budget, logs the deferred try, checks, and
    adversarial robots leave no set."""
    skills = Path(__file__).resolve().parents[1] / "agents/skills/provable"
    doc = verify(paper, "hardware", mode="proven", skills=str(skills), progress=False)
    assert isinstance(doc, Certificate), doc.summary()
    assert (doc.bound.kind, doc.bound.value) == (BoundKind.PROVEN, 1.0)
    assert [leg.skill for leg in doc.strategy] == ["l2", "l1_hardware"]
    assert all(leg.probability["kind"] == "proven" and leg.steps for leg in doc.strategy)
    assert doc.parameters.proof is not None and doc.parameters.proof["max_errors"] == 256
    first = [a for a in doc.attempts if doc.skills[a.skill].name == "l1"]
    assert first and all(a.verdict.condition == "proof_budget" for a in first), first
    assert all("first try" in (a.verdict.reason or "") for a in first), first
    r = check(doc)
    assert r.checks, r.message
    s = validate(doc, rollouts=40, seed=5, noise="adversarial")
    assert s["outside_sets"] == 0 and s["violations"] == 0 and s["accepted"] == 40, s


def test_probes_refute_a_candidate_before_its_proof_and_only_proven_legs_are_certified(
    paper: Scenario,
) -> None:
    """`complete` on Sec. V with the provable set: the provable l1 straight from X0 is refuted by
    a sampled real trajectory (it enters l4 at step 7) without running its proof, which used to
    exhaust the piece budget; the search goes on and certifies ξ3 then l1, both proven, and the
    certificate checks (the probes are deterministic)."""
    skills = Path(__file__).resolve().parents[1] / "agents/skills/provable"
    doc = verify(
        paper, "sec5", mode="proven", search="complete", skills=str(skills), progress=False
    )
    assert isinstance(doc, Certificate), doc.summary()
    refuted = [a for a in doc.attempts if a.verdict.condition == "proof_refuted"]
    assert refuted, [a.verdict for a in doc.attempts]
    assert all("refuted by probe" in (a.verdict.reason or "") for a in refuted)
    assert all(a.verdict.step and a.verdict.step >= 1 for a in refuted)
    assert [leg.skill for leg in doc.strategy] == ["l3", "l1"]
    assert all(leg.probability["kind"] == "proven" and leg.steps for leg in doc.strategy)
    assert "refuted" not in json.dumps([leg.probability for leg in doc.strategy])
    r = check(doc)
    assert r.checks, r.message


def test_best_search_proves_lazily_and_is_no_worse_than_complete(paper: Scenario) -> None:
    """`best` in proven mode with the default budget: legs are first bounded by the probes and
    proven only when popped (each with a 200-piece first try), so no failing candidate costs a
    20,000-piece proof here (the eager search took 396 s on this task, docs/proven.md); the
    certificate is the optimum of `complete`'s space (F no higher than `complete`'s), every
    certified leg is proven, and it checks."""
    best = verify(paper, LEG0, init="sec5", mode="proven", search="best", progress=False)
    complete = verify(paper, LEG0, init="sec5", mode="proven", search="complete", progress=False)
    assert isinstance(best, Certificate), best.summary()
    assert isinstance(complete, Certificate), complete.summary()
    assert best.bound.kind is BoundKind.PROVEN
    assert best.bound.total_horizon <= complete.bound.total_horizon
    assert [(leg.skill, leg.horizon) for leg in best.strategy] == [("l3", 7)]
    assert all(leg.probability["kind"] == "proven" and leg.steps for leg in best.strategy)
    # Every attempt is a decided leg: proven, or failed with a proof condition.
    for a in best.attempts:
        v = a.verdict
        assert v.kind is VerdictKind.VERIFIED or v.condition in (
            "proof_budget",
            "proof_reach",
            "proof_refuted",
        ), v
    r = check(best)
    assert r.checks, r.message
