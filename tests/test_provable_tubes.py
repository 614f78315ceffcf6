"""The law-in-tubes teacher of provable skills (``Teacher.LAW_IN_TUBES``, ``agents/teacher.py`` and
``agents/provable.py``): the walls-only law inside the tubes of the legs a proof needs, a given
skill elsewhere, blended in between; a net started from that skill keeps it and is pulled to the
law in the tubes; the clip-aware fit; the tube legs as a training option with typed errors."""

from __future__ import annotations

import importlib.util
import re
import shutil
import types
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import torch

import agents.provable
import skillweave
from agents.clearance import ClearanceField
from agents.provable import (
    ProvableConfig,
    TubeLeg,
    _fit_error,
    parse_tube_leg,
    teacher_law,
    train_provable_skill,
    tube_states,
)
from agents.teacher import Teacher, TeacherLaw
from agents.train import main as train_main
from skillweave._core import Scenario

REPO = Path(__file__).resolve().parents[1]
PAPER = REPO / "agents" / "skills" / "paper"
SEC5 = TubeLeg("sec5", ((str(PAPER / "l3.safetensors"), 7),))
TINY = ProvableConfig(
    batches=40,
    batch_size=256,
    deepz_batch=128,
    rollouts=64,
    rollout_steps=8,
    seed=5,
    teacher=Teacher.LAW_IN_TUBES,
    fallback=str(PAPER / "l1.safetensors"),
    tube_legs=(SEC5,),
    tube_rollouts=24,
    tube_steps=12,
    learning_rate=1e-3,
    law_weight=3.0,
    route_deepz_factor=0.05,
    saturation_aware=True,
    init_from_fallback=True,
)
U_MAX = (0.22, 0.15)


def tube_variants() -> types.ModuleType:
    """scripts/tube_variants.py as a module (the measured variants of docs/proven.md)."""
    spec = importlib.util.spec_from_file_location(
        "tube_variants", REPO / "scripts/tube_variants.py"
    )
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def capture_distillation(monkeypatch) -> list[ProvableConfig]:
    """Replaces the distillation by a copy of the paper's l1 and returns the list that collects
    the configuration of every call."""
    seen: list[ProvableConfig] = []

    def fake(scenario, goal, out, config, *, progress=False):
        seen.append(config)
        shutil.copy(PAPER / "l1.safetensors", out)
        return {}

    monkeypatch.setattr(agents.provable, "train_provable_skill", fake)
    return seen


@pytest.fixture(scope="module")
def paper():
    return Scenario.builtin("paper")


@pytest.fixture(scope="module")
def teacher(paper):
    return teacher_law(paper, "l1", TINY)


def test_tube_legs_parse_and_bad_ones_name_the_part(tmp_path):
    leg = parse_tube_leg("appendix_b:a/l3.safetensors@9+b/l2.safetensors@10")
    assert leg == TubeLeg("appendix_b", (("a/l3.safetensors", 9), ("b/l2.safetensors", 10)))
    for text, part in [
        ("sec5", "expected INIT:FILE@STEPS"),
        ("sec5:l3.safetensors", "prefix 1 ('l3.safetensors') is not FILE@STEPS"),
        ("sec5:l3@7+l2@x", "prefix 2: steps 'x' is not an integer"),
        ("sec5:l3@0", "prefix 1: steps must be positive, got 0"),
    ]:
        with pytest.raises(ValueError, match="^" + repr(text).replace("+", r"\+")) as err:
            parse_tube_leg(text)
        assert part in str(err.value)


def test_the_tubes_follow_the_prefix_then_the_law(paper):
    x = tube_states(paper, "l1", TINY)
    # One leg, 24 starts through ξ3 (none collides), two noise scales, 12 steps each.
    assert x.shape == (2 * 24 * 12, 3)
    # The law's loops start where ξ3 leaves the robot after 7 steps: in l3.
    first = x[:24]
    assert (first[:, 0] > 2.2).all() and (first[:, 0] < 3.0).all()
    assert (first[:, 1] > 1.4).all() and (first[:, 1] < 2.2).all()
    with pytest.raises(ValueError, match="tube leg 0: 'nowhere' is not an initial set"):
        tube_states(paper, "l1", replace(TINY, tube_legs=(TubeLeg("nowhere", SEC5.prefix),)))


