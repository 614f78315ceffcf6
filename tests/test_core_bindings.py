"""The Rust binding layer: typed errors naming the argument and shape, agreement between batch
and scalar APIs, geometry oracles through Python, and reproducible seeding."""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest

from skillweave import _core as c

SCENARIO = """
[workspace]
xmin = 0.0
xmax = 4.0
ymin = 0.0
ymax = 4.0
[robot]
radius = 0.1
[[regions]]
name = "a"
kind = "target"
rect = [0.5, 2.0, 0.5, 2.0]
[[regions]]
name = "b"
kind = "obstacle"
rect = [1.5, 3.0, 1.0, 2.5]
[[regions]]
name = "c"
polygon = [[1.0, 1.0], [3.5, 1.2], [2.0, 3.5]]
"""


@pytest.fixture(scope="module")
def paper() -> c.Scenario:
    return c.Scenario.builtin("paper")


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (
            lambda p: c.step(np.zeros((5, 2)), np.zeros((5, 2)), None, c.RobotParams()),
            "states must have shape (N, 3), got (5, 2)",
        ),
        (
            lambda p: c.step(np.zeros((5, 3)), np.zeros((4, 2)), None, c.RobotParams()),
            "inputs must have shape (5, 2), got (4, 2)",
        ),
        (
            lambda p: c.step(np.zeros((2, 3)), np.zeros((2, 2)), np.zeros(3), c.RobotParams()),
            "noise must have shape (N, 3), got (3,)",
        ),
        (lambda p: c.project_inputs(np.zeros(2), c.RobotParams()), "actions must have shape"),
        (
            lambda p: p.label_matrix(np.zeros((3, 3))),
            "positions must have shape (N, 2), got (3, 3)",
        ),
        (lambda p: c.ObservationTransform(p, "l1")(np.zeros((2, 2))), "states must have shape"),
        (
            lambda p: c.ReachCore(p, "l1", 3).step(np.zeros((2, 2))),
            "actions must have shape (3, 2)",
        ),
        (lambda p: c.TaskCore(p).step(np.zeros(3)), "action must have shape (2,), got (3,)"),
        (
            lambda p: c.Simulator(c.RobotParams(), 2).step([[0.1, 0.0], [math.nan, 0.0]]),
            "inputs must be finite",
        ),
    ],
)
def test_shape_errors_name_argument_and_shape(paper: c.Scenario, call, message: str) -> None:
    with pytest.raises(c.ShapeError) as info:
        call(paper)
    assert message in str(info.value)
    assert isinstance(info.value, ValueError)


def test_scenario_errors_carry_the_field_path() -> None:
    bad = SCENARIO.replace("rect = [1.5, 3.0, 1.0, 2.5]", "rect = [1.5, 3.0, 1.0, 4.5]")
    with pytest.raises(c.ScenarioError, match=r"regions\[1\]\.rect"):
        c.Scenario.from_toml(bad, "mine.toml")
    with pytest.raises(c.ScenarioError, match=r"robot\.speed"):
        c.Scenario.from_toml(SCENARIO.replace("radius = 0.1", "speed = 1"))
    with pytest.raises(c.ScenarioError, match="no region"):
        c.Scenario.builtin("paper").region("nowhere")
    with pytest.raises(c.SkillweaveError):
        c.RobotParams(radius=-1.0)


def test_batch_step_equals_row_by_row() -> None:
    rng = np.random.default_rng(0)
    params = c.RobotParams()
    states = rng.uniform(-2, 2, (64, 3))
    inputs = rng.uniform(-0.5, 0.5, (64, 2))
    noise = rng.uniform(-0.002, 0.002, (64, 3))
    batch = c.step(states, inputs, noise, params)
    for i in range(64):
        one = c.step(states[i : i + 1], inputs[i : i + 1], noise[i : i + 1], params)
        np.testing.assert_array_equal(batch[i], one[0])
    # Closed form for u2 = 0 after projection: straight line of length u1_max.
    x = c.step(np.array([[1.0, 1.0, 0.5]]), np.array([[1.0, 0.0]]), None, params)[0]
    np.testing.assert_allclose(x, [1.0 + 0.22 * math.cos(0.5), 1.0 + 0.22 * math.sin(0.5), 0.5])


