"""The native vector env and the SB3 adapter against the single env (the oracle).

With noise off, N robots stepped together must follow exactly the trajectories of N single envs
started in the same states under the same actions; finished episodes are reset in the same step
(``SAME_STEP``) with their last observation in ``infos["final_obs"]``.
"""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path
from types import ModuleType
from typing import Any

import gymnasium
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import envs
from envs.sb3 import ReachVecEnv, make_reach_vec_env
from envs.vector import UnicycleReachVectorEnv
from skillweave._core import ObservationTransform, Scenario


def free_starts(scenario: Scenario, n: int, seed: int, goal: str = "l1") -> np.ndarray:
    return scenario.sample_free(n, seed, exclude=[goal])


def make_vec(num_envs: int, **kwargs: Any) -> UnicycleReachVectorEnv:
    env = gymnasium.make_vec(
        envs.REACH_ID, num_envs=num_envs, vectorization_mode="vector_entry_point", **kwargs
    )
    assert isinstance(env, UnicycleReachVectorEnv)
    return env


def test_make_vec_builds_the_native_env_with_the_registered_limit() -> None:
    env = make_vec(8)
    assert env.num_envs == 8
    assert env.max_episode_steps == envs.REACH_MAX_EPISODE_STEPS
    assert env.metadata["autoreset_mode"] is AutoresetMode.SAME_STEP
    assert env.single_observation_space.shape == (6,)
    assert env.observation_space.shape == (8, 6)
    assert env.action_space.shape == (8, 2)
    obs, info = env.reset(seed=0)
    assert obs.shape == (8, 6) and obs in env.observation_space


def test_vector_env_matches_single_envs_without_noise() -> None:
    n, horizon = 6, 120
    vec = make_vec(n, noise=False, goal="l3")
    scenario: Scenario = vec.scenario
    starts = free_starts(scenario, n, 17, goal="l3")
    actions = np.random.default_rng(0).uniform(-1, 1, (horizon, n, 2)).astype(np.float32)
    # steer everyone roughly forward so some episodes end inside the horizon
    actions[:, :, 0] = np.abs(actions[:, :, 0])
    vec_obs, _ = vec.reset(seed=0, options={"state": starts})
    singles = [gymnasium.make(envs.REACH_ID, noise=False, goal="l3") for _ in range(n)]
    single_obs = np.array(
        [e.reset(seed=0, options={"state": s})[0] for e, s in zip(singles, starts, strict=True)]
    )
    np.testing.assert_array_equal(vec_obs, single_obs)
    alive = np.ones(n, dtype=bool)
    ended = 0
    for t in range(horizon):
        vec_obs, vec_rew, vec_term, vec_trunc, infos = vec.step(actions[t])
        for i in np.flatnonzero(alive):
            obs, rew, term, trunc, info = singles[i].step(actions[t, i])
            assert vec_rew[i] == pytest.approx(rew, abs=1e-12), (t, i)
            assert vec_term[i] == term and info["collided"] == infos["collided"][i], (t, i)
            if term:
                assert infos["_final_obs"][i]
                np.testing.assert_allclose(infos["final_obs"][i], obs, rtol=0, atol=1e-12)
                alive[i] = False
                ended += 1
            else:
                np.testing.assert_allclose(vec_obs[i], obs, rtol=0, atol=1e-12)
                assert not vec_trunc[i]
        if not alive.any():
            break
    assert ended > 0, "the test must exercise at least one termination"


