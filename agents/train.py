"""Training the base skills of a scenario with stable-baselines3 (``python -m agents.train``).

Owns the training command: one skill per target region that the scenario's tasks need (for
``paper``: l1, l2, l3, i.e. the paper's ξ1, ξ2, ξ3), each trained on the native vectorised Rust
env (:class:`envs.sb3.ReachVecEnv`) with PPO (default) or SAC, a 2×40 ReLU actor by default, and
saved twice: the SB3 model (``<goal>.zip`` plus ``<goal>.vecnormalize.pkl``, for further training)
and the exported skill (``<goal>.safetensors``, the Rust core's format) whose metadata holds the
training summary (algorithm, steps, seed, success rate on the Table 1 test set, wall time, the
reward and hyper-parameters). The skills are merged into the folder's ``skills.toml``
(:mod:`agents.manifest`).

Reward (the choice behind *good verification material*), in two phases when ``warmup_steps``
is set (the shipped skills: 2M of 3M steps):

1. ``warmup_reward``: the core's default reward (episodes end on reaching, entry bonus, Euclidean
   progress toward the centroid). Ending episodes on reaching gives several times more episodes,
   hence start states, per step: obstacle avoidance from every start is learnt here.
2. ``reward``: the core's :class:`RewardConfig` with ``terminate_on_goal=False`` (episodes
   continue inside the goal), no entry bonus (an entry bonus pays for leaving and re-entering)
   but a per-step ``stay_bonus`` inside the goal, progress measured on the geodesic distance to
   the centroid around the obstacles (:mod:`agents.geodesic`), and two terms added here in the
   adapter (:class:`ShapedCore`): inside the goal a penalty ``centre·d`` on the distance to the
   centroid and ``speed·|a1|`` on the forward command. They make the closed loop drive to the
   centroid and stop there, so that a reachable set contracts into the goal instead of circling
   through it.

Start states are uniform over the free workspace outside the goal, the other target regions
included (a task's next leg starts in the previous target); the avoided regions are the
scenario's obstacles only. With ``near_fraction`` > 0 that share of the episodes (in both phases)
starts instead in the band within ``near_margin`` of an inflated obstacle or a wall
(:mod:`agents.starts`), where the uniformly trained skills' failures start.

Options measured for the near-obstacle failures (off by default): a share ``hard_fraction`` of
the episodes started from the states where the current policy fails (a pool refreshed every
``hard_every`` rollouts, :class:`agents.starts.FailureStarts`; the shipped skills use it), a
potential-based clearance shaping term in both phases (``RewardSpec.clearance``,
:mod:`agents.clearance`), and linear decays of PPO's learning rate and entropy coefficient over
the last phase (``lr_final``, ``ent_final``, :class:`LinearDecay`).
"""

from __future__ import annotations

import argparse
import json
import platform
import shlex
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any, TypeAlias

import numpy as np
import numpy.typing as npt
from stable_baselines3.common.callbacks import BaseCallback, CallbackList

from agents.clearance import ClearanceField
from agents.evaluate import TEST_SEED, success_report
from agents.export import TrainingInfo, export_skill
from agents.geodesic import GeodesicField
from agents.manifest import merge_manifest
from agents.progress import PhaseBar
from agents.provable import ProvableConfig, TubeLeg, parse_tube_leg
from agents.starts import FailureRefresh, FailureStarts, NearStarts, StartMix
from agents.teacher import Teacher
from envs.sb3 import ReachVecEnv
from envs.scenarios import ScenarioLike, resolve_scenario
from skillweave._core import RewardConfig, Scenario, load_skill
from skillweave._types import F64

ALGORITHMS = ("ppo", "sac")
"""Supported algorithms."""


@dataclass(frozen=True)
class RewardSpec:
    """The training reward: the core's :class:`RewardConfig` fields plus the adapter's terms."""

    progress: float = 10.0
    reach_bonus: float = 0.0
    collision_penalty: float = 10.0
    time_penalty: float = 0.01
    stay_bonus: float = 1.0
    terminate_on_goal: bool = False
    centre: float = 2.0
    """Penalty per metre of distance to the goal's centroid, per step inside the goal."""
    speed: float = 0.5
    """Penalty on ``|a1|`` (normalised forward command), per step inside the goal."""
    geodesic: bool = True
    """Progress measured on the geodesic distance around the obstacles (:mod:`agents.geodesic`)
    instead of the core's Euclidean distance to the centroid."""
    clearance: float = 0.0
    """Scale ``k`` of the potential-based clearance shaping ``γ·Φ(x') − Φ(x)`` with
    ``Φ = −k·max(0, c − d)`` (:mod:`agents.clearance`; 0: off)."""
    clearance_margin: float = 0.3
    """Its band ``c`` (m): the clearance below which the potential falls."""

    def core_config(self) -> RewardConfig:
        """The part computed by the Rust core."""
        return RewardConfig(
            progress=0.0 if self.geodesic else self.progress,
            reach_bonus=self.reach_bonus,
            collision_penalty=self.collision_penalty,
            time_penalty=self.time_penalty,
            stay_bonus=self.stay_bonus,
            terminate_on_goal=self.terminate_on_goal,
        )


