"""The slipping-wheel model (the paper's "oil on one wheel") through Python.

Oracles: zero slip is the nominal step and the nominal simulator bit for bit; the delivered input
equals converting to wheel speeds, scaling the slipping wheel by (1 - s) and converting back
(written out here in NumPy); a straight command with full slip on the right wheel pivots about it
(v' = v/2, ω' = -v/b); a systematic slip makes the robot drift to the side of the slipping wheel.
"""

from __future__ import annotations

import numpy as np
import pytest

from skillweave._core import (
    TURTLEBOT3_TRACK,
    TURTLEBOT3_WHEEL_RADIUS,
    RobotParams,
    ShapeError,
    Simulator,
    SkillweaveError,
    SlipModel,
    SlipSimulator,
    step,
)

PARAMS = RobotParams()


def commands(n: int, seed: int, scale: float = 1.5) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.column_stack(
        [rng.uniform(-0.22, 0.22, n) * scale, rng.uniform(-0.15, 0.15, n) * scale]
    )


def states(n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.column_stack(
        [rng.uniform(0, 5, n), rng.uniform(0, 5, n), rng.uniform(-np.pi, np.pi, n)]
    )


def test_defaults_are_the_turtlebot3_waffle_pi() -> None:
    m = SlipModel()
    assert (m.slip, m.wheel) == (0.0, "right")
    assert m.wheel_radius == TURTLEBOT3_WHEEL_RADIUS == 0.033
    assert m.track == TURTLEBOT3_TRACK == 0.287


@pytest.mark.parametrize("wheel", ["left", "right"])
def test_zero_slip_equals_the_nominal_step_exactly(wheel: str) -> None:
    x, u = states(300, 1), commands(300, 2)
    nu = np.random.default_rng(3).uniform(-0.002, 0.002, (300, 3))
    m = SlipModel(0.0, wheel)
    assert np.array_equal(m.step(x, u, nu, PARAMS), step(x, u, nu, PARAMS))
    assert np.array_equal(m.step(x, u, None, PARAMS), step(x, u, None, PARAMS))
    assert np.array_equal(m.effective_inputs(u), u)


def test_zero_slip_simulator_reproduces_the_nominal_simulator() -> None:
    n = 50
    x0, u = states(n, 4), commands(n, 5)
    nominal = Simulator(PARAMS, n, seed=9)
    slipping = SlipSimulator(PARAMS, np.zeros(n), seed=9)
    nominal.set_states(x0)
    slipping.set_states(x0)
    for _ in range(10):
        a = nominal.step(u)
        b = slipping.step(u)
    assert np.array_equal(a, b)
    # Slip changes the trajectory, reproducibly from the seed.
    again = SlipSimulator(PARAMS, np.full(n, 0.3), seed=9)
    other = SlipSimulator(PARAMS, np.full(n, 0.3), seed=9)
    again.set_states(x0)
    other.set_states(x0)
    for _ in range(10):
        c = again.step(u)
        d = other.step(u)
    assert np.array_equal(c, d)
    assert not np.allclose(c, a)


@pytest.mark.parametrize("wheel", ["left", "right"])
@pytest.mark.parametrize("slip", [0.1, 0.5, 1.0])
def test_delivered_input_is_the_wheel_model(wheel: str, slip: float) -> None:
    r, b = 0.05, 0.4
    m = SlipModel(slip, wheel, wheel_radius=r, track=b)
    u = commands(200, 6)
    v, w = u[:, 0], u[:, 1]
    # NumPy oracle: wheel speeds, slip, back.
    wr, wl = (v + w * b / 2) / r, (v - w * b / 2) / r
    if wheel == "right":
        wr = (1 - slip) * wr
    else:
        wl = (1 - slip) * wl
    want = np.column_stack([r * (wr + wl) / 2, r * (wr - wl) / b])
    np.testing.assert_allclose(m.effective_inputs(u), want, atol=1e-14)
    np.testing.assert_allclose(
        m.wheel_speeds(u), np.column_stack([(v - w * b / 2) / r, (v + w * b / 2) / r])
    )
    np.testing.assert_allclose(m.body_velocities(m.wheel_speeds(u)), u, atol=1e-15)


def test_full_slip_pivots_about_the_stuck_wheel() -> None:
    m = SlipModel(1.0, "right")
    np.testing.assert_allclose(m.effective_inputs([[0.2, 0.0]]), [[0.1, -0.2 / 0.287]], atol=1e-15)


def test_slip_steps_the_delivered_input_with_the_nominal_discretisation() -> None:
    m = SlipModel(0.4, "left")
    x, u = states(60, 7), commands(60, 8)
    projected = np.column_stack([np.clip(u[:, 0], -0.22, 0.22), np.clip(u[:, 1], -0.15, 0.15)])
    delivered = m.effective_inputs(projected)
    # The nominal step projects again, a no-op only where |delivered| is within the bounds.
    inside = (np.abs(delivered[:, 0]) <= 0.22) & (np.abs(delivered[:, 1]) <= 0.15)
    assert inside.sum() >= 10
    np.testing.assert_array_equal(
        m.step(x, u, None, PARAMS)[inside], step(x[inside], delivered[inside], None, PARAMS)
    )


def test_systematic_slip_drifts_towards_the_slipping_wheel() -> None:
    # Driving straight east from the origin: right-wheel slip turns clockwise (south), left-wheel
    # slip counter-clockwise (north); the faster the slip, the larger the drift.
    x0 = np.zeros((1, 3))
    finals = {}
    for wheel in ["left", "right"]:
        for slip in [0.1, 0.3]:
            sim = SlipSimulator(PARAMS, [slip], wheel=wheel, seed=0)
            sim.set_states(x0)
            for _ in range(5):
                sim.step([[0.22, 0.0]], noise=False)
            finals[wheel, slip] = sim.states[0]
    assert finals["right", 0.1][1] < 0 < finals["left", 0.1][1]
    assert finals["right", 0.3][1] < finals["right", 0.1][1]
    assert finals["left", 0.3][1] > finals["left", 0.1][1]
    # Closed form of the heading: ω' = ∓ s v / b per step (a quarter turn at most here).
    assert finals["right", 0.3][2] == pytest.approx(-5 * 0.3 * 0.22 / 0.287, abs=1e-12)


def test_invalid_arguments_raise_typed_errors() -> None:
    for bad in [-0.1, 1.01, float("nan")]:
        with pytest.raises(SkillweaveError, match="slip"):
            SlipModel(bad)
    with pytest.raises(SkillweaveError, match="wheel"):
        SlipModel(0.1, "front")
    with pytest.raises(SkillweaveError, match="track"):
        SlipModel(0.1, track=0.0)
    with pytest.raises(ShapeError, match="slips"):
        SlipSimulator(PARAMS, np.zeros((2, 2)))
    with pytest.raises(ShapeError, match=r"slips must have shape \(N,\), got \(\)"):
        SlipSimulator(PARAMS, 0.3)
    sim = SlipSimulator(PARAMS, [0.1, 0.2])
    with pytest.raises(ShapeError):
        sim.step(np.zeros((3, 2)))
    with pytest.raises(SkillweaveError, match="slip"):
        sim.set_slips([0.1, 1.5])
    with pytest.raises(ShapeError):
        sim.set_slips([0.1])
    with pytest.raises(ShapeError, match="inputs"):
        SlipModel(0.2).step(np.zeros((2, 3)), np.zeros((1, 2)), None, PARAMS)
    with pytest.raises(ShapeError):
        SlipModel(0.2).effective_inputs([[np.inf, 0.0]])
    np.testing.assert_array_equal(sim.slips, [0.1, 0.2])
    sim.set_slips(np.array([0.0, 1.0]))
    np.testing.assert_array_equal(sim.slips, [0.0, 1.0])
