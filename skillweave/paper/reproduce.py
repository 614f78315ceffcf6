"""Reproduce the paper's experiments (Sec. V, Appendices A-B) and the sim-to-real study.

Usage: ``skillweave reproduce [--out out/paper] [--quick] [--only NAME ...]`` (also
``python -m skillweave.paper.reproduce``)

Writes ``report.md`` (tables, parameters, software version) and PNG figures into ``--out``:

* ``sec5``: the task of Sec. V with M = 600,000, ε = 0.03 (verified, strategy, horizons, bound,
  runtime; Fig. 4 analogue);
* ``tradeoff``: M = 50,000 with ε = 0.1 (the paper: the first transition verifies, the second
  fails on obstacles): the paper's order (the composer on the task with ``!l1 U l3`` added, and
  the two legs through ``skillweave.chain.run_chain``, Fig. 5 analogue), then the task as stated
  (either order), an ε escalation and ``step`` mode;
* ``sweep``: M ∈ {10k, 50k, 150k, 600k} × ε ∈ {0.01, 0.03, 0.1} (table and plot);
* ``appendix_b``: the three-region sequence task;
* ``hardware``: the task of Sec. V-C in simulation, 11 initial states from its X0, the rollouts
  drawn over the certified sets (Figs. 7-9 analogue);
* ``table1``: Table 1 for the shipped skills (:mod:`skillweave.paper.table1`);
* ``slip``: the oil on one wheel (``skillweave._core.SlipSimulator``) against the strategy
  certified with V = 0.002, with and without the runtime monitor (``agents.monitor``): how often
  the monitor fires before a collision, with how many steps of warning, and how often on nominal
  rollouts (Fig. 10 analogue).

``--quick`` uses small sample sizes and rollout counts (CI smoke test, well under a minute per
experiment); the default settings are the paper's.
"""

from __future__ import annotations

import argparse
import platform
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import numpy.typing as npt

import skillweave
from agents.composite import CompositePolicy
from agents.monitor import monitored_rollout
from envs.rendering import draw_scene
from skillweave._core import (
    CertifiedTube,
    ReachResult,
    Scenario,
    Simulator,
    SlipSimulator,
    load_skill,
)
from skillweave._types import F64

if TYPE_CHECKING:
    from matplotlib.figure import Figure
from skillweave.certificate import Leg as StrategyLeg
from skillweave.certificate import MoveKind, Verdict
from skillweave.chain import Law, Leg, initial_box, run_chain
from skillweave.outputs import save_figure, write_atomic
from skillweave.paper.commands import add_reproduce_arguments
from skillweave.paper.table1 import table1 as make_table1
from skillweave.skills import SKILLS_ROOT
from skillweave.verification import Certificate, Diagnosis, load_skills, validate, verify
from skillweave.world import as_scenario

PAPER = {
    "sec5_runtime_s": 66.0,
    "sec5_m50k_runtime_s": 12.0,
    "bounds": (0.9869, 0.9853, 0.9829),
}
"""The paper's figures: runtimes of Sec. V and V-C, and its reported bounds."""


@dataclass(frozen=True)
class Settings:
    """Sample sizes and rollout counts of one run."""

    samples: int
    tradeoff_samples: int
    sweep_samples: tuple[int, ...]
    sweep_eps: tuple[float, ...]
    slip_robots: int
    slip_range: tuple[float, float]
    seed: int
    tradeoff_eps: tuple[float, ...] = (0.1, 0.15, 0.2, 0.3)
    rollouts: int = 10_000

    @staticmethod
    def full() -> Settings:
        return Settings(
            600_000,
            50_000,
            (10_000, 50_000, 150_000, 600_000),
            (0.01, 0.03, 0.1),
            200,
            (0.05, 0.3),
            0,
        )

    @staticmethod
    def quick() -> Settings:
        return Settings(
            20_000, 5_000, (2_000, 10_000), (0.03, 0.1), 200, (0.05, 0.3), 0, (0.1, 0.2), 1_000
        )


@dataclass
class Section:
    """One part of the report."""

    title: str
    lines: list[str]


