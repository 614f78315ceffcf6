"""PPO fine-tuning of a provable skill (issue 15): the distilled net of :mod:`agents.provable` as
the starting actor, reinforcement learning to avoid the obstacles, and DeepZ's relaxation error
kept small by a regulariser so that the proof engine can still prove its closed loop.

What it owns: :class:`FinetuneConfig` and :func:`finetune_provable_skill`, which

- reads the starting skill file (6-40-40-2 ReLU, ``clip`` actions, ``goal_relative_v1``) and
  copies its layers into a stable-baselines3 PPO actor (``mlp_extractor.policy_net`` and
  ``action_net``) with a small initial log-std; the critic is new, and for the first
  ``critic_warmup`` of the steps only the critic (and nothing of the actor) is trained;
- trains on the project's env (:func:`agents.train.make_env` over :class:`envs.sb3.ReachVecEnv`:
  the last phase's shaped reward of the shipped recipe, :func:`agents.recipe.recipe_config`, with
  its start curriculum near the obstacles and from the current policy's failures) with the
  observation normalisation **fixed** to the file's mean and variance (a ``VecNormalize`` whose
  observation statistics never update, :class:`FrozenStats`; the return statistics for the
  reward scale do);
- after every PPO update runs ``reg_steps`` Adam steps on the actor alone (:class:`RegularisedPPO`)
  whose loss is ``deepz_weight`` × DeepZ's relaxation error
  (:func:`agents.provable.deepz_relaxation_error`) over boxes of random half-width up to
  ``box_half_width`` (x, y, θ) around states of the last rollout (× ``rollout_deepz``) and
  around the anchor states, mapped by the observation Jacobian as in
  :func:`agents.provable.train_provable_skill`, plus ``anchor_weight`` × the squared difference
  between the net and a held net (the starting one, or ``anchor_from``) on the anchor states:
  the held net's own noisy closed loops that reach the goal without a collision, from the other
  targets (where legs into this goal begin; ``anchor_others``) and from the ends of given
  prefix legs (:class:`AnchorLeg`, e.g. Sec. V's ξ3 from X0: the leg-1 tube, drawn
  ``leg_weight`` times as often), and the same states perturbed. The anchor is meant to keep
  the legs the proofs were made on while the RL changes the rest;
- writes the skill file with the file's normalisation and the fine-tuning summary in its metadata.

Measured in ``docs/proven.md`` ("PPO fine-tuning of the provable l1"; the variants in
``scripts/finetune_variants.py``): no variant both keeps the Sec. V proof and reaches Table 1's
95 %; the defaults are P1's options (proven in one of its two runs, 55.5 %).

Deterministic for a seed (torch on CPU, ``threads`` threads). ``python -m agents.train --provable
--provable-finetune STEPS`` reaches it (``--provable-from FILE`` starts from a skill file instead of
distilling first), and so does ``skillweave train --provable-finetune STEPS``.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import torch
from safetensors.numpy import load_file
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from stable_baselines3.common.running_mean_std import RunningMeanStd
from stable_baselines3.common.vec_env import VecMonitor, VecNormalize
from torch import nn

from agents.evaluate import TEST_SEED, rollout, success_report, test_states
from agents.export import (
    TrainingInfo,
    skill_from_layers,
    skill_metadata,
)
from agents.provable import observe, observe_jacobian, relu_clip_actor
from agents.starts import FailureRefresh, FailureStarts, NearStarts
from skillweave._core import Scenario, Skill, load_skill
from skillweave._types import F64


@dataclass(frozen=True)
class AnchorLeg:
    """A leg into the goal that a proof needs, held by the anchor: from uniform starts in the
    scenario's initial set ``init``, the skill file ``prefix`` for ``steps`` steps (the legs
    before it), then the held net (e.g. Sec. V: ``sec5``, the paper's ξ3, 7 steps)."""

    init: str
    prefix: str
    steps: int


@dataclass(frozen=True)
class FinetuneConfig:
    """Everything that determines a fine-tuning run (recorded in the skill's metadata)."""

    steps: int = 1_000_000
    seed: int = 0
    n_envs: int = 64
    n_steps: int = 128
    batch_size: int = 1024
    n_epochs: int = 10
    learning_rate: float = 1e-4
    gamma: float = 0.99
    gae_lambda: float = 0.95
    clip_range: float = 0.2
    ent_coef: float = 0.0
    max_grad_norm: float = 0.5
    critic_net: tuple[int, ...] = (128, 128)
    log_std_init: float = -1.5
    """Initial log-std of the Gaussian policy (the starting net is its mean)."""
    critic_warmup: float = 0.1
    """Share of the steps during which only the critic is trained (the actor and its log-std
    frozen; the updates after the rollouts that end within it)."""
    max_episode_steps: int = 60
    deepz_weight: float = 0.3
    box_half_width: float = 0.15
    rollout_deepz: float = 1.0
    """The DeepZ term's weight on the rollout's states relative to the anchor's (0: the term on
    the anchor states only, the RL free elsewhere)."""
    reg_steps: int = 8
    """Adam steps of the regulariser after each PPO update (0: none)."""
    reg_batch: int = 2048
    """Rollout states and anchor states per regulariser step (each)."""
    reg_learning_rate: float = 3e-4
    anchor_weight: float = 1.0
    """Weight of the squared distance to the starting net on the anchor states (0: none)."""
    anchor_rollouts: int = 1024
    anchor_steps: int = 40
    anchor_perturb: float = 0.1
    """Half-width (m, rad) of the perturbed copies of the anchor states."""
    anchor_legs: tuple[AnchorLeg, ...] = ()
    """Legs whose states join the anchor (:class:`AnchorLeg`; empty: the other targets only)."""
    leg_weight: float = 4.0
    """The states of ``anchor_legs`` are drawn this many times as often as the others."""
    anchor_others: bool = True
    """Anchor the closed loops from the other targets too (False: ``anchor_legs`` only)."""
    near_fraction: float = 0.3
    hard_fraction: float = 0.15
    threads: int = 1

    def summary(self) -> dict[str, Any]:
        doc = asdict(self)
        doc["critic_net"] = list(self.critic_net)
        return doc


MONITOR_STARTS = 300
"""Free starts of the progress lines' success figure."""


class FrozenStats(RunningMeanStd):
    """Observation statistics that never update: the file's normalisation, fixed."""

    def __init__(self, mean: F64, var: F64) -> None:
        super().__init__(shape=mean.shape)
        self.mean = np.asarray(mean, dtype=np.float64).copy()
        self.var = np.asarray(var, dtype=np.float64).copy()

    def update(self, arr: np.ndarray) -> None:
        """Nothing: the statistics are the skill file's."""

    def copy(self) -> FrozenStats:
        return FrozenStats(self.mean, self.var)


@dataclass(frozen=True)
class StartingNet:
    """The starting skill file's layers and normalisation."""

    weights: list[np.ndarray]
    biases: list[np.ndarray]
    normalize: dict[str, Any]
    goal_xy: tuple[float, float]
    path: str

    @property
    def std(self) -> F64:
        n = self.normalize
        return np.sqrt(np.asarray(n["var"], dtype=np.float64) + float(n["epsilon"]))

    def normalised(self, obs: F64) -> F64:
        n = self.normalize
        z = (obs - np.asarray(n["mean"], dtype=np.float64)) / self.std
        return np.asarray(np.clip(z, -n["clip"], n["clip"]), dtype=np.float64)


def read_starting_net(path: str | Path, scenario: Scenario, goal: str) -> StartingNet:
    """The layers of a provable skill file (the shipped layout; anything else a ValueError
    naming the file and the field)."""
    skill = load_skill(path, scenario.hash)
    where = f"{path}"
    if skill.goal != goal:
        raise ValueError(f"{where}: goal is {skill.goal!r}, the fine-tuning is for {goal!r}")
    if skill.activation != "relu" or skill.action_kind != "clip":
        raise ValueError(
            f"{where}: activation {skill.activation!r} / action.kind {skill.action_kind!r}; "
            "fine-tuning needs relu / clip (the PPO actor's)"
        )
    if skill.observation_id != "goal_relative_v1":
        raise ValueError(
            f"{where}: observation.id {skill.observation_id!r} is not goal_relative_v1"
        )
    meta = skill.metadata
    obs = meta["observation"]
    assert isinstance(obs, dict)
    normalize = obs.get("normalize")
    if not isinstance(normalize, dict):
        raise ValueError(f"{where}: observation.normalize is missing (the fixed normalisation)")
    params = obs["params"]
    tensors = load_file(str(path))
    n = len(skill.layer_sizes) - 1
    weights = [tensors[f"layers.{i}.weight"] for i in range(n)]
    biases = [tensors[f"layers.{i}.bias"] for i in range(n)]
    return StartingNet(
        weights, biases, dict(normalize), (float(params["goal_x"]), float(params["goal_y"])), where
    )


def anchor_states(
    scenario: Scenario, goal: str, net: StartingNet, config: FinetuneConfig
) -> tuple[F64, F64]:
    """The held net's own noisy closed loops (Rust rollouts of the file) from uniform starts in
    the other targets (with ``anchor_others``) and from the ends of ``config.anchor_legs``'
    prefixes, ``anchor_steps`` steps each, the rollouts that reach ``goal`` without a collision
    kept (all their states, the settling in the goal included), plus the same states perturbed
    by up to ``anchor_perturb``
    (see the module docs); and each state's sampling weight (``leg_weight`` on the legs')."""
    skill = load_skill(net.path, scenario.hash)
    rng = np.random.default_rng(config.seed + 7)
    others = [t.name for t in scenario.regions if t.kind == "target" and t.name != goal]
    groups: list[tuple[F64, float]] = []
    if others and config.anchor_others:
        k = max(config.anchor_rollouts // len(others), 1)
        parts = []
        for name in others:
            v = scenario.region(name).vertices
            xy = rng.uniform(np.min(v, 0), np.max(v, 0), size=(k, 2))
            parts.append(np.column_stack([xy, rng.uniform(-np.pi, np.pi, size=k)]))
        groups.append((np.vstack(parts), 1.0))
    for i, leg in enumerate(config.anchor_legs):
        if leg.init not in scenario.initial_sets:
            raise ValueError(f"anchor leg {i}: {leg.init!r} is not an initial set of the scenario")
        x0 = scenario.initial_sets[leg.init].sample(config.anchor_rollouts, config.seed + 13 + i)
        pre = rollout(load_skill(leg.prefix, scenario.hash), scenario, x0, leg.steps)
        groups.append((pre.states[-1][~pre.collided], config.leg_weight))
    states, weights = [], []
    for j, (starts, weight) in enumerate(groups):
        run = rollout(skill, scenario, starts, config.anchor_steps, seed=config.seed + 11 + j)
        kept = run.states[:, run.success].reshape(-1, 3)
        p = config.anchor_perturb
        states += [kept, kept + rng.uniform(-p, p, kept.shape)]
        weights += [np.full(2 * len(kept), weight)]
    if not states:
        return np.empty((0, 3)), np.empty(0)
    return np.vstack(states), np.concatenate(weights)


class RegularisedPPO(PPO):
    """PPO whose every update is followed by the regulariser's steps on the actor, and whose
    actor stays frozen during the critic's warm-up (see the module docs)."""

    regulariser: Regulariser | None = None
    critic_warmup: float = 0.0
    """Steps (not a share) of the critic's warm-up."""

    def train(self) -> None:
        actor = actor_parameters(self)
        frozen = self.num_timesteps <= self.critic_warmup
        if frozen:
            for p in actor:
                p.requires_grad_(False)
        super().train()
        if frozen:
            for p in actor:
                p.requires_grad_(True)
        elif self.regulariser is not None:
            self.regulariser.step(self)


def actor_layers_of(model: PPO) -> list[nn.Linear]:
    """The PPO actor's affine layers, in order (policy net, then action net)."""
    linears = [m for m in model.policy.mlp_extractor.policy_net if isinstance(m, nn.Linear)]
    head = model.policy.action_net
    assert isinstance(head, nn.Linear)
    return [*linears, head]


def actor_parameters(model: PPO) -> list[nn.Parameter]:
    """The actor's parameters and the log-std."""
    return [p for layer in actor_layers_of(model) for p in layer.parameters()] + [
        model.policy.log_std
    ]


def _forward(layers: list[nn.Linear], x: torch.Tensor) -> torch.Tensor:
    for i, layer in enumerate(layers):
        x = layer(x)
        if i + 1 < len(layers):
            x = torch.relu(x)
    return x


class Regulariser:
    """The DeepZ term on the last rollout's and the anchor's states plus the anchor's imitation
    of the starting net, minimised by its own Adam on the actor's layers."""

    def __init__(
        self,
        model: PPO,
        goal: str,
        net: StartingNet,
        anchors: F64,
        anchor_weights: F64,
        config: FinetuneConfig,
        teacher: StartingNet | None = None,
    ) -> None:
        from agents.provable import deepz_relaxation_error

        self._deepz = deepz_relaxation_error
        self.config = config
        self.goal = goal
        self.net = net
        self.layers = actor_layers_of(model)
        params = [p for layer in self.layers for p in layer.parameters()]
        self.opt = torch.optim.Adam(params, lr=config.reg_learning_rate)
        self.gen = torch.Generator().manual_seed(config.seed + 3)
        self.mean = np.asarray(net.normalize["mean"], dtype=np.float64)
        self.anchor = self._tensors(anchors)
        self.anchor_weights = torch.from_numpy(np.asarray(anchor_weights, dtype=np.float64))
        held = net if teacher is None else teacher
        start = [nn.Linear(w.shape[1], w.shape[0]) for w in held.weights]
        with torch.no_grad():
            for lin, w, b in zip(start, held.weights, held.biases, strict=True):
                lin.weight.copy_(torch.from_numpy(np.asarray(w, dtype=np.float32)))
                lin.bias.copy_(torch.from_numpy(np.asarray(b, dtype=np.float32)))
            # The held net's own (pre-clip) outputs, in its own normalisation.
            z = held.normalised(observe(anchors, held.goal_xy)).astype(np.float32)
            self.anchor_target = _forward(start, torch.from_numpy(z))
        self.last: dict[str, float] = {"deepz": float("nan"), "anchor": float("nan")}

    def _tensors(self, states: F64) -> tuple[torch.Tensor, torch.Tensor]:
        obs = self.net.normalised(observe(states, self.net.goal_xy))
        jac = observe_jacobian(states, self.net.goal_xy) / self.net.std[None, :, None]
        return (
            torch.from_numpy(obs.astype(np.float32)),
            torch.from_numpy(jac.astype(np.float32)),
        )

    def states_of(self, normalised: np.ndarray) -> F64:
        """The (x, y, θ) states behind normalised observations (the file's normalisation)."""
        raw = np.asarray(normalised, dtype=np.float64) * self.net.std + self.mean
        return np.column_stack([raw[:, 0], raw[:, 1], np.arctan2(raw[:, 3], raw[:, 2])])

    def _term(self, obs: torch.Tensor, jac: torch.Tensor) -> torch.Tensor:
        half = self.config.box_half_width * torch.rand((len(obs), 3), generator=self.gen)
        gens = jac * half.unsqueeze(1)
        return self._deepz(self.layers, obs, gens).mean()

    def step(self, model: PPO) -> None:
        """``reg_steps`` Adam steps on the last rollout's states and the anchors."""
        c = self.config
        if c.reg_steps < 1:
            return
        buf = model.rollout_buffer.observations.reshape(-1, 6)
        obs, jac = self._tensors(self.states_of(buf))
        na = len(self.anchor[0])
        for _ in range(c.reg_steps):
            idx = torch.randint(0, len(obs), (c.reg_batch,), generator=self.gen)
            term = self._term(obs[idx], jac[idx])
            loss = c.deepz_weight * c.rollout_deepz * term
            dz = float(term.detach())
            if na:
                ia = torch.multinomial(
                    self.anchor_weights, c.reg_batch, replacement=True, generator=self.gen
                )
                xa, ja = self.anchor[0][ia], self.anchor[1][ia]
                fit = ((_forward(self.layers, xa) - self.anchor_target[ia]) ** 2).mean()
                loss = loss + c.deepz_weight * self._term(xa, ja) + c.anchor_weight * fit
                self.last["anchor"] = float(fit.detach())
            self.opt.zero_grad()
            loss.backward()  # type: ignore[no-untyped-call]
            self.opt.step()
            self.last["deepz"] = dz


class Progress(BaseCallback):
    """One line per ``every`` rollouts: steps, the mean episode return, the success of the current
    deterministic actor from ``MONITOR_STARTS`` free starts (drawn with the run's seed, not the
    Table-1 test seed), the regulariser's terms."""

    def __init__(
        self,
        scenario: Scenario,
        net: StartingNet,
        every: int,
        regulariser: Regulariser,
        enabled: bool,
        seed: int,
    ) -> None:
        super().__init__()
        self.scenario, self.net, self.every, self.reg = scenario, net, every, regulariser
        self.enabled = enabled
        self.goal = regulariser.goal
        self.starts = test_states(scenario, self.goal, MONITOR_STARTS, seed + 101)
        self.rollouts = 0
        self.t0 = time.perf_counter()

    def success(self) -> float:
        """The current actor's success from the monitor starts (Rust rollouts, 200 steps)."""
        skill = current_skill(self.reg.layers, self.net, self.scenario, self.goal)
        return float(rollout(skill, self.scenario, self.starts, 200).success.mean())

    def _on_rollout_end(self) -> None:
        self.rollouts += 1
        if not self.enabled or self.rollouts % self.every:
            return
        infos = list(self.model.ep_info_buffer or [])
        ret = np.mean([e["r"] for e in infos]) if infos else float("nan")
        print(
            f"{self.goal} finetune {self.model.num_timesteps} steps: episode return {ret:.2f}, "
            f"monitor success {100 * self.success():.1f} %, "
            f"deepz {self.reg.last['deepz']:.4f}, anchor {self.reg.last['anchor']:.5f}, "
            f"{time.perf_counter() - self.t0:.0f} s",
            flush=True,
        )

    def _on_step(self) -> bool:
        return True


def current_skill(
    layers: list[nn.Linear],
    net: StartingNet,
    scenario: Scenario,
    goal: str,
    training: TrainingInfo | None = None,
) -> Skill:
    """The actor ``layers`` as a core skill with the starting file's normalisation (``training``:
    the metadata's training summary; default a placeholder)."""
    actor = relu_clip_actor(layers, "provable_ppo_finetune")
    meta = skill_metadata(
        actor,
        goal=goal,
        goal_xy=net.goal_xy,
        scenario_hash=scenario.hash,
        action_low=[-1.0, -1.0],
        action_high=[1.0, 1.0],
        training=training or TrainingInfo(algorithm="provable_ppo_finetune", steps=0, seed=0),
        normalize=dict(net.normalize),
    )
    return skill_from_layers(actor.weights, actor.biases, meta)


def finetune_provable_skill(
    scenario: Scenario,
    goal: str,
    start: str | Path,
    out: str | Path,
    config: FinetuneConfig,
    *,
    progress: bool = False,
    eval_states: int = 1200,
    anchor_from: str | Path | None = None,
) -> dict[str, Any]:
    """Fine-tunes the skill file ``start`` by PPO with the regulariser and writes ``out``; returns a
    summary (Table-1 success and collisions on ``eval_states`` test starts, the regulariser's
    last terms, seconds). ``anchor_from``: the skill file whose closed loops and actions the
    anchor holds (default ``start``; e.g. start from an obstacle-avoiding skill and anchor it to
    the provable one on its legs)."""
    from agents.recipe import goal_margins, recipe_config
    from agents.train import make_env, obstacles, with_clearance_margin

    t0 = time.perf_counter()
    torch.set_num_threads(config.threads)
    net = read_starting_net(start, scenario, goal)
    tc = recipe_config(config.steps, seed=config.seed, threads=config.threads)
    tc = replace(
        tc,
        warmup_steps=0,
        n_envs=config.n_envs,
        max_episode_steps=config.max_episode_steps,
        near_fraction=config.near_fraction,
        hard_fraction=config.hard_fraction,
    )
    if goal in (margins := goal_margins(scenario)):
        tc = with_clearance_margin(tc, margins[goal])
    avoid = obstacles(scenario)
    hard = None
    callbacks: list[BaseCallback] = []
    if config.hard_fraction > 0:
        near = NearStarts(scenario, goal, tc.near_margin, config.seed, avoid)
        hard = FailureStarts(scenario, goal, config.seed, avoid, near, tc.hard_probes)
        callbacks.append(FailureRefresh(hard, tc.hard_every))
    venv = make_env(scenario, goal, tc, seed=config.seed, reward=tc.reward, hard=hard)
    n = net.normalize
    env = VecNormalize(
        VecMonitor(venv),
        norm_obs=True,
        norm_reward=True,
        clip_obs=float(n["clip"]),
        gamma=config.gamma,
        epsilon=float(n["epsilon"]),
    )
    env.obs_rms = FrozenStats(np.asarray(n["mean"]), np.asarray(n["var"]))  # type: ignore[assignment]
    hidden = [w.shape[0] for w in net.weights[:-1]]
    model = RegularisedPPO(
        "MlpPolicy",
        env,
        seed=config.seed,
        device="cpu",
        verbose=0,
        n_steps=config.n_steps,
        batch_size=config.batch_size,
        n_epochs=config.n_epochs,
        learning_rate=config.learning_rate,
        gamma=config.gamma,
        gae_lambda=config.gae_lambda,
        clip_range=config.clip_range,
        ent_coef=config.ent_coef,
        max_grad_norm=config.max_grad_norm,
        policy_kwargs={
            "net_arch": {"pi": hidden, "vf": list(config.critic_net)},
            "activation_fn": nn.ReLU,
            "log_std_init": config.log_std_init,
        },
    )
    from stable_baselines3.common.logger import Logger

    model.set_logger(Logger(folder=None, output_formats=[]))
    with torch.no_grad():
        for layer, w, b in zip(actor_layers_of(model), net.weights, net.biases, strict=True):
            if tuple(layer.weight.shape) != w.shape:
                raise ValueError(f"{net.path}: layer shape {w.shape} != the actor's")
            layer.weight.copy_(torch.from_numpy(np.asarray(w, dtype=np.float32)))
            layer.bias.copy_(torch.from_numpy(np.asarray(b, dtype=np.float32)))
    teacher = net if anchor_from is None else read_starting_net(anchor_from, scenario, goal)
    if config.anchor_weight > 0:
        anchors, anchor_weights = anchor_states(scenario, goal, teacher, config)
    else:
        anchors, anchor_weights = np.empty((0, 3)), np.empty(0)
    reg = Regulariser(model, goal, net, anchors, anchor_weights, config, teacher)
    model.regulariser = reg
    model.critic_warmup = config.critic_warmup * config.steps
    every = max(1, 100_000 // (config.n_envs * config.n_steps))
    callbacks.append(Progress(scenario, net, every, reg, progress, config.seed))
    model.learn(config.steps, callback=CallbackList(callbacks))
    wall = time.perf_counter() - t0
    layers = actor_layers_of(model)
    weights = [lin.weight.detach().numpy().astype(np.float32) for lin in layers]
    moved = float(max(np.abs(w - s).max() for w, s in zip(weights, net.weights, strict=True)))
    summary: dict[str, Any] = {
        "start": Path(start).name,
        "anchor_from": Path(anchor_from).name if anchor_from is not None else None,
        "steps": int(model.num_timesteps),
        "anchor_states": len(anchors),
        # None before the regulariser's first step (NaN is not JSON)
        **{f"{k}_last": (v if np.isfinite(v) else None) for k, v in reg.last.items()},
        "max_weight_change": moved,
        "seconds": round(wall, 1),
    }
    info = TrainingInfo(
        algorithm="provable_ppo_finetune",
        steps=int(model.num_timesteps),
        seed=config.seed,
        extra={"finetune": config.summary(), "fit": summary},
    )
    current_skill(layers, net, scenario, goal, info).save(Path(out))
    env.close()
    if eval_states > 0:
        report = success_report(
            load_skill(out, scenario.hash), scenario, eval_states, 200, seed=TEST_SEED
        )
        summary["success_rate"] = report.success_rate
        summary["collision_rate"] = report.collision_rate
    return summary
