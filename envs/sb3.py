"""Stable-Baselines3 ``VecEnv`` adapter over the Rust batch ``ReachCore`` (skill training).

Owns the SB3 face of N reach episodes stepped together in Rust: ``step_wait`` is one core call (GIL
released, numpy in and out); finished episodes are reset by the core in the same call and reported
the SB3 way, with ``infos[i]["terminal_observation"]``, ``infos[i]["TimeLimit.truncated"]`` and
``infos[i]["is_success"]`` for each finished episode ``i`` (the only per-robot Python work is
building SB3's list of info dicts and filling the finished ones). Seeding follows SB3:
``seed(s)`` takes effect at the next ``reset``; the constructor's ``seed`` (default: fresh entropy)
seeds the core at construction.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env import VecEnv, VecMonitor
from stable_baselines3.common.vec_env.base_vec_env import VecEnvIndices, VecEnvStepReturn

from envs.reach_core import build_reach_core, start_states
from envs.scenarios import ScenarioLike, as_action, draw_seed, parse_reset_options
from skillweave._core import RewardConfig, Scenario
from skillweave._types import F64


def _empty_infos(n: int) -> list[dict[str, Any]]:
    """``n`` fresh empty dicts: SB3's ``VecEnv`` API wants one info dict per env (a comprehension
    is the fastest way to build them, ~40 us for 1,024)."""
    return [{} for _ in range(n)]


class ReachVecEnv(VecEnv):
    """``num_envs`` reach episodes as one SB3 ``VecEnv`` (same env as ``UnicycleReach-v0``).

    Truncation after ``max_episode_steps`` steps is the core's. ``set_options`` applies the
    options of environment 0 to every robot (``{"state": (3,) or (N, 3)}`` or
    ``{"init_set": name}``), since the batch is reset as one. ``get_attr``/``set_attr``/
    ``env_method`` act on this adapter (there are no sub-envs) and return one value per index.
    """

    def __init__(
        self,
        num_envs: int,
        scenario: ScenarioLike = "paper",
        goal: str = "l1",
        avoid: Sequence[str] | None = None,
        reward_config: RewardConfig | Mapping[str, Any] | None = None,
        noise: bool = True,
        init_set: str | None = None,
        max_episode_steps: int = 200,
        seed: int | None = None,
    ) -> None:
        setup = build_reach_core(
            scenario, goal, num_envs, avoid, reward_config, noise, init_set, max_episode_steps
        )
        self.scenario: Scenario = setup.scenario
        self.core = setup.core
        self.goal = goal
        self.max_episode_steps = int(max_episode_steps)
        self.render_mode: str | None = None
        super().__init__(int(num_envs), setup.observation_space, setup.action_space)
        self._actions: F64 = np.zeros((self.num_envs, 2))
        self._rng = np.random.default_rng(seed)
        self.core.seed(draw_seed(self._rng))

    def reset(self) -> F64:
        """Resets every episode (reseeding the core first if ``seed`` was called)."""
        if self._seeds[0] is not None:
            self._rng = np.random.default_rng(int(self._seeds[0]))
            self.core.seed(draw_seed(self._rng))
        state, init_set = parse_reset_options(self.scenario, self._options[0])
        obs = self.core.reset(
            start_states(self.scenario, self.num_envs, state, init_set, self._rng)
        )
        self._reset_seeds()
        self._reset_options()
        self.reset_infos = _empty_infos(self.num_envs)
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        """Stores the (N, 2) normalised actions for :meth:`step_wait`."""
        self._actions = as_action(actions, (self.num_envs, 2), "actions")

    def step_wait(self) -> VecEnvStepReturn:
        """One core step of every robot; returns ``(obs, rewards, dones, infos)``."""
        obs, reward, terminated, truncated, final_obs, reached, _ = self.core.step(self._actions)
        dones = terminated | truncated
        infos = _empty_infos(self.num_envs)
        for i in np.flatnonzero(dones).tolist():  # finished episodes only
            infos[i]["terminal_observation"] = final_obs[i]
            infos[i]["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
            infos[i]["is_success"] = bool(reached[i])
        return obs, reward.astype(np.float32), dones, infos

    def close(self) -> None:
        """Nothing to release (the core is freed with the adapter)."""

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        """The adapter's attribute ``attr_name``, once per index."""
        value = getattr(self, attr_name)
        return [value] * len(list(self._get_indices(indices)))

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        """Sets the adapter's attribute (shared by every index)."""
        setattr(self, attr_name, value)

    def env_method(
        self,
        method_name: str,
        *method_args: Any,
        indices: VecEnvIndices = None,
        **method_kwargs: Any,
    ) -> list[Any]:
        """Calls the adapter's method once; its result is repeated per index."""
        result = getattr(self, method_name)(*method_args, **method_kwargs)
        return [result] * len(list(self._get_indices(indices)))

    def env_is_wrapped(
        self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None
    ) -> list[bool]:
        """No sub-env is wrapped."""
        return [False] * len(list(self._get_indices(indices)))

    def _get_indices(self, indices: VecEnvIndices) -> Iterable[int]:
        if indices is None:
            return range(self.num_envs)
        if isinstance(indices, int):
            return [indices]
        return indices


def make_reach_vec_env(num_envs: int, *, monitor: bool = True, **kwargs: Any) -> VecEnv:
    """A :class:`ReachVecEnv` (kwargs as its constructor), wrapped in ``VecMonitor`` by default so
    that SB3 logs episode returns and lengths."""
    env = ReachVecEnv(num_envs, **kwargs)
    return VecMonitor(env) if monitor else env