def timed_verify(
    scenario: Scenario, task: str, samples: int, eps: float, seed: int, **options: Any
) -> tuple[Certificate | Diagnosis, float]:
    """Verification with its wall time in seconds."""
    t0 = time.perf_counter()
    doc = verify(scenario, task, samples=samples, eps=eps, seed=seed, progress=False, **options)
    return doc, time.perf_counter() - t0


def describe(doc: Certificate | Diagnosis, runtime: float) -> list[str]:
    """Markdown lines: verified, strategy, horizons, bound, runtime (or the reasons)."""
    lines = [f"- runtime: {runtime:.1f} s", f"- verified: **{doc.verified}**"]
    if isinstance(doc, Certificate):
        lines += [
            f"- strategy (skills): {', '.join(doc.skill_names)}",
            f"- horizons H_k: {doc.horizons}",
            f"- bound: {bound_text(doc)}",
        ]
    else:
        lines += [f"- reason: {r}" for r in doc.reasons()[:6]]
    return lines


def validation(doc: Certificate | Diagnosis, sc: Scenario, st: Settings) -> list[str]:
    """Markdown line: Monte-Carlo validation of a certificate (x0 uniform in X0, noise in V)."""
    if not isinstance(doc, Certificate):
        return []
    v = validate(doc, rollouts=st.rollouts, seed=st.seed + 1, scenario=sc)
    return [
        f"- validation: {v['robots']} rollouts, {v['accepted']} accepted, {v['violations']} "
        f"violations ({v['collisions']} collisions, {v['departures']} DFA departures), "
        f"{v['outside_sets']} left a certified set"
    ]


def bound_text(doc: Certificate) -> str:
    """The bound's value and kind."""
    b = doc.bound
    value = "vacuous" if b.value is None else f"{b.value:.4f}"
    return f"{value} ({b.kind.value}, F = {b.total_horizon})"


LEG_COLOURS = ("tab:orange", "tab:green", "tab:purple", "tab:brown")
"""Colour of leg k's sets: ``LEG_COLOURS[k % 4]``."""

POSITION_LABELS = ("position x₁ (m)", "position x₂ (m)")
"""Axis labels of every scene figure (the workspace plane)."""


def leg_caption(k: int, leg: StrategyLeg) -> str:
    """What leg ``k`` of a strategy is: an edge leg's skill and DFA edge, or a prefix (a
    self-loop leg) and the DFA state it stays in."""
    skill = leg.skill or "no skill"
    if leg.move.kind is MoveKind.EDGE:
        return f"leg {k + 1}: {skill}, edge q{leg.from_state}→q{leg.to_state}"
    return f"leg {k + 1}: {leg.move.kind.value} with {skill}, staying in q{leg.from_state}"


def draw_initial_set(ax: Any, scenario: Scenario, init: str | None) -> list[Any]:
    """X0 (the initial set ``init`` of the scenario, its position box) hatched; its legend
    handle (none without ``init``)."""
    from matplotlib.patches import Rectangle

    if init is None:
        return []
    box = scenario.initial_sets[init]
    (x0, y0), (x1, y1) = box.lower[:2], box.upper[:2]
    patch = Rectangle(
        (x0, y0), x1 - x0, y1 - y0, fill=False, hatch="////", edgecolor="black", lw=1.2, zorder=4
    )
    patch.set_label(f"X0 (initial set {init})")
    ax.add_patch(patch)
    return [patch]


def draw_sets(ax: Any, doc: Certificate | Diagnosis) -> list[Any]:
    """The projected certified sets of every leg (polygons of the step summaries); one legend
    handle per leg (:func:`leg_caption`)."""
    from matplotlib.lines import Line2D

    handles = []
    for k, leg in enumerate(doc.strategy):
        colour = LEG_COLOURS[k % len(LEG_COLOURS)]
        for s in leg.steps:
            poly = s.polygon
            if len(poly) >= 2:
                closed = np.vstack([poly, poly[:1]])
                ax.plot(closed[:, 0], closed[:, 1], color=colour, lw=0.6)
        label = f"{leg_caption(k, leg)} (certified sets, projected)"
        handles.append(Line2D([], [], color=colour, lw=1.2, label=label))
    return handles


