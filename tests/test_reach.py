"""The ε-RandUP engine through Python: results, chaining, callbacks, typed errors, sets."""

from __future__ import annotations

import numpy as np
import pytest

from skillweave._core import (
    ConstantInput,
    GoToPoint,
    ReachError,
    ReachSet,
    Scenario,
    ScenarioError,
    ShapeError,
    SkillError,
    convex_hull_3d,
    reach,
    reach_sample_size,
)
from skillweave.chain import Leg, initial_box, run_chain

STAY0 = [([], ["l1", "l4", "l5"])]
REACH0 = [(["l3"], ["l1", "l4", "l5"])]


@pytest.fixture(scope="module")
def paper() -> Scenario:
    return Scenario.builtin("paper")


def law_l3(sc: Scenario) -> GoToPoint:
    return GoToPoint(sc.region("l3").centroid)


def test_first_transition_of_section_v_verifies(paper: Scenario) -> None:
    res = reach(
        paper,
        law_l3(paper),
        initial_box(paper, "sec5"),
        REACH0,
        STAY0,
        num_samples=20_000,
        horizon=20,
    )
    assert res.verified and res.horizon == 7
    assert res.verdict == {"kind": "verified", "horizon": 7}
    assert len(res.steps) == 7 and [s.step for s in res.steps] == list(range(1, 8))
    last = res.steps[-1]
    assert last.reach is True and last.answers["l3"] == "inside"
    assert all(s.stay for s in res.steps[:-1])
    assert last.vertices.ndim == 2 and last.vertices.shape[1] == 3
    assert last.polygon.shape[1] == 2 and last.polygon.shape[0] >= 3
    assert last.padding == pytest.approx(0.03, abs=1e-12)
    assert set(res.timings) == {"sampling", "network", "dynamics", "hull", "checks", "total"}
    prob = res.probability
    assert prob["kind"] == "paper_convention" and prob["sets"] == 7
    assert prob["value"] == pytest.approx(0.9996**7)
    # The projected polygon's vertices are projections of hull vertices.
    verts = last.vertices[:, :2]
    for v in last.polygon:
        assert np.min(np.linalg.norm(verts - v, axis=1)) < 1e-12
    # Clearances: one per region, positive exactly for the "disjoint" answers, and for the
    # obstacles no larger than any polygon vertex's distance to the inflated, padded obstacle.
    r = paper.robot.radius
    for s in res.steps:
        assert set(s.clearances) == set(s.answers)
        for name, c in s.clearances.items():
            assert (c > 0) == (s.answers[name] == "disjoint"), (s.step, name, c)
        for name in ("l4", "l5"):
            region = paper.region(name)
            vertex_gap = min(region.signed_distance(*v) for v in s.polygon) - r - s.padding
            assert 0 < s.clearances[name] <= vertex_gap + 1e-12
    assert last.clearances["l3"] < 0  # inside l3: they meet


def test_sets_contain_independent_rollouts(paper: Scenario) -> None:
    law = law_l3(paper)
    box = initial_box(paper, "sec5")
    res = reach(paper, law, box, REACH0, STAY0, num_samples=20_000, horizon=7, seed=3)
    rng = np.random.default_rng(5)
    x = box.sample(1000, seed=11)
    v = paper.robot.noise_bound
    from skillweave._core import step

    for rec in res.steps:
        u = law(x)
        x = step(x, u, rng.uniform(-v, v, size=(len(x), 3)), paper.robot)
        assert rec.set.contains(x).all()


def test_chaining_and_trajectory_mode(paper: Scenario) -> None:
    legs = [
        Leg(law_l3(paper), REACH0, STAY0),
        Leg(GoToPoint(paper.region("l1").centroid), [(["l1"], ["l4", "l5"])], [([], ["l4", "l5"])]),
    ]
    for mode in ("segment", "trajectory"):
        out = run_chain(
            paper, initial_box(paper, "sec5"), legs, mode=mode, num_samples=5000, horizon=40
        )
        assert out[0].verified
        assert len(out) == 2
        assert (out[0].particles is not None) == (mode == "trajectory")
    parts = out[0].particles
    assert parts is not None and parts.shape == (5000, 3)
    with pytest.raises(ReachError, match="segment"):
        reach(paper, law_l3(paper), parts, REACH0, STAY0, num_samples=10)


def test_progress_callback(paper: Scenario) -> None:
    seen: list[tuple[int, int]] = []

    def cb(step: int, horizon: int, elapsed: float) -> None:
        assert elapsed >= 0.0
        seen.append((step, horizon))

    reach(
        paper,
        law_l3(paper),
        initial_box(paper, "sec5"),
        REACH0,
        STAY0,
        num_samples=2000,
        horizon=9,
        progress=cb,
    )
    assert seen == [(t, 9) for t in range(1, 8)]
    with pytest.raises(ReachError, match="cancelled at step 3"):
        reach(
            paper,
            law_l3(paper),
            initial_box(paper, "sec5"),
            REACH0,
            STAY0,
            num_samples=2000,
            progress=lambda s, h, e: s < 3,
        )

    def boom(step: int, horizon: int, elapsed: float) -> bool:
        raise RuntimeError("stop here")

    with pytest.raises(RuntimeError, match="stop here"):
        reach(
            paper,
            law_l3(paper),
            initial_box(paper, "sec5"),
            REACH0,
            STAY0,
            num_samples=2000,
            progress=boom,
        )


