"""Diagnoses that help (issue 16, item 5): a failed verification writes the failing leg's figure
(its sets coloured by status, the failing set outlined in its colour, the region it may touch,
rollouts from X0) and carries ``hints`` derived from the failure; following a hint changes the
verdict. Small M throughout (5000 samples, a few seconds per search)."""

from __future__ import annotations

import json

import matplotlib.image as mpimg
import numpy as np
import pytest
from matplotlib.colors import to_rgb

from skillweave import Diagnosis, verify
from skillweave._core import Scenario
from skillweave.certificate import SetStatus, VerdictKind
from skillweave.cli import main
from skillweave.hints import Hint, HintKind, render
from skillweave.plots import STATUS_COLOURS, failure_plot
from skillweave.verification import load_skills

SEC5 = "F l2 & F l3 & (!l3 U l2) & (!(l4 | l5 | l6) U l3)"
M = 5000


@pytest.fixture(scope="module")
def paper() -> Scenario:
    return Scenario.builtin("paper")


@pytest.fixture(scope="module")
def failed(paper: Scenario) -> Diagnosis:
    d = verify(paper, SEC5, init="sec5", samples=M, progress=False)
    assert isinstance(d, Diagnosis)
    return d


def test_paper_search_failure_hints_best_search_which_verifies(paper, failed):
    kinds = [h.kind for h in failed.hints]
    assert HintKind.SEARCH in kinds
    hint = failed.hints[kinds.index(HintKind.SEARCH)]
    assert hint.values["search"] == "best"
    assert f"{len(failed.attempts)} legs" in hint.because
    assert render(hint).startswith("try --search best: ")
    assert "try --search best" in failed.summary()
    search = hint.values["search"]
    followed = verify(paper, SEC5, init="sec5", num_samples=M, search=search, progress=False)
    assert followed.verified and not followed.hints


def test_failing_leg_figure_shows_the_failing_set_and_region(paper, failed, tmp_path):
    leg = failed.failed_leg
    assert leg is not None
    attempt = failed.attempts[leg.attempt]
    verdict = attempt.verdict
    assert verdict.kind is VerdictKind.FAILED and verdict.regions == ("l3",)
    assert leg.steps[-1].step == verdict.step == 6
    assert leg.steps[-1].status is SetStatus.VIOLATES
    rollouts = failed.rollouts(paper, load_skills(paper), n=8, seed=1)
    assert len(rollouts) == 8 and rollouts[0].shape == (verdict.step + 1, 3)
    init = paper.initial_sets["sec5"]
    starts = np.stack([r[0] for r in rollouts])
    assert np.all(starts >= init.lower) and np.all(starts <= init.upper)
    path, patches = failure_plot(failed, paper, tmp_path / "f.png", rollouts)
    assert len(patches) == len(leg.steps)
    assert patches[-1].get_facecolor()[:3] == pytest.approx(to_rgb(STATUS_COLOURS["violates"]))
    assert patches[0].get_facecolor()[:3] == pytest.approx(to_rgb(STATUS_COLOURS["outside"]))
    img = mpimg.imread(path)[..., :3]
    assert img.shape[0] > 400 and img.shape[1] > 400
    red = np.asarray(to_rgb(STATUS_COLOURS["violates"]))
    # The failing set is drawn nearly opaque in its colour: such pixels are there.
    assert (np.abs(img - red).max(axis=2) < 0.08).sum() > 20


def test_cli_failure_writes_figure_and_hints(tmp_path, capsys):
    out = tmp_path / "out"
    argv = ["verify", "--init", "sec5", "--task", SEC5, "--samples", str(M), "--quiet"]
    assert main([*argv, "--rollouts", "4", "--out", str(out)]) == 1
    text = capsys.readouterr().out
    assert "hints:" in text and "try --search best" in text
    doc = json.loads((out / "diagnosis.json").read_text())
    assert [h["kind"] for h in doc["hints"]][0] == "search"
    assert (out / "failed_leg.png").stat().st_size > 10_000
    assert "failed_leg.png" in (out / "report.md").read_text()
    assert main(["check", str(out / "diagnosis.json")]) == 1  # regenerates exactly, hints too
    assert "regenerates exactly" in capsys.readouterr().out


def test_horizon_hint_from_legs_that_ran_out_and_it_verifies(paper):
    d = verify(paper, "F l3", init="sec5", samples=M, horizon=4, progress=False)
    assert not d.verified
    hints = {h.kind: h for h in d.hints}
    h = hints[HintKind.HORIZON]
    assert h.values["horizon"] == 8 and "H̄ = 4" in h.because
    assert render(h).startswith("try --horizon 8: ")
    followed = verify(paper, "F l3", init="sec5", samples=M, horizon=8, progress=False)
    assert followed.verified


def test_every_hint_kind_renders_its_option():
    cases = {
        "search": ({"search": "best"}, "--search best"),
        "horizon": ({"horizon": 80}, "--horizon 80"),
        "resolution": ({"epsilon": 0.015, "samples": 20000}, "--epsilon 0.015 --samples 20000"),
        "mode": ({"mode": "trajectory"}, "--mode trajectory"),
        "proof": (
            {"max_pieces": 400, "max_errors": 128, "grid": [10, 10, 1]},
            "--proof-pieces 400 --proof-errors 128 --proof-grid 10,10,1",
        ),
        "max_runs": ({"max_runs": 4000}, "max_runs=4000"),
    }
    assert set(cases) == {k.value for k in HintKind}
    for kind, (fields, option) in cases.items():
        hint = Hint.from_dict({"kind": kind, "because": "x", **fields})
        assert render(hint) == f"try {option}: x"
