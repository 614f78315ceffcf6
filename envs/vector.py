"""Native vector env of ``skillweave/UnicycleReach-v0`` over the Rust batch ``ReachCore``.

Owns the ``gymnasium.vector.VectorEnv`` face of N reach episodes stepped together in Rust (GIL
released, numpy in and out, no Python loop over robots). Autoreset is ``SAME_STEP``: a finished
episode is reset inside the same ``step``; its last observation is in ``infos["final_obs"]`` (rows
selected by ``infos["_final_obs"]``) and the returned observation is the new episode's first.
Created by ``gymnasium.make_vec("skillweave/UnicycleReach-v0", num_envs=N,
vectorization_mode="vector_entry_point")``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import numpy.typing as npt
from gymnasium.error import ResetNeeded
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from envs.pickling import reduce_env, remember
from envs.reach_core import build_reach_core, start_states
from envs.scenarios import ScenarioLike, as_action, draw_seed, parse_reset_options
from skillweave._core import RewardConfig, Scenario
from skillweave._types import F64


class UnicycleReachVectorEnv(VectorEnv[F64, npt.NDArray[Any], npt.NDArray[Any]]):
    """N independent ``UnicycleReach-v0`` episodes in one Rust ``ReachCore``.

    Same observation, action, reward, start states and termination as
    :class:`envs.unicycle_reach.UnicycleReachEnv`; truncation after ``max_episode_steps`` steps is
    done by the core (a vector env has no ``TimeLimit`` wrapper).

    ``step`` returns ``infos`` with, per robot, ``reached``, ``collided`` and ``cost`` (this step;
    the Safety-Gymnasium cost, 1.0 on a collision else 0.0, float64) and, for
    the robots whose episode ended, ``final_obs`` (N, obs_dim) with mask ``_final_obs`` and
    ``final_info`` (their ``reached``/``collided``) with mask ``_final_info``, as Gymnasium's
    ``SyncVectorEnv`` reports them in ``SAME_STEP`` mode.
    ``reset(seed=s)`` seeds all robots' start and noise streams from ``self.np_random``;
    ``options={"state": (3,) or (N, 3)}`` or ``{"init_set": name}`` choose the start states.
    """

    metadata: dict[str, Any] = {"autoreset_mode": AutoresetMode.SAME_STEP, "render_modes": []}

    def __init__(
        self,
        num_envs: int = 1,
        scenario: ScenarioLike = "paper",
        goal: str = "l1",
        avoid: Sequence[str] | None = None,
        reward_config: RewardConfig | Mapping[str, Any] | None = None,
        noise: bool = True,
        init_set: str | None = None,
        max_episode_steps: int = 200,
        render_mode: str | None = None,
    ) -> None:
        if render_mode is not None:
            raise ValueError(
                f"the native vector env does not render, got render_mode={render_mode!r}"
            )
        remember(
            self,
            num_envs=num_envs,
            scenario=scenario,
            goal=goal,
            avoid=avoid,
            reward_config=reward_config,
            noise=noise,
            init_set=init_set,
            max_episode_steps=max_episode_steps,
        )
        setup = build_reach_core(
            scenario, goal, num_envs, avoid, reward_config, noise, init_set, max_episode_steps
        )
        self.scenario: Scenario = setup.scenario
        self.core = setup.core
        self.num_envs = int(num_envs)
        self.goal = goal
        self.max_episode_steps = int(max_episode_steps)
        self.render_mode = None
        self.single_observation_space = setup.observation_space
        self.single_action_space = setup.action_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._all = np.ones(self.num_envs, dtype=np.bool_)
        self._started = False

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[F64, dict[str, Any]]:
        """Resets every episode; ``seed`` (an int) reseeds the generator behind all robots."""
        if seed is not None and not isinstance(seed, int | np.integer):
            raise TypeError(f"seed must be an int or None (one seed for all robots), got {seed!r}")
        super().reset(seed=None if seed is None else int(seed))
        state, init_set = parse_reset_options(self.scenario, options)
        self.core.seed(draw_seed(self.np_random))
        obs = self.core.reset(
            start_states(self.scenario, self.num_envs, state, init_set, self.np_random)
        )
        self._started = True
        return obs, {}

    def step(
        self, actions: npt.ArrayLike
    ) -> tuple[F64, npt.NDArray[Any], npt.NDArray[Any], npt.NDArray[Any], dict[str, Any]]:
        """Steps every robot with (N, 2) normalised actions (same-step autoreset)."""
        if not self._started:
            raise ResetNeeded("step() before reset(): call reset() first")
        acts = as_action(actions, (self.num_envs, 2), "actions")
        obs, reward, terminated, truncated, final_obs, reached, collided = self.core.step(acts)
        done = terminated | truncated
        infos: dict[str, Any] = {
            "reached": reached,
            "_reached": self._all,
            "collided": collided,
            "_collided": self._all,
            "cost": collided.astype(np.float64),
            "_cost": self._all,
        }
        if done.any():
            infos["final_obs"] = final_obs
            infos["_final_obs"] = done
            infos["final_info"] = {
                "reached": reached,
                "_reached": done,
                "collided": collided,
                "_collided": done,
            }
            infos["_final_info"] = done
        return obs, reward, terminated, truncated, infos

    def __reduce__(self) -> tuple[Any, ...]:
        """Pickles as the constructor arguments, the generator and the current states."""
        return reduce_env(self, lambda: self.core.states if self._started else None)

    @property
    def states(self) -> F64:
        """Current (N, 3) unwrapped states (after the same-step resets)."""
        return self.core.states