def test_array_inputs_in_place_and_converted_agree() -> None:
    """A C-contiguous float64 array is read in place; lists, float32, big-endian, Fortran order
    and strided views are converted first: all give the same result, and the input is not
    changed."""
    rng = np.random.default_rng(2)
    params = c.RobotParams()
    states = rng.uniform(-2, 2, (32, 3))
    inputs = rng.uniform(-0.5, 0.5, (32, 2))
    want = c.step(states, inputs, None, params)
    wide = np.zeros((32, 4))
    wide[:, ::2] = inputs
    for u in (
        inputs.tolist(),
        np.asfortranarray(inputs),
        wide[:, ::2],
        inputs.astype(">f8"),
    ):
        np.testing.assert_array_equal(c.step(states, u, None, params), want)
    before = states.copy()
    c.step(states, inputs, None, params)
    np.testing.assert_array_equal(states, before)
    np.testing.assert_array_equal(
        c.step(states.astype(np.float32), inputs, None, params),
        c.step(states.astype(np.float32).astype(np.float64), inputs, None, params),
    )
    with pytest.raises(c.ShapeError, match="inputs must be finite"):
        c.step(states, np.asfortranarray(np.full((32, 2), np.inf)), None, params)


def test_reach_core_step_returns_fresh_arrays(paper: c.Scenario) -> None:
    """Each step's arrays are new: keeping the previous step's results is safe."""
    core = c.ReachCore(paper, "l1", 8, seed=1)
    actions = np.full((8, 2), 0.5)
    first = core.step(actions)
    kept = [a.copy() for a in first]
    second = core.step(actions)
    for a, b, k in zip(first, second, kept, strict=True):
        assert a is not b and not np.shares_memory(a, b)
        np.testing.assert_array_equal(a, k)


def test_simulator_seeding_and_noise_bound() -> None:
    params = c.RobotParams()
    inputs = np.tile([0.2, 0.1], (100, 1))
    runs = []
    for seed in (3, 3, 4):
        sim = c.Simulator(params, 100, seed=seed)
        sim.step(inputs)
        runs.append(sim.states)
    np.testing.assert_array_equal(runs[0], runs[1])
    assert not np.array_equal(runs[0], runs[2])
    clean = c.step(np.zeros((100, 3)), inputs, None, params)
    assert np.abs(runs[0] - clean).max() <= params.noise_bound


def test_label_matrix_agrees_with_label_for_every_rule() -> None:
    s = c.Scenario.from_toml(SCENARIO)
    pts = np.random.default_rng(1).uniform(0, 4, (300, 2))
    for rule in ("exact", "reach", "avoid"):
        m = s.label_matrix(pts, rule)
        assert m.shape == (300, 3) and m.dtype == np.bool_
        for p, row in zip(pts, m, strict=True):
            names = {n for n, inside in zip(s.region_names, row, strict=True) if inside}
            assert s.label(float(p[0]), float(p[1]), rule) == frozenset(names)
    with pytest.raises(c.SkillweaveError):
        s.label(1.0, 1.0, "bogus")


def test_realisable_labels_cover_a_dense_grid() -> None:
    s = c.Scenario.from_toml(SCENARIO)
    g = (np.arange(400) + 0.5) / 100.0
    pts = np.stack(np.meshgrid(g, g), -1).reshape(-1, 2)
    m = s.label_matrix(pts)
    grid = {frozenset(n for n, v in zip(s.region_names, row, strict=True) if v) for row in m}
    exact = set(s.realisable_labels())
    assert grid <= exact
    # Overlaps a-b, a-c, b-c and a-b-c all exist in this layout.
    assert frozenset({"a", "b", "c"}) in exact and frozenset() in exact


