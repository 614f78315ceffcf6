"""The single Gymnasium envs: API conformance, seeding, reset options, task info and rendering.

``check_env`` runs on every registered ``skillweave/`` id, discovered from the registry. Rendering
is checked by content: each region's interior pixels carry its kind's colour composited over the
white background, the robot disc and heading arrow appear at the robot's pose.
"""

from __future__ import annotations

import os
import subprocess
import sys
import warnings
from pathlib import Path
from typing import Any

import matplotlib
import matplotlib.image

matplotlib.use("Agg")

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from matplotlib.colors import to_rgb

import envs
from envs.rendering import (
    KIND_COLOURS,
    REGION_ALPHA,
    ROBOT_COLOUR,
    TRAJECTORY_COLOUR,
    ScenarioRenderer,
    drawn_radius,
    region_colour,
)
from envs.unicycle_task import label_by_kind
from skillweave._core import ObservationTransform, Scenario, ScenarioError, ShapeError

SKILLWEAVE_IDS = sorted(env_id for env_id in gymnasium.registry if env_id.startswith("skillweave/"))


def test_both_ids_are_registered() -> None:
    assert {envs.REACH_ID, envs.TASK_ID} <= set(SKILLWEAVE_IDS)
    assert gymnasium.spec(envs.REACH_ID).max_episode_steps == envs.REACH_MAX_EPISODE_STEPS
    assert gymnasium.spec(envs.TASK_ID).max_episode_steps == envs.TASK_MAX_EPISODE_STEPS


def test_reimport_registration_is_idempotent() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        envs.register_envs()


@pytest.mark.parametrize("env_id", SKILLWEAVE_IDS)
def test_check_env_passes_without_warnings(env_id: str) -> None:
    env = gymnasium.make(env_id)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped)
    env.close()


@pytest.mark.parametrize(
    ("env_id", "kwargs"),
    [
        (envs.REACH_ID, {"goal": "l3", "init_set": "sec5", "noise": False}),
        (envs.REACH_ID, {"goal": "l2", "reward_config": {"terminate_on_goal": False}}),
        (envs.TASK_ID, {"task": "F l2", "init_set": "hardware"}),
    ],
)
def test_check_env_passes_with_non_default_arguments(env_id: str, kwargs: dict[str, Any]) -> None:
    env = gymnasium.make(env_id, **kwargs)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped)


def raw(env: gymnasium.Env[Any, Any]) -> Any:
    """The unwrapped skillweave env (typed loosely: its attributes are the class's own)."""
    return env.unwrapped


def rollout(env: gymnasium.Env[Any, Any], seed: int, steps: int, **reset: Any) -> np.ndarray:
    """States visited under a fixed action sequence (independent of the env's seed)."""
    actions = np.random.default_rng(1234).uniform(-1, 1, (steps, 2)).astype(np.float32)
    _, info = env.reset(seed=seed, **reset)
    states = [info["state"]]
    for action in actions:
        _, _, terminated, truncated, info = env.step(action)
        states.append(info["state"])
        if terminated or truncated:
            break
    return np.array(states)


@pytest.mark.parametrize("env_id", SKILLWEAVE_IDS)
def test_same_seed_gives_the_same_trajectory(env_id: str) -> None:
    env = gymnasium.make(env_id)
    first = rollout(env, 42, 60)
    second = rollout(env, 42, 60)
    np.testing.assert_array_equal(first, second)
    other = rollout(gymnasium.make(env_id), 42, 60)
    np.testing.assert_array_equal(first, other)


@pytest.mark.parametrize("env_id", SKILLWEAVE_IDS)
def test_different_seeds_give_different_noise(env_id: str) -> None:
    env = gymnasium.make(env_id)
    quiet = gymnasium.make(env_id, noise=False)
    scenario: Scenario = raw(env).scenario
    start = scenario.sample_free(1, 3, exclude=scenario.region_names)[0]
    options = {"state": start}
    a = rollout(env, 1, 5, options=options)
    b = rollout(env, 2, 5, options=options)
    clean = rollout(quiet, 1, 5, options=options)
    n = min(len(a), len(b), len(clean))
    assert n >= 2
    np.testing.assert_array_equal(a[0], b[0])  # same exact start
    assert not np.array_equal(a[1:n], b[1:n])
    # one step from a common state differs from the noise-free step by at most V per component
    bound = scenario.robot.noise_bound
    assert np.all(np.abs(a[1] - clean[1]) <= bound + 1e-12)
    assert np.all(np.abs(b[1] - clean[1]) <= bound + 1e-12)
    assert np.any(np.abs(a[1] - clean[1]) > 0)


