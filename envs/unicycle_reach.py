"""``skillweave/UnicycleReach-v0``: the skill-training env (reach one goal region, avoid obstacles).

Owns the single-episode Gymnasium face of the Rust :class:`skillweave._core.ReachCore`: the core
computes the observation (its shared ``ObservationTransform``), the shaped reward, reaching and
collision; this class adds Gymnasium seeding, reset options and rendering.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
import numpy.typing as npt
from gymnasium.error import ResetNeeded

from envs.pickling import reduce_env, remember
from envs.reach_core import build_reach_core, start_states
from envs.rendering import RENDER_MODES, ScenarioRenderer
from envs.scenarios import ScenarioLike, as_action, as_state, draw_seed, parse_reset_options
from skillweave._core import RewardConfig, Scenario
from skillweave._types import F64

CORE_NO_TRUNCATION = 2**31 - 1
"""``max_steps`` given to the core so that only Gymnasium's ``TimeLimit`` truncates episodes."""


def unwrap_heading(previous: float, cos: float, sin: float) -> float:
    """The unwrapped heading nearest to ``previous`` whose (cos, sin) is given.

    One step turns by at most ``u2_max * tau + V`` (far below pi), so this recovers the unwrapped
    state from an observation (to within rounding)."""
    delta = (math.atan2(sin, cos) - previous + math.pi) % (2.0 * math.pi) - math.pi
    return previous + delta


