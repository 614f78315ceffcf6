"""Training smoke test: a tiny-budget PPO run trains, saves, exports, loads in Rust and passes
both parity checks; plus the pieces of the training command (targets, reward terms, manifest,
CLI) and the evaluation rollouts against closed forms."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import skillweave
from agents.clearance import ClearanceField
from agents.evaluate import rollout, success_report, with_radius
from agents.manifest import read_manifest, write_manifest
from agents.parity import action_parity, closed_loop_parity, load_trained
from agents.starts import FailureStarts, NearStarts, StartMix
from agents.train import (
    LinearDecay,
    RewardSpec,
    ShapedCore,
    TrainConfig,
    main,
    make_env,
    skill_targets,
    train_skill,
)
from skillweave._core import ReachCore, RewardConfig, Scenario

PARITY_TOL = 1e-5
LOOP_TOL = 1e-6


@pytest.fixture(scope="module")
def paper() -> Scenario:
    return Scenario.builtin("paper")


@pytest.fixture(scope="module")
def tiny(tmp_path_factory: pytest.TempPathFactory, paper: Scenario) -> Path:
    """A 4,096-step PPO run for l3 (16 robots x 128 steps x 2 rollouts)."""
    out = tmp_path_factory.mktemp("tiny")
    config = TrainConfig(steps=4096, n_envs=16, eval_states=200, seed=7)
    res = train_skill(paper, "l3", out, config, progress_bar=False)
    assert res.skill_path.exists() and res.model_path.exists()
    assert (out / "l3.vecnormalize.pkl").exists()
    return out


def test_tiny_training_exports_a_valid_skill_with_its_summary(tiny: Path, paper: Scenario) -> None:
    skill = skillweave.load_skill(tiny / "l3.safetensors", paper.hash)
    meta = skill.metadata
    assert skill.goal == "l3" and skill.layer_sizes == [6, 40, 40, 2]
    assert skill.activation == "relu" and skill.action_kind == "clip"
    t = meta["training"]
    assert t["algorithm"] == "PPO" and t["seed"] == 7 and t["steps"] == 4096
    assert 0.0 <= t["success_rate"] <= 1.0 and t["wall_time_s"] > 0
    assert t["evaluation"]["test_states"] == 200
    assert t["config"]["reward"]["terminate_on_goal"] is False
    assert meta["observation"]["params"] == dict(
        zip(("goal_x", "goal_y"), paper.region("l3").centroid, strict=True)
    )
    assert "normalize" in meta["observation"]
    # The stored success rate is the evaluation's (same test set, same noise seed).
    again = success_report(skill, paper, 200, 200)
    assert again.success_rate == t["success_rate"]


def test_tiny_training_parity(tiny: Path, paper: Scenario) -> None:
    skill = skillweave.load_skill(tiny / "l3.safetensors", paper.hash)
    trained = load_trained(tiny / "l3.zip", paper, "l3")
    err = action_parity(trained, skill, paper, 10_000, seed=1)
    print(f"max |rust - torch| = {err:.3g}")
    assert err <= PARITY_TOL
    for start in ([4.0, 4.0, 0.3], [0.5, 2.5, -2.0]):
        loop = closed_loop_parity(trained, skill, paper, start, steps=200)
        assert loop.steps >= 1
        assert loop.max_diff <= LOOP_TOL, loop.max_diff


def test_training_is_reproducible(tmp_path: Path, paper: Scenario) -> None:
    config = TrainConfig(steps=2048, n_envs=16, eval_states=50, seed=3)
    a = train_skill(paper, "l2", tmp_path / "a", config, progress_bar=False)
    b = train_skill(paper, "l2", tmp_path / "b", config, progress_bar=False)
    c = train_skill(paper, "l2", tmp_path / "c", replace(config, seed=4), progress_bar=False)
    obs = np.random.default_rng(0).normal(size=(100, 6))
    ea, eb, ec = (skillweave.load_skill(r.skill_path).evaluate(obs) for r in (a, b, c))
    np.testing.assert_array_equal(ea, eb)
    assert np.abs(ea - ec).max() > 1e-4


def test_training_leaves_no_logger_folders(
    tmp_path: Path, paper: Scenario, monkeypatch: pytest.MonkeyPatch
) -> None:
    import tempfile

    scratch = tmp_path / "tmp"
    scratch.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(scratch))
    config = TrainConfig(steps=2048, n_envs=16, eval_states=20, seed=3)
    res = train_skill(paper, "l2", tmp_path / "out", config, progress_bar=False)
    assert res.skill_path.exists()
    assert list(scratch.iterdir()) == [], "SB3's default logger folder was created"


def test_targets_are_the_task_targets(paper: Scenario) -> None:
    assert skill_targets(paper) == ["l1", "l2", "l3"]
    source = Path(__file__).resolve().parents[1] / "rust_core" / "scenarios" / "paper.toml"
    text = source.read_text().split("[tasks.sec5]")[0]
    text += '[tasks.t]\nformula = "F l2 & !l4 U l2"\ninit = "sec5"\n'
    one = Scenario.from_toml(text)
    assert skill_targets(one) == ["l2"]


def test_shaped_reward_terms(paper: Scenario) -> None:
    """Inside the goal the adapter subtracts centre * d + speed * |a1| (closed form)."""
    reward = RewardConfig(stay_bonus=1.0, reach_bonus=0.0, terminate_on_goal=False)
    raw = ReachCore(paper, "l3", 2, noise=False, reward=reward)
    shaped = ShapedCore(ReachCore(paper, "l3", 2, noise=False, reward=reward), 2.0, 0.5)
    cx, cy = paper.region("l3").centroid
    starts = np.array([[cx + 0.1, cy, 0.0], [4.0, 4.0, 0.0]])  # inside / far outside
    raw.reset(starts)
    shaped.reset(starts)
    actions = np.array([[0.5, 0.0], [0.5, 0.0]])
    r0 = raw.step(actions)[1]
    r1 = shaped.step(actions)[1]
    d = 0.1 + 0.5 * 0.22  # moved straight along +x by a1 * u1_max
    np.testing.assert_allclose(r1 - r0, [-(2.0 * d + 0.5 * 0.5), 0.0], atol=1e-12)
    env = make_env(paper, "l1", TrainConfig(n_envs=4), seed=0)
    assert isinstance(env.core, ShapedCore) and env.num_envs == 4


def constant_skill(
    paper: Scenario, a1: float, a2: float, goal: str, path: Path
) -> skillweave.Skill:
    """An exported skill whose action is always ``(a1, a2)`` (zero weights, the action as bias)."""
    from agents.export import write_skill

    meta = {
        "format_version": 1,
        "activation": "relu",
        "layer_sizes": [6, 1, 2],
        "observation": {
            "id": "goal_relative_v1",
            "dim": 6,
            "params": dict(zip(("goal_x", "goal_y"), paper.region(goal).centroid, strict=True)),
        },
        "action": {"kind": "clip", "low": [-1.0, -1.0], "high": [1.0, 1.0]},
        "goal": goal,
        "scenario_hash": paper.hash,
        "training": {"algorithm": "none", "steps": 0, "seed": 0},
    }
    w = [np.zeros((1, 6)), np.zeros((2, 1))]
    b = [np.zeros(1), np.array([a1, a2])]
    return skillweave.load_skill(write_skill(path, w, b, meta))


def test_rollout_matches_closed_form_and_counts_collisions(paper: Scenario, tmp_path: Path) -> None:
    """A constant-action skill: straight driving (closed form), collision frozen, success."""
    # Facing +y below l3 (x in [2.2, 3.0], y in [1.4, 2.2], shrunk: y >= 1.5): full speed.
    fwd = constant_skill(paper, 1.0, 0.0, "l3", tmp_path / "fwd.safetensors")
    starts = np.array([[2.6, 0.95, np.pi / 2], [4.5, 4.5, 0.0]])  # reaches / hits x = 4.9 wall
    r = rollout(fwd, paper, starts, 10, noise=False)
    np.testing.assert_allclose(r.states[:, 0, 1], 0.95 + 0.22 * np.arange(11), atol=1e-12)
    assert r.first_reach[0] == 3  # 0.95 + 3 * 0.22 = 1.61 >= 1.5, 1.39 < 1.5 at step 2
    assert r.collided_at[1] == 2  # x: 4.72, 4.94 > 4.9 (workspace shrunk by 0.1)
    np.testing.assert_allclose(r.states[2:, 1, 0], 4.94, atol=1e-12)
    assert r.success.tolist() == [True, False]


def test_with_radius_shrinks_by_the_margin(paper: Scenario) -> None:
    wide = with_radius(paper, 0.13)
    assert wide.robot.radius == 0.13 and paper.robot.radius == 0.1
    col = paper.region_names.index("l3")
    pts = np.array([[2.32, 1.8], [2.34, 1.8]])  # l3's left side x = 2.2: +0.12, +0.14
    assert paper.label_matrix(pts, rule="reach")[:, col].tolist() == [True, True]
    assert wide.label_matrix(pts, rule="reach")[:, col].tolist() == [False, True]


def test_manifest_round_trip(tmp_path: Path) -> None:
    write_manifest(
        tmp_path,
        scenario="paper",
        scenario_hash="abc",
        command='python -m agents.train --out "x y"',
        skills={"reach_l1": ("l1", "l1.safetensors")},
    )
    m = read_manifest(tmp_path)
    assert (m.scenario, m.scenario_hash) == ("paper", "abc")
    assert m.command == 'python -m agents.train --out "x y"'
    assert m.by_goal("l1").path == (tmp_path / "l1.safetensors").resolve()
    with pytest.raises(KeyError, match="l2"):
        m.by_goal("l2")
    (tmp_path / "skills.toml").write_text('[skills.a]\npath = "a"\ngoal = "l1"\n')
    with pytest.raises(ValueError, match="scenario"):
        read_manifest(tmp_path)


def test_cli_trains_the_requested_skills(tmp_path: Path, paper: Scenario) -> None:
    out = tmp_path / "cli"
    argv = ["--out", str(out), "--skills", "l2", "--steps", "1024", "--n-envs", "8"]
    assert main([*argv, "--eval-states", "20", "--no-progress", "--net", "16,16"]) == 0
    m = read_manifest(out)
    assert list(m.skills) == ["reach_l2"] and m.scenario_hash == paper.hash
    assert "--skills l2" in m.command
    assert skillweave.load_skill(m.by_goal("l2").path).layer_sizes == [6, 16, 16, 2]
    with pytest.raises(SystemExit):
        main(["--out", str(out), "--net", "0,4"])


def test_tiny_sac_training_parity(tmp_path: Path, paper: Scenario) -> None:
    """SAC (tanh-squashed actor) through the same command path: export, load, both parities."""
    config = TrainConfig(algo="sac", steps=1024, n_envs=8, eval_states=50, seed=2)
    config = replace(config, sac={**config.sac, "learning_starts": 256, "buffer_size": 4096})
    res = train_skill(paper, "l1", tmp_path, config, progress_bar=False)
    skill = skillweave.load_skill(res.skill_path, paper.hash)
    assert skill.action_kind == "tanh_squash" and skill.metadata["training"]["algorithm"] == "SAC"
    trained = load_trained(res.model_path, paper, "l1")
    assert action_parity(trained, skill, paper, 10_000, seed=2) <= PARITY_TOL
    loop = closed_loop_parity(trained, skill, paper, [4.0, 1.0, 2.0], steps=200)
    assert loop.max_diff <= LOOP_TOL


def test_two_phase_training_counts_both_phases(tmp_path: Path, paper: Scenario) -> None:
    config = TrainConfig(steps=4096, warmup_steps=2048, n_envs=16, eval_states=50, seed=5)
    res = train_skill(paper, "l2", tmp_path, config, progress_bar=False)
    t = skillweave.load_skill(res.skill_path, paper.hash).metadata["training"]
    assert t["steps"] == 4096 == res.steps
    assert t["config"]["warmup_steps"] == 2048
    assert t["config"]["warmup_reward"]["terminate_on_goal"] is True
    trained = load_trained(res.model_path, paper, "l2")
    assert (
        action_parity(trained, skill=skillweave.load_skill(res.skill_path), scenario=paper) <= 1e-5
    )


def _clearance(scenario: Scenario, xy: np.ndarray) -> np.ndarray:
    """Oracle: distance from each position to the nearest obstacle or wall, less the radius."""
    r = scenario.robot.radius
    x0, x1, y0, y1 = scenario.bounds
    walls = np.min(np.column_stack([xy[:, 0] - x0, x1 - xy[:, 0], xy[:, 1] - y0, y1 - xy[:, 1]]), 1)
    obst = [g for g in scenario.regions if g.kind == "obstacle"]
    sd = np.array([[g.signed_distance(float(x), float(y)) for g in obst] for x, y in xy])
    return np.minimum(walls, sd.min(axis=1)) - r


def test_near_starts_lie_in_the_band(paper: Scenario) -> None:
    """Every pool state is free, outside the goal, and within the margin of an obstacle or wall;
    the pool covers both the walls and each obstacle, and a seed reproduces it."""
    pool = NearStarts(paper, "l2", 0.3, seed=1, size=2000)
    assert len(pool) == 2000
    c = _clearance(paper, pool.states[:, :2])
    assert c.min() > 0.0 and c.max() <= 0.3 + 1e-9
    col = paper.region_names.index("l2")
    assert not paper.label_matrix(np.ascontiguousarray(pool.states[:, :2]), "reach")[:, col].any()
    for name in ("l4", "l5", "l6"):  # each obstacle has pool states beside it
        g = paper.region(name)
        sd = np.array([g.signed_distance(float(x), float(y)) for x, y in pool.states[:, :2]])
        assert (sd <= 0.1 + 0.3).sum() > 20, name
    assert np.array_equal(pool.states, NearStarts(paper, "l2", 0.3, seed=1, size=2000).states)
    # Uniform starts lie in the band much less often than pool starts (always).
    uniform = paper.sample_free(4000, 9, exclude=["l2"])
    assert 0.1 < (_clearance(paper, uniform[:, :2]) <= 0.3).mean() < 0.9
    with pytest.raises(ValueError, match="margin"):
        NearStarts(paper, "l2", 0.0, seed=1)


def test_start_mix_restarts_from_the_pool(paper: Scenario) -> None:
    """fraction 1: every reset and every restarted episode starts in the pool (its first
    observation returned); fraction 0: the core's uniform starts, as without the wrapper."""
    pool = NearStarts(paper, "l3", 0.3, seed=2, size=500)
    members = {tuple(s) for s in pool.states}
    n = 32
    core = StartMix(ReachCore(paper, "l3", n, seed=5, max_steps=3), pool, 1.0, seed=0)
    obs = core.reset()
    assert all(tuple(s) in members for s in core.states)
    np.testing.assert_array_equal(obs, core.transform(core.states))
    for _ in range(3):  # every episode is truncated at the third step and restarted
        obs, *_ = core.step(np.zeros((n, 2)))
    assert all(tuple(s) in members for s in core.states) and (core.elapsed == 0).all()
    np.testing.assert_array_equal(obs, core.transform(core.states))
    plain = ReachCore(paper, "l3", n, seed=5, max_steps=3)
    none = StartMix(ReachCore(paper, "l3", n, seed=5, max_steps=3), pool, 0.0, seed=0)
    np.testing.assert_array_equal(plain.reset(), none.reset())
    for _ in range(3):
        np.testing.assert_array_equal(
            plain.step(np.zeros((n, 2)))[0], none.step(np.zeros((n, 2)))[0]
        )
    half = StartMix(ReachCore(paper, "l3", 2000, seed=5), pool, 0.5, seed=0)
    half.reset()
    share = np.mean([tuple(s) in members for s in half.states])
    assert 0.45 < share < 0.55