@pytest.mark.parametrize("env_id", SKILLWEAVE_IDS)
def test_reset_to_an_exact_state(env_id: str) -> None:
    env = gymnasium.make(env_id)
    scenario: Scenario = raw(env).scenario
    start = scenario.sample_free(1, 8)[0]
    start[2] = 7.5  # an unwrapped heading stays unwrapped in the state
    obs, info = env.reset(seed=0, options={"state": start.tolist()})
    np.testing.assert_array_equal(info["state"], start)
    np.testing.assert_allclose(obs[:4], [start[0], start[1], np.cos(7.5), np.sin(7.5)], atol=1e-15)
    assert obs in env.observation_space


@pytest.mark.parametrize("env_id", SKILLWEAVE_IDS)
def test_reset_from_a_named_initial_set(env_id: str) -> None:
    env = gymnasium.make(env_id)
    scenario: Scenario = raw(env).scenario
    for name, box in scenario.initial_sets.items():
        starts = np.array(
            [env.reset(seed=s, options={"init_set": name})[1]["state"] for s in range(20)]
        )
        assert np.all(starts >= box.lower) and np.all(starts <= box.upper), name
        assert len(np.unique(starts[:, 0])) == 20, "seeds must give different starts"


@pytest.mark.parametrize("env_id", SKILLWEAVE_IDS)
@pytest.mark.parametrize(
    ("options", "error", "match"),
    [
        ({"bogus": 1}, ValueError, "bogus"),
        ({"init_set": "no_such_set"}, ValueError, "no_such_set"),
        ({"state": [0.0, 0.0, 0.0], "init_set": "sec5"}, ValueError, "exclusive"),
        ({"state": [0.0, 0.0]}, ShapeError, r"\(2,\)"),
        ({"state": [0.0, float("nan"), 0.0]}, ShapeError, "finite"),
    ],
)
def test_bad_reset_options_are_rejected(
    env_id: str, options: dict[str, Any], error: type[Exception], match: str
) -> None:
    env = gymnasium.make(env_id)
    with pytest.raises(error, match=match):
        env.reset(seed=0, options=options)


@pytest.mark.parametrize(
    ("env_id", "kwargs", "error", "match"),
    [
        (envs.REACH_ID, {"goal": "nope"}, ScenarioError, "nope"),
        (envs.REACH_ID, {"avoid": ["zz"]}, ScenarioError, "zz"),
        (envs.REACH_ID, {"init_set": "zz"}, ValueError, "zz"),
        (envs.REACH_ID, {"scenario": "no/such/file.toml"}, ScenarioError, "file.toml"),
        (envs.REACH_ID, {"reward_config": {"bogus": 1.0}}, TypeError, "bogus"),
        (envs.TASK_ID, {"init_set": "zz"}, ValueError, "zz"),
        (envs.TASK_ID, {"render_mode": "ascii"}, ValueError, "ascii"),
    ],
)
def test_bad_constructor_arguments_are_rejected(
    env_id: str, kwargs: dict[str, Any], error: type[Exception], match: str
) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # gymnasium warns about unknown render modes first
        with pytest.raises(error, match=match):
            gymnasium.make(env_id, **kwargs)


@pytest.mark.parametrize("env_id", SKILLWEAVE_IDS)
def test_scenario_from_a_toml_path_or_object(env_id: str, tmp_path: Path) -> None:
    paper = Scenario.builtin("paper")
    path = tmp_path / "copy.toml"
    path.write_text(paper.to_toml())
    from_path = gymnasium.make(env_id, scenario=str(path))
    from_object = gymnasium.make(env_id, scenario=paper)
    assert raw(from_path).scenario.hash == paper.hash == raw(from_object).scenario.hash
    np.testing.assert_array_equal(rollout(from_path, 4, 20), rollout(from_object, 4, 20))


def test_reach_observation_is_the_rust_transform() -> None:
    env = gymnasium.make(envs.REACH_ID, goal="l3")
    transform = ObservationTransform(raw(env).scenario, "l3")
    obs, info = env.reset(seed=5)
    np.testing.assert_array_equal(obs, transform(info["state"][None, :])[0])
    for _ in range(40):
        obs, _, terminated, truncated, info = env.step(env.action_space.sample())
        np.testing.assert_allclose(obs, transform(info["state"][None, :])[0], atol=1e-12)
        if terminated or truncated:
            break