def test_a_tube_leg_sets_its_own_loops_and_radii(paper):
    # The leg's own rollouts, noise scales and steps replace the config's for its tube alone.
    own = replace(SEC5, rollouts=10, noise=(1.0, 3.0, 5.0), steps=4)
    x = tube_states(paper, "l1", replace(TINY, tube_legs=(own,)))
    assert x.shape == (3 * 10 * 4, 3)
    # Skipped law steps are run, not kept: the last 3 of each loop's 4 steps, the same states.
    later = tube_states(paper, "l1", replace(TINY, tube_legs=(replace(own, skip=1),)))
    assert np.array_equal(later, x.reshape(3, 4, 10, 3)[:, 1:].reshape(-1, 3))
    # Radii of its own: the law's weight at a state 0.35 m off a tube state of that leg is 1
    # with radii 0.4 / 0.7 m, and between 0 and 1 with the config's 0.25 / 0.5 m.
    narrow = teacher_law(paper, "l1", TINY)
    wide = teacher_law(paper, "l1", replace(TINY, tube_legs=(replace(SEC5, radii=(0.4, 0.7)),)))
    assert wide.tube_radii is not None and np.array_equal(wide.tubes, narrow.tubes)
    off = np.ascontiguousarray(narrow.tubes[:1] + [0.0, 0.35, 0.0])
    assert wide.tube_weight(off)[0] == 1.0 and 0 < narrow.tube_weight(off)[0] < 1
    # Two legs with different radii: each state takes the largest weight over the groups.
    both = teacher_law(
        paper, "l1", replace(TINY, tube_legs=(SEC5, replace(SEC5, radii=(0.4, 0.7))))
    )
    assert both.tube_weight(off)[0] == 1.0
    for bad, message in [
        ({"rollouts": 0}, "tube leg 'sec5': rollouts must be positive, got 0"),
        ({"steps": 0}, "tube leg 'sec5': steps must be positive, got 0"),
        ({"noise": ()}, "tube leg 'sec5': noise must be non-empty scales >= 0"),
        ({"radii": (0.5, 0.4)}, "tube leg 'sec5': radii must be 0 <= inner < outer"),
        ({"steps": 4, "skip": 4}, "tube leg 'sec5': skip must be 0 <= skip < steps, got 4"),
        ({"skip": -1}, "tube leg 'sec5': skip must be 0 <= skip < steps, got -1"),
    ]:
        with pytest.raises(ValueError, match=re.escape(message)):
            replace(SEC5, **bad)
    with pytest.raises(
        ValueError, match=re.escape("tube leg 0: skip 12 is not below its 12 steps")
    ):
        tube_states(paper, "l1", replace(TINY, tube_legs=(replace(SEC5, skip=12),)))
    with pytest.raises(ValueError, match=r"tube_radii has shape \(1, 2\), expected"):
        TeacherLaw(
            paper,
            "l1",
            Teacher.LAW_IN_TUBES,
            fallback=narrow.fallback,
            tubes=narrow.tubes,
            tube_radii=np.array([[0.25, 0.5]]),
        )


