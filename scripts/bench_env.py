"""Benchmark of the simulator, printed from ONE run.

1. Steps/s of one ``skillweave/UnicycleReach-v0`` through ``gymnasium.make`` beside Gymnasium's
   pure-Python ``CartPole-v1`` (same wrappers, actions drawn before timing).
2. Robot-steps/s of the native vector env (``gymnasium.make_vec`` with the vector entry point)
   with 1,024 robots beside a NumPy-vectorised implementation of the same work per step: the
   exact-discretised unicycle with input clipping and bounded noise, collision against the
   obstacles inflated by the robot radius and against the workspace, the goal test (shrunk by the
   radius), the region labels, the goal-relative observation, the shaped reward and same-step
   autoreset.

Aims (from the issue): single env no slower than CartPole-v1; batch at least 10 M robot-steps/s and
at least 3x NumPy. Each aim is printed as MET or MISSED.

Usage: ``python scripts/bench_env.py [--robots 1024] [--seconds 2.0]``
"""

from __future__ import annotations

import argparse
import os
import platform
import time
from collections.abc import Callable
from typing import Any, cast

import gymnasium
import numpy as np
import numpy.typing as npt

import envs
from envs.vector import UnicycleReachVectorEnv
from skillweave._core import Scenario
from skillweave._types import F64


def timed_rate(step_once: Callable[[], None], seconds: float, batch: int) -> float:
    """Calls ``step_once`` in batches until ``seconds`` have passed; returns calls per second."""
    count = 0
    start = time.perf_counter()
    while True:
        for _ in range(batch):
            step_once()
        count += batch
        elapsed = time.perf_counter() - start
        if elapsed >= seconds:
            return count / elapsed


def interleaved_rates(
    contenders: dict[str, tuple[Callable[[], None], int]], seconds: float, rounds: int
) -> dict[str, tuple[float, float]]:
    """(best, median) calls/s of each contender, timed in alternating rounds of
    ``seconds / rounds`` each, so that load from other processes hits all of them alike."""
    for step_once, batch in contenders.values():  # warm-up
        for _ in range(batch):
            step_once()
    samples: dict[str, list[float]] = {name: [] for name in contenders}
    for _ in range(rounds):
        for name, (step_once, batch) in contenders.items():
            samples[name].append(timed_rate(step_once, seconds / rounds, batch))
    return {name: (max(r), float(np.median(r))) for name, r in samples.items()}


def single_env_stepper(env_id: str, **kwargs: Any) -> Callable[[], None]:
    """One ``step`` of an env made with ``gymnasium.make`` (resetting when an episode ends),
    with actions drawn beforehand."""
    env = gymnasium.make(env_id, **kwargs)
    env.reset(seed=0)
    env.action_space.seed(0)
    actions = [env.action_space.sample() for _ in range(4096)]
    index = 0

    def step_once() -> None:
        nonlocal index
        _, _, terminated, truncated, _ = env.step(actions[index])
        index = (index + 1) % len(actions)
        if terminated or truncated:
            env.reset()

    return step_once


class NumpyReach:
    """The reach env's per-step work for N robots, vectorised with NumPy (the baseline)."""

    def __init__(self, scenario: Scenario, goal: str, num: int, max_steps: int, seed: int) -> None:
        robot = scenario.robot
        self.u_max = np.array([robot.u1_max, robot.u2_max])
        self.tau = robot.tau
        self.noise_bound = robot.noise_bound
        self.radius = robot.radius
        self.bounds = scenario.bounds
        self.outside_is_collision = scenario.outside_is_collision
        self.max_steps = max_steps
        self.rng = np.random.default_rng(seed)
        self.polygons = [np.asarray(r.vertices, dtype=np.float64) for r in scenario.regions]
        self.obstacles = [i for i, r in enumerate(scenario.regions) if r.kind == "obstacle"]
        self.goal = scenario.region_names.index(goal)
        self.goal_centroid = np.array(scenario.region(goal).centroid)
        self.states = self._sample(num)
        self.elapsed = np.zeros(num, dtype=np.int64)
        self.dist = np.linalg.norm(self.states[:, :2] - self.goal_centroid, axis=1)

    def _sample(self, n: int) -> F64:
        xmin, xmax, ymin, ymax = self.bounds
        return np.column_stack(
            [
                self.rng.uniform(xmin, xmax, n),
                self.rng.uniform(ymin, ymax, n),
                self.rng.uniform(-np.pi, np.pi, n),
            ]
        )

    @staticmethod
    def signed_distance(points: F64, vertices: F64) -> F64:
        """Signed Euclidean distance of (N, 2) points to a CCW convex polygon (negative inside)."""
        edges = np.roll(vertices, -1, axis=0) - vertices  # (K, 2)
        rel = points[:, None, :] - vertices[None, :, :]  # (N, K, 2)
        t = np.clip((rel * edges).sum(-1) / (edges * edges).sum(-1), 0.0, 1.0)
        nearest = rel - t[..., None] * edges
        dist = np.sqrt((nearest * nearest).sum(-1)).min(axis=1)
        outward = edges[:, 1] * rel[..., 0] - edges[:, 0] * rel[..., 1]  # > 0 right of the edge
        inside = np.all(outward <= 0.0, axis=1)
        return np.where(inside, -dist, dist)

    def step(self, actions: F64) -> tuple[F64, F64, npt.NDArray[np.bool_], npt.NDArray[np.bool_]]:
        u = np.clip(actions, -1.0, 1.0) * self.u_max
        half = 0.5 * u[:, 1] * self.tau
        length = u[:, 0] * self.tau * np.sinc(half / np.pi)  # np.sinc(x) = sin(pi x)/(pi x)
        heading = self.states[:, 2] + half
        noise = self.rng.uniform(-self.noise_bound, self.noise_bound, self.states.shape)
        self.states[:, 0] += length * np.cos(heading) + noise[:, 0]
        self.states[:, 1] += length * np.sin(heading) + noise[:, 1]
        self.states[:, 2] += self.tau * u[:, 1] + noise[:, 2]
        pos = self.states[:, :2]
        sd = np.column_stack([self.signed_distance(pos, poly) for poly in self.polygons])
        labels = sd <= 0.0
        collided = np.any(sd[:, self.obstacles] < self.radius, axis=1)
        if self.outside_is_collision:
            xmin, xmax, ymin, ymax = self.bounds
            r = self.radius
            collided |= (pos[:, 0] < xmin + r) | (pos[:, 0] > xmax - r)
            collided |= (pos[:, 1] < ymin + r) | (pos[:, 1] > ymax - r)
        reached = (sd[:, self.goal] <= -self.radius) & labels[:, self.goal]
        rel = self.goal_centroid - pos
        dist = np.hypot(rel[:, 0], rel[:, 1])
        reward = 10.0 * (self.dist - dist) - 0.01 + 10.0 * reached - 10.0 * collided
        self.dist = dist
        self.elapsed += 1
        terminated = reached | collided
        truncated = (self.elapsed >= self.max_steps) & ~terminated
        done = terminated | truncated
        if done.any():
            self.states[done] = self._sample(int(done.sum()))
            self.elapsed[done] = 0
            self.dist[done] = np.linalg.norm(self.states[done, :2] - self.goal_centroid, axis=1)
            rel = self.goal_centroid - self.states[:, :2]
        c, s = np.cos(self.states[:, 2]), np.sin(self.states[:, 2])
        obs = np.column_stack(
            [
                self.states[:, :2],
                c,
                s,
                c * rel[:, 0] + s * rel[:, 1],
                -s * rel[:, 0] + c * rel[:, 1],
            ]
        )
        return obs, reward, terminated, truncated