def test_reach_terminates_on_reaching_the_goal() -> None:
    env = gymnasium.make(envs.REACH_ID, goal="l1", noise=False)
    scenario: Scenario = raw(env).scenario
    cx, cy = scenario.region("l1").centroid
    obs, _ = env.reset(seed=0, options={"state": [cx, cy, 0.0]})
    obs, reward, terminated, truncated, info = env.step(np.zeros(2, dtype=np.float32))
    assert terminated and not truncated
    assert info["reached"] and not info["collided"]
    assert float(reward) > 0  # the reach bonus dominates the time penalty
    # the observation is the final one (robot at the goal), not the autoreset's next start
    np.testing.assert_allclose(obs[:2], [cx, cy], atol=1e-12)
    np.testing.assert_allclose(info["state"], [cx, cy, 0.0], atol=1e-12)


@pytest.mark.parametrize("env_id", SKILLWEAVE_IDS)
def test_entering_an_obstacle_terminates_with_collision(env_id: str) -> None:
    env = gymnasium.make(env_id, noise=False)
    scenario: Scenario = raw(env).scenario
    obstacle = next(r for r in scenario.regions if r.kind == "obstacle")
    cx, cy = obstacle.centroid
    env.reset(seed=0, options={"state": [cx, cy, 0.0]})
    _, _, terminated, _, info = env.step(np.zeros(2, dtype=np.float32))
    assert terminated and info["collided"]


def test_task_env_reports_labels_and_uses_the_task_init_set() -> None:
    env = gymnasium.make(envs.TASK_ID, task="sec5", noise=False)
    scenario: Scenario = raw(env).scenario
    task = scenario.tasks["sec5"]
    assert raw(env).formula == task.formula
    box = scenario.initial_sets[task.init]
    obs, info = env.reset(seed=3)
    assert np.all(info["state"] >= box.lower) and np.all(info["state"] <= box.upper)
    assert obs.shape == (4,)
    x, y, _ = info["state"]
    assert info["label"] == label_by_kind(scenario, x, y)
    # standing still keeps the label the core reports equal to the one at reset
    _, reward, _, _, still = env.step(np.zeros(2, dtype=np.float32))
    assert still["label"] == info["label"] and reward == 0.0
    # driving into a region shows its name in the label
    target = scenario.region("l3")
    tx, ty = target.centroid
    env.reset(seed=0, options={"state": [tx, ty, 0.0]})
    _, _, _, _, inside = env.step(np.zeros(2, dtype=np.float32))
    assert "l3" in inside["label"] and isinstance(inside["label"], frozenset)


def test_task_labels_apply_the_radius_by_kind() -> None:
    """Targets count once the disc is inside, obstacles once it touches (signed-distance oracle);
    the label at reset (computed in Python) equals the core's label after a zero step."""
    env = gymnasium.make(envs.TASK_ID, noise=False)
    scenario: Scenario = raw(env).scenario
    radius = scenario.robot.radius
    assert radius > 0
    rng = np.random.default_rng(0)
    xmin, xmax, ymin, ymax = scenario.bounds
    # points near region boundaries, where the radius rule decides
    points = []
    for region in scenario.regions:
        cx, cy = region.centroid
        for vx, vy in np.asarray(region.vertices):
            for t in rng.uniform(0.6, 1.4, 8):
                points.append((cx + t * (vx - cx), cy + t * (vy - cy)))
    checked = 0
    for x, y in points:
        if not (xmin < x < xmax and ymin < y < ymax):
            continue
        expected = set()
        for region in scenario.regions:
            d = region.signed_distance(x, y)
            if abs(abs(d) - radius) < 1e-9:
                break  # too close to call
            if (region.kind == "target" and d < -radius) or (
                region.kind == "obstacle" and d < radius
            ):
                expected.add(region.name)
        else:
            _, info = env.reset(seed=0, options={"state": [x, y, 0.3]})
            _, _, _, _, after = env.step(np.zeros(2, dtype=np.float32))
            assert info["label"] == expected, (x, y)
            assert after["label"] == expected, (x, y)
            checked += 1
    assert checked > 50


def test_task_env_accepts_ltl_text_and_switching_tasks() -> None:
    env = gymnasium.make(envs.TASK_ID, task="F l1 & F l3")
    assert raw(env).task_name is None and raw(env).formula == "F l1 & F l3"
    env.reset(seed=0)
    env.reset(seed=0, options={"task": "sec5"})
    assert raw(env).task_name == "sec5"