def test_the_teacher_is_the_law_in_the_tubes_and_the_fallback_far_from_them(paper, teacher):
    law = TeacherLaw(paper, "l1", Teacher.LAW_OR_TURN, TINY.k_ang, TINY.k_turn, law_clearance=0.1)
    tubes = np.ascontiguousarray(teacher.tubes)
    a, by_law = teacher.split(tubes)
    assert np.array_equal(teacher.tube_weight(tubes), np.ones(len(tubes)))
    assert by_law.all() and np.allclose(a, law.actions(tubes), atol=1e-12)
    # Far from every tube state: the fallback's clipped actions, exactly.
    rng = np.random.default_rng(0)
    far = np.column_stack(
        [rng.uniform(0.3, 1.0, 200), rng.uniform(0.3, 1.0, 200), rng.uniform(-3, 3, 200)]
    )
    assert (teacher.tube_weight(far) == 0).all()
    b, by_law_far = teacher.split(far)
    xi1 = teacher.fallback.skill_action(np.ascontiguousarray(far), U_MAX) / np.array(U_MAX)
    assert not by_law_far.any() and np.array_equal(b, xi1)
    # In between: the weight falls from 1 to 0 with the distance, the action a convex blend.
    offset = np.array([0.0, 0.0, 0.0])
    ws = []
    for d in np.linspace(0.0, 1.0, 21):
        offset[1] = d
        ws.append(teacher.tube_weight(tubes[:1] + offset)[0])
    assert ws[0] == 1.0 and ws[-1] == 0.0 and all(u >= v for u, v in zip(ws, ws[1:], strict=False))
    assert any(0 < w < 1 for w in ws)


def test_the_law_teaches_near_the_goal_and_only_where_its_loop_clears_the_obstacles(paper, teacher):
    goal = paper.region("l1")
    # Just outside the goal (0.1 m north of it) the law teaches, whatever the tubes.
    north = np.array([[0.6, 4.6, 0.5], [0.6, 4.6, -2.0]])
    assert np.array_equal(teacher.tube_weight(north), np.ones(2))
    assert (goal.signed_distances(np.ascontiguousarray(north[:, :2])) > 0).all()
    # Around the tubes, the law's share is zero wherever its own loop would not clear the
    # obstacles (law_is_safe with the obstacles counted), and the fallback's action is taught.
    rng = np.random.default_rng(2)
    x = np.ascontiguousarray(teacher.tubes[::7] + rng.uniform(-0.3, 0.3, teacher.tubes[::7].shape))
    x[:, 2] += rng.uniform(-1.5, 1.5, len(x))
    a, by_law = teacher.split(x)
    safe = teacher.law_is_safe(x, ClearanceField(paper))
    near = teacher.tube_weight(x) > 0
    assert (near & ~safe).any() and (near & safe).any()
    assert not (by_law & ~safe).any()
    xi1 = teacher.fallback.skill_action(x, U_MAX) / np.array(U_MAX)
    assert np.array_equal(a[~safe], xi1[~safe])


def test_the_teacher_needs_a_matching_fallback_and_ordered_radii(paper, teacher):
    l2 = skillweave.load_skill(PAPER / "l2.safetensors", paper.hash)
    with pytest.raises(ValueError, match="fallback skill's goal is 'l2', the teacher's 'l1'"):
        TeacherLaw(paper, "l1", Teacher.LAW_IN_TUBES, fallback=l2, tubes=teacher.tubes)
    with pytest.raises(ValueError, match="tube_inner 0.5 must be >= 0 and below tube_outer 0.4"):
        TeacherLaw(
            paper,
            "l1",
            Teacher.LAW_IN_TUBES,
            fallback=teacher.fallback,
            tubes=teacher.tubes,
            tube_inner=0.5,
            tube_outer=0.4,
        )
    with pytest.raises(ValueError, match="needs ProvableConfig.fallback and tube_legs"):
        teacher_law(paper, "l1", replace(TINY, fallback=None))


def test_the_clip_aware_fit_leaves_saturated_outputs_alone():
    h = torch.tensor([[3.0, -0.5], [0.2, -4.0], [0.5, 0.9]])
    y = torch.tensor([[1.0, -0.4], [1.0, -1.0], [-1.0, 1.0]])
    plain = _fit_error(h, y, False)
    aware = _fit_error(h, y, True)
    assert torch.allclose(plain, (h - y) ** 2)
    # Beyond the saturated side: no error; inside: the distance to the clip; unsaturated: plain.
    assert torch.allclose(aware, torch.tensor([[0.0, 0.01], [0.64, 0.0], [2.25, 0.01]]))