def finish_scene(ax: Any, title: str, handles: Sequence[Any]) -> None:
    """Axis labels with units, the title and the legend (below the scene) of a scene figure."""
    ax.set_xlabel(POSITION_LABELS[0])
    ax.set_ylabel(POSITION_LABELS[1])
    ax.set_title(title)
    ax.legend(
        handles=list(handles),
        loc="upper center",
        bbox_to_anchor=(0.5, -0.1),
        fontsize=7,
        frameon=False,
    )


def scene_figure(
    scenario: Scenario,
    doc: Certificate | Diagnosis | None,
    init: str | None,
    trajectories: Sequence[F64] = (),
    title: str = "",
    colour: str = "tab:blue",
    what: str = "rollouts",
) -> Figure:
    """The scene, X0, the certified sets of every leg and ``trajectories`` (``what`` they are,
    for the legend)."""
    from matplotlib.lines import Line2D

    fig, ax = plt.subplots(figsize=(6, 6.8))
    draw_scene(ax, scenario)
    handles = draw_initial_set(ax, scenario, init)
    if doc is not None:
        handles += draw_sets(ax, doc)
    for tr in trajectories:
        ax.plot(tr[:, 0], tr[:, 1], color=colour, lw=0.8)
    if len(trajectories):
        handles.append(Line2D([], [], color=colour, lw=0.8, label=f"{len(trajectories)} {what}"))
    finish_scene(ax, title, handles)
    return fig


def figure(
    path: Path,
    scenario: Scenario,
    doc: Certificate | Diagnosis | None,
    trajectories: Sequence[F64] = (),
    title: str = "",
    colour: str = "tab:blue",
    init: str | None = None,
    what: str = "rollouts",
) -> Path:
    """:func:`scene_figure`, saved as PNG."""
    fig = scene_figure(scenario, doc, init, trajectories, title, colour, what)
    save_figure(fig, path, dpi=120, bbox_inches="tight")
    plt.close(fig)
    return path


def sec5(out: Path, sc: Scenario, st: Settings) -> Section:
    doc, rt = timed_verify(sc, "sec5", st.samples, 0.03, st.seed)
    figure(
        out / "fig4_sec5.png",
        sc,
        doc,
        title="Sec. V task: the certified sets of each leg",
        init="sec5",
    )
    lines = [
        f"M = {st.samples}, ε = 0.03 (paper: ξ3 then ξ1, H = 7, 26, bound 0.9869, 66 s)",
        *describe(doc, rt),
        *validation(doc, sc, st),
        "",
        "![Sec. V](fig4_sec5.png)",
    ]
    return Section("Section V: the task", lines)


def leg_gaps(leg: StrategyLeg, regions: Sequence[str]) -> dict[str, float]:
    """The smallest clearance of a leg's sets from each of ``regions`` that every set records (the
    distance by which a padded set misses the region inflated by the robot radius)."""
    steps = leg.steps
    return {
        name: min(s.clearance[name] for s in steps)
        for name in regions
        if steps and all(name in s.clearance for s in steps)
    }


def closest_approach(doc: Certificate | Diagnosis, regions: Sequence[str]) -> list[str]:
    """Markdown lines: per leg, :func:`leg_gaps` (a padding ε larger by less than a gap would not
    have touched that region)."""
    lines = []
    for k, leg in enumerate(doc.strategy):
        if gaps := leg_gaps(leg, regions):
            text = ", ".join(f"{name} {gap:.3f} m" for name, gap in gaps.items())
            lines.append(f"  - leg {k + 1} ({leg.skill or 'prefix'}): {text}")
    return lines


PAPER_ORDER = "F l1 & F l3 & (!l1 U l3) & (!(l4 | l5) U l1) & (!(l4 | l5) U l3)"
"""The Sec. V task with the order of the paper's strategy (ℓ3 first, then ℓ1) made part of it."""