# ---------------------------------------------------------------------------------------------
# rendering, by content


def composite(colour: str, alpha: float) -> np.ndarray:
    """RGB (0..255) of ``colour`` at opacity ``alpha`` over white."""
    return 255.0 * (alpha * np.array(to_rgb(colour)) + (1.0 - alpha))


def interior_points(scenario: Scenario, name: str, renderer: ScenarioRenderer) -> list[tuple]:
    """Points of region ``name`` only (no other region), away from its edges and its label."""
    region = scenario.region(name)
    cx, cy = region.centroid
    c_row, c_col = renderer.world_to_pixel(cx, cy)
    points = []
    for t in np.linspace(0.3, 0.9, 7):
        for vx, vy in np.asarray(region.vertices):
            x, y = cx + t * (vx - cx), cy + t * (vy - cy)
            row, col = renderer.world_to_pixel(x, y)
            near_label = abs(row - c_row) < 10 and abs(col - c_col) < 16
            edge_px = -region.signed_distance(x, y) * pixels_per_metre(renderer)
            if scenario.label(x, y) == {name} and not near_label and edge_px > 3:
                points.append((row, col))
    return points


def pixels_per_metre(renderer: ScenarioRenderer) -> float:
    r0, c0 = renderer.world_to_pixel(0.0, 0.0)
    r1, c1 = renderer.world_to_pixel(1.0, 0.0)
    return float(c1 - c0)


@pytest.mark.parametrize("env_id", SKILLWEAVE_IDS)
def test_rgb_array_shows_regions_in_their_kind_colours(env_id: str) -> None:
    env = gymnasium.make(env_id, render_mode="rgb_array")
    scenario: Scenario = raw(env).scenario
    env.reset(seed=0)
    frame = np.asarray(env.render())
    assert isinstance(frame, np.ndarray) and frame.dtype == np.uint8
    assert frame.ndim == 3 and frame.shape[2] == 3
    renderer = raw(env)._renderer
    robot_xy = raw(env).state[:2]
    kinds = set()
    for region in scenario.regions:
        expected = composite(region_colour(region.kind), REGION_ALPHA)
        points = [
            (r, c)
            for r, c in interior_points(scenario, region.name, renderer)
            if np.hypot(*(np.array(renderer.world_to_pixel(*robot_xy)) - (r, c))) > 30
        ]
        assert points, f"no clear interior pixel for region {region.name}"
        for row, col in points:
            np.testing.assert_allclose(frame[row, col], expected, atol=4, err_msg=region.name)
        kinds.add(region.kind)
    assert {"target", "obstacle"} <= kinds
    assert len({tuple(composite(KIND_COLOURS[k], REGION_ALPHA).round()) for k in kinds}) == len(
        kinds
    )


@pytest.mark.parametrize("env_id", SKILLWEAVE_IDS)
def test_rgb_array_shows_the_robot_pose(env_id: str) -> None:
    env = gymnasium.make(env_id, render_mode="rgb_array")
    scenario: Scenario = raw(env).scenario
    start = scenario.sample_free(1, 21, exclude=scenario.region_names)[0]
    radius = drawn_radius(scenario)
    # keep the start away from every region so the disc is drawn on white
    for seed in range(22, 200):
        if all(r.signed_distance(*start[:2]) > 3 * radius for r in scenario.regions):
            break
        start = scenario.sample_free(1, seed, exclude=scenario.region_names)[0]
    env.reset(seed=0, options={"state": start})
    frame = np.asarray(env.render())
    renderer = raw(env)._renderer
    x, y, theta = start
    side = np.array([-np.sin(theta), np.cos(theta)])
    ahead = np.array([np.cos(theta), np.sin(theta)])
    robot_rgb = 255.0 * np.array(to_rgb(ROBOT_COLOUR))
    for sign in (1, -1):  # beside the heading arrow, inside the disc
        row, col = renderer.world_to_pixel(*(np.array([x, y]) + sign * 0.6 * radius * side))
        np.testing.assert_allclose(frame[row, col], robot_rgb, atol=4)
    # the arrow continues beyond the disc along the heading, dark on white
    row, col = renderer.world_to_pixel(*(np.array([x, y]) + 1.5 * radius * ahead))
    assert frame[row - 1 : row + 2, col - 1 : col + 2].min() < 100
    # behind the robot there is only background
    row, col = renderer.world_to_pixel(*(np.array([x, y]) - 1.6 * radius * ahead))
    np.testing.assert_array_equal(frame[row, col], [255, 255, 255])