def test_same_step_autoreset_semantics() -> None:
    n = 64
    vec = make_vec(n, max_episode_steps=7)
    scenario: Scenario = vec.scenario
    transform = ObservationTransform(scenario, "l1")
    vec.reset(seed=3)
    rng = np.random.default_rng(1)
    finished_any = False
    for _ in range(14):
        before = vec.core.elapsed.copy()
        obs, _, terminated, truncated, infos = vec.step(rng.uniform(-1, 1, (n, 2)))
        done = terminated | truncated
        # truncation exactly when the episode reaches max_episode_steps without terminating
        np.testing.assert_array_equal(truncated, (before + 1 >= 7) & ~terminated)
        assert not np.any(terminated & truncated)
        if done.any():
            finished_any = True
            np.testing.assert_array_equal(infos["_final_obs"], done)
            np.testing.assert_array_equal(infos["_final_info"], done)
            final = infos["final_info"]
            np.testing.assert_array_equal(
                final["collided"][done] | final["reached"][done], terminated[done]
            )
            # finished episodes restart: elapsed back to 0, obs is the new start's observation
            np.testing.assert_array_equal(vec.core.elapsed[done], 0)
            np.testing.assert_allclose(obs[done], transform(vec.states[done]), atol=1e-12)
            assert not np.allclose(infos["final_obs"][done], obs[done])
        else:
            assert "final_obs" not in infos
        np.testing.assert_array_equal(vec.core.elapsed[~done], before[~done] + 1)
        np.testing.assert_allclose(obs[~done], transform(vec.states[~done]), atol=1e-12)
    assert finished_any


def test_record_episode_statistics_sees_same_step_episodes() -> None:
    """Standing still without noise: every episode is truncated at the limit with return
    -limit * time_penalty (no progress), as Gymnasium's statistics wrapper must report."""
    from gymnasium.wrappers.vector import RecordEpisodeStatistics

    limit = 5
    env = RecordEpisodeStatistics(make_vec(16, noise=False, max_episode_steps=limit))
    env.reset(seed=0)
    for t in range(1, 2 * limit + 1):
        _, reward, terminated, truncated, infos = env.step(np.zeros((16, 2)))
        np.testing.assert_allclose(reward, -0.01)
        assert not terminated.any()
        np.testing.assert_array_equal(truncated, t % limit == 0)
        if t % limit == 0:
            np.testing.assert_array_equal(infos["episode"]["l"], limit)
            np.testing.assert_allclose(infos["episode"]["r"], -0.01 * limit, atol=1e-9)
        else:
            assert "episode" not in infos


def test_vector_seeding_is_reproducible() -> None:
    def run(seed: int) -> np.ndarray:
        vec = make_vec(16)
        obs, _ = vec.reset(seed=seed)
        actions = np.random.default_rng(9).uniform(-1, 1, (20, 16, 2))
        out = [obs]
        for a in actions:
            out.append(vec.step(a)[0])
        return np.array(out)

    np.testing.assert_array_equal(run(5), run(5))
    assert not np.allclose(run(5), run(6))


def test_vector_reset_options() -> None:
    vec = make_vec(10)
    scenario: Scenario = vec.scenario
    box = scenario.initial_sets["sec5"]
    vec.reset(seed=0, options={"init_set": "sec5"})
    assert np.all(vec.states >= box.lower) and np.all(vec.states <= box.upper)
    start = np.array([1.0, 1.0, 0.5])
    vec.reset(seed=0, options={"state": start})
    np.testing.assert_array_equal(vec.states, np.tile(start, (10, 1)))
    with pytest.raises(ValueError, match="bogus"):
        vec.reset(options={"bogus": 0})
    with pytest.raises(TypeError, match="seed"):
        vec.reset(seed=[1, 2])  # type: ignore[arg-type]


# ---------------------------------------------------------------------------------------------
# SB3 adapter


