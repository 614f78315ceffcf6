"""The provable skill set (agents/skills/provable): its manifest lists a complete set bound to the
built-in scenario; every skill trained for it keeps Table 1's success floor (issue 15: the
provable skills keep Table-1 success >= 95 %), measured here on the 1,200 test starts rather than
read from the files; and on each paper task's proven strategy every tracked trajectory lies in
its own piece with its own start and noise substituted (issue 15's acceptance on the paper
tasks; `rust_core/tests/proof_tubes.rs` does the same for Sec. V's first leg in Rust)."""

from __future__ import annotations

import importlib.util
import types
from pathlib import Path

import numpy as np
import pytest

import skillweave
from agents import evaluate
from agents.manifest import read_manifest
from skillweave import _core
from skillweave._core import Scenario

REPO = Path(__file__).resolve().parents[1]
SET = REPO / "agents" / "skills" / "provable"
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


def _bench_proven() -> types.ModuleType:
    """scripts/bench_proven.py as a module: its ``TASK_LEGS`` and ``legs`` are the paper tasks'
    strategies that docs/proven.md's tables prove."""
    spec = importlib.util.spec_from_file_location("bench_proven", REPO / "scripts/bench_proven.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


BENCH = _bench_proven()
LEG_SKILL = {"sec5": "l1", "appendix_b": "l1", "hardware": "l1_hardware"}
"""The set's l1 skill that proves the task's leg into l1 (docs/proven.md)."""


def tracked_noise(rng: np.random.Generator, steps: int, n: int, v: float) -> np.ndarray:
    """(steps, n, 3) noise: a third i.i.d. uniform, a third one fixed corner of [-V, V]^3 per
    trajectory, a third a corner drawn afresh at every step."""
    kind = np.arange(n) % 3
    iid = rng.uniform(-v, v, (steps, n, 3))
    fixed = np.broadcast_to(v * rng.choice([-1.0, 1.0], (1, n, 3)), (steps, n, 3))
    switching = v * rng.choice([-1.0, 1.0], (steps, n, 3))
    return np.where(
        (kind == 0)[None, :, None], iid, np.where((kind == 1)[None, :, None], fixed, switching)
    )


def substituted(
    piece: dict, x0: np.ndarray, noise: np.ndarray, v: float
) -> tuple[np.ndarray, np.ndarray]:
    """The piece's affine form with each trajectory's own start ``x0`` (n, 3) and ``noise``
    (global steps, n, 3) substituted: (n, 3) points and the (3,) half-widths left free (the error
    terms and the rounding box)."""
    gens = np.asarray(piece["gens"], dtype=np.float64)
    mid, half = np.asarray(piece["start_mid"]), np.asarray(piece["start_half"])
    eps = np.zeros((len(x0), len(gens)))
    error = np.zeros(len(gens), dtype=bool)
    for j, (kind, step, dim) in enumerate(piece["tags"]):
        if kind == "start":
            eps[:, j] = (x0[:, dim] - mid[dim]) / half[dim]
        elif kind == "noise":
            eps[:, j] = noise[step - 1, :, dim] / v
        else:
            error[j] = True
    free = np.asarray(piece["rb"]) + np.abs(gens[error]).sum(axis=0)
    return np.asarray(piece["centre"]) + eps @ gens, free


@pytest.mark.parametrize("task", list(BENCH.TASK_LEGS))
def test_every_tracked_trajectory_lies_in_its_own_piece(task: str, paper: Scenario) -> None:
    """The proven strategy of each paper task with the set (the engine's defaults): 300 tracked
    trajectories from X0 (uniform and corner starts; i.i.d., fixed-corner and switching-corner
    noise), stepped by the Rust dynamics with the skills' own actions, each checked at every
    step against every piece that owns its start, with its start and noise substituted into the
    piece's affine form and only the error terms free. Hull containment alone would not see a
    dropped error term; this check does (the same trajectories against the forms without their
    error terms leave them)."""
    names = [goal for goal, _ in BENCH.TASK_LEGS[task]]
    skills = [
        skillweave.load_skill(SET / f"{LEG_SKILL[task]}.safetensors", paper.hash)
        if goal == "l1"
        else skillweave.load_skill(SET.parent / "paper" / f"{goal}.safetensors", paper.hash)
        for goal in names
    ]
    legs = BENCH.legs(task, 40, 40)
    init = paper.initial_sets[task]
    lo, hi = np.asarray(init.lower), np.asarray(init.upper)
    rep = _core.prove_strategy(paper, skills, (tuple(lo), tuple(hi)), legs, record=True)
    assert rep["verdict"] == "proven", rep["failure"]
    horizons = [leg["horizon"] for leg in rep["legs"]]
    r = paper.robot
    v, u_max = r.noise_bound, (r.u1_max, r.u2_max)
    rng = np.random.default_rng(17)
    n = 300
    x0 = rng.uniform(lo, hi, (n, 3))
    x0[::4] = np.where(rng.random((len(x0[::4]), 3)) < 0.5, lo, hi)  # corners of X0
    noise = tracked_noise(rng, sum(horizons), n, v)
    x, t_global, checks, slack = x0.copy(), 0, 0, 0.0
    for skill, tube in zip(skills, rep["tubes"], strict=True):
        for pieces in tube[1:]:
            x = _core.step(x, skill.skill_action(x, u_max), noise[t_global], r)
            t_global += 1
            owned = np.zeros(n, dtype=bool)
            for piece in pieces:
                mid, half = np.asarray(piece["start_mid"]), np.asarray(piece["start_half"])
                own = np.all(np.abs(x0 - mid) <= half, axis=1)
                if not own.any():
                    continue
                owned |= own
                q, free = substituted(piece, x0[own], noise[:, own], v)
                off = np.abs(x[own] - q)
                assert np.all(off <= free + 1e-12), (task, t_global, (off - free).max())
                checks += int(own.sum())
                # Without the error terms (rounding box only) some trajectory leaves its form.
                slack = max(slack, float((off - np.asarray(piece["rb"])).max()))
            assert owned.all(), (task, t_global, int((~owned).sum()))
    assert t_global == sum(horizons) and checks >= n * t_global
    assert slack > 1e-6, slack


def test_a_goals_skills_are_tried_in_the_manifests_order(paper: Scenario, tmp_path: Path) -> None:
    """The folder's skills come in the order its skills.toml lists them (not sorted by file), and
    a search tries a goal's skills in that order: with `l1_hardware` listed before `l1` the
    hardware task is proven by it without `l1`'s deferred first try, which the shipped order
    runs first (tests/test_proven_mode.py)."""
    from skillweave import Certificate, verify
    from skillweave.skills import from_folder

    shipped = from_folder(SET, paper).skills
    assert [s.name for s in shipped] == ["l1", "l1_hardware", "l2", "l3"]
    text = (SET / "skills.toml").read_text()
    head = text.split("\n[skills.", 1)[0]
    rows = [("l1_hardware", "l1"), ("l1", "l1"), ("l2", "l2"), ("l3", "l3")]
    paths = {"l1": SET, "l1_hardware": SET, "l2": SET.parent / "paper", "l3": SET.parent / "paper"}
    body = "".join(
        f'\n[skills.reach_{name}]\npath = "{paths[name] / name}.safetensors"\ngoal = "{goal}"\n'
        for name, goal in rows
    )
    (tmp_path / "skills.toml").write_text(head + body)
    assert [s.name for s in from_folder(tmp_path, paper).skills] == [n for n, _ in rows]
    doc = verify(paper, "hardware", mode="proven", skills=str(tmp_path), progress=False)
    assert isinstance(doc, Certificate), doc.summary()
    assert [leg.skill for leg in doc.strategy] == ["l2", "l1_hardware"]
    tried = [doc.skills[a.skill].name for a in doc.attempts]
    assert "l1" not in tried, tried