def paper_order_legs(xi3: Law, xi1: Law) -> list[Leg]:
    """The paper's Sec. V strategy as two legs: ``xi3`` from X0 into ℓ3, then ``xi1`` into ℓ1,
    avoiding ℓ4 and ℓ5 (and ℓ1 on the way to ℓ3). Each leg's stay guard is what the composer's
    settling rule (``docs/semantics.md``) admits before the leg's horizon: the source state's
    self-loop, the edge and the target's self-loop together (so a set may already be partly
    inside its goal). ``scripts/bench_reach.py`` times the same legs."""
    avoid = ["l4", "l5"]
    return [
        Leg(xi3, [(["l3"], ["l1", *avoid])], [([], ["l1", *avoid])]),
        Leg(xi1, [(["l1"], avoid)], [([], avoid)]),
    ]


def paper_order_chain(sc: Scenario, samples: int, eps: float, seed: int) -> list[ReachResult]:
    """:func:`paper_order_legs` with the scenario's skills, run from the ``sec5`` initial set,
    stopping after the first leg that does not verify."""
    by_goal = {s.goal: s for s in load_skills(sc)}
    legs = paper_order_legs(by_goal["l3"], by_goal["l1"])
    return run_chain(sc, initial_box(sc, "sec5"), legs, num_samples=samples, epsilon=eps, seed=seed)


def chain_lines(
    results: Sequence[ReachResult], names: Sequence[str], regions: Sequence[str]
) -> list[str]:
    """Markdown lines: per leg of a chain (its skill in ``names``), its outcome and its sets'
    closest approach to ``regions`` (steps after the start; a set that meets a region has
    clearance ≤ 0)."""
    lines: list[str] = []
    for name_k, r in zip(names, results, strict=False):
        what = Verdict.from_dict(r.verdict).describe()
        gaps = {
            name: min(st.clearances[name] for st in r.steps[1:] if name in st.clearances)
            for name in regions
            if any(name in st.clearances for st in r.steps[1:])
        }
        text = ", ".join(f"{name} {gap:.3f} m" for name, gap in gaps.items())
        lines.append(f"  - leg {len(lines) + 1} ({name_k}): {what}; closest approach: {text}")
    return lines


