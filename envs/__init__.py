"""Gymnasium environments for the skillweave unicycle (TurtleBot3) simulator.

Importing this package registers (Gymnasium 1.x has no entry-point plugins):

* ``skillweave/UnicycleReach-v0``: reach one goal region avoiding obstacles (skill training), with
  a native vector entry point: ``gymnasium.make_vec("skillweave/UnicycleReach-v0", num_envs=N,
  vectorization_mode="vector_entry_point")`` gives :class:`envs.vector.UnicycleReachVectorEnv`;
* ``skillweave/UnicycleTask-v0``: an LTL task of a scenario (zero-shot evaluation), with a vector
  entry point: ``gymnasium.make_vec("skillweave/UnicycleTask-v0", num_envs=N,
  vectorization_mode="vector_entry_point")`` gives :class:`envs.task_vector.UnicycleTaskVectorEnv`.

The Rust core is imported lazily, when an env is made. :mod:`envs.sb3` holds the Stable-Baselines3
``VecEnv`` adapter and :mod:`envs.rendering` the pictures. The public classes are re-exported here
(``envs.UnicycleTaskEnv``, ``envs.RuntimeMonitor``, ...), each imported on first use (the SB3
adapter needs the ``train`` extra, the renderer the ``plots`` extra).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

import gymnasium

if TYPE_CHECKING:
    from envs.rendering import ScenarioRenderer
    from envs.sb3 import ReachVecEnv, make_reach_vec_env
    from envs.task_vector import UnicycleTaskVectorEnv
    from envs.unicycle_reach import UnicycleReachEnv
    from envs.unicycle_task import UnicycleTaskEnv
    from envs.vector import UnicycleReachVectorEnv
    from envs.wrappers import RuntimeMonitor, SafetyGymnasiumStep

_EXPORTS = {
    "UnicycleReachEnv": "envs.unicycle_reach",
    "UnicycleTaskEnv": "envs.unicycle_task",
    "UnicycleReachVectorEnv": "envs.vector",
    "UnicycleTaskVectorEnv": "envs.task_vector",
    "RuntimeMonitor": "envs.wrappers",
    "SafetyGymnasiumStep": "envs.wrappers",
    "ReachVecEnv": "envs.sb3",
    "make_reach_vec_env": "envs.sb3",
    "ScenarioRenderer": "envs.rendering",
}
"""Public name -> the module that defines it."""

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
            vector_entry_point="envs.task_vector:UnicycleTaskVectorEnv",
            max_episode_steps=TASK_MAX_EPISODE_STEPS,
        )


register_envs()


def __getattr__(name: str) -> Any:
    """Imports a re-exported name's module on first use (PEP 562)."""
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'envs' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_EXPORTS})


__all__ = [
    "REACH_ID",
    "REACH_MAX_EPISODE_STEPS",
    "TASK_ID",
    "TASK_MAX_EPISODE_STEPS",
    "register_envs",
    "ReachVecEnv",
    "RuntimeMonitor",
    "SafetyGymnasiumStep",
    "ScenarioRenderer",
    "UnicycleReachEnv",
    "UnicycleReachVectorEnv",
    "UnicycleTaskEnv",
    "UnicycleTaskVectorEnv",
    "make_reach_vec_env",
]