def training_metadata(out: Path, goal: str) -> dict[str, Any]:
    """The ``training`` metadata of the skill for ``goal`` that a run wrote into ``out``."""
    return skillweave.load_skill(read_manifest(out).by_goal(goal).path).metadata["training"]


def test_cli_near_starts_and_collision_penalty_are_recorded(tmp_path: Path) -> None:
    out = tmp_path / "near"
    argv = ["--out", str(out), "--skills", "l1", "--steps", "1024", "--n-envs", "8"]
    extra = ["--near-fraction", "0.4", "--near-margin", "0.25", "--collision-penalty", "20"]
    assert main([*argv, *extra, "--eval-states", "20", "--no-progress"]) == 0
    t = training_metadata(out, "l1")
    cfg = t["config"]
    assert (cfg["near_fraction"], cfg["near_margin"]) == (0.4, 0.25)
    assert cfg["reward"]["collision_penalty"] == 20 == cfg["warmup_reward"]["collision_penalty"]
    env = make_env(Scenario.builtin("paper"), "l1", TrainConfig(n_envs=4, near_fraction=0.5), 0)
    assert isinstance(env.core, ShapedCore)
    with pytest.raises(SystemExit):
        main([*argv, "--near-fraction", "1.5"])


def test_clearance_field_matches_the_exact_clearance(paper: Scenario) -> None:
    """The grid field equals the exact clearance at its nodes and is within the bilinear error
    (h / 2 for a 1-Lipschitz function) between them; the potential is the closed form."""
    field = ClearanceField(paper)
    nodes = field.grid.points()[::97]
    np.testing.assert_allclose(field(nodes), _clearance(paper, nodes), atol=1e-9)
    xy = np.random.default_rng(3).uniform(0.0, 5.0, size=(3000, 2))
    exact = _clearance(paper, xy)
    assert np.abs(field(xy) - exact).max() <= 0.5 * field.grid.h
    phi = field.potential(xy, 20.0, 0.25)
    np.testing.assert_allclose(phi, -20.0 * np.maximum(0.0, 0.25 - field(xy)), atol=1e-12)
    assert (phi[exact > 0.25 + field.grid.h] == 0.0).all() and phi.min() < -5.0


