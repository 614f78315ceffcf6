"""The runtime monitor through Python: the certified tube, the online monitor, the Gymnasium
wrapper and the monitored batch rollout.

Oracles: distances to a padded cube and to a box are closed forms; on constructed trajectories
the monitor fires exactly at the first step outside (known by construction) and never before; it
never fires on trajectories inside their sets (noise bounded well below ε); the fallback stops the
robot (noise-free: the state stays put); the online alarms equal the offline first departures.
"""

from __future__ import annotations

import math
from pathlib import Path

import gymnasium
import numpy as np
import pytest

import envs  # noqa: F401  (registers the ids)
from agents.composite import CompositePolicy
from agents.monitor import MonitoredPolicy, monitored_rollout
from envs.wrappers import RuntimeMonitor
from skillweave._core import (
    CertifiedTube,
    GeometryError,
    Monitor,
    RobotParams,
    Scenario,
    ShapeError,
    Simulator,
    SlipSimulator,
    step,
)
from skillweave.verification import Certificate, Diagnosis, verify

CUBE = np.array([[i & 1, (i >> 1) & 1, (i >> 2) & 1] for i in range(8)], dtype=np.float64)
PARAMS = RobotParams()


def ball(centre: np.ndarray, eps: float) -> tuple[str, np.ndarray, float]:
    """The padded single point: the ball of radius eps around centre."""
    return ("hull", np.asarray(centre, dtype=np.float64).reshape(1, 3), eps)


def test_padded_cube_and_box_distances_are_closed_forms() -> None:
    tube = CertifiedTube([("hull", CUBE, 0.1), ("box", [0, 0, 0], [1, 1, 1])])
    assert len(tube) == 2 and (tube.first_step, tube.last_step) == (0, 1)
    assert tube.kind(0) == "hull" and tube.kind(1) == "box" and tube.kind(2) is None
    pts = np.array([[0.5, 0.5, 0.5], [1.09, 0.5, 0.5], [1.3, 0.5, 0.5], [1.1, 1.1, 0.5]])
    want_hull = [0.0, 0.0, 0.2, math.sqrt(0.02) - 0.1]
    np.testing.assert_allclose(tube.distances(0, pts), want_hull, atol=1e-12)
    np.testing.assert_array_equal(tube.contains(0, pts), [True, True, False, False])
    want_box = [0.0, 0.09, 0.3, math.sqrt(0.02)]
    np.testing.assert_allclose(tube.distances(1, pts), want_box, atol=1e-12)
    assert np.isnan(tube.distances(2, pts)).all()
    assert not tube.contains(2, pts).any()


def test_distances_are_in_the_scaled_coordinates() -> None:
    # Physical points of the cube [0, 1/2]^2 x [0, 2] are the unit cube under S = diag(2, 2, 1/2).
    phys = CUBE * np.array([0.5, 0.5, 2.0])
    tube = CertifiedTube([("hull", phys, 0.1)], scaling_position=2.0, scaling_heading=0.5)
    assert tube.scaling == (2.0, 0.5)
    d = tube.distances(0, [[0.6, 0.25, 1.0], [0.25, 0.25, 2.4], [0.25, 0.25, 1.0]])
    np.testing.assert_allclose(d, [0.1, 0.1, 0.0], atol=1e-12)
    assert tube.position_padding(0) == pytest.approx(0.05)


def lateral_tube(steps: int, eps: float) -> CertifiedTube:
    """Balls of radius eps around (0.2 t, 0, 0), t = 0..steps."""
    return CertifiedTube([ball(np.array([0.2 * t, 0.0, 0.0]), eps) for t in range(steps + 1)])