def batch_steppers(robots: int) -> tuple[Callable[[], None], Callable[[], None]]:
    """One step of the native vector env and one of the NumPy baseline, both of ``robots``."""
    vec = gymnasium.make_vec(
        envs.REACH_ID, num_envs=robots, vectorization_mode="vector_entry_point"
    )
    vec.reset(seed=0)
    actions = np.random.default_rng(0).uniform(-1.0, 1.0, (64, robots, 2))
    scenario = cast(UnicycleReachVectorEnv, vec.unwrapped).scenario
    baseline = NumpyReach(scenario, "l1", robots, envs.REACH_MAX_EPISODE_STEPS, seed=0)
    index = 0

    def native_step() -> None:
        nonlocal index
        vec.step(actions[index])
        index = (index + 1) % len(actions)

    def numpy_step() -> None:
        nonlocal index
        baseline.step(actions[index])
        index = (index + 1) % len(actions)

    return native_step, numpy_step


def verdict(ok: bool) -> str:
    return "MET" if ok else "MISSED"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", type=int, default=1024, help="robots in the batch (1024)")
    parser.add_argument("--seconds", type=float, default=4.0, help="time per contender (4.0)")
    parser.add_argument("--rounds", type=int, default=8, help="alternating rounds (8)")
    args = parser.parse_args()

    cores = os.cpu_count()
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(
        f"machine: {platform.machine()}, {cores} logical CPUs, load {load:.2f}, "
        f"python {platform.python_version()}, numpy {np.__version__}, "
        f"gymnasium {gymnasium.__version__}"
    )
    print(f"rates: best (median) of {args.rounds} alternating rounds, {args.seconds:g} s each")
    single = interleaved_rates(
        {
            envs.REACH_ID: (single_env_stepper(envs.REACH_ID), 256),
            "CartPole-v1": (single_env_stepper("CartPole-v1"), 256),
        },
        args.seconds,
        args.rounds,
    )
    (ours, ours_med), (cart, cart_med) = single[envs.REACH_ID], single["CartPole-v1"]
    print(f"single env  {envs.REACH_ID} : {ours:10,.0f} ({ours_med:,.0f}) steps/s")
    print(f"single env  CartPole-v1                 : {cart:10,.0f} ({cart_med:,.0f}) steps/s")
    print(f"  ratio {ours / cart:.2f}x CartPole-v1   aim >= 1x: {verdict(ours >= cart)}")

    native_step, numpy_step = batch_steppers(args.robots)
    batch = interleaved_rates(
        {"native": (native_step, 32), "numpy": (numpy_step, 4)}, args.seconds, args.rounds
    )
    native, native_med = (r * args.robots for r in batch["native"])
    numpy_rate, numpy_med = (r * args.robots for r in batch["numpy"])
    print(
        f"batch {args.robots} robots  native vector env  : "
        f"{native:12,.0f} ({native_med:,.0f}) robot-steps/s"
    )
    print(
        f"batch {args.robots} robots  NumPy-vectorised   : "
        f"{numpy_rate:12,.0f} ({numpy_med:,.0f}) robot-steps/s"
    )
    print(
        f"  ratio {native / numpy_rate:.2f}x NumPy   aim >= 3x: {verdict(native >= 3 * numpy_rate)}"
    )
    print(f"  aim >= 10,000,000 robot-steps/s: {verdict(native >= 1e7)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