def test_clearance_shaping_is_potential_based(paper: Scenario) -> None:
    """The shaped reward minus the unshaped one is gamma * Phi(x') - Phi(x) at every step, so its
    discounted sum over an episode telescopes to gamma^T Phi(x_T) - Phi(x_0)."""
    reward = RewardConfig(stay_bonus=0.0, terminate_on_goal=False)
    field = ClearanceField(paper)
    gamma, k, c = 0.9, 20.0, 0.4
    raw = ReachCore(paper, "l3", 2, noise=False, reward=reward, max_steps=100)
    shaped = ShapedCore(
        ReachCore(paper, "l3", 2, noise=False, reward=reward, max_steps=100),
        0.0,
        0.0,
        clearance=field,
        clearance_scale=k,
        clearance_margin=c,
        gamma=gamma,
    )
    starts = np.array([[4.0, 0.6, 0.0], [1.0, 4.0, np.pi / 2]])  # driving at the walls x, y = 4.9
    raw.reset(starts)
    shaped.reset(starts)
    acts = np.array([[1.0, 0.0], [1.0, 0.0]])
    total, discount = np.zeros(2), 1.0
    path = [starts[:, :2] + t * 0.22 * np.array([[1.0, 0.0], [0.0, 1.0]]) for t in range(4)]
    for t in range(3):  # the third step ends 0.14 m from the walls, before any collision
        diff = shaped.step(acts)[1] - raw.step(acts)[1]
        expected = gamma * field.potential(path[t + 1], k, c) - field.potential(path[t], k, c)
        np.testing.assert_allclose(diff, expected, atol=1e-12)
        total += discount * diff
        discount *= gamma
    np.testing.assert_allclose(
        total, discount * field.potential(path[3], k, c) - field.potential(path[0], k, c), atol=1e-9
    )
    assert (total < -1.0).all()  # both drove into the band toward the wall