def test_monitor_fires_exactly_at_the_first_departure() -> None:
    steps, eps = 15, 0.03
    tube = lateral_tube(steps, eps)
    rates = np.array([0.0, 0.004, 0.0023, 0.0019])  # lateral drift per step
    # First t with rate * t > eps: never, 8, 14, never (0.0019 * 15 = 0.0285).
    expect = np.array([-1, 8, 14, -1])
    mon = Monitor(tube, 4)
    for t in range(steps + 3):
        before = mon.fired.copy()
        x = np.column_stack([np.full(4, 0.2 * min(t, steps)), rates * t, np.zeros(4)])
        fired_now = mon.observe(t, x)
        newly = mon.fired & ~before
        np.testing.assert_array_equal(newly, expect == t)
        assert fired_now == int((expect == t).sum())
    np.testing.assert_array_equal(mon.alarm_steps, expect)
    d = mon.alarm_distances
    np.testing.assert_allclose(d[[1, 2]], [0.004 * 8 - eps, 0.0023 * 14 - eps], atol=1e-12)
    assert np.isnan(d[[0, 3]]).all()
    # The fallback zeroes exactly the fired robots' inputs.
    u = np.full((4, 2), 0.1)
    np.testing.assert_array_equal(mon.fallback(u), [[0.1, 0.1], [0, 0], [0, 0], [0.1, 0.1]])
    # Offline over the same trajectories: the same alarms.
    traj = np.stack(
        [
            np.column_stack(
                [
                    0.2 * np.minimum(np.arange(steps + 3), steps),
                    r * np.arange(steps + 3),
                    np.zeros(steps + 3),
                ]
            )
            for r in rates
        ]
    )
    off_steps, off_d = tube.first_departures(traj)
    np.testing.assert_array_equal(off_steps, expect)
    np.testing.assert_allclose(off_d[[1, 2]], d[[1, 2]])
    dist = tube.distances_outside(traj)
    assert dist.shape == (4, steps + 3)
    assert np.isnan(dist[:, steps + 1 :]).all()
    np.testing.assert_allclose(dist[1, :16], np.maximum(0.004 * np.arange(16) - eps, 0), atol=1e-12)
    mon.reset()
    assert not mon.fired.any()


def test_construction_and_argument_errors_are_typed() -> None:
    with pytest.raises(GeometryError, match="at least one set"):
        CertifiedTube([])
    with pytest.raises(GeometryError, match="set 1"):
        CertifiedTube([ball(np.zeros(3), 0.1), ("sphere", np.zeros(3), 1.0)])
    with pytest.raises(GeometryError, match="set 0"):
        CertifiedTube([("box", [0, 0, 0], [0, 1, 1])])
    with pytest.raises(GeometryError, match="epsilon"):
        CertifiedTube([("hull", CUBE, -0.1)])
    with pytest.raises(GeometryError, match="scaling"):
        CertifiedTube([ball(np.zeros(3), 0.1)], scaling_heading=0.0)
    with pytest.raises(ShapeError):
        CertifiedTube([("hull", np.array([[np.nan, 0, 0]]), 0.1)])
    with pytest.raises(GeometryError, match="tuple"):
        CertifiedTube([[0, 1]])
    tube = lateral_tube(3, 0.1)
    mon = Monitor(tube, 2)
    with pytest.raises(ShapeError):
        mon.observe(0, np.zeros((3, 3)))
    with pytest.raises(ShapeError, match="finite"):
        mon.observe(0, [[0, 0, 0], [np.inf, 0, 0]])
    with pytest.raises(ShapeError, match=r"\(N, S, 3\)"):
        tube.first_departures(np.zeros((2, 3)))


def straight(t: int, x: np.ndarray) -> np.ndarray:
    """Drive straight at full speed."""
    return np.tile([0.22, 0.0], (x.shape[0], 1))


def nominal_tube(x0: np.ndarray, steps: int, eps: float) -> CertifiedTube:
    """Balls of radius eps around the noise-free straight trajectory from x0."""
    xs = [x0]
    for _ in range(steps):
        xs.append(step(xs[-1][None, :], [[0.22, 0.0]], None, PARAMS)[0])
    return CertifiedTube([ball(x, eps) for x in xs])