@dataclass(frozen=True)
class TrainConfig:
    """Everything that determines a training run (recorded in each skill's metadata)."""

    algo: str = "ppo"
    steps: int = 3_000_000
    seed: int = 0
    net: tuple[int, ...] = (40, 40)
    critic_net: tuple[int, ...] = (128, 128)
    n_envs: int = 64
    max_episode_steps: int = 60
    threads: int = 1
    reward: RewardSpec = field(default_factory=RewardSpec)
    eval_states: int = 1200
    eval_horizon: int = 200
    ppo: dict[str, Any] = field(
        default_factory=lambda: {
            "n_steps": 128,
            "batch_size": 1024,
            "n_epochs": 10,
            "learning_rate": 5e-4,
            "gamma": 0.99,
            "gae_lambda": 0.95,
            "clip_range": 0.2,
            "ent_coef": 0.005,
            "max_grad_norm": 0.5,
        }
    )
    sac: dict[str, Any] = field(
        default_factory=lambda: {
            "learning_rate": 1e-3,
            "buffer_size": 300_000,
            "batch_size": 256,
            "gamma": 0.99,
            "train_freq": 1,
            "gradient_steps": 2,
            "learning_starts": 5_000,
        }
    )
    log_std_init: float = -0.5
    near_fraction: float = 0.0
    """Share of the training episodes started near an obstacle or a wall (:mod:`agents.starts`)."""
    near_margin: float = 0.3
    """Width (m) of that band around the inflated obstacles and the shrunk workspace border."""
    hard_fraction: float = 0.0
    """Share of the training episodes (both phases) started from the states where the current
    policy fails (:class:`agents.starts.FailureStarts`; 0: off)."""
    hard_last: bool = True
    """Use that pool in the last phase too (False: in the warm-up phase only)."""
    hard_every: int = 8
    """Rollouts between two refreshes of that pool."""
    hard_probes: int = 2048
    """Probe starts per refresh (half near the obstacles when ``near_fraction`` > 0)."""
    provable: bool = False
    """Train provable skills instead (:mod:`agents.provable`: distillation of the go-to-point law
    with a penalty on DeepZ's relaxation error); the PPO options are then unused."""
    provable_weight: float = 0.3
    """Weight of the DeepZ relaxation-error term (``provable`` only)."""
    provable_batches: int = 4000
    """Adam batches of the distillation (``provable`` only)."""
    provable_box: float = 0.15
    """Largest half-width (x, y, θ) of the boxes of the DeepZ term (``provable`` only)."""
    provable_teacher: Teacher = Teacher.GO_TO_POINT
    """The analytic teacher distilled (:mod:`agents.teacher`; ``provable`` only)."""
    provable_law_weight: float = 1.0
    """How many times as often the states where the law teaches are drawn (``provable`` with a
    ``law_or_*`` teacher only; :class:`agents.provable.ProvableConfig`'s ``law_weight``)."""
    provable_fallback: str | None = None
    """``law_in_tubes``: the skill file taught outside the tubes (``ProvableConfig.fallback``)."""
    provable_tubes: tuple[TubeLeg, ...] = ()
    """``law_in_tubes``: the legs whose tubes the law teaches in (``ProvableConfig.tube_legs``)."""
    provable_init_from_fallback: bool = False
    """``law_in_tubes``: start from the fallback's weights and normalisation."""
    provable_tube_radii: tuple[float, float] | None = None
    """``law_in_tubes``: the law's inner and outer distances to the tubes (None:
    ``ProvableConfig``'s)."""
    provable_clip_aware: bool = False
    """Fit the clipped actions (``ProvableConfig.saturation_aware``)."""
    provable_learning_rate: float | None = None
    """The distillation's first learning rate (None: ``ProvableConfig``'s)."""
    provable_route_deepz: float | None = None
    """The DeepZ term's weight off the law's states, relative (None: ``ProvableConfig``'s)."""
    provable_dagger: tuple[float, ...] = ()
    """Fractions of the batches after which DAgger rounds run (``ProvableConfig.dagger_at``)."""
    provable_goal_band: tuple[float, float] | None = (0.3, 0.6)
    """``law_in_tubes``: the law also teaches within the first distance (m) of the goal, blended
    out by the second; None: the tubes only (``ProvableConfig.goal_band``)."""
    provable_tube_obstacles: bool = True
    """``law_in_tubes``: the law teaches in the tubes only where its own loop keeps clear of the
    obstacles (``ProvableConfig.tube_obstacles``)."""
    warmup_steps: int = 0
    """Steps of a first phase with ``warmup_reward`` (of the ``steps`` in all; 0: none)."""
    lr_final: float | None = None
    """PPO: the learning rate falls linearly from ``ppo["learning_rate"]`` to this value over
    the last phase (the steps after ``warmup_steps``); None: constant."""
    ent_final: float | None = None
    """PPO: the entropy coefficient falls linearly from ``ppo["ent_coef"]`` to this value over
    the last phase; None: constant."""
    warmup_reward: RewardSpec = field(
        default_factory=lambda: RewardSpec(
            reach_bonus=10.0,
            stay_bonus=0.0,
            terminate_on_goal=True,
            centre=0.0,
            speed=0.0,
            geodesic=False,
        )
    )

    @property
    def gamma(self) -> float:
        """The discount factor of the chosen algorithm."""
        return float(self.ppo["gamma"] if self.algo == "ppo" else self.sac["gamma"])

    def summary(self) -> dict[str, Any]:
        """JSON-serialisable form (stored in the metadata)."""
        doc = asdict(self)
        doc["net"] = list(self.net)
        doc["critic_net"] = list(self.critic_net)
        doc["hyperparameters"] = doc.pop(self.algo)
        doc["provable_teacher"] = self.provable_teacher.value
        doc["provable_tubes"] = [leg.summary() for leg in self.provable_tubes]
        doc["provable_dagger"] = list(self.provable_dagger)
        doc.pop("sac" if self.algo == "ppo" else "ppo")
        return doc