def test_sb3_adapter_matches_the_vector_env_and_reports_sb3_infos() -> None:
    n = 8
    vec = make_vec(n, noise=False, max_episode_steps=30)
    sb3 = ReachVecEnv(n, noise=False, max_episode_steps=30, seed=0)
    starts = free_starts(vec.scenario, n, 4)
    obs_v, _ = vec.reset(seed=0, options={"state": starts})
    sb3.seed(0)  # the same generator as the vector env's reset(seed=0): same autoreset starts
    sb3.set_options({"state": starts})
    obs_s = sb3.reset()
    np.testing.assert_array_equal(obs_v, obs_s)
    rng = np.random.default_rng(2)
    saw_truncation = False
    for _ in range(35):
        a = rng.uniform(-1, 1, (n, 2)).astype(np.float32)
        obs_v, rew_v, term_v, trunc_v, info_v = vec.step(a)
        obs_s, rew_s, done_s, infos = sb3.step(a)  # type: ignore[assignment]
        np.testing.assert_array_equal(obs_v, obs_s)
        np.testing.assert_allclose(rew_v, rew_s, rtol=1e-6)
        np.testing.assert_array_equal(done_s, term_v | trunc_v)
        assert len(infos) == n
        for i in range(n):
            if done_s[i]:
                np.testing.assert_array_equal(
                    infos[i]["terminal_observation"], info_v["final_obs"][i]
                )
                assert infos[i]["TimeLimit.truncated"] == bool(trunc_v[i])
                assert infos[i]["is_success"] == bool(info_v["reached"][i])
                saw_truncation |= bool(trunc_v[i])
            else:
                assert infos[i] == {}
    assert saw_truncation


def test_sb3_seed_applies_at_next_reset() -> None:
    sb3 = ReachVecEnv(4)

    def run() -> np.ndarray:
        out: list[Any] = [sb3.reset()]
        for _ in range(10):
            out.append(sb3.step(np.full((4, 2), 0.5, dtype=np.float32))[0])
        return np.array(out)

    sb3.seed(123)
    first = run()
    sb3.seed(123)
    np.testing.assert_array_equal(run(), first)
    sb3.seed(124)
    assert not np.allclose(run(), first)
    assert sb3.get_attr("render_mode") == [None] * 4
    box = sb3.scenario.initial_sets["sec5"]
    sb3.set_options({"init_set": "sec5"})
    sb3.reset()
    states = sb3.core.states
    assert np.all(states >= box.lower) and np.all(states <= box.upper)
    assert len(np.unique(states[:, 0])) == 4
    assert sb3.env_is_wrapped(gymnasium.Wrapper, indices=[0, 2]) == [False, False]


def test_sb3_ppo_trains_on_the_adapter() -> None:
    from stable_baselines3 import PPO
    from stable_baselines3.common.logger import Logger

    env = make_reach_vec_env(8, seed=0, goal="l3")
    model = PPO("MlpPolicy", env, n_steps=64, batch_size=128, n_epochs=2, seed=0, device="cpu")
    model.set_logger(Logger(folder=None, output_formats=[]))  # no /tmp/SB3-<time> folder
    model.learn(2000)
    assert model.num_timesteps >= 2000
    action, _ = model.predict(np.asarray(env.reset()), deterministic=True)
    assert action.shape == (8, 2)
    # VecMonitor reported finished episodes
    assert model.ep_info_buffer is not None and len(model.ep_info_buffer) > 0


# ---------------------------------------------------------------------------------------------
# the benchmark's NumPy baseline must do the same work as the core (a fair comparison)