def chain_scene(
    sc: Scenario,
    results: Sequence[ReachResult],
    title: str,
    names: Sequence[str] = (),
    init: str | None = "sec5",
) -> Figure:
    """The projected sets of a chain's legs (leg k's skill in ``names``), X0; a failing leg's
    last set (the one that fails its check) outlined in red over a light fill."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    fig, ax = plt.subplots(figsize=(6, 6.8))
    draw_scene(ax, sc)
    handles = draw_initial_set(ax, sc, init)
    for k, r in enumerate(results):
        colour = LEG_COLOURS[k % len(LEG_COLOURS)]
        for st in r.steps:
            poly = np.asarray(st.polygon, dtype=np.float64)
            if len(poly) >= 2:
                closed = np.vstack([poly, poly[:1]])
                ax.plot(closed[:, 0], closed[:, 1], color=colour, lw=0.6)
        skill = names[k] if k < len(names) else f"skill {k + 1}"
        outcome = "verified" if r.verified else "fails"
        handles.append(
            Line2D([], [], color=colour, lw=1.2, label=f"leg {k + 1}: {skill} ({outcome})")
        )
        if not r.verified and r.steps:
            poly = np.asarray(r.steps[-1].polygon, dtype=np.float64)
            if len(poly) >= 3:
                ax.fill(poly[:, 0], poly[:, 1], color="tab:red", alpha=0.15, lw=0)
                closed = np.vstack([poly, poly[:1]])
                ax.plot(closed[:, 0], closed[:, 1], color="tab:red", lw=1.6)
                label = f"leg {k + 1}: the set that fails its check"
                handles.append(
                    Patch(facecolor="tab:red", alpha=0.3, edgecolor="tab:red", label=label)
                )
    finish_scene(ax, title, handles)
    return fig


def chain_figure(
    path: Path, sc: Scenario, results: Sequence[ReachResult], title: str, names: Sequence[str] = ()
) -> Path:
    """:func:`chain_scene`, saved as PNG."""
    fig = chain_scene(sc, results, title, names)
    save_figure(fig, path, dpi=120, bbox_inches="tight")
    plt.close(fig)
    return path


def first_failure(doc: Certificate | Diagnosis) -> str:
    """``verified`` or the failing leg of a diagnosis (after the legs that verified)."""
    if isinstance(doc, Certificate):
        return f"verified ({', '.join(doc.skill_names)}, F = {sum(doc.horizons)})"
    d = doc
    ok = [d.attempt_name(a) for a in d.attempts if a.verdict.kind.value == "verified"]
    failed = [a for a in d.attempts if a.verdict.kind.value != "verified"]
    if failed:
        bad = f"{d.attempt_name(failed[0])}: {d.outcome(failed[0])}"
    else:
        bad = next(iter(d.reasons()), "no leg tried")
    return ("; ".join(f"{r} verified" for r in ok) + "; " if ok else "") + bad


def tradeoff(out: Path, sc: Scenario, st: Settings) -> Section:
    m = st.tradeoff_samples
    order_doc, order_rt = timed_verify(sc, PAPER_ORDER, m, 0.1, st.seed, init="sec5")
    chain = paper_order_chain(sc, m, 0.1, st.seed)
    chain_figure(
        out / "fig5_tradeoff.png",
        sc,
        chain,
        title=f"The paper's order at M = {m}, ε = 0.1 m: ξ3 into ℓ3, then ξ1 into ℓ1",
        names=["ξ3", "ξ1"],
    )
    doc, rt = timed_verify(sc, "sec5", m, 0.1, st.seed)
    figure(
        out / "fig5b_tradeoff_task.png",
        sc,
        doc,
        title=f"The composer on the Sec. V task at M = {m}, ε = 0.1 m",
        init="sec5",
    )
    second = chain[1] if len(chain) > 1 else None
    if chain[0].verified and second is not None and not second.verified:
        verdict = "as in the paper, the first transition verifies and the second fails"
    else:
        verdict = "unlike the paper, " + (
            "the first transition fails" if not chain[0].verified else "both transitions verify"
        )
    # Where the conservatism starts to bite: the same M with growing padding, every task.
    rows = ["| task | ε | outcome (paper search) |", "|---|---|---|"]
    for task in ("sec5", "hardware", "appendix_b"):
        for eps in st.tradeoff_eps:
            d, _ = timed_verify(sc, task, m, eps, st.seed)
            rows.append(f"| {task} | {eps} | {first_failure(d)} |")
    step_doc, step_rt = timed_verify(sc, "sec5", m, 0.03, st.seed, mode="step")
    lines = [
        f"M = {m}, ε = 0.1 (paper: 12 s; the first transition verifies, the second fails because "
        "the sets hit obstacles).",
        "",
        "**The paper's order** (ξ3 into ℓ3, then ξ1 into ℓ1): the composer on the Sec. V task "
        f"with `!l1 U l3` added (`{PAPER_ORDER}`):",
        "",
        *describe(order_doc, order_rt),
        "- the same two legs run one after the other (`skillweave.chain.run_chain`, drawn below; "
        "closest approach: how far the padded sets miss each obstacle inflated by the robot "
        f"radius): {verdict}",
        *chain_lines(chain, ("ξ3", "ξ1"), ("l4", "l5")),
        "",
        "![trade-off](fig5_tradeoff.png)",
        "",
        "**The task as stated** (ℓ1 and ℓ3 in either order): Alg. 2 backtracks when a subtree "
        "fails and tries the DFA's other successor, so it may find the other order:",
        "",
        *describe(doc, rt),
        "- legs tried:",
        *[f"  - {r}" for r in doc.reasons()[:8]],
        "- closest approach of the certified sets to the obstacles:",
        *closest_approach(doc, ("l4", "l5")),
        "",
        "![trade-off, the composer](fig5b_tradeoff_task.png)",
        "",
        f"The same M = {m} with growing padding ε: the first ε at which a task stops verifying, "
        "and which transition fails (the workspace boundary counts as a region to avoid in this "
        "scenario):",
        "",
        *rows,
        "",
        f"`step` mode (fresh samples and the padding re-applied at every step, the mode with the "
        f"finite-sample theorem), same M = {m}, ε = 0.03: the sets grow by the padding and the "
        "noise box at every step.",
        "",
        f"- runtime: {step_rt:.1f} s; outcome: {first_failure(step_doc)}",
    ]
    return Section("The conservatism trade-off", lines)


def sweep(out: Path, sc: Scenario, st: Settings) -> Section:
    rows = ["| M | ε | verified | bound | runtime (s) |", "|---|---|---|---|---|"]
    grid: dict[tuple[int, float], tuple[bool, float]] = {}
    for m in st.sweep_samples:
        for eps in st.sweep_eps:
            doc, rt = timed_verify(sc, "sec5", m, eps, st.seed)
            bound = bound_text(doc) if isinstance(doc, Certificate) else "-"
            grid[m, eps] = (doc.verified, rt)
            rows.append(f"| {m} | {eps} | {doc.verified} | {bound} | {rt:.1f} |")
    fig = sweep_figure(grid, st.sweep_samples, st.sweep_eps)
    save_figure(fig, out / "sweep.png", dpi=120, bbox_inches="tight")
    plt.close(fig)
    return Section("Sweep over M and ε", [*rows, "", "![sweep](sweep.png)"])


def sweep_figure(
    grid: dict[tuple[int, float], tuple[bool, float]],
    samples: Sequence[int],
    epsilons: Sequence[float],
) -> Figure:
    """Runtime against M, one line per ε; a black dot where the task verified."""
    from matplotlib.lines import Line2D

    fig, ax = plt.subplots(figsize=(6, 4))
    for eps in epsilons:
        ms = list(samples)
        ax.plot(ms, [grid[m, eps][1] for m in ms], marker="o", label=f"padding ε = {eps} m")
        for m in ms:
            if grid[m, eps][0]:
                ax.scatter([m], [grid[m, eps][1]], color="k", zorder=3, s=12)
    ax.set_xscale("log")
    ax.set_xlabel("M, samples per set (log scale)")
    ax.set_ylabel("verification runtime (s)")
    ax.set_title("Sec. V task: runtime and outcome over M and ε")
    handles, _ = ax.get_legend_handles_labels()
    verified = Line2D([], [], color="k", marker="o", ls="", markersize=4, label="verified")
    ax.legend(handles=[*handles, verified], fontsize=8)
    return fig


def appendix_b(out: Path, sc: Scenario, st: Settings) -> Section:
    doc, rt = timed_verify(sc, "appendix_b", st.samples, 0.03, st.seed)
    figure(
        out / "appendix_b.png",
        sc,
        doc,
        title="Appendix B: the three-region sequence task",
        init="appendix_b",
    )
    return Section(
        "Appendix B: three-region sequence",
        [*describe(doc, rt), *validation(doc, sc, st), "", "![Appendix B](appendix_b.png)"],
    )


def physical_policy(policy: CompositePolicy) -> Callable[[int, F64], F64]:
    """``(t, states) -> physical inputs`` of a composite policy (no monitor of its own)."""
    u_max = np.asarray(policy.u_max)
    return lambda t, x: policy.actions(x, t) * u_max


def collisions(sc: Scenario, trajectories: F64) -> npt.NDArray[np.int64]:
    """(N,) first step touching an obstacle (inflated by the radius) or leaving the workspace,
    -1 when none."""
    n, s, _ = trajectories.shape
    pos = np.ascontiguousarray(trajectories[:, :, :2].reshape(-1, 2))
    hit = sc.in_collision(pos).reshape(n, s)
    return np.where(hit.any(axis=1), hit.argmax(axis=1), -1)


def first_hits(sc: Scenario, trajectories: F64, hit: npt.NDArray[np.int64]) -> str:
    """What the colliding rollouts touched first: obstacle names (or the workspace boundary) with
    counts, e.g. ``l4: 130, boundary: 8``."""
    idx = np.flatnonzero(hit >= 0)
    if len(idx) == 0:
        return "-"
    pos = np.ascontiguousarray(trajectories[idx, hit[idx], :2])
    touched = sc.label_matrix(pos, rule="avoid")
    names = sc.region_names
    obstacles = [j for j, r in enumerate(sc.regions) if r.kind == "obstacle"]
    counts: dict[str, int] = {}
    for row in touched:
        hit_names = [names[j] for j in obstacles if row[j]] or ["boundary"]
        for n in hit_names:
            counts[n] = counts.get(n, 0) + 1
    return ", ".join(f"{k}: {v}" for k, v in sorted(counts.items()))


def hardware_cert(sc: Scenario, st: Settings) -> tuple[Certificate | Diagnosis, float]:
    return timed_verify(sc, "hardware", st.samples, 0.03, st.seed, record_hulls=True)


def hardware(
    out: Path, sc: Scenario, st: Settings, cached: tuple[Certificate | Diagnosis, float]
) -> Section:
    doc, rt = cached
    lines = [
        f"M = {st.samples}, ε = 0.03 (paper: ξ2 then ξ1, H = 23, 20, bound 0.9829)",
        *describe(doc, rt),
        *validation(doc, sc, st),
    ]
    if not isinstance(doc, Certificate):
        return Section("Hardware experiment in simulation", lines)
    policy = CompositePolicy.from_certificate(doc, sc)
    tube = CertifiedTube.from_certificate(doc.to_json())
    x0 = sc.initial_sets["hardware"].sample(11, st.seed)
    run = monitored_rollout(
        physical_policy(policy),
        tube,
        Simulator(sc.robot, 11, st.seed),
        x0,
        policy.total_horizon,
        apply_fallback=False,
    )
    hits = collisions(sc, run.trajectories)
    figure(
        out / "fig7_hardware.png",
        sc,
        doc,
        list(run.trajectories),
        title="Sec. V-C in simulation: 11 rollouts from X0 over the certified sets",
        init="hardware",
        what="rollouts from X0 (noise in V)",
    )
    lines += [
        f"- 11 rollouts from X0: {int((run.alarm_steps >= 0).sum())} left a certified set, "
        f"{int((hits >= 0).sum())} collided",
        "",
        "![hardware](fig7_hardware.png)",
    ]
    return Section("Hardware experiment in simulation", lines)


CORRIDOR = "corridor"
"""The built-in corridor scenario (A then B, obstacle O): the slip experiment's fallback."""


