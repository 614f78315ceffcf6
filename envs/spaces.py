"""Observation and action spaces of the skillweave envs, derived from a scenario.

Owns the bounds: positions lie in the workspace widened by one maximal step (the robot may end an
episode one step outside when leaving the workspace counts as a collision; unbounded otherwise),
headings appear as (cos, sin) in [-1, 1], and goal-relative features are bounded by the workspace
diagonal plus that step. Actions are always ``Box[-1, 1]^2`` (the Rust core scales them to the input
bounds).
"""

from __future__ import annotations

import math

import numpy as np
from gymnasium import spaces

from skillweave._core import ObservationTransform, Scenario


def action_space() -> spaces.Box:
    """``Box[-1, 1]^2`` (float32): normalised (linear, angular) velocity commands."""
    return spaces.Box(low=-1.0, high=1.0, shape=(2,), dtype=np.float32)


def position_bounds(scenario: Scenario) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper bounds of (x1, x2) that any observed position satisfies."""
    xmin, xmax, ymin, ymax = scenario.bounds
    if not scenario.outside_is_collision:
        return np.full(2, -np.inf), np.full(2, np.inf)
    robot = scenario.robot
    margin = robot.u1_max * robot.tau + 2.0 * robot.noise_bound + robot.radius
    return np.array([xmin - margin, ymin - margin]), np.array([xmax + margin, ymax + margin])


def task_observation_space(scenario: Scenario) -> spaces.Box:
    """``[x1, x2, cos(theta), sin(theta)]`` (float64) of the task env."""
    plo, phi = position_bounds(scenario)
    low = np.concatenate([plo, [-1.0, -1.0]])
    high = np.concatenate([phi, [1.0, 1.0]])
    return spaces.Box(low=low, high=high, dtype=np.float64)


def reach_observation_space(scenario: Scenario, transform: ObservationTransform) -> spaces.Box:
    """The space of ``transform``'s observations (float64).

    For ``goal_relative_v1`` = [x1, x2, cos, sin, gx_body, gy_body] the bounds are explicit; any
    other transform id gets an unbounded box of its ``dim``.
    """
    if transform.id != "goal_relative_v1":
        return spaces.Box(low=-np.inf, high=np.inf, shape=(transform.dim,), dtype=np.float64)
    plo, phi = position_bounds(scenario)
    if np.all(np.isfinite(plo)):
        reach = float(math.hypot(*(phi - plo)))
    else:
        reach = np.inf
    low = np.concatenate([plo, [-1.0, -1.0, -reach, -reach]])
    high = np.concatenate([phi, [1.0, 1.0, reach, reach]])
    return spaces.Box(low=low, high=high, dtype=np.float64)