def test_a_net_started_from_the_fallback_keeps_it_and_moves_to_the_law_in_the_tubes(
    paper, teacher, tmp_path
):
    free = paper.sample_free(300, 9, exclude=["l1"])
    far = free[teacher.tube_weight(free) == 0]
    tubes = np.ascontiguousarray(teacher.tubes)
    target, _ = teacher.split(tubes)
    xi1 = teacher.fallback

    def tube_error(skill):
        return float(np.abs(skill.skill_action(tubes, U_MAX) / np.array(U_MAX) - target).mean())

    start = tmp_path / "start.safetensors"
    train_provable_skill(paper, "l1", start, replace(TINY, batches=1, learning_rate=1e-12))
    s0 = skillweave.load_skill(start, paper.hash)
    assert np.allclose(s0.skill_action(far, U_MAX), xi1.skill_action(far, U_MAX), atol=1e-6)
    assert s0.metadata["observation"]["normalize"] == xi1.metadata["observation"]["normalize"]
    out = tmp_path / "l1.safetensors"
    fit = train_provable_skill(paper, "l1", out, TINY)
    s1 = skillweave.load_skill(out, paper.hash)
    assert tube_error(s1) < 0.7 * tube_error(s0), fit
    # Away from the tubes it stays near the fallback.
    moved = np.abs(s1.skill_action(far, U_MAX) - xi1.skill_action(far, U_MAX)) / np.array(U_MAX)
    assert moved.mean() < 0.25
    rec = s1.metadata["training"]["provable"]
    assert rec["teacher"] == "law_in_tubes" and rec["fallback"] == "l1.safetensors"
    assert rec["tube_legs"] == [{"init": "sec5", "prefix": [["l3.safetensors", 7]]}]


def test_a_dagger_round_can_also_start_from_a_tube_legs_starts(paper, tmp_path):
    # The same fit with the Sec. V leg named in dagger_legs: its round adds the net's own loop
    # from that leg's starts (24 through xi3's 7 steps, 12 steps at noise 1 and 3 x V), on top of
    # the round's loop from fresh starts, which is the same in both (the same seed, the same net).
    base = replace(TINY, batches=4, dagger_at=(0.5,))
    plain = train_provable_skill(paper, "l1", tmp_path / "a.safetensors", base)
    out = tmp_path / "b.safetensors"
    legs = train_provable_skill(paper, "l1", out, replace(base, dagger_legs=("sec5",)))
    extra = legs["states"] - plain["states"]
    assert 0.9 * 2 * 24 * 12 <= extra <= 2 * 24 * 12, extra
    rec = skillweave.load_skill(out, paper.hash).metadata["training"]["provable"]
    assert rec["dagger_legs"] == ["sec5"]
    with pytest.raises(ValueError, match=re.escape("dagger_legs: 'hardware' is not a tube leg")):
        train_provable_skill(
            paper, "l1", tmp_path / "c.safetensors", replace(base, dagger_legs=("hardware",))
        )
    assert not (tmp_path / "c.safetensors").exists()