def slip(
    out: Path, sc: Scenario, st: Settings, cached: tuple[Certificate | Diagnosis, float]
) -> Section:
    doc, _ = cached
    x_start = [3.0, 3.0, 3.925]  # the paper's initial state of the oil experiment
    note = "the `hardware` task of the `paper` scenario"
    if not isinstance(doc, Certificate):
        # Without a certificate of the paper's task, the same study on the composer's corridor
        # scenario with its go-to-point skills (a strategy that verifies).
        sc = Scenario.builtin(CORRIDOR)
        doc, _ = timed_verify(
            sc, "a_then_b", 3000, 0.01, st.seed, skills="goto", search="best", horizon=30
        )
        if not isinstance(doc, Certificate):
            return Section("Sim-to-real: oil on one wheel", ["- no certified strategy to run"])
        box = sc.initial_sets["start"]
        x_start = [float(v) for v in 0.5 * (np.asarray(box.lower) + np.asarray(box.upper))]
        note = (
            "the corridor scenario's `a_then_b` task with go-to-point skills, verified with "
            "M = 3000, ε = 0.01, best-first search (the paper's `hardware` task did not verify "
            "with the shipped skills, see above)"
        )
    policy = CompositePolicy.from_certificate(
        doc, sc, skills="goto" if sc.name != "paper" else None
    )
    tube = CertifiedTube.from_certificate(doc.to_json())
    f = policy.total_horizon
    n = st.slip_robots
    rng = np.random.default_rng(st.seed)
    slips = rng.uniform(*st.slip_range, n)
    x0 = np.tile(x_start, (n, 1))
    pol = physical_policy(policy)
    rows = []
    res: dict[str, Any] = {}
    for label, s in [("nominal", np.zeros(n)), ("slipping", slips)]:
        free = monitored_rollout(
            pol, tube, SlipSimulator(sc.robot, s, seed=st.seed), x0, f, apply_fallback=False
        )
        guarded = monitored_rollout(pol, tube, SlipSimulator(sc.robot, s, seed=st.seed), x0, f)
        hit_free = collisions(sc, free.trajectories)
        hit_guarded = collisions(sc, guarded.trajectories)
        fired = free.alarm_steps >= 0
        collided = hit_free >= 0
        before = collided & fired & (free.alarm_steps < hit_free)
        warn = (hit_free - free.alarm_steps)[before]
        res[label] = (free, hit_free)
        rows.append(
            f"| {label} | {n} | {int(fired.sum())} | {int(collided.sum())} | "
            f"{int(before.sum())} | {np.median(warn) if len(warn) else '-'} | "
            f"{int(warn.min()) if len(warn) else '-'} | {int((hit_guarded >= 0).sum())} | "
            f"{first_hits(sc, free.trajectories, hit_free)} |"
        )
    free, hit = res["slipping"]
    figure(
        out / "fig10_slip.png",
        sc,
        doc,
        list(free.trajectories[:40]),
        title="Oil on one wheel: slipping rollouts without the monitor",
        colour="tab:red",
        init="hardware" if sc.name == "paper" else "start",
        what="slipping rollouts from x0",
    )
    lines = [
        f"Slip factor s uniform in {st.slip_range} on the right wheel (the wheel delivers (1 − s) "
        f"of its speed), x0 = {tuple(round(v, 3) for v in x_start)}, in {note}; strategy "
        f"certified with V = {sc.robot.noise_bound}, bound {bound_text(doc)}.",
        "",
        "| rollouts | N | monitor fired | collided (no monitor) | fired before the collision "
        "| median warning (steps) | min warning | collided with monitor (stop) "
        "| first touched (no monitor) |",
        "|---|---|---|---|---|---|---|---|---|",
        *rows,
        "",
        "![slip](fig10_slip.png)",
    ]
    return Section("Sim-to-real: oil on one wheel, and the runtime monitor", lines)