class ShapedCore:
    """A ``ReachCore`` whose ``step`` adds the adapter's reward terms (see the module docs).

    Everything else is delegated to the wrapped core; the terms are computed from the step's
    arrays in numpy: the distance to the centroid is the norm of the observation's goal-relative
    part (of the final observation for episodes that ended this step), and with a ``field`` the
    progress term ``progress · (D(x) − D(x'))`` on its potential ``D`` (the wrapped core's own
    progress weight should then be 0); with a ``clearance`` field the potential-based term
    ``γ·Φ(x') − Φ(x)``, ``Φ = clearance.potential(·, clearance_scale, clearance_margin)``. For an
    episode that ended this step ``x'`` is its final position: at a collision (clearance ≤ 0)
    ``Φ(x') = −k·c`` instead of the 0 of an absorbing state in Ng et al.'s invariance argument, so
    the term is the invariant shaping plus ``γ·k·c`` more collision penalty.
    """

    def __init__(
        self,
        core: Any,
        centre: float,
        speed: float,
        field: GeodesicField | None = None,
        progress: float = 0.0,
        clearance: ClearanceField | None = None,
        clearance_scale: float = 0.0,
        clearance_margin: float = 0.3,
        gamma: float = 0.99,
    ) -> None:
        self._core = core
        self._centre = float(centre)
        self._speed = float(speed)
        self._field = field
        self._progress = float(progress)
        self._clearance = clearance
        self._clear = (float(clearance_scale), float(clearance_margin))
        self._gamma = float(gamma)
        self._prev: F64 | None = None

    def __getattr__(self, name: str) -> Any:
        return getattr(self._core, name)

    def reset(self, states: Any = None) -> F64:
        """The core's reset (remembering the start positions)."""
        obs: F64 = self._core.reset(states)
        self._prev = obs[:, :2].copy()
        return obs

    def step(self, actions: npt.ArrayLike) -> tuple[Any, ...]:
        """The core's step with the shaped reward."""
        acts = np.asarray(actions, dtype=np.float64)
        obs, reward, terminated, truncated, final_obs, reached, collided = self._core.step(acts)
        done = terminated | truncated
        last = np.where(done[:, None], final_obs, obs)
        dist = np.hypot(last[:, 4], last[:, 5])
        a1 = np.abs(np.clip(acts[:, 0], -1.0, 1.0))
        reward = reward - reached * (self._centre * dist + self._speed * a1)
        prev = self._prev if self._prev is not None else last[:, :2]
        if self._field is not None:
            gain = self._field(prev) - self._field(last)
            reward = reward + self._progress * np.where(collided, 0.0, gain)
        if self._clearance is not None:
            k, c = self._clear
            phi = self._clearance.potential
            reward = reward + self._gamma * phi(last, k, c) - phi(prev, k, c)
        self._prev = obs[:, :2].copy()
        return obs, reward, terminated, truncated, final_obs, reached, collided


class LinearDecay(BaseCallback):
    """Sets PPO's learning rate and entropy coefficient before each update: linear in the step
    count from their initial values at ``start`` to ``lr_final`` / ``ent_final`` at ``end``
    (None: that one is left alone)."""

    def __init__(
        self, start: int, end: int, lr_final: float | None, ent_final: float | None
    ) -> None:
        super().__init__()
        if not end > start:
            raise ValueError(f"the decay needs end > start, got {start}..{end}")
        self.span = (int(start), int(end))
        self.finals = (lr_final, ent_final)
        self.initial: tuple[float, float] | None = None

    def fraction(self) -> float:
        """Share of the decay done at the model's current step count (clipped to [0, 1])."""
        start, end = self.span
        return float(np.clip((self.model.num_timesteps - start) / (end - start), 0.0, 1.0))

    def _on_training_start(self) -> None:
        model: Any = self.model  # PPO or SAC: both have ent_coef
        if self.initial is None:
            self.initial = (float(model.lr_schedule(1.0)), float(model.ent_coef))

    def _on_rollout_end(self) -> None:
        from stable_baselines3.common.utils import ConstantSchedule

        assert self.initial is not None
        f = self.fraction()
        lr_final, ent_final = self.finals
        if lr_final is not None:
            lr = self.initial[0] + f * (float(lr_final) - self.initial[0])
            self.model.lr_schedule = ConstantSchedule(lr)
        if ent_final is not None:
            model: Any = self.model
            model.ent_coef = self.initial[1] + f * (float(ent_final) - self.initial[1])

    def _on_step(self) -> bool:
        return True


def make_env(
    scenario: Scenario,
    goal: str,
    config: TrainConfig,
    seed: int,
    n_envs: int | None = None,
    reward: RewardSpec | None = None,
    hard: FailureStarts | None = None,
) -> ReachVecEnv:
    """The training env of one skill: the SB3 adapter with the shaped reward (``reward``,
    default ``config.reward``), noise on, starts uniform over the free workspace outside
    ``goal`` (a share ``config.near_fraction`` near the obstacles and walls, and with a ``hard``
    pool a share ``config.hard_fraction`` from it), the obstacles avoided."""
    spec = config.reward if reward is None else reward
    avoid = obstacles(scenario)
    env = ReachVecEnv(
        config.n_envs if n_envs is None else n_envs,
        scenario=scenario,
        goal=goal,
        avoid=avoid,
        reward_config=spec.core_config(),
        noise=True,
        max_episode_steps=config.max_episode_steps,
        seed=seed,
    )
    # The wrappers stand in for the core (they delegate what they do not change to it).
    core: Any = env.core
    if config.near_fraction > 0:
        pool = NearStarts(scenario, goal, config.near_margin, seed, avoid)
        core = StartMix(core, pool, config.near_fraction, seed)
    if hard is not None and config.hard_fraction > 0:
        core = StartMix(core, hard, config.hard_fraction, seed + 1)
    field = GeodesicField(scenario, goal, avoid) if spec.geodesic else None
    clear = ClearanceField(scenario, avoid) if spec.clearance > 0 else None
    core = ShapedCore(
        core,
        spec.centre,
        spec.speed,
        field,
        spec.progress,
        clear,
        spec.clearance,
        spec.clearance_margin,
        config.gamma,
    )
    env.core = core
    return env


def obstacles(scenario: Scenario) -> list[str]:
    """Names of the scenario's regions of kind ``obstacle``."""
    return [r.name for r in scenario.regions if r.kind == "obstacle"]


def skill_targets(scenario: Scenario) -> list[str]:
    """The target regions that the scenario's tasks mention, in region order (one skill each)."""
    from skillweave.ltl import parse

    used: set[str] = set()
    for task in scenario.tasks.values():
        used.update(parse(task.formula, scenario=scenario).propositions)
    return [r.name for r in scenario.regions if r.kind == "target" and r.name in used]


def skill_name(goal: str) -> str:
    """Manifest name of the skill reaching ``goal``."""
    return f"reach_{goal}"


@dataclass(frozen=True)
class SkillResult:
    """What training one skill produced."""

    goal: str
    skill_path: Path
    model_path: Path
    steps: int
    seed: int
    wall_time_s: float
    success_rate: float


