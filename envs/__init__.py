"""Gymnasium environments for the skillweave unicycle (TurtleBot3) simulator.

Importing this package registers (Gymnasium 1.x has no entry-point plugins):

* ``skillweave/UnicycleReach-v0``: reach one goal region avoiding obstacles (skill training), with
  a native vector entry point: ``gymnasium.make_vec("skillweave/UnicycleReach-v0", num_envs=N,
  vectorization_mode="vector_entry_point")`` gives :class:`envs.vector.UnicycleReachVectorEnv`;
* ``skillweave/UnicycleTask-v0``: an LTL task of a scenario (zero-shot evaluation).

The Rust core is imported lazily, when an env is made. :mod:`envs.sb3` holds the Stable-Baselines3
``VecEnv`` adapter and :mod:`envs.rendering` the pictures.
"""

from __future__ import annotations

import gymnasium

REACH_ID = "skillweave/UnicycleReach-v0"
"""Id of the reach (skill-training) env."""

TASK_ID = "skillweave/UnicycleTask-v0"
"""Id of the task (zero-shot evaluation) env."""

REACH_MAX_EPISODE_STEPS = 200
"""Registered time limit of the reach env (steps)."""

TASK_MAX_EPISODE_STEPS = 500
"""Registered time limit of the task env (steps)."""


def register_envs() -> None:
    """Registers the skillweave ids with Gymnasium (idempotent)."""
    if REACH_ID not in gymnasium.registry:
        gymnasium.register(
            id=REACH_ID,
            entry_point="envs.unicycle_reach:UnicycleReachEnv",
            vector_entry_point="envs.vector:UnicycleReachVectorEnv",
            max_episode_steps=REACH_MAX_EPISODE_STEPS,
        )
    if TASK_ID not in gymnasium.registry:
        gymnasium.register(
            id=TASK_ID,
            entry_point="envs.unicycle_task:UnicycleTaskEnv",
            max_episode_steps=TASK_MAX_EPISODE_STEPS,
        )


register_envs()

__all__ = [
    "REACH_ID",
    "REACH_MAX_EPISODE_STEPS",
    "TASK_ID",
    "TASK_MAX_EPISODE_STEPS",
    "register_envs",
]