def table1_section(out: Path, st: Settings, quick: bool) -> Section:
    root = SKILLS_ROOT / "paper"
    skills = {g: load_skill(root / f"{g}.safetensors") for g in ("l1", "l2", "l3")}
    text = make_table1(skills, "paper", 200 if quick else 1200, 200)
    return Section("Table 1: the shipped skills", text.splitlines())


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m skillweave.paper.reproduce``: the same as ``skillweave reproduce``."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_reproduce_arguments(ap)
    return reproduce(ap.parse_args(argv))


def reproduce(args: argparse.Namespace) -> int:
    """Runs the experiments ``args.only`` and writes ``args.out/report.md`` and the figures."""
    st = Settings.quick() if args.quick else Settings.full()
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    sc = as_scenario("paper")
    load_skills(sc)  # fail early when the shipped skills are missing
    t0 = time.perf_counter()
    sections: list[Section] = []
    hw: tuple[Certificate | Diagnosis, float] | None = None
    for name in args.only:
        print(f"[reproduce] {name} ...", flush=True)
        if name in ("hardware", "slip") and hw is None:
            hw = hardware_cert(sc, st)
        if name == "sec5":
            sections.append(sec5(out, sc, st))
        elif name == "tradeoff":
            sections.append(tradeoff(out, sc, st))
        elif name == "sweep":
            sections.append(sweep(out, sc, st))
        elif name == "appendix_b":
            sections.append(appendix_b(out, sc, st))
        elif name == "hardware" and hw is not None:
            sections.append(hardware(out, sc, st, hw))
        elif name == "table1":
            sections.append(table1_section(out, st, args.quick))
        elif name == "slip" and hw is not None:
            sections.append(slip(out, sc, st, hw))
    total = time.perf_counter() - t0
    head = [
        "# skillweave: reproduction of the paper's experiments",
        "",
        f"- software: skillweave {skillweave.__version__}, Python {platform.python_version()}, "
        f"{platform.platform()}",
        f"- settings: {'quick' if args.quick else 'full'}: {st}",
        f"- paper's figures: Sec. V runtimes {PAPER['sec5_runtime_s']} s (M = 600,000) and "
        f"{PAPER['sec5_m50k_runtime_s']} s (M = 50,000); bounds (Sec. V, Appendix B, hardware) "
        f"{PAPER['bounds']}",
        f"- total time: {total:.1f} s",
        "",
    ]
    body = [line for s in sections for line in ["", f"## {s.title}", "", *s.lines]]
    write_atomic(out / "report.md", "\n".join(head + body) + "\n")
    print(f"[reproduce] wrote {out / 'report.md'} in {total:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