def _build_model(config: TrainConfig, env: Any, tensorboard: str | None) -> Any:
    import torch
    from stable_baselines3 import PPO, SAC

    arch = {"pi": list(config.net), "vf": list(config.critic_net), "qf": list(config.critic_net)}
    model: PPO | SAC
    if config.algo == "ppo":
        kwargs = {"net_arch": {"pi": arch["pi"], "vf": arch["vf"]}}
        model = PPO(
            "MlpPolicy",
            env,
            seed=config.seed,
            device="cpu",
            verbose=0,
            tensorboard_log=tensorboard,
            policy_kwargs={
                **kwargs,
                "activation_fn": torch.nn.ReLU,
                "log_std_init": config.log_std_init,
            },
            **config.ppo,
        )
    else:
        model = SAC(
            "MlpPolicy",
            env,
            seed=config.seed,
            device="cpu",
            verbose=0,
            tensorboard_log=tensorboard,
            policy_kwargs={"net_arch": {"pi": arch["pi"], "qf": arch["qf"]}},
            **config.sac,
        )
    if tensorboard is None:
        # Without an explicit logger SB3 makes an empty /tmp/SB3-<time> folder on every run.
        from stable_baselines3.common.logger import Logger

        model.set_logger(Logger(folder=None, output_formats=[]))
    return model


def tensorboard_dir(requested: str | None) -> str | None:
    """``requested`` if TensorBoard is importable (a warning and None otherwise)."""
    if requested is None:
        return None
    try:
        import tensorboard  # noqa: F401
    except ImportError:
        print("warning: tensorboard is not installed; --tensorboard ignored", file=sys.stderr)
        return None
    return requested