def test_step_mode_probability(paper: Scenario) -> None:
    box = initial_box(paper, "sec5")
    tame = reach(
        paper,
        ConstantInput(0.1, 0.05),
        box,
        [(["l3"], [])],
        [([], [])],
        num_samples=20_000,
        horizon=2,
        mode="step",
    )
    p = tame.probability
    assert p["kind"] == "theorem" and p["boundary_condition"] is True
    assert len(p["per_step"]) == 2 and p["per_step"][0]["delta"] is not None
    assert p["combined"]["union_bound"] is not None and 0.0 < p["combined"]["union_bound"] <= 1.0
    wild = reach(paper, law_l3(paper), box, REACH0, STAY0, num_samples=2000, horizon=2, mode="step")
    w = wild.probability
    assert w["combined"]["union_bound"] is None
    assert all(s["delta"] is None and s["log10_delta"] > 0 for s in w["per_step"])
    assert all(s.acceptance is not None and 0 < s.acceptance <= 1 for s in wild.steps)


def test_bad_input_is_typed(paper: Scenario) -> None:
    box = initial_box(paper, "sec5")
    law = law_l3(paper)
    for kwargs in (
        {"num_samples": 0},
        {"epsilon": 0.0},
        {"epsilon": float("nan")},
        {"horizon": 0},
        {"mode": "sideways"},
        {"scaling": (1.0, -1.0)},
    ):
        with pytest.raises(ReachError):
            reach(paper, law, box, REACH0, STAY0, **kwargs)  # type: ignore[arg-type]
    with pytest.raises(ShapeError):
        ReachSet.box([0.0, 0.0, float("nan")], [1.0, 1.0, 1.0])
    with pytest.raises(ShapeError):
        ReachSet.box([0.0, 0.0], [1.0, 1.0])
    with pytest.raises(ShapeError):
        ReachSet.box([1.0, 0.0, 0.0], [0.0, 1.0, 1.0])
    with pytest.raises(ShapeError):
        reach(paper, law, np.zeros((5, 2)), REACH0, STAY0, mode="trajectory")
    with pytest.raises(ScenarioError):
        reach(paper, law, box, [(["nowhere"], [])], STAY0)
    with pytest.raises(ReachError):
        reach(paper, 42, box, REACH0, STAY0)  # type: ignore[arg-type]
    # A string is a skill file path: a missing file is a skill error.
    with pytest.raises(SkillError, match="not a law"):
        reach(paper, "not a law", box, REACH0, STAY0)
    with pytest.raises(ReachError):
        GoToPoint((1.0, 1.0), max_distance=0.0)


def test_sets_hulls_and_sample_size() -> None:
    cube = np.array([[i, j, k] for i in (0, 1) for j in (0, 1) for k in (0, 1)], dtype=float)
    pts = np.vstack([cube, np.random.default_rng(0).uniform(0.1, 0.9, size=(500, 3))])
    assert len(convex_hull_3d(pts)) == 8
    flat = np.column_stack([np.random.default_rng(1).uniform(size=(300, 2)), np.full(300, 0.5)])
    assert len(convex_hull_3d(flat)) >= 3
    s = ReachSet.padded_hull(pts, 0.05)
    assert s.kind == "padded" and s.hull_kind == "solid" and s.contains(pts).all()
    pi = np.pi
    assert s.volume == pytest.approx(
        1 + 6 * 0.05 + 3 * pi * 0.05**2 + 4 / 3 * pi * 0.05**3, rel=1e-9
    )
    x = s.sample(4000, seed=2)
    assert s.contains(x).all()
    assert not s.contains(np.array([[1.2, 0.5, 0.5]])).any()
    # About vol(cube)/vol(padded) of the samples lie in the cube itself.
    inside = np.all((x >= 0) & (x <= 1), axis=1).mean()
    assert inside == pytest.approx(1 / s.volume, abs=0.03)
    box = ReachSet.box([0.0, 0.0, 0.0], [0.1, 0.1, 0.02])
    m1 = reach_sample_size(box, 0.03, 1.2, 1e-3)
    m2 = reach_sample_size(box, 0.03, 1.2, 1e-9)
    assert m1 is not None and m2 is not None and 0 < m1 < m2
    with pytest.raises(ReachError):
        reach_sample_size(box, 0.03, 1.2, 1.5)


def test_go_to_point_matches_its_formula() -> None:
    law = GoToPoint((1.0, 2.0), k_lin=0.5, c_lin=0.3, forward_only=False)
    x = np.random.default_rng(3).uniform(-1, 3, size=(100, 3))
    e = np.array([1.0, 2.0]) - x[:, :2]
    ex = np.cos(x[:, 2]) * e[:, 0] + np.sin(x[:, 2]) * e[:, 1]
    ey = -np.sin(x[:, 2]) * e[:, 0] + np.cos(x[:, 2]) * e[:, 1]
    want = np.column_stack([0.5 * np.clip(ex, -0.3, 0.3), np.clip(ey, -0.15, 0.15)])
    np.testing.assert_allclose(law(x), want, atol=1e-12)
    assert law.lipschitz_bound > 1.0