def test_law_in_tubes_is_a_training_option_with_typed_errors(tmp_path, capsys):
    base = ["--scenario", "paper", "--out", str(tmp_path / "set"), "--skills", "l1", "--provable"]
    base += ["--provable-teacher", "law_in_tubes", "--no-progress"]
    tube = f"sec5:{PAPER / 'l3.safetensors'}@7"
    fallback = ["--provable-fallback", str(PAPER / "l1.safetensors")]
    for extra, message in [
        ([], "needs --provable-fallback and --provable-tube"),
        ([*fallback, "--provable-tube", "sec5:l3@seven"], "steps 'seven' is not an integer"),
        (
            [*fallback, "--provable-tube", "sec5:missing.safetensors@7"],
            "missing.safetensors: no such",
        ),
        ([*fallback, "--provable-tube", tube, "--provable-dagger", "0.5,2"], "must lie in (0, 1)"),
        (
            [*fallback, "--provable-tube", tube, "--provable-goal-band", "0.6"],
            "--provable-goal-band '0.6': expected INNER,OUTER or none",
        ),
        (
            [*fallback, "--provable-tube", tube, "--provable-goal-band", "0.6,0.3"],
            "--provable-goal-band '0.6,0.3': need 0 <= INNER < OUTER",
        ),
        (
            [*fallback, "--provable-tube", f"{tube},radii=1/0.5"],
            "radii must be 0 <= inner < outer",
        ),
    ]:
        with pytest.raises(SystemExit) as exc:
            train_main([*base, *extra])
        assert exc.value.code == 2
        assert message in capsys.readouterr().err
    with pytest.raises(SystemExit):
        train_main([*base[:-3], "--no-progress", *fallback])
    assert "need --provable-teacher law_in_tubes" in capsys.readouterr().err
    for extra in (["--provable-goal-band", "none"], ["--no-provable-tube-obstacles"]):
        with pytest.raises(SystemExit):
            train_main([*base[:-3], "--no-progress", *extra])
        assert "need --provable-teacher law_in_tubes" in capsys.readouterr().err


def test_the_training_options_reach_the_distillation(tmp_path, monkeypatch, capsys):
    seen = capture_distillation(monkeypatch)
    l3, l2 = PAPER / "l3.safetensors", PAPER / "l2.safetensors"
    args = ["--scenario", "paper", "--out", str(tmp_path / "set"), "--skills", "l1", "--provable"]
    args += ["--provable-teacher", "law_in_tubes", "--no-progress", "--seed", "4"]
    args += ["--provable-fallback", str(PAPER / "l1.safetensors")]
    args += ["--provable-tube", f"sec5:{l3}@7", "--provable-tube", f"appendix_b:{l3}@9+{l2}@10"]
    args += ["--provable-tube-radii", "0.4,0.7", "--provable-clip-aware"]
    args += ["--provable-init-from-fallback", "--provable-lr", "0.001"]
    args += ["--provable-route-deepz", "0.05", "--provable-dagger", "0.5"]
    assert train_main(args) == 0
    (c,) = seen
    assert c.teacher is Teacher.LAW_IN_TUBES and c.seed == 4
    assert c.fallback == str(PAPER / "l1.safetensors")
    assert c.tube_legs == (
        TubeLeg("sec5", ((str(l3), 7),)),
        TubeLeg("appendix_b", ((str(l3), 9), (str(l2), 10))),
    )
    assert (c.tube_inner, c.tube_outer) == (0.4, 0.7)
    assert c.saturation_aware and c.init_from_fallback
    assert (c.learning_rate, c.route_deepz_factor, c.dagger_at) == (0.001, 0.05, (0.5,))
    assert "law_in_tubes" in (tmp_path / "set" / "skills.toml").read_text()
    for bad, message in [("0.7,0.4", "need 0 <= INNER < OUTER"), ("0.4", "expected INNER,OUTER")]:
        with pytest.raises(SystemExit):
            train_main([*args, "--provable-tube-radii", bad])
        assert message in capsys.readouterr().err


def test_the_measured_variants_are_valid_configurations(capsys):
    mod = tube_variants()
    assert [leg.init for leg in mod.PAPER_TUBES] == ["sec5", "appendix_b", "hardware"]
    for leg in mod.PAPER_TUBES:
        assert all(Path(f).is_file() and k > 0 for f, k in leg.prefix)
    for name, overrides in mod.VARIANTS.items():
        c = replace(mod.BASE, **overrides)
        assert c.teacher is Teacher.LAW_IN_TUBES and Path(c.fallback).is_file(), name
        assert 0 <= c.tube_inner < c.tube_outer and all(0 < f < 1 for f in c.dagger_at), name
    with pytest.raises(SystemExit):
        mod.main(["T0", "out.safetensors"])
    with pytest.raises(SystemExit):
        mod.main(["T10", "out.safetensors", "--fallback", "no_such_l1.safetensors"])
    assert "--fallback no_such_l1.safetensors: no such file" in capsys.readouterr().err


