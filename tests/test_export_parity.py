"""Export parity: untrained SB3 models on a dummy Box env with the skills' spaces, exported and
evaluated in Rust, agree with ``model.predict(obs, deterministic=True)`` (after VecNormalize where
used) to 1e-5 over 10,000 random observations."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import torch
from gymnasium import spaces
from stable_baselines3 import PPO, SAC
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

import skillweave
from agents.export import ExportError, TrainingInfo, export_skill
from agents.skill import SkillPolicy

N_OBS = 10_000
TOL = 1e-5
GOAL_XY = (1.5, 2.5)

torch.set_num_threads(1)


class DummySkillEnv(gym.Env[np.ndarray, np.ndarray]):
    """Only the spaces matter: goal_relative_v1 observations, unicycle action box."""

    def __init__(
        self, low: tuple[float, float] = (-1.0, -1.0), high: tuple[float, float] = (1.0, 1.0)
    ):
        self.observation_space = spaces.Box(-np.inf, np.inf, (6,), np.float32)
        self.action_space = spaces.Box(np.array(low, np.float32), np.array(high, np.float32))

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        return np.zeros(6, np.float32), {}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        return np.zeros(6, np.float32), 0.0, False, False, {}


def random_observations(n: int, seed: int) -> np.ndarray:
    """goal_relative_v1 observations of random states in a 5 x 5 workspace."""
    rng = np.random.default_rng(seed)
    x, y, th = rng.uniform(0, 5, n), rng.uniform(0, 5, n), rng.uniform(-np.pi, np.pi, n)
    c, s = np.cos(th), np.sin(th)
    dx, dy = GOAL_XY[0] - x, GOAL_XY[1] - y
    return np.stack([x, y, c, s, c * dx + s * dy, -s * dx + c * dy], axis=1)


def vec_normalize(seed: int, clip: float = 5.0) -> VecNormalize:
    venv = VecNormalize(
        DummyVecEnv([DummySkillEnv]), norm_obs=True, norm_reward=False, clip_obs=clip
    )
    rng = np.random.default_rng(seed)
    venv.obs_rms.mean = np.array([2.5, 2.5, 0.0, 0.0, 0.0, 0.0]) + rng.normal(size=6) * 0.1
    venv.obs_rms.var = rng.uniform(0.2, 3.0, size=6)
    return venv


def assert_parity(model: Any, path: Path, obs: np.ndarray, venv: VecNormalize | None) -> np.ndarray:
    skill = skillweave.load_skill(path, scenario_hash="cafe")
    want, _ = model.predict(
        venv.normalize_obs(obs) if venv is not None else obs, deterministic=True
    )
    got = skill.evaluate(obs)
    err = float(np.abs(got - want).max())
    assert got.shape == want.shape == (len(obs), 2)
    print(f"max |rust - torch| = {err:.3g}")
    assert err <= TOL, f"max |rust - torch| = {err:.3g}"
    return got


def test_ppo_with_vecnormalize_parity(tmp_path: Path) -> None:
    venv = vec_normalize(0)
    model = PPO("MlpPolicy", venv, policy_kwargs={"net_arch": [40, 40]}, seed=3, device="cpu")
    # Larger output weights so that a share of the means leaves the box: the clip is exercised.
    with torch.no_grad():
        model.policy.action_net.weight.mul_(300.0)
    path = export_skill(
        model,
        tmp_path / "ppo.safetensors",
        goal="xi1",
        goal_xy=GOAL_XY,
        scenario_hash="cafe",
        vec_normalize=venv,
        training=TrainingInfo("PPO", steps=0, seed=3, success_rate=0.0, extra={"n_envs": 1}),
    )
    obs = random_observations(N_OBS, 1)
    obs[:100] *= 50.0  # far outside the statistics: the normalisation clip is exercised
    got = assert_parity(model, path, obs, venv)
    assert 0.01 < np.mean(np.abs(got) == 1.0) < 0.99
    meta = skillweave.load_skill(path).metadata
    assert meta["activation"] == "tanh"  # PPO's default activation_fn
    assert meta["action"]["kind"] == "clip"
    assert meta["layer_sizes"] == [6, 40, 40, 2]
    assert meta["observation"]["normalize"]["clip"] == 5.0
    np.testing.assert_array_equal(meta["observation"]["normalize"]["var"], venv.obs_rms.var)
    assert meta["training"] == {
        "algorithm": "PPO",
        "steps": 0,
        "seed": 3,
        "success_rate": 0.0,
        "n_envs": 1,
    }
    assert meta["observation"]["params"] == {"goal_x": 1.5, "goal_y": 2.5}


def test_sac_parity_with_asymmetric_box(tmp_path: Path) -> None:
    env = DummySkillEnv(low=(-0.5, -2.0), high=(1.0, 1.5))
    model = SAC("MlpPolicy", env, policy_kwargs={"net_arch": [40, 40]}, seed=4, device="cpu")
    with torch.no_grad():
        model.actor.mu.weight.mul_(10.0)  # reach the flat parts of tanh too
    path = export_skill(
        model, tmp_path / "sac.safetensors", goal="xi2", goal_xy=GOAL_XY, scenario_hash="cafe"
    )
    obs = random_observations(N_OBS, 2)
    got = assert_parity(model, path, obs, None)
    assert np.all(got >= [-0.5, -2.0]) and np.all(got <= [1.0, 1.5])
    meta = skillweave.load_skill(path).metadata
    assert (meta["activation"], meta["action"]["kind"]) == ("relu", "tanh_squash")
    assert meta["action"]["low"] == [-0.5, -2.0] and meta["action"]["high"] == [1.0, 1.5]
    assert "normalize" not in meta["observation"]
    assert meta["training"]["algorithm"] == "SAC" and meta["training"]["seed"] == 4


def test_sac_with_vecnormalize_and_relu_ppo(tmp_path: Path) -> None:
    venv = vec_normalize(5, clip=2.0)
    sac = SAC("MlpPolicy", venv, policy_kwargs={"net_arch": [40, 40]}, seed=6, device="cpu")
    p = export_skill(
        sac,
        tmp_path / "s.safetensors",
        goal="g",
        goal_xy=GOAL_XY,
        scenario_hash="cafe",
        vec_normalize=venv,
    )
    obs = random_observations(N_OBS, 3)
    assert_parity(sac, p, obs, venv)
    ppo = PPO(
        "MlpPolicy",
        DummySkillEnv(),
        policy_kwargs={"net_arch": [40, 40], "activation_fn": torch.nn.ReLU},
        seed=7,
        device="cpu",
    )
    p = export_skill(
        ppo, tmp_path / "p.safetensors", goal="g", goal_xy=GOAL_XY, scenario_hash="cafe"
    )
    assert_parity(ppo, p, obs, None)
    assert skillweave.load_skill(p).activation == "relu"
    # The SB3-style wrapper gives the same actions as the model.
    pol = SkillPolicy.load(p)
    want, _ = ppo.predict(obs[:50], deterministic=True)
    np.testing.assert_allclose(pol.predict(obs[:50])[0], want, rtol=0, atol=TOL)


def test_physical_inputs_follow_predict(tmp_path: Path) -> None:
    """skill_action(states) = predict(transform(states)) * (u1_max, u2_max)."""
    model = PPO(
        "MlpPolicy", DummySkillEnv(), policy_kwargs={"net_arch": [40, 40]}, seed=8, device="cpu"
    )
    path = export_skill(
        model, tmp_path / "p.safetensors", goal="g", goal_xy=GOAL_XY, scenario_hash="cafe"
    )
    rng = np.random.default_rng(9)
    states = np.column_stack(
        [rng.uniform(0, 5, 2000), rng.uniform(0, 5, 2000), rng.uniform(-np.pi, np.pi, 2000)]
    )
    x, y, th = states.T
    c, s = np.cos(th), np.sin(th)
    dx, dy = GOAL_XY[0] - x, GOAL_XY[1] - y
    obs = np.stack([x, y, c, s, c * dx + s * dy, -s * dx + c * dy], axis=1)
    want, _ = model.predict(obs, deterministic=True)
    u = skillweave.load_skill(path).skill_action(states, (0.22, 0.15))
    np.testing.assert_allclose(u, want * np.array([0.22, 0.15]), rtol=0, atol=TOL)


def test_unsupported_models_are_refused(tmp_path: Path) -> None:
    sde = PPO("MlpPolicy", DummySkillEnv(), use_sde=True, device="cpu")
    with pytest.raises(ExportError, match="gSDE"):
        export_skill(sde, tmp_path / "x.safetensors", goal="g", goal_xy=GOAL_XY, scenario_hash="h")
    elu = PPO(
        "MlpPolicy",
        DummySkillEnv(),
        policy_kwargs={"activation_fn": torch.nn.ELU},
        device="cpu",
    )
    with pytest.raises(ExportError, match="unsupported module ELU"):
        export_skill(elu, tmp_path / "x.safetensors", goal="g", goal_xy=GOAL_XY, scenario_hash="h")