class UnicycleReachEnv(gym.Env[npt.NDArray[Any], npt.NDArray[Any]]):
    """Drive a TurtleBot3-like unicycle into a goal region of a skillweave scenario while avoiding
    the obstacle regions.

    ## Description

    The robot follows the exact-discretised unicycle of the paper (Section V-A): with state
    (x1, x2, θ) and inputs (u1, u2), ``x1' = x1 + u1 sinc(u2 τ/2) cos(θ + u2 τ/2) + ν1`` (likewise
    x2 with sin) and ``θ' = θ + τ u2 + ν3``, the noise ν uniform in [-V, V]^3. The env trains one
    *skill*: a controller that brings the robot into the ``goal`` region (shrunk by the robot
    radius) from anywhere in the free workspace, without entering an avoided region (inflated by
    the radius) and, when the scenario says so, without leaving the workspace.

    ## Action Space

    ``Box(-1, 1, (2,), float32)``: normalised commands (a1, a2). The Rust core clips them to
    [-1, 1] and scales them to the input bounds, u = (a1 · u1_max, a2 · u2_max) (0.22 m/s and
    0.15 rad/s in the ``paper`` scenario).

    ## Observation Space

    The Rust ``ObservationTransform`` (id ``goal_relative_v1``), shared with the verifier so that a
    skill sees the same input in training and verification; float64, shape (6,):

    | index | observation                                              |
    |-------|----------------------------------------------------------|
    | 0, 1  | position x1, x2 [m]                                      |
    | 2, 3  | cos θ, sin θ                                             |
    | 4, 5  | goal centroid minus position, in the robot frame [m]     |

    Positions are bounded by the workspace widened by one maximal step.

    ## Rewards

    From the core's :class:`RewardConfig` (``reward_config``): per step
    ``progress · (d_prev − d)`` (d the distance to the goal centroid) ``− time_penalty``, plus
    ``reach_bonus`` on reaching the goal and ``− collision_penalty`` on a collision (and
    ``stay_bonus`` per step inside the goal when ``terminate_on_goal`` is false).

    ## Starting State

    Uniform over the free workspace outside the goal, or uniform in the initial set ``init_set``
    of the scenario; ``reset(options={"state": [x1, x2, θ]})`` starts at an exact state and
    ``reset(options={"init_set": name})`` samples from a named initial set.

    ## Episode End

    Terminated when the robot reaches the goal (unless ``terminate_on_goal`` is false) or
    collides (an avoided region, or leaving the workspace when that counts as a collision).
    Truncated by the registered time limit (200 steps).

    ## Arguments

    ``gymnasium.make("skillweave/UnicycleReach-v0", scenario="paper", goal="l1", avoid=None,
    reward_config=None, noise=True, init_set=None, render_mode=None)``

    * ``scenario``: built-in name, TOML path or ``Scenario``.
    * ``goal``: the region to reach.
    * ``avoid``: regions to avoid (default: those of kind ``obstacle``).
    * ``reward_config``: a ``RewardConfig`` or a mapping of its fields.
    * ``noise``: whether the bounded noise ν is applied.
    * ``init_set``: default initial set for resets (default: the free workspace).
    * ``render_mode``: ``"rgb_array"`` or ``"human"``.

    ``info`` holds ``state`` (the unwrapped state after the step), ``reached``, ``collided`` and
    ``cost``, the Safety-Gymnasium cost signal: 1.0 on a step in collision (an avoided region, or
    leaving the workspace when that counts), else 0.0 (0.0 at reset).
    :class:`envs.wrappers.SafetyGymnasiumStep` returns it as the six-value step
    ``(obs, reward, cost, terminated, truncated, info)`` of safe-RL libraries.

    ## Version History

    * v0: initial version.
    """

    metadata: dict[str, Any] = {"render_modes": list(RENDER_MODES), "render_fps": 10}

    def __init__(
        self,
        scenario: ScenarioLike = "paper",
        goal: str = "l1",
        avoid: Sequence[str] | None = None,
        reward_config: RewardConfig | Mapping[str, Any] | None = None,
        noise: bool = True,
        init_set: str | None = None,
        render_mode: str | None = None,
    ) -> None:
        if render_mode is not None and render_mode not in RENDER_MODES:
            raise ValueError(
                f"render_mode must be None or one of {RENDER_MODES}, got {render_mode!r}"
            )
        remember(
            self,
            scenario=scenario,
            goal=goal,
            avoid=avoid,
            reward_config=reward_config,
            noise=noise,
            init_set=init_set,
            render_mode=render_mode,
        )
        setup = build_reach_core(
            scenario, goal, 1, avoid, reward_config, noise, init_set, CORE_NO_TRUNCATION
        )
        self.scenario: Scenario = setup.scenario
        self.core = setup.core
        self.goal = goal
        self.init_set = init_set
        self.render_mode = render_mode
        self.observation_space = setup.observation_space
        self.action_space = setup.action_space
        self._state: F64 = np.zeros(3)
        self._action: F64 = np.zeros((1, 2))
        self._trajectory: list[F64] = []
        self._renderer: ScenarioRenderer | None = None

    def __reduce__(self) -> tuple[Any, ...]:
        """Pickles as the constructor arguments, the generator and the current state."""
        return reduce_env(self, lambda: self._state.copy() if self._trajectory else None)

    @property
    def state(self) -> F64:
        """The current unwrapped state (x1, x2, θ) (a copy)."""
        return np.array(self._state, dtype=np.float64)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[F64, dict[str, Any]]:
        """Starts an episode; seeds the core's RNG from ``self.np_random``."""
        super().reset(seed=seed)
        state, init_set = parse_reset_options(self.scenario, options)
        self.core.seed(draw_seed(self.np_random))
        one = None if state is None else as_state(state)[None, :]
        obs = self.core.reset(start_states(self.scenario, 1, one, init_set, self.np_random))
        self._state = self.core.states[0]
        self._trajectory = [self._state]
        if self.render_mode == "human":
            self.render()
        info = {"state": self._state.copy(), "reached": False, "collided": False, "cost": 0.0}
        return obs[0], info

    def step(self, action: npt.ArrayLike) -> tuple[F64, SupportsFloat, bool, bool, dict[str, Any]]:
        """Applies one normalised action; returns the Gymnasium 5-tuple."""
        if not self._trajectory:
            raise ResetNeeded("step() before reset(): call reset() first")
        self._action[0] = as_action(action, (2,))  # into the (1, 2) buffer the core reads
        obs, reward, terminated, truncated, final_obs, reached, collided = self.core.step(
            self._action
        )
        term, trunc = bool(terminated[0]), bool(truncated[0])
        if term or trunc:  # the core has already started its next episode: report the final one
            observation = final_obs[0]
            x, y, c, s = observation[:4].tolist()
            state = np.array([x, y, unwrap_heading(float(self._state[2]), c, s)])
        else:
            observation = obs[0]
            state = self.core.states[0]
        self._state = state
        if self.render_mode is not None:
            self._trajectory.append(state)
        info = {
            "state": state.copy(),
            "reached": bool(reached[0]),
            "collided": bool(collided[0]),
            "cost": 1.0 if collided[0] else 0.0,
        }
        if self.render_mode == "human":
            self.render()
        return observation, float(reward[0]), term, trunc, info

    def render(self) -> npt.NDArray[np.uint8] | None:
        """The scene with the robot and this episode's trajectory (see ``render_mode``)."""
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass one to gymnasium.make")
            return None
        if self._renderer is None:
            self._renderer = ScenarioRenderer(
                self.scenario,
                self.render_mode,
                fps=self.metadata["render_fps"],
                title=f"reach {self.goal}",
            )
        return self._renderer.render(np.asarray(self._trajectory))

    def close(self) -> None:
        """Closes the render window, if any (safe to call twice)."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
