"""Step mode with local Lipschitz constants through `verify`, the certificate and `check`
(issue 15 item 5): ``lipschitz="local"`` samples the same sets as the global constant (only the
δ_t differ, each no larger than the global one's), is recorded in ``parameters.lipschitz``,
re-run by ``check`` (a forged source is named), refused outside step mode and for an unknown
name (``ParameterError`` naming ``lipschitz``; the CLI exits 2), and a step-mode document
without the field reads as the global constant. Small M and a coarse local covering keep it
under a few seconds."""

from __future__ import annotations

import copy
from typing import Any

import numpy as np
import pytest

from skillweave import Certificate, ParameterError, VerifyOptions, check, verify
from skillweave._core import Scenario
from skillweave.cli import main

LEG0 = "F l3 & (!(l4 | l5) U l3)"
M = 4000
LOCAL = {"lipschitz": "local", "lipschitz_grid": (2, 2, 2), "lipschitz_refine": 200}


@pytest.fixture(scope="module")
def paper() -> Scenario:
    return Scenario.builtin("paper")


def step_cert(paper: Scenario, **kw: Any) -> Certificate:
    doc = verify(paper, LEG0, init="sec5", mode="step", num_samples=M, progress=False, **kw)
    assert isinstance(doc, Certificate), doc.summary()
    return doc


@pytest.fixture(scope="module")
def pair(paper: Scenario) -> tuple[Certificate, Certificate]:
    return step_cert(paper), step_cert(paper, **LOCAL)


def test_local_constants_sample_the_same_sets_with_smaller_deltas(
    pair: tuple[Certificate, Certificate],
) -> None:
    glob, loc = pair
    assert glob.parameters.lipschitz is None  # the global constant: the field is absent
    assert loc.parameters.lipschitz == {
        "source": "local",
        "grid": {"cells": [2, 2, 2], "refine": 200},
    }
    assert [leg.horizon for leg in loc.strategy] == [leg.horizon for leg in glob.strategy]
    for lg, ll in zip(glob.strategy, loc.strategy, strict=True):
        for sg, sl in zip(lg.steps, ll.steps, strict=True):
            np.testing.assert_array_equal(sg.hull_vertices, sl.hull_vertices)
        pg, pl = lg.probability, ll.probability
        assert "local" not in pg
        # The local report lists the global constant's δ_t on the same sets beside its own.
        beside = [s["log10_delta"] for s in pl["local"]["global_per_step"]]
        assert beside == pytest.approx([s["log10_delta"] for s in pg["per_step"]], rel=1e-12)
        local = [s["log10_delta"] for s in pl["per_step"]]
        assert len(local) == len(beside) > 0
        assert all(a <= b for a, b in zip(local, beside, strict=True))
        # The shipped ξ3's local constants are far below its global one (33.4 in docs).
        consts = [s["lipschitz"] for s in pl["local"]["per_step"]]
        assert max(consts) < pg["lipschitz"] / 5
        assert min(b - a for a, b in zip(local, beside, strict=True)) > 1.0
    assert "local Lipschitz constant" in loc.bound.note
    assert "local" not in glob.bound.note
    assert "local Lipschitz constant" in loc.summary()
    assert "local" not in glob.summary()


def test_check_reruns_the_local_constants_and_names_a_forged_source(
    pair: tuple[Certificate, Certificate],
) -> None:
    _, loc = pair
    assert check(loc).checks
    forged: dict[str, Any] = copy.deepcopy(loc.to_dict())
    forged["parameters"]["lipschitz"]["source"] = "global"
    report = check(forged)
    assert not report.checks
    assert report.mismatch is not None
    # Named where the regeneration first differs: the bound's words or the leg's report.
    named = ("bound", "strategy[0].probability", "strategy[0].risk")
    assert report.mismatch.field.startswith(named)
    coarser: dict[str, Any] = copy.deepcopy(loc.to_dict())
    coarser["parameters"]["lipschitz"]["grid"]["refine"] = 0
    assert not check(coarser).checks


def test_the_global_constant_is_the_absent_field(pair: tuple[Certificate, Certificate]) -> None:
    """A step-mode document without ``parameters.lipschitz`` (every one written before the
    option) is the global constant; the field given with the global source is not the
    regenerated document."""
    glob, loc = pair
    assert check(glob).checks
    stated: dict[str, Any] = copy.deepcopy(glob.to_dict())
    stated["parameters"]["lipschitz"] = {**loc.to_dict()["parameters"]["lipschitz"]}
    stated["parameters"]["lipschitz"]["source"] = "global"
    report = check(stated)
    assert not report.checks
    assert report.mismatch is not None
    assert report.mismatch.field == "parameters.lipschitz"
    dropped: dict[str, Any] = copy.deepcopy(loc.to_dict())
    del dropped["parameters"]["lipschitz"]
    assert not check(dropped).checks


def test_bad_lipschitz_options_are_parameter_errors_naming_the_field(paper: Scenario) -> None:
    with pytest.raises(ParameterError, match=r"lipschitz.*'tight'|lipschitz.*\"tight\""):
        VerifyOptions(lipschitz="tight")
    with pytest.raises(ParameterError, match=r"lipschitz.*local.*segment"):
        VerifyOptions(mode="segment", lipschitz="local")
    with pytest.raises(ParameterError, match=r"lipschitz\.grid\.cells"):
        VerifyOptions(mode="step", lipschitz="local", lipschitz_grid=(0, 2, 2))
    assert VerifyOptions(mode="step", lipschitz="local").lipschitz == "local"
    assert VerifyOptions().lipschitz == "global"


def test_cli_lipschitz_flag(
    tmp_path: Any, capsys: pytest.CaptureFixture[str], paper: Scenario
) -> None:
    base = ["verify", "--scenario", "paper", "--task", LEG0, "--init", "sec5", "--quiet"]
    assert main([*base, "--mode", "segment", "--lipschitz", "local"]) == 2
    assert "lipschitz" in capsys.readouterr().err
    out = tmp_path / "run"
    argv = [*base, "--mode", "step", "--samples", str(M), "--lipschitz", "local"]
    assert main([*argv, "--lipschitz-grid", "2,2,2", "--rollouts", "0", "--out", str(out)]) == 0
    doc = Certificate.load(out / "certificate.json")
    assert doc.parameters.lipschitz is not None
    assert doc.parameters.lipschitz["source"] == "local"
    assert doc.parameters.lipschitz["grid"]["cells"] == [2, 2, 2]
    assert main(["check", str(out / "certificate.json")]) == 0