def test_linear_decay_sets_lr_and_entropy() -> None:
    """Closed form: v0 + f (v1 - v0), f the share of the last phase done (clipped)."""
    from types import SimpleNamespace

    from stable_baselines3.common.utils import ConstantSchedule

    model = SimpleNamespace(num_timesteps=0, lr_schedule=ConstantSchedule(5e-4), ent_coef=0.01)
    decay = LinearDecay(1000, 3000, lr_final=1e-4, ent_final=None)
    decay.model = model  # type: ignore[assignment]
    decay._on_training_start()
    for steps, f in ((500, 0.0), (1500, 0.25), (3000, 1.0), (4000, 1.0)):
        model.num_timesteps = steps
        decay._on_rollout_end()
        assert decay.fraction() == f
        assert model.lr_schedule(0.3) == pytest.approx(5e-4 + f * (1e-4 - 5e-4), abs=1e-15)
        assert model.ent_coef == 0.01
    with pytest.raises(ValueError, match="end > start"):
        LinearDecay(5, 5, 0.0, 0.0)


def test_cli_shaping_and_decay_options_are_used_and_recorded(tmp_path: Path) -> None:
    """Tiny two-phase run: the options reach the metadata and the trained model ends the last
    phase at the final learning rate and entropy coefficient."""
    from stable_baselines3 import PPO

    out = tmp_path / "opts"
    argv = ["--out", str(out), "--skills", "l1", "--steps", "2048", "--n-envs", "8"]
    extra = ["--warmup-steps", "1024", "--clearance-shaping", "15", "--clearance-margin", "0.2"]
    extra += ["--lr-final", "0", "--ent-final", "0.001"]
    assert main([*argv, *extra, "--eval-states", "20", "--no-progress"]) == 0
    t = training_metadata(out, "l1")
    cfg = t["config"]
    assert (cfg["lr_final"], cfg["ent_final"]) == (0.0, 0.001)
    for phase in ("reward", "warmup_reward"):
        assert (cfg[phase]["clearance"], cfg[phase]["clearance_margin"]) == (15.0, 0.2)
    model = PPO.load(out / "l1.zip", device="cpu")
    assert model.ent_coef == pytest.approx(0.001)
    assert model.policy.optimizer.param_groups[0]["lr"] == 0.0  # the last update's rate
    env = make_env(
        Scenario.builtin("paper"), "l1", TrainConfig(n_envs=4, reward=RewardSpec(clearance=5.0)), 0
    )
    assert isinstance(env.core, ShapedCore) and env.core._clearance is not None
    for bad in (["--clearance-shaping", "-1"], ["--clearance-margin", "0"], ["--lr-final", "-1"]):
        with pytest.raises(SystemExit):
            main([*argv, *bad])