def test_collision_and_free_sampling(paper: c.Scenario) -> None:
    free = paper.sample_free(500, seed=2, exclude=["l1"])
    assert free.shape == (500, 3)
    assert not paper.in_collision(free[:, :2]).any()
    np.testing.assert_array_equal(free, paper.sample_free(500, seed=2, exclude=["l1"]))
    hits = paper.in_collision(np.array([[0.05, 2.5], [1.845, 2.595], [3.0, 3.0]]))
    assert hits.tolist() == [True, True, False]
    with pytest.raises(c.GeometryError):
        c.Scenario.from_toml(SCENARIO.replace("radius = 0.1", "radius = 3.0")).sample_free(1, 0)


def test_observation_closed_form(paper: c.Scenario) -> None:
    t = c.ObservationTransform(paper, "l3")
    gx, gy = paper.region("l3").centroid
    assert t.params == pytest.approx({"goal_x": gx, "goal_y": gy})
    o = t(np.array([[gx, gy - 1.0, math.pi / 2], [gx, gy - 1.0, 0.0]]))
    np.testing.assert_allclose(o[0], [gx, gy - 1.0, 0.0, 1.0, 1.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(o[1], [gx, gy - 1.0, 1.0, 0.0, 0.0, 1.0], atol=1e-12)
    assert t(np.zeros((0, 3))).shape == (0, 6)


def test_reach_core_autoreset_and_seed(paper: c.Scenario) -> None:
    core = c.ReachCore(paper, "l3", 4, seed=5, noise=False)
    gx, gy = paper.region("l3").centroid
    start = np.array([[gx, gy - 0.7, math.pi / 2]] * 4)
    core.reset(start)
    obs, reward, term, trunc, final, reached, collided = core.step(np.tile([1.0, 0.0], (4, 1)))
    assert not term.any() and not reached.any()
    # Second step: y = 1.1 + 2 * 0.22 = 1.54 >= 1.5, inside l3 shrunk by the radius.
    obs, reward, term, trunc, final, reached, collided = core.step(np.tile([1.0, 0.0], (4, 1)))
    assert term.all() and reached.all() and not collided.any()
    assert (final != 0).any(axis=1).all() and (core.elapsed == 0).all()
    np.testing.assert_allclose(obs, core.transform(core.states))

    def run(seed: int) -> np.ndarray:
        k = c.ReachCore(paper, "l2", 8, seed=0)
        k.seed(seed)
        out = [k.reset()]
        for _ in range(20):
            out.append(k.step(np.full((8, 2), 0.5))[0])
        return np.concatenate(out)

    np.testing.assert_array_equal(run(1), run(1))
    assert not np.array_equal(run(1), run(2))
    with pytest.raises(IndexError):
        core.reset_one(10)


def test_round_trip_and_hash(paper: c.Scenario) -> None:
    back = c.Scenario.from_toml(paper.to_toml())
    assert back.hash == paper.hash and len(paper.hash) == 64
    assert back.region_names == paper.region_names
    assert set(paper.tasks) == {"sec5", "appendix_b", "hardware"}
    assert paper.tasks["sec5"].init == "sec5"
    assert "paper" in c.Scenario.builtin_names()


def test_pickling(paper: c.Scenario) -> None:
    back = pickle.loads(pickle.dumps(paper))
    assert back.hash == paper.hash and back.name == paper.name
    assert back.initial_sets["sec5"].lower.tolist() == [3.2, 3.2, 4.24]
    params = c.RobotParams(u1_max=0.3, radius=0.05)
    assert pickle.loads(pickle.dumps(params)) == params


def test_region_signed_distances_batch_matches_the_scalar_call() -> None:
    region = c.Scenario.builtin("paper").region("l4")
    pts = np.random.default_rng(0).uniform(0.0, 5.0, size=(500, 2))
    batch = region.signed_distances(pts)
    assert batch.shape == (500,)
    assert np.array_equal(batch, [region.signed_distance(float(x), float(y)) for x, y in pts])
    inside = region.signed_distances(np.array([region.centroid]))
    assert inside[0] < 0
    with pytest.raises(c.ShapeError, match=r"positions"):
        region.signed_distances(np.zeros((3, 3)))
    with pytest.raises(c.ShapeError, match=r"positions"):
        region.signed_distances(np.array([[np.nan, 1.0]]))
