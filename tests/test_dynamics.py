"""The unicycle dynamics through Python: closed forms, clipping, noise bounds, batch vs single.

Oracles: u2 = 0 is a straight line of length u1·τ per step; a constant (u1, u2) without noise
sweeps the circle of radius u1/u2 (the exact discretisation puts every chord endpoint on it);
the noise is the difference to the noise-free step and must lie in [-V, V]^3.
"""

from __future__ import annotations

import math

import gymnasium
import numpy as np
import pytest

import envs  # noqa: F401  (registers the ids)
from skillweave._core import (
    RobotParams,
    ShapeError,
    Simulator,
    project_inputs,
    sinc,
    step,
)

PARAMS = RobotParams()


def random_states(n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.column_stack(
        [rng.uniform(-5, 5, n), rng.uniform(-5, 5, n), rng.uniform(-10, 10, n)]
    ).astype(np.float64)


def test_default_params_are_the_papers() -> None:
    assert (PARAMS.u1_max, PARAMS.u2_max, PARAMS.tau, PARAMS.noise_bound) == (
        0.22,
        0.15,
        1.0,
        0.002,
    )


@pytest.mark.parametrize("z", [0.0, 1e-9, -3e-6, 1e-4, 0.5, -1.3, 3.0])
def test_sinc_matches_series_and_quotient(z: float) -> None:
    expected = 1.0 - z * z / 6.0 + z**4 / 120.0 if abs(z) < 1e-3 else math.sin(z) / z
    assert sinc(z) == pytest.approx(expected, rel=1e-15, abs=1e-16)


@pytest.mark.parametrize("tau", [1.0, 0.5])
def test_zero_turn_rate_moves_on_a_straight_line(tau: float) -> None:
    params = RobotParams(tau=tau)
    start = np.array([[0.3, -1.2, 0.7]])
    u1 = 0.17
    states = [start[0]]
    current = start
    for _ in range(25):
        current = step(current, np.array([[u1, 0.0]]), None, params)
        states.append(current[0])
    traj = np.array(states)
    heading = np.array([math.cos(0.7), math.sin(0.7)])
    k = np.arange(len(traj))
    expected = start[0, :2] + np.outer(k * u1 * tau, heading)
    np.testing.assert_allclose(traj[:, :2], expected, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(traj[:, 2], 0.7)
    # perpendicular offset from the initial heading line is zero
    normal = np.array([-heading[1], heading[0]])
    np.testing.assert_allclose((traj[:, :2] - start[0, :2]) @ normal, 0.0, atol=1e-12)


@pytest.mark.parametrize(
    ("u1", "u2", "tau"), [(0.2, 0.1, 1.0), (-0.15, 0.15, 1.0), (0.22, -0.07, 0.5)]
)
def test_constant_inputs_stay_on_the_circle(u1: float, u2: float, tau: float) -> None:
    params = RobotParams(tau=tau)
    theta0 = 1.1
    start = np.array([[1.0, 2.0, theta0]])
    radius = u1 / u2
    centre = start[0, :2] + radius * np.array([-math.sin(theta0), math.cos(theta0)])
    current = start
    for k in range(1, 120):
        current = step(current, np.array([[u1, u2]]), None, params)
        assert math.dist(current[0, :2], centre) == pytest.approx(abs(radius), abs=1e-11)
        assert current[0, 2] == pytest.approx(theta0 + k * u2 * tau, abs=1e-12)


def test_inputs_are_clipped_to_the_bounds() -> None:
    raw = np.array([[1.0, -1.0], [-0.5, 0.5], [0.1, -0.05], [0.22, 0.15]])
    clipped = project_inputs(raw, PARAMS)
    np.testing.assert_array_equal(
        clipped, [[0.22, -0.15], [-0.22, 0.15], [0.1, -0.05], [0.22, 0.15]]
    )
    states = random_states(len(raw), 1)
    np.testing.assert_array_equal(
        step(states, raw, None, PARAMS), step(states, clipped, None, PARAMS)
    )


def test_explicit_noise_is_added() -> None:
    states = random_states(50, 2)
    inputs = np.tile([0.1, 0.05], (50, 1))
    noise = np.random.default_rng(3).uniform(-0.002, 0.002, (50, 3))
    np.testing.assert_allclose(
        step(states, inputs, noise, PARAMS),
        step(states, inputs, None, PARAMS) + noise,
        rtol=0,
        atol=1e-13,
    )


def test_simulator_noise_stays_within_the_bound_and_fills_it() -> None:
    n = 20_000
    sim = Simulator(PARAMS, n, seed=11)
    states = random_states(n, 4)
    sim.set_states(states)
    inputs = np.random.default_rng(5).uniform(-0.3, 0.3, (n, 2))
    noisy = sim.step(inputs, noise=True)
    noise = noisy - step(states, inputs, None, PARAMS)
    bound = PARAMS.noise_bound
    assert np.all(np.abs(noise) <= bound + 1e-12)
    # uniform on [-V, V]: the extremes come close to ±V and the mean is near 0
    assert np.all(noise.max(axis=0) > 0.99 * bound)
    assert np.all(noise.min(axis=0) < -0.99 * bound)
    assert np.all(np.abs(noise.mean(axis=0)) < 0.05 * bound)


def test_simulator_without_noise_equals_the_batch_step() -> None:
    n = 300
    sim = Simulator(PARAMS, n, seed=0)
    states = random_states(n, 6)
    sim.set_states(states)
    inputs = np.random.default_rng(7).uniform(-0.3, 0.3, (n, 2))
    out = sim.step(inputs, noise=False)
    np.testing.assert_array_equal(out, step(states, inputs, None, PARAMS))
    np.testing.assert_array_equal(sim.states, out)
    assert sim.num_robots == n


def test_simulator_is_reproducible_per_seed() -> None:
    states = random_states(64, 8)
    inputs = np.full((64, 2), 0.1)

    def run(seed: int) -> np.ndarray:
        sim = Simulator(PARAMS, 64, seed=seed)
        sim.set_states(states)
        for _ in range(10):
            sim.step(inputs)
        return sim.states

    np.testing.assert_array_equal(run(3), run(3))
    assert not np.allclose(run(3), run(4))
    sim = Simulator(PARAMS, 64, seed=3)
    sim.set_states(states)
    first = sim.step(inputs)
    sim.reseed(3)
    sim.set_states(states)
    np.testing.assert_array_equal(sim.step(inputs), first)


def test_batch_robots_are_independent_of_each_other() -> None:
    """Row i of a batch step equals the step of robot i alone (no cross-talk, any batch size)."""
    states = random_states(257, 9)
    inputs = np.random.default_rng(10).uniform(-0.3, 0.3, (257, 2))
    batch = step(states, inputs, None, PARAMS)
    for i in (0, 128, 256):
        np.testing.assert_array_equal(
            batch[i], step(states[i : i + 1], inputs[i : i + 1], None, PARAMS)[0]
        )


def test_single_env_follows_the_batch_step() -> None:
    env = gymnasium.make("skillweave/UnicycleReach-v0", noise=False)
    scenario = env.unwrapped.scenario  # type: ignore[attr-defined]
    robot = scenario.robot
    start = scenario.sample_free(1, 5, exclude=["l1"])[0]
    _, info = env.reset(seed=0, options={"state": start})
    np.testing.assert_array_equal(info["state"], start)
    actions = np.random.default_rng(1).uniform(-1, 1, (30, 2)).astype(np.float32)
    expected = start[None, :]
    for a in actions:
        physical = np.asarray(a, dtype=np.float64)[None, :] * [robot.u1_max, robot.u2_max]
        expected = step(expected, physical, None, robot)
        _, _, terminated, _, info = env.step(a)
        np.testing.assert_allclose(info["state"], expected[0], rtol=0, atol=1e-12)
        if terminated:
            break


@pytest.mark.parametrize(
    ("states", "inputs", "noise", "name"),
    [
        (np.zeros((4, 2)), np.zeros((4, 2)), None, "states"),
        (np.zeros((4, 3)), np.zeros((4, 3)), None, "inputs"),
        (np.zeros((4, 3)), np.zeros((5, 2)), None, "inputs"),
        (np.zeros((4, 3)), np.zeros((4, 2)), np.zeros((4, 2)), "noise"),
        (np.zeros(3), np.zeros((1, 2)), None, "states"),
        (np.array([[0.0, np.nan, 0.0]]), np.zeros((1, 2)), None, "states"),
        (np.zeros((1, 3)), np.array([[np.inf, 0.0]]), None, "inputs"),
    ],
)
def test_bad_shapes_raise_shape_error_naming_the_argument(
    states: np.ndarray, inputs: np.ndarray, noise: np.ndarray | None, name: str
) -> None:
    with pytest.raises(ShapeError, match=name):
        step(states, inputs, noise, PARAMS)


def test_simulator_rejects_bad_shapes() -> None:
    sim = Simulator(PARAMS, 3, seed=0)
    with pytest.raises(ShapeError, match="inputs"):
        sim.step(np.zeros((2, 2)))
    with pytest.raises(ShapeError, match="states"):
        sim.set_states(np.zeros((3, 4)))
    with pytest.raises(ShapeError, match="actions"):
        project_inputs(np.zeros((3, 3)), PARAMS)