def test_cli_clearance_margin_per_goal(tmp_path: Path) -> None:
    """``--clearance-margin-for l1=0.05`` sets that skill's band in both phases and leaves the
    other skill at ``--clearance-margin``; malformed, non-positive, repeated or untrained goals
    are refused before any training."""
    out = tmp_path / "margins"
    argv = ["--out", str(out), "--skills", "l1,l3", "--steps", "1024", "--n-envs", "8"]
    argv += ["--warmup-steps", "512", "--clearance-shaping", "5", "--clearance-margin", "0.2"]
    assert (
        main([*argv, "--clearance-margin-for", "l1=0.05", "--eval-states", "10", "--no-progress"])
        == 0
    )
    for goal, margin in (("l1", 0.05), ("l3", 0.2)):
        cfg = training_metadata(out, goal)["config"]
        for phase in ("reward", "warmup_reward"):
            assert cfg[phase]["clearance_margin"] == margin, (goal, phase)
    for bad in (
        ["l1"],
        ["l1=0"],
        ["l1=x"],
        ["=0.1"],
        ["l2=0.1"],
        ["l1=0.1", "--clearance-margin-for", "l1=0.2"],
    ):
        refused = tmp_path / "refused"
        with pytest.raises(SystemExit):
            main([*argv, "--out", str(refused), "--clearance-margin-for", *bad])
        assert not refused.exists(), bad