def test_monitored_rollout_nominal_never_fires_slipping_fires_and_stops() -> None:
    steps, eps, n = 12, 0.1, 64
    x0 = np.array([1.0, 2.0, 0.3])
    tube = nominal_tube(x0, steps, eps)
    start = np.tile(x0, (n, 1))
    # Nominal with noise: |ν| <= V = 0.002 per coordinate, at most 12 * 0.002 * sqrt(3) = 0.042
    # from the noise-free state: inside every ball, so the monitor must never fire.
    nominal = monitored_rollout(straight, tube, Simulator(PARAMS, n, seed=1), start, steps)
    assert (nominal.alarm_steps == -1).all()
    # Slip on the right wheel: without the fallback the alarms equal the offline check.
    slips = np.linspace(0.05, 0.3, n)
    free = monitored_rollout(
        straight, tube, SlipSimulator(PARAMS, slips, seed=1), start, steps, apply_fallback=False
    )
    off_steps, _ = tube.first_departures(free.trajectories)
    np.testing.assert_array_equal(free.alarm_steps, off_steps)
    assert (free.alarm_steps > 0).all()
    # Larger slip leaves earlier (non-increasing in the slip factor).
    assert (np.diff(free.alarm_steps) <= 0).all()
    # With the fallback (noise-free to see the stop exactly): from the alarm on the state is held.
    held = monitored_rollout(
        straight, tube, SlipSimulator(PARAMS, slips, seed=1), start, steps, noise=False
    )
    for i in range(n):
        k = int(held.alarm_steps[i])
        assert k > 0
        assert (held.trajectories[i, k:] == held.trajectories[i, k]).all()
        assert not (held.trajectories[i, k - 1] == held.trajectories[i, k]).all()


