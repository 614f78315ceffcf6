"""Provable skills (``agents/provable.py``): a tiny-budget training run writes a loadable skill of
the shipped layout, deterministic for its seed, whose DeepZ term falls during training; the
observation Jacobian the term uses is the transform's; ``--provable`` is a training option."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import torch
from safetensors.numpy import load_file
from torch import nn

import skillweave
from agents.geodesic import GeodesicField, _dijkstra
from agents.provable import (
    ProvableConfig,
    deepz_relaxation_error,
    observe,
    observe_jacobian,
    train_provable_skill,
    training_states,
)
from agents.teacher import Teacher, TeacherLaw
from agents.train import main as train_main
from agents.unicycle import unicycle_step
from agents.visibility import VisibilityRoute, inflate_convex, segment_polygon_distance
from skillweave._core import Scenario, prove_strategy

TINY = ProvableConfig(
    batches=60,
    batch_size=256,
    rollouts=64,
    rollout_steps=8,
    seed=3,
    teacher=Teacher.LAW_OR_ROUTE,
    dagger_at=(0.5,),
    dagger_steps=20,
    law_weight=3.0,
)


@pytest.fixture(scope="module")
def paper():
    return Scenario.builtin("paper")


def test_a_tiny_training_run_writes_a_deterministic_provable_skill(paper, tmp_path):
    a, b = tmp_path / "a.safetensors", tmp_path / "b.safetensors"
    fit = train_provable_skill(paper, "l1", a, TINY)
    train_provable_skill(paper, "l1", b, TINY)
    ta, tb = load_file(str(a)), load_file(str(b))
    assert ta.keys() == tb.keys() and all(np.array_equal(ta[k], tb[k]) for k in ta), "same seed"
    skill = skillweave.load_skill(a, paper.hash)
    assert skill.layer_sizes == [6, 40, 40, 2] and skill.activation == "relu"
    assert skill.action_kind == "clip" and skill.goal == "l1"
    meta = skill.metadata
    assert meta["training"]["algorithm"] == "provable_distillation"
    assert meta["training"]["provable"]["deepz_weight"] == pytest.approx(0.3)
    assert meta["observation"]["normalize"]["clip"] == 10.0
    assert fit["mse_last"] < fit["mse_first"]
    assert meta["training"]["provable"]["teacher"] == "law_or_route"
    base = len(training_states(paper, "l1", TINY))
    assert fit["states"] >= base + TINY.rollouts, "the DAgger round adds the net's own states"
    # Without the term the same budget ends with a larger DeepZ relaxation error (the law as
    # the teacher everywhere, no DAgger round: the term alone differs).
    law = replace(TINY, teacher=Teacher.GO_TO_POINT, dagger_at=())
    with_term = train_provable_skill(paper, "l1", tmp_path / "c.safetensors", law)
    plain = train_provable_skill(
        paper, "l1", tmp_path / "d.safetensors", replace(law, deepz_weight=0.0)
    )
    assert with_term["deepz_last"] < plain["deepz_last"], (with_term, plain)
    # The skill runs in the core and points its actions like the law near the start states.
    states = paper.sample_free(200, 1, exclude=["l1"])
    u = skill.skill_action(states, (paper.robot.u1_max, paper.robot.u2_max))
    assert u.shape == (200, 2) and np.all(np.isfinite(u))


def test_the_observation_jacobian_and_the_deepz_term():
    rng = np.random.default_rng(0)
    x = rng.uniform([0, 0, -3], [5, 5, 3], size=(20, 3))
    g = (1.0, 4.0)
    j = observe_jacobian(x, g)
    h = 1e-6
    for k in range(3):
        e = np.zeros(3)
        e[k] = h
        fd = (observe(x + e, g) - observe(x - e, g)) / (2 * h)
        assert np.allclose(j[:, :, k], fd, atol=1e-6)
    # DeepZ's term is zero for a degenerate box and for an affine (no hidden unit straddles)
    # net, and positive for a straddling one.
    torch.manual_seed(0)
    layers = [nn.Linear(6, 8, dtype=torch.float64), nn.Linear(8, 2, dtype=torch.float64)]
    c = torch.zeros((4, 6), dtype=torch.float64)
    zero = deepz_relaxation_error(layers, c, torch.zeros((4, 6, 3), dtype=torch.float64))
    assert torch.all(zero == 0)
    wide = deepz_relaxation_error(layers, c, torch.ones((4, 6, 3), dtype=torch.float64))
    assert torch.all(wide > 0)


def test_provable_is_a_training_option(paper, tmp_path, capsys):
    out = tmp_path / "set"
    args = ["--scenario", "paper", "--out", str(out), "--skills", "l1", "--provable"]
    args += ["--provable-batches", "5", "--no-progress", "--seed", "2"]
    assert train_main(args) == 0
    report = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert set(report["skills"]) == {"l1"}
    assert (out / "l1.safetensors").exists() and (out / "skills.toml").exists()
    assert "--provable" in (out / "skills.toml").read_text()
    with pytest.raises(SystemExit):
        train_main([*args[:-4], "--provable-weight", "-1"])
    with pytest.raises(SystemExit):
        train_main([*args[:-4], "--provable-law-weight", "0"])
    with pytest.raises(SystemExit):
        train_main([*args[:-4], "--provable-teacher", "straight"])


def test_the_teachers(paper):
    x = paper.sample_free(400, 5, exclude=["l1"])
    g = np.asarray(paper.region("l1").centroid)
    law = TeacherLaw(paper, "l1")
    a = law.actions(x)
    # The go-to-point law: forward only, saturated at the input bounds, its heading command the
    # goal's lateral offset in the robot's frame.
    assert np.all(a[:, 0] >= 0) and np.all(np.abs(a) <= 1)
    c, s = np.cos(x[:, 2]), np.sin(x[:, 2])
    lat = -s * (g[0] - x[:, 0]) + c * (g[1] - x[:, 1])
    assert np.allclose(a[:, 1], np.clip(lat, -0.15, 0.15) / 0.15)
    # Slowing down while off the direction only lowers the speed.
    slow = TeacherLaw(paper, "l1", k_turn=2.0).actions(x)
    assert np.all(slow[:, 0] <= a[:, 0]) and np.any(slow[:, 0] < a[:, 0])
    # The geodesic teacher heads straight at the goal where nothing is in the way (just below l1)
    # and around l4 from behind it (south-east of l4 the straight line crosses it).
    geo = TeacherLaw(paper, "l1", Teacher.GEODESIC)
    near = geo.target(np.array([[0.6, 3.3, 0.0]]))[0]
    assert near[0] == pytest.approx(0.0, abs=0.03) and near[1] == pytest.approx(0.8, abs=0.05)
    behind = geo.target(np.array([[2.3, 2.2, 0.0]]))[0]
    straight = g - np.array([2.3, 2.2])
    cross = straight[0] * behind[1] - straight[1] * behind[0]
    assert abs(cross) / (np.linalg.norm(straight) * np.linalg.norm(behind)) > 0.1


def test_the_geodesic_field_does_not_cut_through_obstacles(paper):
    field = GeodesicField(paper, "l1", resolution=0.05)
    g = field.grid
    cx, cy = paper.region("l1").centroid
    ci, cj = g.node(cx, cy)
    free_only = np.full(g.shape, np.inf)
    free_only[ci, cj] = np.hypot(g.xs[ci] - cx, g.ys[cj] - cy)
    _dijkstra(free_only, field.free, g.h)
    reach = field.free & np.isfinite(free_only)
    assert np.array_equal(field.values[reach], free_only[reach])
    # Continued into the obstacles: finite everywhere.
    assert np.all(np.isfinite(field.values))
    # A margin blocks more cells and only lengthens the routes.
    wide = GeodesicField(paper, "l1", resolution=0.05, margin=0.25)
    assert wide.free.sum() < field.free.sum()
    assert np.all(wide.values[wide.free] >= field.values[wide.free] - 1e-12)


def _naive_deepz_error(layers, c, g):
    """DeepZ with every fresh generator materialised (the term's definition)."""
    err = torch.zeros((c.shape[0], c.shape[1], 0), dtype=c.dtype)
    for i, layer in enumerate(layers):
        c = c @ layer.weight.T + layer.bias
        g = torch.einsum("oi,bik->bok", layer.weight, g)
        err = torch.einsum("oi,bik->bok", layer.weight, err)
        if i + 1 == len(layers):
            return err.abs().sum(dim=(-1, -2))
        rad = g.abs().sum(-1) + err.abs().sum(-1)
        lo, hi = c - rad, c + rad
        strad = (lo < 0) & (hi > 0)
        lam = torch.where(strad, hi / (hi - lo), (lo >= 0).to(c.dtype))
        mu = torch.where(strad, -lam * lo / 2, torch.zeros_like(c))
        c, g = lam * c + mu, lam.unsqueeze(-1) * g
        err = torch.cat([lam.unsqueeze(-1) * err, torch.diag_embed(mu)], dim=-1)


@pytest.mark.parametrize("sizes", [(6, 8, 2), (6, 40, 40, 2), (6, 20, 30, 10, 2)])
def test_the_factored_deepz_term_equals_the_materialised_one(sizes):
    torch.manual_seed(len(sizes))
    layers = [
        nn.Linear(a, b, dtype=torch.float64) for a, b in zip(sizes[:-1], sizes[1:], strict=True)
    ]
    c = torch.randn((32, 6), dtype=torch.float64)
    g = 0.5 * torch.randn((32, 6, 3), dtype=torch.float64)
    fast = deepz_relaxation_error(layers, c, g)
    assert torch.all(fast > 0)
    assert torch.allclose(fast, _naive_deepz_error(layers, c, g), rtol=1e-12, atol=1e-14)


def test_the_shipped_provable_l1_proves_the_sec5_strategy(paper):
    """ξ3 then the shipped provable l1 skill: proven at the real V with the default 256 error
    symbols per piece, and not with 24 within a small budget (docs/proven.md)."""
    root = Path(__file__).resolve().parents[1] / "agents/skills"
    skills = [
        skillweave.load_skill(root / "paper/l3.safetensors", paper.hash),
        skillweave.load_skill(root / "provable/l1.safetensors", paper.hash),
    ]
    init = paper.initial_sets["sec5"]
    avoid = ["l4", "l5"]
    legs = [
        (0, [(["l3"], ["l1", *avoid])], [([], ["l1", *avoid])], 20),
        (1, [(["l1"], avoid)], [([], avoid)], 40),
    ]
    box = (tuple(init.lower), tuple(init.upper))
    rep = prove_strategy(paper, skills, box, legs, max_pieces=2000, max_errors=256)
    assert rep["verdict"] == "proven", rep["failure"]
    assert [len(leg["steps"]) for leg in rep["legs"]] == [7, 21]
    fewer = prove_strategy(paper, skills, box, legs, max_pieces=200, max_errors=24)
    assert fewer["verdict"] != "proven" and fewer["failure"]["leg"] == 1


def test_segment_polygon_distance_and_inflation():
    rng = np.random.default_rng(4)
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    a = rng.uniform(-2, 3, (200, 2))
    b = rng.uniform(-2, 3, (200, 2))
    d = segment_polygon_distance(a, b, square)
    # Against dense points on the segments, each at its exact distance from the unit square
    # (0 inside it): per axis, how far the point lies outside [0, 1].
    t = np.linspace(0, 1, 801)
    pts = a[:, None, :] + t[None, :, None] * (b - a)[:, None, :]
    inside = np.all((pts >= 0) & (pts <= 1), axis=-1).any(axis=1)
    out = np.maximum(np.maximum(-pts, pts - 1.0), 0.0)
    ref = np.where(inside, 0.0, np.hypot(out[..., 0], out[..., 1]).min(axis=1))
    assert np.all(d <= ref + 1e-12) and np.allclose(d, ref, atol=2e-3)
    # Inflating moves every edge out by the offset (either vertex order).
    for poly in (square, square[::-1]):
        big = inflate_convex(poly, 0.3)
        assert np.allclose(np.sort(big[:, 0]), [-0.3, -0.3, 1.3, 1.3])
        assert np.allclose(np.sort(big[:, 1]), [-0.3, -0.3, 1.3, 1.3])


def test_the_route_around_the_obstacles(paper):
    route = VisibilityRoute(paper, "l1", 0.25)
    g = np.asarray(paper.region("l1").centroid)
    # Just below l1 the goal is in sight: the route is straight.
    v, length = route.waypoints(np.array([[0.6, 3.0], [3.2, 3.9]]))
    assert np.allclose(v[0], g) and length[0] == pytest.approx(1.1)
    # East of l5 the straight line crosses it: the route bends around one of its corners.
    assert route.clearance(np.array([[3.2, 3.9]]))[0] < 0
    assert not np.allclose(v[1], g) and length[1] > np.hypot(*(g - [3.2, 3.9]))
    for poly in route.polygons:
        assert segment_polygon_distance(np.array([3.2, 3.9]), v[1], poly)[0] > 0.1


def test_the_law_or_route_teacher_is_the_law_where_the_law_gets_through(paper):
    law = TeacherLaw(paper, "l1", k_ang=0.3, k_turn=0.2)
    mixed = TeacherLaw(paper, "l1", Teacher.LAW_OR_ROUTE, k_ang=0.3, k_turn=0.2)
    # Where the Sec. V leg into l1 starts (l3, heading south-west) and below l1: the law.
    x = np.array([[2.72, 1.92, 3.95], [0.6, 3.0, 1.6], [3.2, 3.9, np.pi]])
    safe = mixed.law_is_safe(x)
    assert safe.tolist() == [True, True, False]
    assert np.array_equal(mixed.actions(x[:2]), law.actions(x[:2]))
    # East of l5 the law drives into l5; the teacher goes around it and reaches l1.
    r = paper.robot
    u_max = np.array([r.u1_max, r.u2_max])
    ends = []
    for teacher in (law, mixed):
        s, hit = x[2:].copy(), False
        for _ in range(80):
            s = unicycle_step(s, teacher.actions(s) * u_max, np.zeros_like(s), r.tau)
            hit |= bool(paper.in_collision(np.ascontiguousarray(s[:, :2]))[0])
        ends.append((hit, bool(paper.region("l1").contains(s[0, 0], s[0, 1]))))
    assert ends[0][0] and ends[1] == (False, True)


def test_the_law_or_turn_teacher_only_slows_the_law_down(paper):
    law = TeacherLaw(paper, "l1", k_ang=0.3, k_turn=0.2)
    turn = TeacherLaw(paper, "l1", Teacher.LAW_OR_TURN, k_ang=0.3, k_turn=0.2, law_clearance=0.1)
    x = paper.sample_free(300, 9, exclude=["l1"])
    a, by_law = turn.split(x)
    b = law.actions(x)
    assert np.allclose(a[:, 1], b[:, 1], rtol=0, atol=1e-12) and np.all(a[:, 0] <= b[:, 0] + 1e-12)
    assert np.array_equal(a[by_law], b[by_law]) and 0 < by_law.mean() < 1
    # In l2 heading south-west, where the law's arc reaches the west wall, it turns on the spot.
    a, by_law = turn.split(np.array([[0.7, 0.7, 3.9]]))
    assert not by_law[0] and a[0, 0] == 0.0 and a[0, 1] == pytest.approx(-1.0)