def test_failure_starts_keep_the_probes_failed_from(paper: Scenario, tmp_path: Path) -> None:
    """Standing still fails from every probe (none starts in the goal); a constant forward policy
    fails exactly where the same rollout of the equivalent Rust skill fails (the oracle); half
    the probes come from the near pool; a seed reproduces the pool."""
    avoid = ["l4", "l5", "l6"]
    near = NearStarts(paper, "l3", 0.2, seed=1, size=1000)
    pool = FailureStarts(paper, "l3", 4, avoid, near, probes=400, steps=30)
    assert np.array_equal(pool.states, near.states) and pool.refreshes == 0
    failed = pool.refresh(lambda obs: np.zeros((len(obs), 2)))
    assert failed.all() and len(pool) == 400 and pool.failure_rate == 1.0
    members = {tuple(s) for s in near.states}
    assert all(tuple(s) in members for s in pool.states[200:])
    assert not any(tuple(s) in members for s in pool.states[:200])
    probes = pool.states.copy()
    fwd = constant_skill(paper, 1.0, 0.0, "l3", tmp_path / "fwd.safetensors")
    again = FailureStarts(paper, "l3", 4, avoid, near, probes=400, steps=30)
    again.refresh(lambda obs: np.zeros((len(obs), 2)))
    np.testing.assert_array_equal(again.states, probes)  # same seed, same probes
    failed = again.refresh(lambda obs: np.tile([1.0, 0.0], (len(obs), 1)))
    second = np.concatenate(
        [
            paper.sample_free(200, again._seed(), avoid=avoid, exclude=["l3"]),
            near.draw(np.random.default_rng(again._seed()), 200),
        ]
    )
    oracle = rollout(fwd, paper, second, 30, avoid=avoid, seed=again._seed())
    np.testing.assert_array_equal(failed, ~oracle.success)
    assert 0 < failed.sum() < 400
    np.testing.assert_array_equal(again.states, second[~oracle.success])


