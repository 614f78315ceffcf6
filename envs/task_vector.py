"""The vector entry point of ``skillweave/UnicycleTask-v0``: ``gymnasium.make_vec(TASK_ID,
num_envs=N, vectorization_mode="vector_entry_point")`` gives :class:`UnicycleTaskVectorEnv`.

Each sub-env is a :class:`envs.unicycle_task.UnicycleTaskEnv` under Gymnasium's ``TimeLimit``
(``max_episode_steps``, default the registered 500), stepped in turn: the task's DFA reads one
label set per robot and step, so the batch is the single env's semantics N times over, with the
same autoreset convention as the reach env's native vector env (``SAME_STEP``: an episode that
ends is reset in the same ``step``, its last observation in ``info["final_obs"]``).
``reset(seed=s)`` seeds sub-env ``i`` with ``s + i``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import gymnasium as gym
from gymnasium.vector import AutoresetMode, SyncVectorEnv
from gymnasium.wrappers import TimeLimit

from envs.scenarios import ScenarioLike, check_num_envs
from envs.unicycle_task import UnicycleTaskEnv


class UnicycleTaskVectorEnv(SyncVectorEnv):
    """``num_envs`` task envs of one scenario and task, batched (see the module)."""

    def __init__(
        self,
        num_envs: int = 1,
        scenario: ScenarioLike = "paper",
        task: str | None = None,
        init_set: str | None = None,
        noise: bool = True,
        max_episode_steps: int = 500,
        render_mode: str | None = None,
    ) -> None:
        n = check_num_envs(num_envs)
        if isinstance(max_episode_steps, bool) or int(max_episode_steps) < 1:
            raise ValueError(f"max_episode_steps must be a positive int, got {max_episode_steps}")
        limit = int(max_episode_steps)

        def make() -> gym.Env[Any, Any]:
            env = UnicycleTaskEnv(scenario, task, init_set, noise, render_mode)
            return TimeLimit(env, max_episode_steps=limit)

        makers: list[Callable[[], gym.Env[Any, Any]]] = [make] * n
        super().__init__(makers, autoreset_mode=AutoresetMode.SAME_STEP)
        self.max_episode_steps = limit
