"""Benchmark: one forward pass of many states through a 2x40 ReLU skill, Rust core vs torch.

Builds an (untrained) SB3 PPO policy with ReLU 2x40 layers, exports it, and times in the same run:

- Rust ``Skill.evaluate`` (float64, rayon over row blocks, normalisation + MLP + clip);
- torch float32 on the same actor modules (``policy_net`` + ``action_net`` + clamp), no autograd;
- torch float64 on a copy of those modules;
- SB3 ``model.predict(obs, deterministic=True)`` (what a Python rollout would call).

Prints the median of ``--repeats`` runs and the ratios torch / Rust. Example::

    .venv/bin/python scripts/bench_policy.py --states 600000
"""

from __future__ import annotations

import argparse
import copy
import os
import statistics
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch
from gymnasium import spaces
from stable_baselines3 import PPO

import skillweave
from agents.export import export_skill


class _Spaces(gym.Env[np.ndarray, np.ndarray]):
    observation_space = spaces.Box(-np.inf, np.inf, (6,), np.float32)
    action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)


def _median_time(fn: Callable[[], object], repeats: int) -> float:
    fn()  # warm-up
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--states", type=int, default=600_000)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--threads", type=int, default=0, help="torch threads (0: torch default)")
    args = ap.parse_args()
    if args.threads:
        torch.set_num_threads(args.threads)

    model = PPO(
        "MlpPolicy",
        _Spaces(),
        policy_kwargs={"net_arch": [40, 40], "activation_fn": torch.nn.ReLU},
        seed=0,
        device="cpu",
    )
    with tempfile.TemporaryDirectory() as tmp:
        path = export_skill(
            model, Path(tmp) / "bench.safetensors", goal="g", goal_xy=(1.0, 1.0), scenario_hash="-"
        )
        skill = skillweave.load_skill(path)

    rng = np.random.default_rng(0)
    obs = rng.normal(size=(args.states, 6)) * 2.0
    obs32 = torch.as_tensor(obs, dtype=torch.float32)
    obs64 = torch.as_tensor(obs, dtype=torch.float64)
    net32 = torch.nn.Sequential(model.policy.mlp_extractor.policy_net, model.policy.action_net)
    net64 = copy.deepcopy(net32).double()

    def torch_forward(net: torch.nn.Module, x: torch.Tensor) -> torch.Tensor:
        with torch.no_grad():
            return net(x).clamp(-1.0, 1.0)

    rust_s = _median_time(lambda: skill.evaluate(obs), args.repeats)
    t32_s = _median_time(lambda: torch_forward(net32, obs32), args.repeats)
    t64_s = _median_time(lambda: torch_forward(net64, obs64), args.repeats)
    sb3_s = _median_time(lambda: model.predict(obs, deterministic=True), max(1, args.repeats // 2))

    err = float(np.abs(skill.evaluate(obs) - torch_forward(net32, obs32).numpy()).max())
    print(f"states: {args.states:,}  layers: {skill.layer_sizes}  activation: {skill.activation}")
    print(f"cpu cores: {os.cpu_count()}  torch threads: {torch.get_num_threads()}")
    rate = args.states / rust_s / 1e6
    print(f"rust evaluate (f64):   {rust_s * 1e3:9.1f} ms  ({rate:.2f} M states/s)")
    print(f"torch forward (f32):   {t32_s * 1e3:9.1f} ms  ratio torch/rust = {t32_s / rust_s:.2f}")
    print(f"torch forward (f64):   {t64_s * 1e3:9.1f} ms  ratio torch/rust = {t64_s / rust_s:.2f}")
    print(f"sb3 predict (f32):     {sb3_s * 1e3:9.1f} ms  ratio sb3/rust   = {sb3_s / rust_s:.2f}")
    print(f"max |rust - torch f32| = {err:.2e}")


if __name__ == "__main__":
    main()