def test_cli_failure_starts_are_refreshed_and_recorded(tmp_path: Path) -> None:
    """4 rollouts of 1,024 steps (2 per phase), a refresh every second one: 2 refreshes."""
    out = tmp_path / "hard"
    argv = ["--out", str(out), "--skills", "l3", "--steps", "4096", "--n-envs", "8"]
    extra = ["--warmup-steps", "2048", "--hard-fraction", "0.5", "--hard-every", "2"]
    assert main([*argv, *extra, "--eval-states", "20", "--no-progress"]) == 0
    t = training_metadata(out, "l3")
    assert (t["config"]["hard_fraction"], t["config"]["hard_every"]) == (0.5, 2)
    assert t["hard_starts"]["refreshes"] == 2 and 0.0 <= t["hard_starts"]["failure_rate"] <= 1.0
    assert t["config"]["hard_last"] is True
    # In the warm-up phase only: its 2 rollouts, 1 refresh; the last phase's env has no pool.
    assert main([*argv, *extra, "--hard-warmup-only", "--eval-states", "20", "--no-progress"]) == 0
    t = training_metadata(out, "l3")
    assert t["config"]["hard_last"] is False and t["hard_starts"]["refreshes"] == 1
    for bad in (["--hard-fraction", "2"], ["--hard-every", "0"]):
        with pytest.raises(SystemExit):
            main([*argv, *bad])