def test_human_render_returns_none_and_draws_a_figure() -> None:
    import matplotlib.pyplot as plt

    env = gymnasium.make(envs.TASK_ID, render_mode="human")
    env.reset(seed=0)  # human mode renders on reset and step
    figure = raw(env)._renderer.figure
    assert figure.number in plt.get_fignums()
    assert env.render() is None
    env.close()
    assert figure.number not in plt.get_fignums()
    env.close()


def test_go_to_region_example_succeeds_and_draws_its_trajectory(tmp_path: Path) -> None:
    root = Path(__file__).resolve().parents[1]
    run = subprocess.run(
        [sys.executable, "scripts/go_to_region.py", "--out", str(tmp_path)],
        cwd=root,
        capture_output=True,
        text=True,
        timeout=300,
        env={**os.environ, "MPLBACKEND": "Agg"},
    )
    assert run.returncode == 0, run.stdout + run.stderr
    assert "l3 (step" in run.stdout and "l1 (step" in run.stdout
    assert run.stdout.index("l3 (step") < run.stdout.index("l1 (step")
    assert "collisions     : 0" in run.stdout
    image = (matplotlib.image.imread(tmp_path / "trajectory.png")[..., :3] * 255).round()
    for colour in (KIND_COLOURS["target"], KIND_COLOURS["obstacle"]):
        expected = composite(colour, REGION_ALPHA)
        assert (np.abs(image - expected).max(axis=-1) <= 4).sum() > 1000, colour
    orange = 255.0 * np.array(to_rgb(TRAJECTORY_COLOUR))
    assert (np.abs(image - orange).max(axis=-1) <= 10).sum() > 50  # the trajectory line


def test_demo_succeeds_and_writes_its_report(tmp_path: Path) -> None:
    # The README's demo (scripts/demo.py, the composer's): the Sec. V task with the shipped skills
    # then the corridor showcase (a self-loop prefix), each with rollouts, plots and reports.
    root = Path(__file__).resolve().parents[1]
    run = subprocess.run(
        [sys.executable, "scripts/demo.py", "--out", str(tmp_path), "--rollouts", "2000"],
        cwd=root,
        capture_output=True,
        text=True,
        timeout=300,
        env={**os.environ, "MPLBACKEND": "Agg"},
    )
    assert run.returncode == 0, run.stdout + run.stderr
    assert (tmp_path / "report.md").is_file()
    # Both verify, and both certificates validate without a violation.
    assert (tmp_path / "certificate.json").is_file()
    assert (tmp_path / "corridor" / "certificate.json").is_file()
    assert run.stdout.count("2000 rollouts, 2000 accepted, 0 violations") == 2, run.stdout
    image = (matplotlib.image.imread(tmp_path / "corridor" / "leg0.png")[..., :3] * 255).round()
    assert image.shape[0] > 100 and image.std() > 1.0


def test_renderer_colours_every_kind_including_none() -> None:
    scenario = Scenario.from_toml(
        """
[workspace]
xmin = 0.0
xmax = 4.0
ymin = 0.0
ymax = 4.0

[[regions]]
name = "goal"
kind = "target"
rect = [0.5, 1.5, 0.5, 1.5]

[[regions]]
name = "rock"
kind = "obstacle"
rect = [2.5, 3.5, 0.5, 1.5]

[[regions]]
name = "room"
rect = [0.5, 1.5, 2.5, 3.5]
""",
        "kinds.toml",
    )
    renderer = ScenarioRenderer(scenario, "rgb_array", size=(400, 400))
    frame = renderer.render(np.array([[3.0, 3.0, 0.0]]))
    assert frame is not None and frame.shape == (400, 400, 3) and frame.dtype == np.uint8
    for name, kind in (("goal", "target"), ("rock", "obstacle"), ("room", None)):
        points = interior_points(scenario, name, renderer)
        assert len(points) > 10
        expected = composite(region_colour(kind), REGION_ALPHA)
        for row, col in points:
            np.testing.assert_allclose(frame[row, col], expected, atol=4, err_msg=name)
    # free workspace far from the robot stays white
    row, col = renderer.world_to_pixel(2.0, 2.0)
    np.testing.assert_array_equal(frame[row, col], [255, 255, 255])
