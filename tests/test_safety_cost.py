"""The Safety-Gymnasium cost signal: ``info["cost"]`` of every env and the six-value step of
:class:`envs.wrappers.SafetyGymnasiumStep`."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import envs  # noqa: F401  (registers the envs)
from envs.vector import UnicycleReachVectorEnv
from envs.wrappers import SafetyGymnasiumStep

FORWARD = np.array([1.0, 0.0])


def drive(env: gym.Env, steps: int) -> list[tuple[float, dict]]:
    out = []
    for _ in range(steps):
        step = env.step(FORWARD)
        assert len(step) == 6
        _, _, cost, terminated, truncated, info = step
        assert cost == info["cost"]
        out.append((cost, info))
        if terminated or truncated:
            break
    return out


def test_reach_env_costs_the_collision_step() -> None:
    env = SafetyGymnasiumStep(
        gym.make("skillweave/UnicycleReach-v0", scenario="paper", goal="l1", noise=False)
    )
    _, info = env.reset(seed=0, options={"state": [1.0, 2.6, 0.0]})  # left of l4, facing it
    assert info["cost"] == 0.0
    steps = drive(env, 40)
    costs = [c for c, _ in steps]
    assert steps[-1][1]["collided"] and costs[-1] == 1.0
    assert costs[:-1] == [0.0] * (len(costs) - 1) and len(costs) > 1


def test_task_env_costs_entering_an_avoided_region_once() -> None:
    # l2 is a target region: entering it is no collision, but `!l2 U l1` must avoid it.
    env = SafetyGymnasiumStep(
        gym.make("skillweave/UnicycleTask-v0", scenario="paper", task="!l2 U l1", noise=False)
    )
    _, info = env.reset(seed=0, options={"state": [1.6, 0.7, np.pi]})
    assert info["cost"] == 0.0
    steps = drive(env, 5)  # 0.22 m a step: in l2 from the third step, out of it after the fifth
    inside = [i for i, (_, info) in enumerate(steps) if "l2" in info["label"]]
    assert inside, "the robot never entered l2"
    costs = [c for c, _ in steps]
    assert costs[inside[0]] == 1.0 and sum(costs) == 1.0  # the violating step only
    assert not any(info["collided"] for _, info in steps)
    # The same drive under a task that does not avoid l2 costs nothing.
    env = SafetyGymnasiumStep(
        gym.make("skillweave/UnicycleTask-v0", scenario="paper", task="F l1", noise=False)
    )
    env.reset(seed=0, options={"state": [1.6, 0.7, np.pi]})
    assert sum(c for c, _ in drive(env, len(steps))) == 0.0


def test_task_env_costs_a_collision() -> None:
    env = SafetyGymnasiumStep(
        gym.make("skillweave/UnicycleTask-v0", scenario="paper", task="F l1", noise=False)
    )
    env.reset(seed=0, options={"state": [1.0, 2.6, 0.0]})
    steps = drive(env, 40)
    assert steps[-1][1]["collided"] and steps[-1][0] == 1.0


def test_vector_env_reports_cost_per_robot() -> None:
    venv = UnicycleReachVectorEnv(2, scenario="paper", goal="l1", noise=False)
    venv.reset(seed=0, options={"state": np.array([[1.0, 2.6, 0.0], [4.0, 4.0, 0.0]])})
    for _ in range(40):
        _, _, terminated, _, infos = venv.step(np.array([FORWARD, [0.0, 0.0]]))
        np.testing.assert_array_equal(infos["cost"], infos["collided"].astype(float))
        if terminated[0]:
            break
    assert infos["cost"].tolist() == [1.0, 0.0]


def test_wrapper_refuses_an_env_without_cost() -> None:
    env = SafetyGymnasiumStep(gym.make("Pendulum-v1"))
    env.reset(seed=0)
    with pytest.raises(KeyError, match="cost"):
        env.step(env.action_space.sample())
