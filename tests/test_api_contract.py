"""One API (issue 17): every public entry point of a run (``reach``, ``Verifier.verify``,
``skillweave.verify``, ``skillweave verify``) has the same default for each shared parameter (the
core's ``Default``: ``ReachParams()`` / ``VerifyOptions()``) and raises the same exception type for
the same bad input: a bad skill file (``SkillFileError``), a bad precision, ε or M
(``ParameterError``). A progress callback's exception cancels the work and is re-raised by every
long call. Small runs only: the defaults are read from what each entry point records, never by
running M = 600,000 samples through a search."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

import skillweave
from skillweave import (
    ComposeSkill,
    ParameterError,
    ReachError,
    ReachParams,
    SkillError,
    SkillFileError,
    VerificationError,
    Verifier,
    VerifyOptions,
    check,
    verify,
)
from skillweave._core import GoToPoint, Scenario, check_certificate, load_skill, reach
from skillweave.chain import initial_box
from skillweave.cli import main

CORRIDOR = Path(__file__).resolve().parents[1] / "rust_core" / "scenarios" / "corridor.toml"
SHARED = ("num_samples", "epsilon", "horizon", "mode", "seed", "scaling", "confidence")


@pytest.fixture(scope="module")
def corridor() -> Scenario:
    return Scenario.load(CORRIDOR)


def _reach(sc: Scenario, **kw: Any) -> Any:
    """One short transition toward `a` from the `start` box."""
    law = GoToPoint(sc.region("a").centroid)
    return reach(sc, law, initial_box(sc, "start"), [(["a"], [])], None, **{"horizon": 1, **kw})


def test_the_defaults_are_the_cores_through_every_entry_point(
    corridor: Scenario, tmp_path: Path
) -> None:
    opts, params = VerifyOptions(), ReachParams()
    # One default per parameter, defined by the core: the two classes agree.
    for name in SHARED:
        assert getattr(opts, name) == getattr(params, name), name
    assert opts.reach == params
    assert (opts.num_samples, opts.epsilon) == (600_000, 0.03)
    assert skillweave.verification.DEFAULT_SAMPLES == opts.num_samples
    # reach: the parameters the run used (H̄ given, the rest defaults).
    used = _reach(corridor).params
    assert used == params.replace(horizon=1)
    # Verifier.verify, skillweave.verify and the CLI record their parameters in the document:
    # a task with no skill for its region is diagnosed before any leg runs.
    goto = [ComposeSkill.go_to(corridor, r) for r in ("a", "b")]
    direct = document_of(Verifier(corridor, goto).verify("unreachable"))
    wrapped = verify(corridor, "unreachable", skills=goto, progress=False)
    out = tmp_path / "out"
    argv = ["verify", "--scenario", str(CORRIDOR), "--task", "unreachable", "--skills", "goto"]
    assert main([*argv, "--quiet", "--rollouts", "0", "--out", str(out)]) == 1
    cli = skillweave.Document.load(out / "diagnosis.json")
    for doc in (direct, wrapped, cli):
        p = doc.parameters
        got = (p.num_samples, p.epsilon, p.horizon_bound, p.mode, p.seed, p.scaling, p.search)
        want = (opts.num_samples, opts.epsilon, opts.horizon, opts.mode, opts.seed)
        assert got == (*want, opts.scaling, opts.search)
        assert (p.confidence, p.precision, p.max_runs) == (
            opts.confidence,
            opts.precision,
            opts.max_runs,
        )
        assert p.prefix_lengths == tuple(opts.prefix_lengths)


def document_of(data: Any) -> skillweave.Document:
    return skillweave.Document.from_dict(data)


def test_the_old_spellings_are_aliases_of_the_one_name(corridor: Scenario) -> None:
    assert VerifyOptions(samples=1234, eps=0.05) == VerifyOptions(num_samples=1234, epsilon=0.05)
    assert ReachParams(samples=99).num_samples == 99
    assert _reach(corridor, samples=500, eps=0.05).params.num_samples == 500
    with pytest.raises(TypeError, match="unexpected keyword argument"):
        VerifyOptions(epsilonn=0.1)
    # The CLI: --epsilon, with --eps kept as its alias; unset flags are the core's defaults.
    from skillweave.cli import _parser
    from skillweave.options import options_from_args

    for flag in ("--epsilon", "--eps"):
        a = _parser().parse_args(["verify", "--task", "a_then_b", flag, "0.05", "--samples", "10"])
        assert options_from_args(a) == VerifyOptions(epsilon=0.05, num_samples=10)
    a = _parser().parse_args(["verify", "--task", "a_then_b"])
    assert options_from_args(a) == VerifyOptions()


def _entry_points(sc: Scenario) -> dict[str, Callable[..., Any]]:
    """Each public entry point, called with keyword overrides (the CLI's through its flags)."""
    goto = [ComposeSkill.go_to(sc, r) for r in ("a", "b")]

    def cli(**kw: Any) -> Any:
        flags = {"num_samples": "--samples", "epsilon": "--epsilon", "precision": "--precision"}
        argv = ["verify", "--scenario", str(CORRIDOR), "--task", "a_then_b", "--skills", "goto"]
        for k, v in kw.items():
            argv += [flags[k], str(v)]
        return main([*argv, "--quiet"])

    def inputs(precision: str) -> Any:
        return goto[0].inputs([[0.5, 2.0, 0.0]], precision=precision)  # type: ignore[arg-type]

    return {
        "reach": lambda **kw: _reach(sc, **kw),
        "ReachParams": lambda **kw: ReachParams(**kw),
        "VerifyOptions": lambda **kw: VerifyOptions(**kw),
        "Verifier.verify": lambda **kw: Verifier(sc, goto).verify("a_then_b", **kw),
        "skillweave.verify": lambda **kw: verify(sc, "a_then_b", skills=goto, progress=False, **kw),
        "ComposeSkill.inputs": lambda **kw: inputs(**kw),
        "cli": cli,
    }


NOT_TAKEN = {("ReachParams", "precision"), ("ComposeSkill.inputs", "epsilon")}
NOT_TAKEN |= {("ComposeSkill.inputs", "num_samples")}
"""(entry point, parameter) pairs that do not exist (a ReachParams has no network precision;
a skill's inputs take no ε or M)."""


@pytest.mark.parametrize(
    ("bad", "needle"),
    [
        ({"precision": "f16"}, '"f16"'),
        ({"epsilon": -1.0}, "epsilon"),
        ({"epsilon": float("nan")}, "epsilon"),
        ({"num_samples": 0}, "num_samples"),
    ],
)
def test_a_bad_parameter_is_the_same_error_through_every_entry_point(
    corridor: Scenario,
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    bad: dict[str, Any],
    needle: str,
) -> None:
    for name, call in _entry_points(corridor).items():
        if (name, next(iter(bad))) in NOT_TAKEN:
            continue
        if name == "cli":
            if "precision" in bad:
                continue  # argparse refuses it first (its choices), exit 2 as well
            assert call(**bad) == 2, name
            err = capsys.readouterr().err
            assert "ParameterError" in err and needle in err, (name, err)
            continue
        with pytest.raises(ParameterError, match=needle) as e:
            call(**bad)
        # The old classes still catch it, whatever the entry point.
        assert isinstance(e.value, ReachError | VerificationError | SkillError | ValueError)
        assert isinstance(e.value, ReachError) and isinstance(e.value, VerificationError), name


def test_a_bad_skill_file_is_the_same_error_through_every_entry_point(
    corridor: Scenario, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = tmp_path / "bad.safetensors"
    bad.write_bytes(b"\x08\x00\x00\x00\x00\x00\x00\x00{broken}")
    toml = tmp_path / "corridor.toml"
    toml.write_text(CORRIDOR.read_text() + f'\n[skills.bad]\npath = "{bad}"\ngoal = "a"\n')
    calls: dict[str, Callable[[], Any]] = {
        "load_skill": lambda: load_skill(bad),
        "ComposeSkill.from_file": lambda: ComposeSkill.from_file(bad, corridor),
        "reach": lambda: reach(corridor, bad, initial_box(corridor, "start"), [(["a"], [])]),
        "skillweave.verify": lambda: verify(toml, "a_then_b", progress=False),
    }
    for name, call in calls.items():
        with pytest.raises(SkillFileError, match="bad.safetensors") as e:
            call()
        assert isinstance(e.value, SkillError) and isinstance(e.value, VerificationError), name
    assert main(["verify", "--scenario", str(toml), "--task", "a_then_b", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "SkillFileError" in err and "bad.safetensors" in err, err


class Stop(Exception):
    """The callback's own exception."""


def _raising(*_: object) -> bool:
    raise Stop("from the callback")


def test_a_callback_exception_cancels_and_is_re_raised_by_every_long_call(
    corridor: Scenario,
) -> None:
    goto = [ComposeSkill.go_to(corridor, r) for r in ("a", "b")]
    fast = {"num_samples": 500, "epsilon": 0.05, "horizon": 30}
    with pytest.raises(Stop):
        _reach(corridor, num_samples=500, progress=_raising)
    with pytest.raises(Stop):
        Verifier(corridor, goto).verify("a_then_b", progress=_raising, **fast)
    with pytest.raises(Stop):
        verify(corridor, "a_then_b", skills=goto, progress=_raising, **fast)
    doc = verify(corridor, "a_then_b", skills=goto, progress=False, search="best", **fast)
    assert isinstance(doc, skillweave.Certificate), doc.summary()
    assert check(doc, skills=goto).checks
    with pytest.raises(Stop):
        check_certificate(doc.to_dict(), corridor, goto, seed=3, progress=_raising)
    # Returning False cancels (an error, not a verdict).
    with pytest.raises(ReachError, match="cancel"):
        _reach(corridor, num_samples=500, progress=lambda *_: False)


def test_documents_are_typed_and_json_only_at_load_and_save(
    corridor: Scenario, tmp_path: Path
) -> None:
    goto = [ComposeSkill.go_to(corridor, r) for r in ("a", "b")]
    doc = verify(corridor, "a_then_b", skills=goto, progress=False, search="best",
                 num_samples=500, epsilon=0.05, horizon=30)  # fmt: skip
    assert isinstance(doc, skillweave.Certificate)
    assert doc.bound.kind is skillweave.BoundKind.PAPER_CONVENTION
    assert all(leg.verdict is not None for leg in doc.strategy)
    assert doc.strategy[0].steps[0].polygon.shape[1] == 2
    assert doc.task.init_lower.shape == (3,)
    with pytest.raises(AttributeError):
        doc.verified = False  # type: ignore[misc]
    path = doc.save(tmp_path / "c.json")
    assert json.loads(path.read_text())["verified"] is True
    assert skillweave.Document.load(path) == doc
    stats = skillweave.validate(doc, rollouts=20, skills=goto, scenario=corridor)
    assert isinstance(stats, skillweave.RolloutStats) and stats.ok and stats.robots == 20


def test_skillweave_verify_is_the_function_and_the_module_is_verification() -> None:
    import importlib

    module = importlib.import_module("skillweave.verification")
    assert skillweave.verify is module.verify and callable(skillweave.verify)
    with pytest.raises(ModuleNotFoundError):
        importlib.import_module("skillweave.verify")