def test_monitored_policy_wraps_a_batch_policy() -> None:
    tube = lateral_tube(5, 0.05)
    pol = MonitoredPolicy(lambda t, x: np.tile([0.2, 0.05], (x.shape[0], 1)), tube, num_robots=2)
    u = pol(0, [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    np.testing.assert_array_equal(u, [[0.2, 0.05], [0.2, 0.05]])
    u = pol(1, [[0.2, 0.0, 0.0], [0.2, 0.3, 0.0]])
    np.testing.assert_array_equal(u, [[0.2, 0.05], [0.0, 0.0]])
    np.testing.assert_array_equal(pol.alarm_steps, [-1, 1])
    pol.reset()
    assert not pol.fired.any() and pol.num_robots == 2


def env_tube(departure: int | None, steps: int, eps: float) -> tuple[CertifiedTube, np.ndarray]:
    """Balls around the noise-free trajectory of the task env under the action (1, 0) from
    (1, 1, 0); from step ``departure`` on the balls are moved 1 m away: the robot leaves there."""
    x = [np.array([1.0, 1.0, 0.0])]
    for _ in range(steps):
        x.append(step(x[-1][None, :], [[0.22, 0.0]], None, PARAMS)[0])
    sets = []
    for t, c in enumerate(x):
        shift = np.array([0.0, 1.0, 0.0]) if departure is not None and t >= departure else 0.0
        sets.append(ball(c + shift, eps))
    return CertifiedTube(sets), np.array(x)


@pytest.mark.parametrize("departure", [None, 0, 4])
def test_gymnasium_wrapper_fires_there_and_stops(departure: int | None) -> None:
    steps = 8
    tube, nominal = env_tube(departure, steps, eps=0.05)
    env = RuntimeMonitor(gymnasium.make("skillweave/UnicycleTask-v0", noise=False), tube)
    _, info = env.reset(seed=0, options={"state": [1.0, 1.0, 0.0]})
    reports = [info["monitor"]]
    states = [info["state"]]
    for _ in range(steps + 2):
        _, _, terminated, truncated, info = env.step(np.array([1.0, 0.0], dtype=np.float32))
        reports.append(info["monitor"])
        states.append(info["state"])
        assert not terminated and not truncated
    for t, rep in enumerate(reports):
        assert rep["step"] == t
        fired = departure is not None and t >= departure
        assert rep["fired"] == fired
        assert rep["fired_now"] == (t == departure)
        assert rep["fallback"] == (departure is not None and t > departure)
        if fired:
            assert rep["alarm_step"] == departure
            assert rep["alarm_distance"] == pytest.approx(1.0 - 0.05, abs=1e-9)
        else:
            assert rep["alarm_step"] is None and rep["alarm_distance"] is None
        if t > steps:
            assert math.isnan(rep["distance"])
    if departure is None:
        np.testing.assert_allclose(np.array(states[: steps + 1]), nominal, atol=1e-12)
    else:
        # Stopped from the departure on: the state is held.
        for s in states[departure:]:
            np.testing.assert_array_equal(s, states[departure])


def test_gymnasium_wrapper_can_terminate_on_fire() -> None:
    tube, _ = env_tube(2, 5, eps=0.05)
    env = RuntimeMonitor(
        gymnasium.make("skillweave/UnicycleTask-v0", noise=False), tube, terminate_on_fire=True
    )
    env.reset(seed=0, options={"state": [1.0, 1.0, 0.0]})
    done = [env.step(np.array([1.0, 0.0], dtype=np.float32))[2] for _ in range(2)]
    assert done == [False, True]


CORRIDOR = Path(__file__).resolve().parents[1] / "rust_core" / "scenarios" / "corridor.toml"
FAST = {"samples": 3000, "eps": 0.01, "horizon": 30, "progress": False}


@pytest.fixture(scope="module")
def corridor_certificate() -> tuple[Scenario, Certificate]:
    sc = Scenario.load(CORRIDOR)
    doc = verify(sc, "a_then_b", search="best", skills="goto", **FAST)
    assert isinstance(doc, Certificate)
    return sc, doc


def test_tube_of_a_certificate_and_the_composite_policy_monitor(
    corridor_certificate: tuple[Scenario, Certificate],
) -> None:
    sc, doc = corridor_certificate
    tube = CertifiedTube.from_certificate(doc.to_json())
    f = sum(doc.horizons)
    assert (len(tube), tube.first_step, tube.last_step) == (f + 1, 0, f)
    assert tube.kind(0) == "box" and tube.kind(1) == "hull" and tube.kind(f + 1) is None
    assert tube.scaling == doc.parameters.scaling
    # The certificate's own rollouts leave no set (the composer's check); neither does ours.
    policy = CompositePolicy.from_certificate(doc, sc, skills="goto")
    u_max = np.asarray(policy.u_max)
    n = 100
    x0 = sc.initial_sets["start"].sample(n, 5)
    run = monitored_rollout(
        lambda t, x: policy.actions(x, t) * u_max, tube, Simulator(sc.robot, n, 5), x0, f
    )
    assert (run.alarm_steps == -1).all()
    # monitor=True: a state outside the certified set at step 0 gets the stop action.
    guarded = CompositePolicy.from_certificate(doc, sc, skills="goto", monitor=True)
    inside = x0[:1]
    outside = inside + np.array([[0.0, 0.5, 0.0]])
    a = guarded.actions(np.vstack([inside, outside]), 0)
    assert np.any(a[0] != 0) and np.all(a[1] == 0)
    np.testing.assert_array_equal(guarded.alarm_steps, [-1, 0])
    guarded.reset()
    assert guarded.alarm_steps is None


def test_a_diagnosis_has_no_tube(corridor_certificate: tuple[Scenario, Certificate]) -> None:
    sc, _ = corridor_certificate
    diag = verify(sc, "unreachable", search="complete", skills="goto", **FAST)
    assert isinstance(diag, Diagnosis)
    with pytest.raises(GeometryError, match="diagnosis"):
        CertifiedTube.from_certificate(diag.to_json())