def test_tube_leg_options_parse_and_bad_ones_name_the_key():
    leg = parse_tube_leg("hardware:l2.safetensors@15,radii=0.45/1.0,skip=2,noise=1/3,steps=30")
    assert leg == TubeLeg(
        "hardware", (("l2.safetensors", 15),), radii=(0.45, 1.0), skip=2, noise=(1.0, 3.0), steps=30
    )
    assert parse_tube_leg("sec5:l3@7, rollouts = 50").rollouts == 50
    for text, part in [
        ("sec5:l3@7,radius=0.4/0.7", "option 'radius=0.4/0.7' is not KEY=VALUE with KEY one of"),
        ("sec5:l3@7,skip", "option 'skip' is not KEY=VALUE"),
        ("sec5:l3@7,radii=0.4", "option radii: '0.4' is not INNER/OUTER"),
        ("sec5:l3@7,skip=x", "option skip: 'x' is not an integer"),
        ("sec5:l3@7,noise=1/a", "option noise: '1/a' is not S[/S...]"),
        ("sec5:l3@7,skip=1,skip=2", "option 'skip' given twice"),
        ("sec5:l3@7,radii=0.7/0.4", "radii must be 0 <= inner < outer, got (0.7, 0.4)"),
        ("sec5:l3@7,steps=5,skip=5", "skip must be 0 <= skip < steps"),
    ]:
        with pytest.raises(ValueError, match="^" + re.escape(repr(text))) as err:
            parse_tube_leg(text)
        assert part in str(err.value), (text, str(err.value))


@pytest.mark.parametrize(
    ("variant", "seed", "tubes"),
    [
        ("T10", 0, ["sec5:{l3}@7", "appendix_b:{l3}@9+{l2}@10", "hardware:{l2}@15"]),
        (
            "T28",
            1,
            [
                "sec5:{l3}@7,skip=13",
                "appendix_b:{l3}@9+{l2}@10",
                "hardware:{l2}@15,radii=0.45/1.0",
            ],
        ),
    ],
)
def test_the_training_cli_gives_the_shipped_skills_recipes(
    variant, seed, tubes, tmp_path, monkeypatch
):
    """`python -m agents.train --provable ...` with the options of
    agents/skills/provable/README.md builds exactly the configuration that
    scripts/tube_variants.py fits for the set's two l1 skills (T10 and T28 with the fallback F2),
    so either command trains them."""
    mod = tube_variants()
    fallback = tmp_path / "F2.safetensors"
    shutil.copy(PAPER / "l1.safetensors", fallback)
    seen = capture_distillation(monkeypatch)
    files = {"l3": mod.XI3, "l2": mod.XI2}
    args = ["--scenario", "paper", "--out", str(tmp_path / "set"), "--skills", "l1", "--provable"]
    args += ["--seed", str(seed), "--threads", "1", "--no-progress"]
    args += ["--provable-teacher", "law_in_tubes", "--provable-fallback", str(fallback)]
    args += ["--provable-init-from-fallback", "--provable-lr", "0.001"]
    for t in tubes:
        args += ["--provable-tube", t.format(**files)]
    args += ["--provable-tube-radii", "0.4,0.7", "--provable-clip-aware"]
    args += ["--provable-law-weight", "1.0", "--provable-batches", "10000"]
    args += ["--provable-dagger", "0.2,0.4,0.6,0.8,0.9", "--provable-route-deepz", "0.05"]
    args += ["--provable-goal-band", "none", "--no-provable-tube-obstacles"]
    assert train_main(args) == 0
    (c,) = seen
    want = replace(mod.BASE, **mod.VARIANTS[variant], seed=seed, fallback=str(fallback))
    assert c == want
    # One option off gives another configuration (the comparison sees every field).
    seen.clear()
    assert train_main([a for a in args if a != "--no-provable-tube-obstacles"]) == 0
    assert seen[0] != want and replace(seen[0], tube_obstacles=False) == want