def load_script(name: str) -> ModuleType:
    path = Path(__file__).resolve().parents[1] / "scripts" / f"{name}.py"
    spec = importlib.util.spec_from_file_location(f"_script_{name}", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_bench_numpy_baseline_matches_the_core() -> None:
    bench = load_script("bench_env")
    n = 512
    vec = make_vec(n, noise=False, max_episode_steps=1000)
    baseline = bench.NumpyReach(vec.scenario, "l1", n, 1000, seed=0)
    baseline.noise_bound = 0.0
    vec.reset(seed=0)
    baseline.states = vec.states.copy()
    baseline.dist = np.linalg.norm(baseline.states[:, :2] - baseline.goal_centroid, axis=1)
    rng = np.random.default_rng(3)
    compared = ended = 0
    for _ in range(30):
        actions = rng.uniform(-1.2, 1.2, (n, 2))
        obs_c, rew_c, term_c, trunc_c, _ = vec.step(actions)
        obs_b, rew_b, term_b, trunc_b = baseline.step(actions)
        np.testing.assert_array_equal(term_b, term_c)
        np.testing.assert_allclose(rew_b, rew_c, atol=1e-9)
        live = ~(term_c | trunc_c)
        np.testing.assert_allclose(obs_b[live], obs_c[live], atol=1e-9)
        compared += int(live.sum())
        ended += int((~live).sum())
        baseline.states[~live] = vec.states[~live]  # follow the core's restarts
        baseline.dist[~live] = np.linalg.norm(
            baseline.states[~live, :2] - baseline.goal_centroid, axis=1
        )
    assert compared > 0 and ended > 0


def test_bench_script_runs() -> None:
    out = subprocess.run(
        [sys.executable, "scripts/bench_env.py", "--robots", "64", "--seconds", "0.05"],
        cwd=Path(__file__).resolve().parents[1],
        capture_output=True,
        text=True,
        timeout=300,
        check=True,
    ).stdout
    for needle in ("CartPole-v1", "native vector env", "NumPy-vectorised", "aim >= 3x"):
        assert needle in out


@pytest.mark.parametrize("make", [UnicycleReachVectorEnv, ReachVecEnv])
def test_batched_envs_check_their_arguments(make: Any) -> None:
    """Both batched envs go through the shared set-up: the same checks, the same messages."""
    with pytest.raises(ValueError, match="num_envs must be at least 1, got 0"):
        make(0)
    with pytest.raises(ValueError, match="max_episode_steps must be at least 1, got 0"):
        make(2, max_episode_steps=0)
    with pytest.raises(ValueError, match="init_set 'nowhere' is not an initial set"):
        make(2, init_set="nowhere")


def test_batched_envs_start_alike_from_an_initial_set() -> None:
    """With the same generator state both batched envs draw the same initial-set sample."""
    vec = UnicycleReachVectorEnv(8, noise=False)
    sb3 = ReachVecEnv(8, noise=False)
    obs_vec, _ = vec.reset(seed=5, options={"init_set": "sec5"})
    sb3.seed(5)
    sb3.set_options({"init_set": "sec5"})
    obs_sb3 = sb3.reset()
    box = vec.scenario.initial_sets["sec5"]
    assert np.all((vec.states >= box.lower) & (vec.states <= box.upper))
    # Same seed, same protocol (one draw for the core, one for the sample): same starts.
    np.testing.assert_array_equal(obs_vec, obs_sb3)


def test_task_env_has_a_vector_entry_point() -> None:
    """``make_vec("skillweave/UnicycleTask-v0", ...)``: N task envs batched with the single env's
    semantics (sub-env i seeded with s + i), truncation after ``max_episode_steps`` and the reach
    env's ``SAME_STEP`` autoreset."""
    from envs.task_vector import UnicycleTaskVectorEnv

    vec = gymnasium.make_vec(
        envs.TASK_ID,
        num_envs=3,
        vectorization_mode="vector_entry_point",
        task="sec5",
        max_episode_steps=4,
    )
    assert isinstance(vec, UnicycleTaskVectorEnv) and vec.num_envs == 3
    obs, info = vec.reset(seed=7)
    assert obs.shape == (3, 4) and list(info["dfa_state"]) == [0, 0, 0]
    single = gymnasium.make(envs.TASK_ID, task="sec5")
    for i in range(3):
        one, _ = single.reset(seed=7 + i)
        np.testing.assert_array_equal(obs[i], one)
    action = np.zeros((3, 2))
    action[:, 0] = 1.0
    for _ in range(3):
        obs, reward, terminated, truncated, info = vec.step(action)
        assert not truncated.any()
        expected, *_ = single.step(action[2])
    np.testing.assert_allclose(obs[2], expected)
    obs, reward, terminated, truncated, info = vec.step(action)
    assert truncated.all() and "final_obs" in info  # SAME_STEP: reset within this step
    assert not np.allclose(obs, np.stack(info["final_obs"]))
    vec.close()
    with pytest.raises(ValueError, match="num_envs"):
        gymnasium.make_vec(envs.TASK_ID, num_envs=0, vectorization_mode="vector_entry_point")
