"""Skills trained to be provable (issue 15): a network of the shipped layout (``goal_relative_v1``
observation, VecNormalize-style clipped normalisation, 6-40-40-2 ReLU, clip-then-scale actions)
distilled from an analytic teacher (:mod:`agents.teacher`; by default the go-to-point law with
heading gain 0.3 and a slow-down while off its direction) with a penalty on DeepZ's relaxation
error.

The penalty is the verifier's own weakness, measured where the skill goes: for each training
state ``x`` a box of random half-widths up to ``box_half_width`` (x, y, θ) around it is mapped to
the normalised observation by the transform's Jacobian at ``x`` (a zonotope with three
generators), pushed through the network by DeepZ (Singh et al., NeurIPS 2018: a straddling ReLU
``l < 0 < u`` becomes ``λx + μ ± μ`` with ``λ = u/(u − l)``, ``μ = −λl/2``, the ``±μ`` a fresh
generator), and the part of the output radius that comes from those fresh generators is added
to the imitation loss with weight ``deepz_weight``. It is a training signal, not a bound (the
proof engine, ``rust_core/src/proof/``, computes the bounds). The measured starting point of
issue 15's probe 4: weight 0.3, boxes up to 0.15 wide, on every state of each batch. The term is
computed with each layer's fresh generators kept factored (:func:`deepz_relaxation_error`) and
the fit runs in float32: 4,000 batches of 4,096 in about 4 minutes on one shared core.

Why the teacher's gains: across a proof piece as wide as the noise tube near the goal (0.25 to
0.45 m), gain 1 sweeps the heading command through its whole clip range; gain 0.3 keeps it
inside the clips. Without a slow-down the first turn of the Sec. V leg (full speed at the
largest turn rate: a 1.5 m radius) takes the robot to the west edge of the goal; ``k_turn`` 0.2
tightens it so that the last approach is nearly centred (``docs/proven.md``, "What was tried").

The training states are those of noisy closed loops of the teacher (noise 1, 5 and 20 × V) from
uniform free starts and from the other targets, the same perturbed by up to ``perturb``, and a
share of uniform workspace states; the batches draw states within ``near_goal_radius`` of the
goal ``near_goal_weight`` times as often. With the obstacle-aware teacher
(``Teacher.LAW_OR_ROUTE``: the law where the law's own loop gets through, a route follower
elsewhere) the states the law teaches can be drawn ``law_weight`` times as often and carry the
DeepZ term at full weight (``route_deepz_factor`` elsewhere); ``dagger_at`` adds, part-way, the
states of the net's own noisy closed loop labelled by the teacher (DAgger, Ross, Gordon and
Bagnell, AISTATS 2011). Those options are measured in ``docs/proven.md`` ("What was tried");
the defaults are the shipped skill's recipe. Deterministic for a seed (torch on CPU, one thread
by default). ``train_provable_skill`` writes one skill file; ``python -m agents.train
--provable`` trains a set.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn

from agents.evaluate import rollout
from agents.export import ActorLayers, TrainingInfo, skill_metadata, write_skill
from agents.teacher import Teacher, TeacherLaw
from agents.unicycle import unicycle_step
from skillweave._core import Scenario, load_skill
from skillweave._types import F64

NORMALIZE_CLIP = 10.0
NORMALIZE_EPS = 1e-8


@dataclass(frozen=True)
class TubeLeg:
    """A leg into the goal that a proof needs (``Teacher.LAW_IN_TUBES``): from uniform starts in
    the scenario's initial set ``init``, the skill files of ``prefix`` for their steps in turn
    (the legs before it), then the law (e.g. Sec. V: ``sec5``, the paper's ξ3 for 7 steps)."""

    init: str
    prefix: tuple[tuple[str, int], ...]
    rollouts: int | None = None
    """This leg's law loops per noise scale (None: ``ProvableConfig.tube_rollouts``)."""
    noise: tuple[float, ...] | None = None
    """This leg's noise scales (× V) of the law loops (None: ``ProvableConfig.tube_noise``)."""
    steps: int | None = None
    """This leg's steps of the law loops (None: ``ProvableConfig.tube_steps``)."""
    radii: tuple[float, float] | None = None
    """This leg's tube ``(inner, outer)`` radii (m; None: ``ProvableConfig.tube_inner`` and
    ``tube_outer``)."""
    skip: int = 0
    """The law loops' first steps run but not kept as tube states (0: all kept; fewer than the
    loops' steps)."""

    def __post_init__(self) -> None:
        if self.rollouts is not None and self.rollouts < 1:
            raise ValueError(
                f"tube leg {self.init!r}: rollouts must be positive, got {self.rollouts}"
            )
        if self.steps is not None and self.steps < 1:
            raise ValueError(f"tube leg {self.init!r}: steps must be positive, got {self.steps}")
        if self.skip < 0 or (self.steps is not None and self.skip >= self.steps):
            raise ValueError(
                f"tube leg {self.init!r}: skip must be 0 <= skip < steps, got {self.skip}"
            )
        if self.radii is not None and not 0 <= self.radii[0] < self.radii[1]:
            raise ValueError(
                f"tube leg {self.init!r}: radii must be 0 <= inner < outer, got {self.radii}"
            )
        if self.noise is not None and (not self.noise or min(self.noise) < 0):
            raise ValueError(
                f"tube leg {self.init!r}: noise must be non-empty scales >= 0, got {self.noise}"
            )

    def loop_rollouts(self, config: ProvableConfig) -> int:
        """This leg's law loops per noise scale: its own, else the config's."""
        return config.tube_rollouts if self.rollouts is None else self.rollouts

    def loop_steps(self, config: ProvableConfig) -> int:
        """This leg's steps of the law loops: its own, else the config's."""
        return config.tube_steps if self.steps is None else self.steps

    def loop_noise(self, config: ProvableConfig) -> tuple[float, ...]:
        """This leg's noise scales (× V) of the law loops: its own, else the config's."""
        return config.tube_noise if self.noise is None else self.noise

    def summary(self) -> dict[str, Any]:
        doc: dict[str, Any] = {
            "init": self.init,
            "prefix": [[Path(p).name, k] for p, k in self.prefix],
        }
        # The per-leg overrides only where set (the metadata of the skills before them stays).
        for key in ("rollouts", "steps"):
            if getattr(self, key) is not None:
                doc[key] = getattr(self, key)
        if self.noise is not None:
            doc["noise"] = list(self.noise)
        if self.radii is not None:
            doc["radii"] = list(self.radii)
        if self.skip:
            doc["skip"] = self.skip
        return doc


TUBE_LEG_KEYS = ("radii", "skip", "rollouts", "steps", "noise")
"""The per-leg options of :func:`parse_tube_leg`, the :class:`TubeLeg` fields of the same names."""


def parse_tube_leg(text: str) -> TubeLeg:
    """``INIT:FILE@STEPS[+FILE@STEPS...][,KEY=VALUE...]`` as a :class:`TubeLeg` (a ValueError
    quoting the text and naming the part that is wrong). The keys are the leg's own options:
    ``radii=INNER/OUTER`` (m), ``skip=K``, ``rollouts=N``, ``steps=N`` and ``noise=S[/S...]``
    (scales of V), e.g. ``hardware:l2.safetensors@15,radii=0.45/1.0``."""
    head, *options = text.split(",")
    init, sep, rest = head.partition(":")
    if not sep or not init.strip() or not rest.strip():
        raise ValueError(f"{text!r}: expected INIT:FILE@STEPS[+FILE@STEPS...][,KEY=VALUE...]")
    prefix = []
    for k, part in enumerate(rest.split("+")):
        path, at, steps = part.rpartition("@")
        if not at or not path.strip():
            raise ValueError(f"{text!r}: prefix {k + 1} ({part!r}) is not FILE@STEPS")
        try:
            n = int(steps)
        except ValueError:
            raise ValueError(
                f"{text!r}: prefix {k + 1}: steps {steps!r} is not an integer"
            ) from None
        if n < 1:
            raise ValueError(f"{text!r}: prefix {k + 1}: steps must be positive, got {n}")
        prefix.append((path.strip(), n))
    fields: dict[str, Any] = {}
    for option in options:
        key, eq, value = (w.strip() for w in option.partition("="))
        if not eq or key not in TUBE_LEG_KEYS:
            raise ValueError(
                f"{text!r}: option {option!r} is not KEY=VALUE with KEY one of "
                f"{', '.join(TUBE_LEG_KEYS)}"
            )
        if key in fields:
            raise ValueError(f"{text!r}: option {key!r} given twice")
        try:
            if key in ("radii", "noise"):
                numbers = tuple(float(v) for v in value.split("/"))
                if key == "radii" and len(numbers) != 2:
                    raise ValueError
                fields[key] = numbers
            else:
                fields[key] = int(value)
        except ValueError:
            want = {"radii": "INNER/OUTER", "noise": "S[/S...]"}.get(key, "an integer")
            raise ValueError(f"{text!r}: option {key}: {value!r} is not {want}") from None
    try:
        return TubeLeg(init.strip(), tuple(prefix), **fields)
    except ValueError as exc:
        raise ValueError(f"{text!r}: {exc}") from None


@dataclass(frozen=True)
class ProvableConfig:
    """Everything that determines a provable skill (recorded in its metadata)."""

    seed: int = 0
    net: tuple[int, ...] = (40, 40)
    batches: int = 4000
    batch_size: int = 4096
    deepz_batch: int = 4096
    """States per batch whose boxes enter the DeepZ term (the first of the batch)."""
    learning_rate: float = 3e-3
    learning_rate_final: float = 1e-4
    deepz_weight: float = 0.3
    box_half_width: float = 0.15
    noise_scales: tuple[float, ...] = (1.0, 5.0, 20.0)
    rollouts: int = 2048
    rollout_steps: int = 40
    perturb: float = 0.3
    uniform_fraction: float = 0.3
    teacher: Teacher = Teacher.GO_TO_POINT
    """The law distilled (:mod:`agents.teacher`)."""
    k_ang: float = 0.3
    """The teacher's heading gain (``GoToPoint``'s ``k_ang``; the saturations stay)."""
    k_turn: float = 0.2
    """The teacher's slow-down while off its direction (:mod:`agents.teacher`; 0: none)."""
    near_goal_weight: float = 4.0
    """States within ``near_goal_radius`` of the goal's centroid are drawn this many times as
    often as the others (the last approach, where the proofs failed; 1: uniform)."""
    near_goal_radius: float = 1.5
    law_clearance: float = 0.1
    """``LAW_OR_ROUTE``: the clearance the law's own loop must keep to be the teacher."""
    law_weight: float = 1.0
    """States where the law teaches are drawn this many times as often as those where the
    route follower does (on top of ``near_goal_weight``; 1: the same)."""
    route_deepz_factor: float = 0.1
    """The DeepZ term's weight on the states where the route follower teaches, relative to the
    law's states (the proofs run where the law teaches; 1: the same everywhere)."""
    dagger_at: tuple[float, ...] = ()
    """Fractions of the batches after which the net's own noisy closed loop is rolled out from
    fresh starts (as the training states' starts, seeded apart) and the states it visits are
    added, labelled by the teacher (DAgger; empty: off)."""
    dagger_steps: int = 100
    """Steps of each of those rollouts."""
    dagger_legs: tuple[str, ...] = ()
    """``LAW_IN_TUBES``: the tube legs (by ``TubeLeg.init``) whose starts also seed each DAgger
    round: the net's own noisy loop from the leg's starts (the ends of its prefix, as its tube's)
    for the leg's steps at each of its noise scales, labelled by the teacher (empty: off)."""
    fallback: str | None = None
    """``LAW_IN_TUBES``: the skill file taught outside the tubes (e.g. the paper's l1)."""
    tube_legs: tuple[TubeLeg, ...] = ()
    """``LAW_IN_TUBES``: the legs whose law tubes the law teaches in (:class:`TubeLeg`)."""
    tube_rollouts: int = 1000
    """Noisy law loops per tube leg (and per noise scale of ``tube_noise``)."""
    tube_steps: int = 35
    tube_noise: tuple[float, ...] = (1.0, 3.0)
    """Noise scales (× V) of the tube loops."""
    tube_inner: float = 0.25
    tube_outer: float = 0.5
    heading_scale: float = 0.5
    goal_band: tuple[float, float] | None = (0.3, 0.6)
    """``LAW_IN_TUBES``: the law also teaches near the goal (``TeacherLaw.goal_band``)."""
    tube_obstacles: bool = True
    """``LAW_IN_TUBES``: only where the law's own loop keeps clear of the obstacles too."""
    saturation_aware: bool = False
    """Fit the clipped action: where the teacher's action is saturated (±1) the net's output is
    only kept from the inside of the clip range, ``max(0, 1 ∓ h)²``, not pulled to ±1 (an
    RL-trained fallback's outputs lie far beyond the clip; off: ``(h − y)²`` everywhere, the
    shipped recipe)."""
    init_from_fallback: bool = False
    """Start from the fallback's weights and normalisation (else a fresh net, the normalisation
    of the training states)."""
    threads: int = 1

    def summary(self) -> dict[str, Any]:
        doc = asdict(self)
        doc["tube_legs"] = [leg.summary() for leg in self.tube_legs]
        doc["tube_noise"] = list(self.tube_noise)
        if self.fallback is not None:
            doc["fallback"] = Path(self.fallback).name
        doc["net"] = list(self.net)
        doc["noise_scales"] = list(self.noise_scales)
        doc["dagger_at"] = list(self.dagger_at)
        doc["dagger_legs"] = list(self.dagger_legs)
        doc["teacher"] = self.teacher.value
        return doc


def observe(states: F64, goal: tuple[float, float]) -> F64:
    """``goal_relative_v1`` of (N, 3) states: ``[x, y, cos θ, sin θ, R(−θ)(g − p)]``."""
    x, y, th = states[:, 0], states[:, 1], states[:, 2]
    c, s = np.cos(th), np.sin(th)
    dx, dy = goal[0] - x, goal[1] - y
    return np.stack([x, y, c, s, c * dx + s * dy, -s * dx + c * dy], axis=1)


def observe_jacobian(states: F64, goal: tuple[float, float]) -> F64:
    """(N, 6, 3) Jacobians of :func:`observe`."""
    x, y, th = states[:, 0], states[:, 1], states[:, 2]
    c, s = np.cos(th), np.sin(th)
    dx, dy = goal[0] - x, goal[1] - y
    j = np.zeros((len(states), 6, 3))
    j[:, 0, 0] = 1.0
    j[:, 1, 1] = 1.0
    j[:, 2, 2] = -s
    j[:, 3, 2] = c
    j[:, 4, 0], j[:, 4, 1], j[:, 4, 2] = -c, -s, -s * dx + c * dy
    j[:, 5, 0], j[:, 5, 1], j[:, 5, 2] = s, -c, -c * dx - s * dy
    return j


def teacher_law(scenario: Scenario, goal: str, config: ProvableConfig) -> TeacherLaw:
    """The teacher ``config`` names for ``goal`` (for ``LAW_IN_TUBES`` with its tubes,
    :func:`tube_states`)."""
    extra: dict[str, Any] = {}
    if config.teacher is Teacher.LAW_IN_TUBES:
        if config.fallback is None or not config.tube_legs:
            raise ValueError(
                f"the {Teacher.LAW_IN_TUBES.value} teacher needs ProvableConfig.fallback and "
                "tube_legs"
            )
        legs = tube_states_by_leg(scenario, goal, config)
        default = (config.tube_inner, config.tube_outer)
        radii = [
            np.tile(default if leg.radii is None else leg.radii, (len(x), 1))
            for leg, x in zip(config.tube_legs, legs, strict=True)
        ]
        per_leg = any(leg.radii is not None for leg in config.tube_legs)
        extra = {
            "fallback": load_skill(config.fallback, scenario.hash),
            "tubes": np.vstack(legs),
            "tube_inner": config.tube_inner,
            "tube_outer": config.tube_outer,
            "tube_radii": np.vstack(radii) if per_leg else None,
            "heading_scale": config.heading_scale,
            "goal_band": config.goal_band,
            "tube_obstacles": config.tube_obstacles,
        }
    return TeacherLaw(
        scenario,
        goal,
        config.teacher,
        config.k_ang,
        config.k_turn,
        law_clearance=config.law_clearance,
        **extra,
    )


def tube_states(scenario: Scenario, goal: str, config: ProvableConfig) -> F64:
    """All the states of :func:`tube_states_by_leg`, stacked."""
    return np.vstack(tube_states_by_leg(scenario, goal, config))


def tube_states_by_leg(scenario: Scenario, goal: str, config: ProvableConfig) -> list[F64]:
    """Per :class:`TubeLeg`, the states of its ``LAW_IN_TUBES`` tube: ``tube_rollouts`` uniform
    starts in its initial set taken through its prefix skills (Rust rollouts, noise on; those
    that collide dropped), then the walls-only law (``LAW_OR_TURN`` with the config's gains)
    for ``tube_steps`` steps under uniform noise of each scale of ``tube_noise`` (the leg's own
    ``rollouts``, ``steps``, ``noise`` where it sets them); all the law's states."""
    law = TeacherLaw(
        scenario,
        goal,
        Teacher.LAW_OR_TURN,
        config.k_ang,
        config.k_turn,
        law_clearance=config.law_clearance,
    )
    r = scenario.robot
    u_max = np.array([r.u1_max, r.u2_max])
    rng = np.random.default_rng(config.seed + 101)
    out: list[F64] = []
    for i, leg in enumerate(config.tube_legs):
        x = leg_starts(scenario, config, i, config.seed + 103 + i)
        steps = leg.loop_steps(config)
        if leg.skip >= steps:
            raise ValueError(f"tube leg {i}: skip {leg.skip} is not below its {steps} steps")
        seen = []
        for scale in leg.loop_noise(config):
            v = scale * r.noise_bound
            y = x.copy()
            for k in range(steps):
                if k >= leg.skip:
                    seen.append(y)
                y = unicycle_step(y, law.actions(y) * u_max, rng.uniform(-v, v, y.shape), r.tau)
        out.append(np.vstack(seen))
    return out


def leg_starts(scenario: Scenario, config: ProvableConfig, i: int, seed: int) -> F64:
    """The starts of tube leg ``i``'s law loops: its rollouts (the leg's or the config's) uniform
    in its initial set (drawn with ``seed``), taken through its prefix skills (Rust rollouts,
    noise on; those that collide dropped)."""
    leg = config.tube_legs[i]
    if leg.init not in scenario.initial_sets:
        raise ValueError(f"tube leg {i}: {leg.init!r} is not an initial set of the scenario")
    x = scenario.initial_sets[leg.init].sample(leg.loop_rollouts(config), seed)
    for j, (path, steps) in enumerate(leg.prefix):
        run = rollout(load_skill(path, scenario.hash), scenario, x, steps, seed=config.seed + j)
        x = np.ascontiguousarray(run.states[-1][~run.collided])
    return x


def rollout_starts(
    scenario: Scenario, goal: str, n: int, seed: int, rng: np.random.Generator
) -> F64:
    """``n`` starts: uniform free ones outside ``goal`` (drawn with ``seed``) and, half of them,
    uniform in the other targets (where legs into this goal begin; drawn from ``rng``), headings
    uniform."""
    starts = scenario.sample_free(n, seed, exclude=[goal])
    others = [t.name for t in scenario.regions if t.kind == "target" and t.name != goal]
    if others:
        # Half of the starts in the other targets (where legs into this goal begin).
        pts = []
        for name in others:
            lo, hi = (
                np.min(scenario.region(name).vertices, 0),
                np.max(scenario.region(name).vertices, 0),
            )
            k = n // (2 * len(others))
            xy = rng.uniform(lo, hi, size=(k, 2))
            pts.append(np.column_stack([xy, rng.uniform(-np.pi, np.pi, size=k)]))
        starts = np.vstack([starts[: n - sum(len(p) for p in pts)], *pts])
    return starts


def training_states(
    scenario: Scenario, goal: str, config: ProvableConfig, law: TeacherLaw | None = None
) -> F64:
    """The states the skill is fitted on (see the module docs; with ``LAW_IN_TUBES`` the tube
    states too)."""
    law = teacher_law(scenario, goal, config) if law is None else law
    rng = np.random.default_rng(config.seed)
    r = scenario.robot
    u_max = (r.u1_max, r.u2_max)
    starts = rollout_starts(scenario, goal, config.rollouts, config.seed, rng)
    visited = []
    for scale in config.noise_scales:
        x = starts.copy()
        v = scale * r.noise_bound
        for _ in range(config.rollout_steps):
            visited.append(x)
            u = law.actions(x) * np.array(u_max)
            x = unicycle_step(x, u, rng.uniform(-v, v, x.shape), r.tau)
    if law.tubes is not None:
        visited.append(law.tubes)
    visited_arr = np.vstack(visited)
    p = config.perturb
    perturbed = visited_arr + rng.uniform(-p, p, visited_arr.shape)
    x0, x1, y0, y1 = scenario.bounds
    m = int(config.uniform_fraction / (1 - config.uniform_fraction) * 2 * len(visited_arr))
    uniform = np.column_stack(
        [rng.uniform(x0, x1, m), rng.uniform(y0, y1, m), rng.uniform(-np.pi, np.pi, m)]
    )
    return np.vstack([visited_arr, perturbed, uniform])


def _relax(c: torch.Tensor, rad: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """DeepZ's slope ``λ`` and offset ``μ`` per neuron of pre-activation centre ``c`` and
    radius ``rad`` (stable neurons: ``λ`` 0 or 1, ``μ`` 0)."""
    lo, hi = c - rad, c + rad
    strad = (lo < 0) & (hi > 0)
    lam = torch.where(strad, hi / (hi - lo).clamp_min(1e-12), (lo >= 0).to(c.dtype))
    mu = torch.where(strad, -lam * lo / 2, torch.zeros_like(c))
    return lam, mu


def _fresh_radius(m: torch.Tensor, mu: torch.Tensor) -> torch.Tensor:
    """Per neuron, the radius ``Σ_k |m_ik| μ_k`` of a block of fresh generators ``m · diag(μ)``
    (``m`` shared (n, k) or per sample (B, n, k); ``μ ≥ 0``)."""
    return mu @ m.abs().T if m.dim() == 2 else (m.abs() * mu.unsqueeze(-2)).sum(-1)


def deepz_relaxation_error(
    layers: list[nn.Linear], centre: torch.Tensor, gens: torch.Tensor
) -> torch.Tensor:
    """Per sample, the output radius (summed over outputs) contributed by DeepZ's fresh
    generators of straddling ReLUs, for the input zonotope ``centre`` (B, n) + ``gens``
    (B, n, k).

    The fresh generators of one layer are kept factored, as a matrix times ``diag(μ)`` with the
    matrix shared by the batch until a later layer's slopes enter it (and those slopes only
    folded into the next weight matrix), so no (B, n, n) tensor is formed for two hidden layers:
    about 10× faster than materialising the generators, the same values."""
    c, g = centre, gens
    # Per layer of fresh symbols: (slopes pending from the last ReLU or None, matrix, μ).
    blocks: list[tuple[torch.Tensor | None, torch.Tensor, torch.Tensor]] = []
    for i, layer in enumerate(layers):
        w = layer.weight
        c = c @ w.T + layer.bias
        g = torch.matmul(w, g)
        blocks = [
            (None, torch.matmul(w if lam is None else w * lam.unsqueeze(-2), m), mu)
            for lam, m, mu in blocks
        ]
        if i + 1 == len(layers):
            break
        rad = g.abs().sum(-1)
        for _, m, mu in blocks:
            rad = rad + _fresh_radius(m, mu)
        lam, mu = _relax(c, rad)
        c = lam * c + mu
        g = lam.unsqueeze(-1) * g
        blocks = [(lam, m, mu_k) for _, m, mu_k in blocks]
        blocks.append((None, torch.eye(c.shape[-1], dtype=c.dtype), mu))
    total = torch.zeros(centre.shape[0], dtype=centre.dtype)
    for _, m, mu in blocks:
        total = total + _fresh_radius(m, mu).sum(-1)
    return total


def _fit_error(h: torch.Tensor, y: torch.Tensor, saturation_aware: bool) -> torch.Tensor:
    """Per entry, the squared error of the net's outputs ``h`` against the teacher's actions
    ``y`` (``ProvableConfig.saturation_aware``)."""
    if not saturation_aware:
        return (h - y) ** 2
    hi, lo = y >= 1.0 - 1e-5, y <= -1.0 + 1e-5
    err = torch.where(hi, torch.relu(1.0 - h), torch.where(lo, torch.relu(h + 1.0), h - y))
    return err**2


def _init_from(
    scenario: Scenario, goal: str, config: ProvableConfig, layers: list[nn.Linear]
) -> tuple[F64, F64]:
    """Copies the fallback's weights into ``layers``; returns its normalisation's mean and
    variance (a ValueError naming the file where its layout is not the shipped one)."""
    from agents.provable_finetune import read_starting_net

    if config.fallback is None:
        raise ValueError("init_from_fallback needs ProvableConfig.fallback")
    net = read_starting_net(config.fallback, scenario, goal)
    shapes = [tuple(w.shape) for w in net.weights]
    want = [tuple(layer.weight.shape) for layer in layers]
    if shapes != want:
        raise ValueError(f"{config.fallback}: layer shapes {shapes}, the net's are {want}")
    with torch.no_grad():
        for layer, w, b in zip(layers, net.weights, net.biases, strict=True):
            layer.weight.copy_(torch.from_numpy(np.asarray(w, dtype=np.float32)))
            layer.bias.copy_(torch.from_numpy(np.asarray(b, dtype=np.float32)))
    n = net.normalize
    return np.asarray(n["mean"], dtype=np.float64), np.asarray(n["var"], dtype=np.float64)


def relu_clip_actor(layers: list[nn.Linear], algorithm: str) -> ActorLayers:
    """The float32 weights and biases of ``layers`` as the shipped layout's actor (ReLU hidden
    layers, clip-then-scale actions), recorded as trained by ``algorithm``."""
    return ActorLayers(
        weights=[layer.weight.detach().numpy().astype(np.float32) for layer in layers],
        biases=[layer.bias.detach().numpy().astype(np.float32) for layer in layers],
        activation="relu",
        action_kind="clip",
        algorithm=algorithm,
    )


def train_provable_skill(
    scenario: Scenario,
    goal: str,
    out: str | Path,
    config: ProvableConfig,
    *,
    progress: bool = False,
) -> dict[str, Any]:
    """Fits the provable skill for ``goal`` and writes ``out`` (a skill file); returns a summary
    (imitation rms per action, the DeepZ term at the start and end, seconds)."""
    start = time.perf_counter()
    torch.manual_seed(config.seed)
    torch.set_num_threads(config.threads)
    cx, cy = scenario.region(goal).centroid
    g = (float(cx), float(cy))
    names = [leg.init for leg in config.tube_legs]
    for name in config.dagger_legs:
        if name not in names:
            raise ValueError(f"dagger_legs: {name!r} is not a tube leg (the legs: {names})")
    # The legs of that name (a leg given twice seeds DAgger once, from its first).
    dagger_legs = sorted({names.index(name) for name in config.dagger_legs})
    law = teacher_law(scenario, goal, config)
    states = training_states(scenario, goal, config, law)
    obs = observe(states, g)
    mean, var = obs.mean(0), obs.var(0)
    sizes = [6, *config.net, 2]
    layers = [
        nn.Linear(a, b, dtype=torch.float32) for a, b in zip(sizes[:-1], sizes[1:], strict=True)
    ]
    if config.init_from_fallback:
        mean, var = _init_from(scenario, goal, config, layers)
    std = np.sqrt(var + NORMALIZE_EPS)

    def forward(x: torch.Tensor) -> torch.Tensor:
        for i, layer in enumerate(layers):
            x = layer(x)
            if i + 1 < len(layers):
                x = torch.relu(x)
        return x

    def normalised(x: F64) -> F64:
        z = np.clip((observe(x, g) - mean) / std, -NORMALIZE_CLIP, NORMALIZE_CLIP)
        return np.asarray(z, dtype=np.float64)

    def tensors(x: F64) -> tuple[torch.Tensor, ...]:
        """Observations, Jacobians, targets, batch weights and DeepZ weights of states ``x``."""
        target, by_law = law.split(x)
        near = np.hypot(x[:, 0] - g[0], x[:, 1] - g[1]) < config.near_goal_radius
        pick = np.where(near, config.near_goal_weight, 1.0) * np.where(
            by_law, config.law_weight, 1.0
        )
        dz = np.where(by_law, 1.0, config.route_deepz_factor)
        arrays = (normalised(x), observe_jacobian(x, g) / std[None, :, None], target, dz)
        # float32 like the file's weights (about 2x faster than float64 on this CPU); the
        # sampling weights stay float64.
        o, j, y, d = (torch.from_numpy(np.asarray(v, dtype=np.float32)) for v in arrays)
        return o, j, y, torch.from_numpy(pick), d

    def net_loop(x: F64, steps: int, v: float, rng: np.random.Generator) -> list[F64]:
        """States of the net's own closed loop from ``x`` under uniform noise of bound ``v``
        (those that collide dropped)."""
        u_max = np.array([scenario.robot.u1_max, scenario.robot.u2_max])
        seen = []
        for _ in range(steps):
            seen.append(x)
            with torch.no_grad():
                a = forward(torch.from_numpy(normalised(x).astype(np.float32))).clamp(-1, 1)
            u = a.numpy().astype(np.float64) * u_max
            x = unicycle_step(x, u, rng.uniform(-v, v, x.shape), scenario.robot.tau)
            x = x[~scenario.in_collision(np.ascontiguousarray(x[:, :2]))]
        return seen

    def own_loop(seed: int) -> F64:
        """States of the net's own noisy closed loop from fresh starts (DAgger) and, per leg of
        ``dagger_legs``, from that leg's starts at its noise scales."""
        rng = np.random.default_rng(seed)
        x = rollout_starts(scenario, goal, config.rollouts, seed, rng)
        seen = net_loop(x, config.dagger_steps, scenario.robot.noise_bound, rng)
        for i in dagger_legs:
            leg = config.tube_legs[i]
            starts = leg_starts(scenario, config, i, seed + 1000 + i)
            steps = leg.loop_steps(config)
            for scale in leg.loop_noise(config):
                seen += net_loop(starts, steps, scale * scenario.robot.noise_bound, rng)
        return np.vstack(seen)

    o_t, j_t, y_t, w_t, d_t = tensors(states)
    params = [p for layer in layers for p in layer.parameters()]
    opt = torch.optim.Adam(params, lr=config.learning_rate)
    decay = (config.learning_rate_final / config.learning_rate) ** (1.0 / max(config.batches, 1))
    sched = torch.optim.lr_scheduler.ExponentialLR(opt, decay)
    gen = torch.Generator().manual_seed(config.seed)
    history = []
    dagger = {round(f * config.batches): k for k, f in enumerate(config.dagger_at)}
    for b in range(config.batches):
        if b in dagger:
            more = own_loop(config.seed + 1 + dagger[b])
            extra = tensors(more)
            o_t, j_t, y_t, w_t, d_t = (
                torch.cat([u, v]) for u, v in zip((o_t, j_t, y_t, w_t, d_t), extra, strict=True)
            )
            states = np.vstack([states, more])
            if progress:
                print(f"{goal} batch {b}: {len(more)} states of its own loop added", flush=True)
        idx = torch.multinomial(w_t, config.batch_size, replacement=True, generator=gen)
        x = o_t[idx]
        h = forward(x)
        mse = _fit_error(h, y_t[idx], config.saturation_aware).mean()
        # The term is measured in every run (reported), and enters the loss with its weight.
        nb = min(config.deepz_batch, config.batch_size)
        half = config.box_half_width * torch.rand((nb, 3), generator=gen)
        gens = j_t[idx[:nb]] * half.unsqueeze(1)
        term = (deepz_relaxation_error(layers, x[:nb], gens) * d_t[idx[:nb]]).mean()
        loss = mse + config.deepz_weight * term
        opt.zero_grad()
        loss.backward()  # type: ignore[no-untyped-call]
        opt.step()
        sched.step()
        if b % 100 == 0 or b == config.batches - 1:
            history.append((b, mse.item(), term.item()))
            if progress:
                print(f"{goal} batch {b}: mse {float(mse):.5f} deepz {float(term):.4f}", flush=True)
    with torch.no_grad():
        rms = torch.sqrt(((forward(o_t).clamp(-1, 1) - y_t) ** 2).mean(0)).numpy()
    seconds = time.perf_counter() - start
    summary = {
        "imitation_rms": [float(v) for v in rms],
        "deepz_first": history[0][2],
        "deepz_last": history[-1][2],
        "mse_first": history[0][1],
        "mse_last": history[-1][1],
        "seconds": round(seconds, 1),
        "states": len(states),
    }
    actor = relu_clip_actor(layers, "provable_distillation")
    meta = skill_metadata(
        actor,
        goal=goal,
        goal_xy=g,
        scenario_hash=scenario.hash,
        action_low=[-1.0, -1.0],
        action_high=[1.0, 1.0],
        training=TrainingInfo(
            algorithm="provable_distillation",
            steps=config.batches * config.batch_size,
            seed=config.seed,
            extra={"provable": config.summary(), "fit": summary},
        ),
        normalize={
            "mean": [float(v) for v in mean],
            "var": [float(v) for v in var],
            "clip": NORMALIZE_CLIP,
            "epsilon": NORMALIZE_EPS,
        },
    )
    write_skill(out, actor.weights, actor.biases, meta)
    return summary