def train_skill(
    scenario: ScenarioLike,
    goal: str,
    out_dir: str | Path,
    config: TrainConfig = TrainConfig(),
    *,
    progress_bar: bool = True,
    tensorboard: str | None = None,
) -> SkillResult:
    """Trains, saves, exports and evaluates the skill reaching ``goal`` (see the module docs)."""
    import stable_baselines3
    import torch
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    if config.algo not in ALGORITHMS:
        raise ValueError(f"algo must be one of {ALGORITHMS}, got {config.algo!r}")
    scen = resolve_scenario(scenario)
    if goal not in scen.region_names:
        raise ValueError(f"goal {goal!r} is not a region of {scen.name!r}: {scen.region_names}")
    torch.set_num_threads(int(config.threads))
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)

    hard = None
    callbacks: list[BaseCallback] = []
    if config.hard_fraction > 0:
        avoid = obstacles(scen)
        near = None
        if config.near_fraction > 0:
            near = NearStarts(scen, goal, config.near_margin, config.seed, avoid)
        hard = FailureStarts(scen, goal, config.seed, avoid, near, config.hard_probes)
        callbacks.append(FailureRefresh(hard, config.hard_every))

    def normalized(reward: RewardSpec, hard: FailureStarts | None) -> VecNormalize:
        venv = make_env(scen, goal, config, seed=config.seed, reward=reward, hard=hard)
        return VecNormalize(
            VecMonitor(venv), norm_obs=True, norm_reward=True, clip_obs=10.0, gamma=config.gamma
        )

    last_hard = hard if config.hard_last or config.warmup_steps == 0 else None
    last = list(callbacks) if last_hard is not None else []
    if config.algo == "ppo" and (config.lr_final is not None or config.ent_final is not None):
        decay = LinearDecay(config.warmup_steps, config.steps, config.lr_final, config.ent_final)
        last.append(decay)

    def bar(phase: str, total: int) -> list[BaseCallback]:
        # PPO collects whole rollouts of n_envs x n_steps: the bar's total is what it will run
        chunk = config.n_envs * int(config.ppo["n_steps"]) if config.algo == "ppo" else 1
        planned = -(-int(total) // chunk) * chunk
        return [PhaseBar(skill_name(goal), phase, planned)] if progress_bar else []

    start = time.perf_counter()
    if config.warmup_steps > 0:  # phase 1: episodes end on reaching (more starts per step)
        warm = normalized(config.warmup_reward, hard)
        model = _build_model(config, warm, tensorboard)
        model.learn(
            int(config.warmup_steps),
            callback=CallbackList(callbacks + bar("warm-up 1/2", config.warmup_steps)),
            tb_log_name=goal,
        )
        env = normalized(config.reward, last_hard)
        env.obs_rms = warm.obs_rms.copy()
        model.set_env(env)
        # at least one rollout in the last phase (tiny budgets: the warm-up's rollout may
        # already exceed the whole budget)
        rest = max(int(config.steps) - int(model.num_timesteps), 1)
        model.learn(
            rest,
            callback=CallbackList(last + bar("main 2/2", rest)),
            tb_log_name=goal,
            reset_num_timesteps=False,
        )
    else:
        env = normalized(config.reward, hard)
        model = _build_model(config, env, tensorboard)
        model.learn(
            int(config.steps),
            callback=CallbackList(last + bar("training 1/1", config.steps)),
            tb_log_name=goal,
        )
    wall = time.perf_counter() - start
    model_path = out / f"{goal}.zip"
    model.save(model_path)
    env.save(str(out / f"{goal}.vecnormalize.pkl"))
    training = TrainingInfo(
        algorithm=type(model).__name__,
        steps=int(model.num_timesteps),
        seed=int(config.seed),
        extra={
            "wall_time_s": round(wall, 1),
            "config": config.summary(),
            **(
                {"hard_starts": {"refreshes": hard.refreshes, "failure_rate": _finite(hard)}}
                if hard is not None
                else {}
            ),
            "versions": {
                "python": platform.python_version(),
                "torch": torch.__version__,
                "stable_baselines3": stable_baselines3.__version__,
            },
        },
    )
    goal_xy = tuple(scen.region(goal).centroid)
    skill_path = out / f"{goal}.safetensors"
    export = {"goal": goal, "goal_xy": goal_xy, "scenario_hash": scen.hash, "vec_normalize": env}
    export_skill(model, skill_path, training=training, **export)  # type: ignore[arg-type]
    report = success_report(
        load_skill(skill_path), scen, config.eval_states, config.eval_horizon, seed=TEST_SEED
    )
    training = replace(training, success_rate=report.success_rate)
    training.extra["evaluation"] = {
        "test_states": report.n_test,
        "test_seed": TEST_SEED,
        "horizon": report.horizon,
        "collision_rate": report.collision_rate,
        # None when no test state succeeded (NaN is not JSON: the loader would reject the file)
        "median_steps": report.median_steps if np.isfinite(report.median_steps) else None,
    }
    export_skill(model, skill_path, training=training, **export)  # type: ignore[arg-type]
    env.close()
    steps = int(model.num_timesteps)
    return SkillResult(goal, skill_path, model_path, steps, config.seed, wall, report.success_rate)


def _finite(hard: FailureStarts) -> float | None:
    """The pool's last failure rate, None before its first refresh (NaN is not JSON)."""
    rate = float(hard.failure_rate)
    return rate if np.isfinite(rate) else None


def train_all(
    scenario: ScenarioLike,
    out_dir: str | Path,
    config: TrainConfig = TrainConfig(),
    goals: Sequence[str] | None = None,
    *,
    progress_bar: bool = True,
    tensorboard: str | None = None,
    command: str = "",
    clearance_margins: Mapping[str, float] | None = None,
    scenario_source: str = "",
) -> list[SkillResult]:
    """Trains every skill ``goals`` (default :func:`skill_targets`) and merges them into the
    folder's manifest (``scenario_source``: the scenario's TOML file, recorded there for people,
    never opened). ``clearance_margins`` (goal -> margin) overrides the clearance-shaping margin
    of both reward phases for those goals (:func:`with_clearance_margin`)."""
    scen = resolve_scenario(scenario)
    targets = list(goals) if goals else skill_targets(scen)
    margins = dict(clearance_margins or {})
    if unknown := sorted(set(margins) - set(targets)):
        raise ValueError(f"clearance margins for goals that are not trained: {unknown}")
    results = []
    for goal in targets:
        cfg = with_clearance_margin(config, margins[goal]) if goal in margins else config
        res = train_skill(
            scen, goal, out_dir, cfg, progress_bar=progress_bar, tensorboard=tensorboard
        )
        print(
            f"{goal}: {res.steps} steps in {res.wall_time_s:.0f} s, "
            f"success {100 * res.success_rate:.1f}% -> {res.skill_path}",
            flush=True,
        )
        results.append(res)
    merge_manifest(
        out_dir,
        scenario=scen.name,
        scenario_hash=scen.hash,
        command=command,
        skills={skill_name(r.goal): (r.goal, r.skill_path.name) for r in results},
        scenario_source=scenario_source,
        scenario_toml=scen.to_toml(),
    )
    return results


def with_clearance_margin(config: TrainConfig, margin: float) -> TrainConfig:
    """``config`` with the clearance-shaping margin of both reward phases set to ``margin``."""
    if not margin > 0:
        raise ValueError(f"clearance margin must be positive, got {margin}")
    return replace(
        config,
        reward=replace(config.reward, clearance_margin=margin),
        warmup_reward=replace(config.warmup_reward, clearance_margin=margin),
    )


def _goal_margin(text: str) -> tuple[str, float]:
    """``GOAL=MARGIN`` of ``--clearance-margin-for``."""
    goal, sep, value = text.partition("=")
    try:
        margin = float(value)
    except ValueError:
        margin = float("nan")
    if not sep or not goal.strip() or not margin > 0:
        raise argparse.ArgumentTypeError(
            f"expected GOAL=MARGIN with a positive margin in metres, got {text!r}"
        )
    return goal.strip(), margin


def _ints(text: str) -> tuple[int, ...]:
    try:
        sizes = tuple(int(s) for s in text.split(",") if s.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated sizes, got {text!r}") from None
    if not sizes or min(sizes) < 1:
        raise argparse.ArgumentTypeError(f"layer sizes must be positive, got {text!r}")
    return sizes


def parser() -> argparse.ArgumentParser:
    """The command-line interface."""
    p = argparse.ArgumentParser(prog="python -m agents.train", description=__doc__.split("\n")[0])
    p.add_argument("--scenario", default="paper", help="built-in name or TOML path")
    p.add_argument("--out", required=True, help="output directory (skills, models, manifest)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--algo", choices=ALGORITHMS, default="ppo")
    p.add_argument("--steps", type=int, default=TrainConfig.steps, help="env steps per skill")
    p.add_argument(
        "--skills",
        default="",
        help="comma-separated goal regions (default: the targets the scenario's tasks name; "
        "skillweave train trains every target)",
    )
    p.add_argument("--net", type=_ints, default=TrainConfig.net, help="actor hidden sizes")
    p.add_argument("--critic-net", type=_ints, default=TrainConfig.critic_net)
    p.add_argument("--n-envs", type=int, default=TrainConfig.n_envs)
    p.add_argument("--max-episode-steps", type=int, default=TrainConfig.max_episode_steps)
    p.add_argument(
        "--warmup-steps",
        type=int,
        default=TrainConfig.warmup_steps,
        help="first phase with episodes ending on reaching (part of --steps)",
    )
    p.add_argument(
        "--near-fraction",
        type=float,
        default=TrainConfig.near_fraction,
        help="share of training episodes started near an obstacle or a wall",
    )
    p.add_argument(
        "--near-margin",
        type=float,
        default=TrainConfig.near_margin,
        help="width (m) of the band around the inflated obstacles and walls",
    )
    p.add_argument(
        "--collision-penalty",
        type=float,
        default=RewardSpec.collision_penalty,
        help="collision penalty of both reward phases",
    )
    p.add_argument(
        "--hard-fraction",
        type=float,
        default=TrainConfig.hard_fraction,
        help="share of training episodes started where the current policy fails",
    )
    p.add_argument(
        "--hard-every",
        type=int,
        default=TrainConfig.hard_every,
        help="rollouts between refreshes of the failure-start pool",
    )
    p.add_argument(
        "--hard-warmup-only",
        action="store_true",
        help="use the failure-start pool in the warm-up phase only",
    )
    p.add_argument(
        "--clearance-shaping",
        type=float,
        default=RewardSpec.clearance,
        help="scale k of the potential-based clearance shaping, both phases (0: off)",
    )
    p.add_argument(
        "--clearance-margin",
        type=float,
        default=RewardSpec.clearance_margin,
        help="band c (m) of the clearance shaping",
    )
    p.add_argument(
        "--clearance-margin-for",
        type=_goal_margin,
        action="append",
        default=[],
        metavar="GOAL=MARGIN",
        help="the clearance-shaping band of one skill (repeatable), e.g. l1=0.05",
    )
    p.add_argument(
        "--lr-final",
        type=float,
        default=None,
        help="PPO: learning rate reached linearly at the end of the last phase",
    )
    p.add_argument(
        "--ent-final",
        type=float,
        default=None,
        help="PPO: entropy coefficient reached linearly at the end of the last phase",
    )
    p.add_argument("--tensorboard", default=None, help="TensorBoard log directory")
    p.add_argument("--threads", type=int, default=TrainConfig.threads, help="torch threads")
    p.add_argument("--eval-states", type=int, default=TrainConfig.eval_states)
    p.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    p.add_argument(
        "--provable",
        action="store_true",
        help="train provable skills (agents.provable: distillation of an analytic teacher + "
        "DeepZ term)",
    )
    p.add_argument("--provable-weight", type=float, default=TrainConfig.provable_weight)
    p.add_argument("--provable-batches", type=int, default=TrainConfig.provable_batches)
    p.add_argument("--provable-box", type=float, default=TrainConfig.provable_box)
    p.add_argument(
        "--provable-teacher",
        choices=[t.value for t in Teacher],
        default=TrainConfig.provable_teacher.value,
        help="the analytic teacher distilled (agents.teacher)",
    )
    p.add_argument(
        "--provable-law-weight",
        type=float,
        default=TrainConfig.provable_law_weight,
        help="draw the states where the law teaches this many times as often (law_or_* teachers)",
    )
    p.add_argument(
        "--provable-fallback",
        default=None,
        metavar="FILE",
        help="law_in_tubes: the skill file taught outside the tubes (e.g. the paper's l1)",
    )
    p.add_argument(
        "--provable-tube",
        action="append",
        default=[],
        metavar="INIT:FILE@STEPS[+FILE@STEPS...][,KEY=VALUE...]",
        help="law_in_tubes: a leg whose tube the law teaches in: from the initial set INIT, the "
        "skill files for their steps in turn, then the law (repeat for several legs); the leg's "
        "own options: radii=INNER/OUTER, skip=K, rollouts=N, steps=N, noise=S[/S...]",
    )
    p.add_argument(
        "--provable-goal-band",
        default=None,
        metavar="INNER,OUTER|none",
        help="law_in_tubes: the law also teaches within INNER (m) of the goal, blended out by "
        "OUTER (default 0.3,0.6); none: the tubes only",
    )
    p.add_argument(
        "--provable-tube-obstacles",
        action=argparse.BooleanOptionalAction,
        default=TrainConfig.provable_tube_obstacles,
        help="law_in_tubes: teach the law in a tube only where its own loop keeps clear of the "
        "obstacles (--no-provable-tube-obstacles: wherever the tube is)",
    )
    p.add_argument(
        "--provable-init-from-fallback",
        action="store_true",
        help="law_in_tubes: start from the fallback's weights and normalisation",
    )
    p.add_argument(
        "--provable-tube-radii",
        default=None,
        metavar="INNER,OUTER",
        help="law_in_tubes: the law alone within INNER (m) of the tubes, the fallback beyond OUTER",
    )
    p.add_argument(
        "--provable-clip-aware",
        action="store_true",
        help="fit the clipped actions: saturated teacher actions only bound the net's outputs",
    )
    p.add_argument("--provable-lr", type=float, default=None, help="first learning rate")
    p.add_argument(
        "--provable-route-deepz",
        type=float,
        default=None,
        help="the DeepZ term's weight off the law's states, relative to on them",
    )
    p.add_argument(
        "--provable-dagger",
        default="",
        metavar="F[,F...]",
        help="fractions of the batches after which a DAgger round adds the net's own states",
    )
    add_finetune_arguments(p)
    return p


def add_finetune_arguments(p: argparse.ArgumentParser) -> None:
    """The options of PPO fine-tuning of provable skills (:mod:`agents.provable_finetune`), shared
    with ``skillweave train``."""
    from agents.provable_finetune import FinetuneConfig

    p.add_argument(
        "--provable-finetune",
        type=int,
        default=0,
        metavar="STEPS",
        help="provable skills: then fine-tune each by PPO for STEPS env steps with the DeepZ "
        "term and an anchor to the distilled net (agents.provable_finetune; 0: off)",
    )
    p.add_argument(
        "--provable-from",
        default=None,
        metavar="FILE",
        help="fine-tune this provable skill file instead of distilling first (one goal: the "
        "file's)",
    )
    p.add_argument(
        "--provable-anchor-weight",
        type=float,
        default=FinetuneConfig.anchor_weight,
        help="fine-tuning: weight of the imitation of the starting net on its own successful "
        "legs from the other targets (0: no anchor)",
    )


def finetune_config(
    args: argparse.Namespace, seed: int, threads: int, error: Callable[[str], Any]
) -> Any:
    """The :class:`agents.provable_finetune.FinetuneConfig` of the parsed options (None when
    ``--provable-finetune`` is 0); ``error`` reports a bad value (argparse's ``error``)."""
    from agents.provable_finetune import FinetuneConfig

    if args.provable_finetune < 0:
        error("--provable-finetune must be non-negative")
    if not (np.isfinite(args.provable_anchor_weight) and args.provable_anchor_weight >= 0):
        error("--provable-anchor-weight must be non-negative")
    if args.provable_from is not None and args.provable_finetune == 0:
        error("--provable-from needs --provable-finetune STEPS")
    if args.provable_from is not None and not Path(args.provable_from).is_file():
        error(f"--provable-from {args.provable_from}: no such file")
    if args.provable_finetune == 0:
        return None
    return FinetuneConfig(
        steps=args.provable_finetune,
        seed=seed,
        threads=threads,
        anchor_weight=args.provable_anchor_weight,
    )


def provable_config(config: TrainConfig) -> ProvableConfig:
    """The :class:`agents.provable.ProvableConfig` of ``config``'s seed, net, threads and
    ``provable_*`` options (the others at ``ProvableConfig``'s defaults)."""
    pc = ProvableConfig(
        seed=config.seed,
        net=tuple(config.net),
        batches=config.provable_batches,
        deepz_weight=config.provable_weight,
        box_half_width=config.provable_box,
        teacher=config.provable_teacher,
        law_weight=config.provable_law_weight,
        fallback=config.provable_fallback,
        tube_legs=config.provable_tubes,
        init_from_fallback=config.provable_init_from_fallback,
        saturation_aware=config.provable_clip_aware,
        dagger_at=config.provable_dagger,
        goal_band=config.provable_goal_band,
        tube_obstacles=config.provable_tube_obstacles,
        threads=config.threads,
    )
    if config.provable_tube_radii is not None:
        inner, outer = config.provable_tube_radii
        pc = replace(pc, tube_inner=inner, tube_outer=outer)
    if config.provable_learning_rate is not None:
        pc = replace(pc, learning_rate=config.provable_learning_rate)
    if config.provable_route_deepz is not None:
        pc = replace(pc, route_deepz_factor=config.provable_route_deepz)
    return pc


def train_provable_all(
    scenario: ScenarioLike,
    out_dir: str | Path,
    config: TrainConfig,
    goals: Sequence[str] | None = None,
    *,
    command: str = "",
    progress: bool = False,
    finetune: Any = None,
    start: str | Path | None = None,
) -> dict[str, dict[str, Any]]:
    """Trains a provable skill per goal (:func:`agents.provable.train_provable_skill`) with the
    seed, threads and ``provable_*`` options of ``config``, and merges them into the manifest.

    With ``finetune`` (an :class:`agents.provable_finetune.FinetuneConfig`) each distilled skill
    (kept as ``<goal>.distilled.safetensors``) is then fine-tuned by PPO into
    ``<goal>.safetensors``; with ``start`` (a skill file) that file is fine-tuned instead of
    distilling first (its goal is the one trained)."""
    from agents.provable import train_provable_skill
    from agents.provable_finetune import finetune_provable_skill, read_starting_net

    scen = resolve_scenario(scenario)
    targets = list(goals) if goals else skill_targets(scen)
    if start is not None:
        if finetune is None:
            raise ValueError("a starting skill file needs a fine-tuning configuration")
        goal = str(load_skill(start, scen.hash).goal)
        if goals and list(goals) != [goal]:
            raise ValueError(f"{start} reaches {goal!r}; the goals asked for are {list(goals)}")
        read_starting_net(start, scen, goal)
        targets = [goal]
    pc = provable_config(config)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    results = {}
    for goal in targets:
        path = out / f"{goal}.safetensors"
        if finetune is None:
            results[goal] = train_provable_skill(scen, goal, path, pc, progress=progress)
        else:
            first = Path(start) if start is not None else out / f"{goal}.distilled.safetensors"
            fits: dict[str, Any] = {}
            if start is None:
                fits["distilled"] = train_provable_skill(scen, goal, first, pc, progress=progress)
            fits["finetuned"] = finetune_provable_skill(
                scen, goal, first, path, finetune, progress=progress, eval_states=config.eval_states
            )
            results[goal] = fits
        print(f"{goal}: {results[goal]} -> {path}", flush=True)
    merge_manifest(
        out,
        scenario=scen.name,
        scenario_hash=scen.hash,
        command=command,
        skills={skill_name(g): (g, f"{g}.safetensors") for g in targets},
        scenario_toml=scen.to_toml(),
    )
    return results


Trainer: TypeAlias = Callable[..., list[SkillResult]]
"""What :func:`main` trains with: :func:`train_all`'s signature (``skillweave batch-train`` gives
:func:`skillweave.batch.train.train_parallel` on its backend)."""


def main(
    argv: Sequence[str] | None = None, *, trainer: Trainer | None = None, command: str = ""
) -> int:
    """Entry point of ``python -m agents.train``: parses ``argv`` and trains with ``trainer``
    (default :func:`train_all`); ``command``: the command line recorded in the manifest
    (default: ``python -m agents.train`` and ``argv``)."""
    p = parser()
    args = p.parse_args(argv)
    if min(args.steps, args.n_envs, args.threads, args.max_episode_steps) < 1:
        p.error("--steps, --n-envs, --max-episode-steps and --threads must be positive")
    if not 0 <= args.warmup_steps < args.steps:
        p.error("--warmup-steps must be in [0, --steps)")
    if not 0.0 <= args.near_fraction <= 1.0 or not args.near_margin > 0:
        p.error("--near-fraction must be in [0, 1] and --near-margin positive")
    if not args.collision_penalty >= 0:
        p.error("--collision-penalty must be non-negative")
    if not 0.0 <= args.hard_fraction <= 1.0 or args.hard_every < 1:
        p.error("--hard-fraction must be in [0, 1] and --hard-every positive")
    if not args.clearance_shaping >= 0 or not args.clearance_margin > 0:
        p.error("--clearance-shaping must be non-negative and --clearance-margin positive")
    for name in ("lr_final", "ent_final"):
        value = getattr(args, name)
        if value is not None and not (np.isfinite(value) and value >= 0):
            p.error(f"--{name.replace('_', '-')} must be non-negative, got {value}")
    base = TrainConfig()
    shaping = {
        "collision_penalty": args.collision_penalty,
        "clearance": args.clearance_shaping,
        "clearance_margin": args.clearance_margin,
    }
    config = TrainConfig(
        algo=args.algo,
        steps=args.steps,
        seed=args.seed,
        net=tuple(args.net),
        critic_net=tuple(args.critic_net),
        n_envs=args.n_envs,
        max_episode_steps=args.max_episode_steps,
        warmup_steps=args.warmup_steps,
        threads=args.threads,
        eval_states=args.eval_states,
        near_fraction=args.near_fraction,
        near_margin=args.near_margin,
        hard_fraction=args.hard_fraction,
        hard_every=args.hard_every,
        hard_last=not args.hard_warmup_only,
        lr_final=args.lr_final,
        ent_final=args.ent_final,
        reward=replace(base.reward, **shaping),
        warmup_reward=replace(base.warmup_reward, **shaping),
    )
    goals = [g.strip() for g in args.skills.split(",") if g.strip()]
    command = command or "python -m agents.train " + " ".join(
        shlex.quote(a) for a in (sys.argv[1:] if argv is None else argv)
    )
    margins = dict(args.clearance_margin_for)
    if len(margins) < len(args.clearance_margin_for):
        p.error("--clearance-margin-for names a goal twice")
    targets = goals or skill_targets(resolve_scenario(args.scenario))
    if unknown := sorted(set(margins) - set(targets)):
        p.error(
            f"--clearance-margin-for names goals that are not trained: {unknown} "
            f"(trained: {targets})"
        )
    start = time.perf_counter()
    if not args.provable and (args.provable_finetune or args.provable_from is not None):
        p.error("--provable-finetune and --provable-from need --provable")
    if args.provable:
        if not (np.isfinite(args.provable_weight) and args.provable_weight >= 0):
            p.error("--provable-weight must be non-negative")
        if args.provable_batches < 1:
            p.error("--provable-batches must be positive")
        if not (np.isfinite(args.provable_box) and args.provable_box > 0):
            p.error("--provable-box must be positive")
        if not (np.isfinite(args.provable_law_weight) and args.provable_law_weight > 0):
            p.error("--provable-law-weight must be positive")
        tubes = []
        for text in args.provable_tube:
            try:
                tubes.append(parse_tube_leg(text))
            except ValueError as exc:
                p.error(f"--provable-tube: {exc}")
        in_tubes = args.provable_teacher == Teacher.LAW_IN_TUBES.value
        if in_tubes and (args.provable_fallback is None or not tubes):
            p.error("--provable-teacher law_in_tubes needs --provable-fallback and --provable-tube")
        if not in_tubes and (args.provable_fallback or tubes or args.provable_init_from_fallback):
            p.error(
                "--provable-fallback, --provable-tube and --provable-init-from-fallback need "
                "--provable-teacher law_in_tubes"
            )
        for path in [args.provable_fallback or ""] + [f for leg in tubes for f, _ in leg.prefix]:
            if path and not Path(path).is_file():
                p.error(f"{path}: no such skill file")
        if args.provable_lr is not None and not (
            np.isfinite(args.provable_lr) and args.provable_lr > 0
        ):
            p.error("--provable-lr must be positive")
        if args.provable_route_deepz is not None and not (
            np.isfinite(args.provable_route_deepz) and args.provable_route_deepz >= 0
        ):
            p.error("--provable-route-deepz must be non-negative")
        try:
            dagger = tuple(float(f) for f in args.provable_dagger.split(",") if f.strip())
        except ValueError:
            p.error(f"--provable-dagger {args.provable_dagger!r}: not a list of fractions")

        def distances(flag: str, text: str, expected: str) -> tuple[float, float]:
            """``INNER,OUTER`` (m) with ``0 <= INNER < OUTER``, else a usage error naming it."""
            try:
                inner, outer = (float(v) for v in text.split(","))
            except ValueError:
                p.error(f"{flag} {text!r}: expected {expected}")
            if not (np.isfinite(outer) and 0 <= inner < outer):
                p.error(f"{flag} {text!r}: need 0 <= INNER < OUTER")
            return inner, outer

        radii = None
        if args.provable_tube_radii is not None:
            radii = distances("--provable-tube-radii", args.provable_tube_radii, "INNER,OUTER")
        if any(not 0 < f < 1 for f in dagger):
            p.error(f"--provable-dagger {args.provable_dagger!r}: fractions must lie in (0, 1)")
        band = TrainConfig.provable_goal_band
        if args.provable_goal_band is not None:
            text = args.provable_goal_band.strip()
            band = (
                None
                if text.lower() == "none"
                else distances("--provable-goal-band", text, "INNER,OUTER or none")
            )
        if not in_tubes and (
            args.provable_goal_band is not None
            or args.provable_tube_obstacles != TrainConfig.provable_tube_obstacles
        ):
            p.error(
                "--provable-goal-band and --no-provable-tube-obstacles need --provable-teacher "
                "law_in_tubes"
            )
        config = replace(
            config,
            provable=True,
            provable_weight=args.provable_weight,
            provable_batches=args.provable_batches,
            provable_box=args.provable_box,
            provable_teacher=Teacher(args.provable_teacher),
            provable_law_weight=args.provable_law_weight,
            provable_fallback=args.provable_fallback,
            provable_tubes=tuple(tubes),
            provable_init_from_fallback=args.provable_init_from_fallback,
            provable_learning_rate=args.provable_lr,
            provable_tube_radii=radii,
            provable_clip_aware=args.provable_clip_aware,
            provable_route_deepz=args.provable_route_deepz,
            provable_dagger=dagger,
            provable_goal_band=band,
            provable_tube_obstacles=args.provable_tube_obstacles,
        )
        fits = train_provable_all(
            args.scenario,
            args.out,
            config,
            goals or None,
            command=command,
            progress=not args.no_progress,
            finetune=finetune_config(args, args.seed, args.threads, p.error),
            start=args.provable_from,
        )
        total = time.perf_counter() - start
        print(json.dumps({"total_wall_time_s": round(total, 1), "skills": fits}))
        return 0
    results = (trainer or train_all)(
        args.scenario,
        args.out,
        config,
        goals or None,
        progress_bar=not args.no_progress,
        tensorboard=tensorboard_dir(args.tensorboard),
        command=command,
        clearance_margins=margins,
    )
    total = time.perf_counter() - start
    print(
        json.dumps(
            {
                "total_wall_time_s": round(total, 1),
                "skills": {r.goal: round(r.success_rate, 4) for r in results},
            }
        )
    )
    return 0


if __name__ == "__main__":
    from skillweave.cli_support import run_command

    raise SystemExit(run_command("python -m agents.train", main))
