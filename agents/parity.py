"""Parity of an exported skill with the stable-baselines3 model it came from.

Owns the two checks that an exported skill means what the trained model means:

* :func:`action_parity`: on random states of the workspace, the Rust forward pass of the skill
  (``Skill.evaluate`` on raw observations) against ``model.predict`` on the observations
  normalised by the model's ``VecNormalize`` (max absolute difference);
* :func:`closed_loop_parity`: noise off, the skill rolled in the Rust core
  (:func:`agents.evaluate.rollout`) against ``model.predict`` called step by step in the
  Gymnasium env ``skillweave/UnicycleReach-v0`` (max absolute state difference over an episode).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import numpy.typing as npt

import envs
from agents.evaluate import rollout
from skillweave._core import ObservationTransform, RewardConfig, Scenario, Skill
from skillweave._types import F64


@dataclass
class TrainedModel:
    """An SB3 model and the ``VecNormalize`` it was trained under (None: raw observations)."""

    model: Any
    vec_normalize: Any | None

    def predict(self, obs: npt.ArrayLike) -> F64:
        """Deterministic actions for raw observations (a batch)."""
        raw = np.asarray(obs, dtype=np.float64)
        x = self.vec_normalize.normalize_obs(raw) if self.vec_normalize is not None else raw
        action, _ = self.model.predict(x, deterministic=True)
        return np.asarray(action, dtype=np.float64)


def load_trained(model_path: str | os.PathLike[str], scenario: Scenario, goal: str) -> TrainedModel:
    """Loads ``<goal>.zip`` (PPO or SAC, by its saved class) and, when present beside it,
    ``<goal>.vecnormalize.pkl`` (attached to a one-robot env of the skill's spaces)."""
    from stable_baselines3 import PPO, SAC
    from stable_baselines3.common.vec_env import VecNormalize

    from envs.sb3 import ReachVecEnv

    path = Path(model_path)
    model: Any = None
    errors = []
    for cls in (PPO, SAC):
        try:
            model = cls.load(path, device="cpu")
            break
        except (ValueError, KeyError, TypeError, AssertionError) as e:
            errors.append(f"{cls.__name__}: {e}")
    if model is None:
        raise ValueError(f"{path}: not a PPO or SAC model ({'; '.join(errors)})")
    stats = path.with_name(path.name.removesuffix(".zip") + ".vecnormalize.pkl")
    venv = None
    if stats.exists():
        venv = VecNormalize.load(str(stats), ReachVecEnv(1, scenario=scenario, goal=goal, seed=0))
        venv.training = False
    return TrainedModel(model, venv)


def random_states(scenario: Scenario, n: int, seed: int) -> F64:
    """``n`` states uniform over the workspace box (obstacles included), headings in [-π, π)."""
    rng = np.random.default_rng(seed)
    x0, x1, y0, y1 = scenario.bounds
    return np.column_stack(
        [rng.uniform(x0, x1, n), rng.uniform(y0, y1, n), rng.uniform(-np.pi, np.pi, n)]
    )


def action_parity(
    trained: TrainedModel, skill: Skill, scenario: Scenario, n: int = 10_000, seed: int = 0
) -> float:
    """max |Rust − torch| over the actions at ``n`` random states."""
    obs = ObservationTransform(scenario, skill.goal)(random_states(scenario, n, seed))
    got = skill.evaluate(obs)
    want = trained.predict(obs)
    if got.shape != want.shape:
        raise ValueError(f"shapes differ: Rust {got.shape}, torch {want.shape}")
    return float(np.abs(got - want).max())


@dataclass(frozen=True)
class ClosedLoop:
    """Both trajectories of a noise-free episode and their largest state difference."""

    rust: F64
    gym: F64
    max_diff: float
    steps: int


def closed_loop_parity(
    trained: TrainedModel, skill: Skill, scenario: Scenario, start: npt.ArrayLike, steps: int = 200
) -> ClosedLoop:
    """Noise off, from ``start``: the Rust rollout of ``skill`` and ``model.predict`` stepped in
    ``skillweave/UnicycleReach-v0`` (episode not ended on reaching; it ends at ``steps`` or on a
    collision), compared state by state over the whole episode."""
    x0 = np.asarray(start, dtype=np.float64).reshape(1, 3)
    rust = rollout(skill, scenario, x0, steps, noise=False)
    env = gym.make(
        envs.REACH_ID,
        scenario=scenario,
        goal=skill.goal,
        noise=False,
        reward_config=RewardConfig(terminate_on_goal=False),
        max_episode_steps=steps,
    )
    obs, info = env.reset(seed=0, options={"state": x0[0]})
    traj = [info["state"]]
    for _ in range(steps):
        action = trained.predict(obs[None, :])[0]
        obs, _, terminated, truncated, info = env.step(action)
        traj.append(info["state"])
        if terminated or truncated:
            break
    env.close()
    g = np.asarray(traj)
    r = rust.states[: len(g), 0, :]
    return ClosedLoop(r, g, float(np.abs(r - g).max()), len(g) - 1)
