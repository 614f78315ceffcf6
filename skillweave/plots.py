"""Figures and the report of a verification (paper Fig. 4 style).

Per DFA transition of the strategy, the projections of the padded sets R̄_t on the position
plane, coloured as in the paper: **yellow** outside the leg's target, **green** inside it,
**red** hitting a region to avoid; the regions to reach green, those to avoid red, others grey,
all labelled; X0 drawn dashed; a few rollouts overlaid; a legend, axis labels in metres and a
title saying what the leg is (an edge ``q -> q'`` or a self-loop prefix). A diagnosis gets the
figure of its failing leg (:func:`failure_figure`). Each figure is built by a ``*_figure``
function (tested on the matplotlib objects) and written by its ``*_plot`` twin. The DFA is drawn
through its DOT text (Graphviz) with the certified path highlighted (:func:`highlighted_dot`),
and a Markdown report ties everything together.
"""

from __future__ import annotations

import re
import shutil
import subprocess
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Patch, Polygon, Rectangle  # noqa: E402

from skillweave._core import Scenario  # noqa: E402
from skillweave._types import F64  # noqa: E402
from skillweave.certificate import BoundKind, MoveKind  # noqa: E402
from skillweave.outputs import save_figure, write_atomic  # noqa: E402

if TYPE_CHECKING:
    from skillweave.certificate import Certificate, Diagnosis, RolloutStats

STATUS_COLOURS: dict[str, str] = {"inside": "#2ca02c", "outside": "#e6c619", "violates": "#d62728"}
"""Set colours by status: inside the target (green), outside it (yellow), may hit an avoided
region (red)."""

NAME = re.compile(r"(!?)\s*([A-Za-z_][A-Za-z0-9_]*)")


def guard_regions(guard: str | None) -> tuple[set[str], set[str]]:
    """(regions named positively, regions named negatively) in a guard's DNF text."""
    pos: set[str] = set()
    neg: set[str] = set()
    for bang, name in NAME.findall(guard or ""):
        if name in {"true", "false"}:
            continue
        (neg if bang else pos).add(name)
    return pos, neg


def padded_outline(polygon: F64 | Sequence[Sequence[float]], padding: float, n: int = 24) -> F64:
    """The outline of ``conv(polygon) ⊕ disc(padding)`` (convex hull of offset points)."""
    p = np.asarray(polygon, dtype=float).reshape(-1, 2)
    a = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    disc = padding * np.stack([np.cos(a), np.sin(a)], axis=1)
    pts = (p[:, None, :] + disc[None, :, :]).reshape(-1, 2) if padding > 0 else p
    return _hull(pts)


def _hull(pts: F64) -> F64:
    pts = np.unique(pts, axis=0)
    if len(pts) < 3:
        return pts
    pts = pts[np.lexsort((pts[:, 1], pts[:, 0]))]

    def half(seq: F64) -> list[F64]:
        out: list[F64] = []
        for q in seq:
            while len(out) >= 2:
                o, a = out[-2], out[-1]
                if (a[0] - o[0]) * (q[1] - o[1]) - (a[1] - o[1]) * (q[0] - o[0]) > 0:
                    break
                out.pop()
            out.append(q)
        return out

    lower, upper = half(pts), half(pts[::-1])
    return np.array(lower[:-1] + upper[:-1])


REGION_COLOURS: dict[str, str] = {"reach": "#2ca02c", "avoid": "#d62728", "other": "#999999"}
"""Region colours by role in the leg: to reach (green), to avoid (red), neither (grey)."""

X0_COLOUR = "#1f3fbf"
ROLLOUT_COLOUR = "#1f77b4"
PATH_COLOUR = "#d62728"


def _workspace_axes(
    scenario: Scenario, roles: dict[str, str], x0: tuple[F64, F64] | None
) -> tuple[Figure, Axes]:
    """A figure of the workspace: its regions coloured by ``roles`` (name to ``reach``,
    ``avoid`` or ``other``) and labelled, X0 (``(lower, upper)``) drawn dashed, axis labels with
    units."""
    fig, ax = plt.subplots(figsize=(6.4, 6))
    x_lo, x_hi, y_lo, y_hi = scenario.bounds
    ax.set_xlim(x_lo, x_hi)
    ax.set_ylim(y_lo, y_hi)
    ax.set_aspect("equal")
    for r in scenario.regions:
        colour = REGION_COLOURS[roles.get(r.name, "other")]
        ax.add_patch(Polygon(r.vertices, closed=True, fc=colour, ec="k", alpha=0.35, lw=1))
        cx, cy = r.centroid
        ax.annotate(r.name, (cx, cy), ha="center", va="center", fontsize=11, weight="bold")
    if x0 is not None:
        lo, hi = x0
        ax.add_patch(
            Rectangle(
                (float(lo[0]), float(lo[1])),
                float(hi[0] - lo[0]),
                float(hi[1] - lo[1]),
                fill=False,
                ec=X0_COLOUR,
                lw=1.8,
                ls="--",
                gid="X0",
                label="X0 (initial set)",
            )
        )
    ax.set_xlabel("x1 (position) [m]")
    ax.set_ylabel("x2 (position) [m]")
    return fig, ax


def _legend(ax: Axes, roles: dict[str, str], statuses: set[str], rollouts: bool) -> None:
    """The legend: the region roles shown, X0, the set statuses drawn, the rollouts."""
    words = {"reach": "region to reach", "avoid": "region to avoid", "other": "other region"}
    status_words = {
        "inside": "R̄_t inside the target",
        "outside": "R̄_t outside the target",
        "violates": "R̄_t may hit an avoided region",
    }
    handles: list[Any] = [
        Patch(fc=REGION_COLOURS[k], ec="k", alpha=0.35, label=words[k])
        for k in ("reach", "avoid", "other")
        if k in set(roles.values()) or (k == "other" and not roles)
    ]
    handles += [h for h in ax.patches if h.get_gid() == "X0"]
    handles += [
        Patch(fc=STATUS_COLOURS[k], ec="k", alpha=0.55, label=status_words[k])
        for k in ("outside", "inside", "violates")
        if k in statuses
    ]
    if rollouts:
        handles.append(Line2D([], [], color=ROLLOUT_COLOUR, lw=1, label="rollouts (noisy)"))
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8)


def _roles(scenario: Scenario, reach: set[str], avoid: set[str]) -> dict[str, str]:
    return {
        r.name: "reach" if r.name in reach else "avoid" if r.name in avoid else "other"
        for r in scenario.regions
    }


def transition_figure(
    cert: Certificate,
    scenario: Scenario,
    leg_index: int,
    trajectories: Sequence[F64] | None = None,
) -> Figure:
    """The Fig. 4-style figure of one leg (regions by role, X0, the leg's sets R̄_t coloured by
    status, rollouts, a legend, axis labels in metres, a title saying what the leg is)."""
    leg = cert.strategy[leg_index]
    edges = cert.dfa.edges
    if leg.move.kind is MoveKind.EDGE and leg.move.edge is not None:
        e = edges[leg.move.edge]
        reach, _ = guard_regions(e.reach)
        _, avoid = guard_regions(e.stay)
    else:
        stays = [e.stay for e in edges if e.source == leg.from_state and e.stay]
        reach, avoid = set(), guard_regions(stays[0] if stays else None)[1]
    roles = _roles(scenario, reach, avoid)
    fig, ax = _workspace_axes(scenario, roles, (cert.task.init_lower, cert.task.init_upper))
    for st in leg.steps:
        outline = padded_outline(st.polygon, st.padding)
        if len(outline) >= 3:
            c = STATUS_COLOURS[st.status.value]
            ax.add_patch(Polygon(outline, closed=True, fc=c, ec="k", alpha=0.55, lw=0.5))
    if trajectories:
        start = sum(lg.horizon for lg in cert.strategy[:leg_index])
        stop = start + leg.horizon
        for tr in trajectories:
            seg = np.asarray(tr[start : stop + 1])
            if len(seg):
                ax.plot(seg[:, 0], seg[:, 1], "-", color=ROLLOUT_COLOUR, lw=0.6, alpha=0.7)
    goal = cert.skill_goal(leg.skill)
    title = f"leg {leg_index}: {leg.title}"
    if goal and leg.move.kind is MoveKind.EDGE:
        title += f" (→ {goal})"
    ax.set_title(f"{title}, H = {leg.horizon}", fontsize=10, wrap=True)
    _legend(ax, roles, {st.status.value for st in leg.steps}, bool(trajectories))
    fig.text(0.01, 0.0, bound_caption(cert), fontsize=7, wrap=True, va="top")
    return fig


def transition_plot(
    cert: Certificate,
    scenario: Scenario,
    leg_index: int,
    path: Path,
    trajectories: Sequence[F64] | None = None,
) -> Path:
    """Writes :func:`transition_figure`; returns the file written."""
    fig = transition_figure(cert, scenario, leg_index, trajectories)
    path.parent.mkdir(parents=True, exist_ok=True)
    save_figure(fig, path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return path


def failure_figure(
    diag: Diagnosis, scenario: Scenario, rollouts: Sequence[F64] | None = None
) -> tuple[Figure, list[Any]]:
    """The figure of a diagnosis' failing leg (:attr:`Diagnosis.failed_leg`): its sets coloured
    by status, the set that failed outlined thick in its status colour, the regions the failure
    names (those it may touch) red, the others grey, X0, ``rollouts``
    (:meth:`Diagnosis.rollouts`) overlaid, a legend. Returns the figure and the set patches
    drawn (the failing set last)."""
    failed = diag.failed_leg
    if failed is None:
        raise ValueError("the diagnosis has no failed leg (nothing was tried)")
    attempt = diag.attempts[failed.attempt]
    verdict = attempt.verdict
    touched = set(verdict.regions)
    fail_step = (
        verdict.step
        if verdict.step is not None
        else (failed.steps[-1].step if failed.steps else None)
    )
    roles = {r.name: "avoid" if r.name in touched else "other" for r in scenario.regions}
    x0 = (diag.task.init_lower, diag.task.init_upper) if attempt.node == 0 else None
    fig, ax = _workspace_axes(scenario, roles, x0)
    drawn: list[Any] = []
    last = None
    for st in failed.steps:
        outline = padded_outline(st.polygon, st.padding)
        if len(outline) < 3:
            continue
        c = STATUS_COLOURS[st.status.value]
        if st.step == fail_step:
            last = Polygon(outline, closed=True, fc=c, ec=c, alpha=0.9, lw=2.5)
        else:
            patch = Polygon(outline, closed=True, fc=c, ec="k", alpha=0.4, lw=0.5)
            drawn.append(ax.add_patch(patch))
    if last is not None:
        drawn.append(ax.add_patch(last))
    for tr in rollouts or []:
        ax.plot(tr[:, 0], tr[:, 1], "-", color=ROLLOUT_COLOUR, lw=0.6, alpha=0.7)
    kind = attempt.move.kind.value
    ax.set_title(
        f"failed leg ({kind}): {diag.attempt_name(attempt)}\n{diag.outcome(attempt)}",
        fontsize=9,
        wrap=True,
    )
    _legend(ax, roles, {st.status.value for st in failed.steps}, bool(rollouts))
    return fig, drawn


def failure_plot(
    diag: Diagnosis,
    scenario: Scenario,
    path: Path,
    rollouts: Sequence[F64] | None = None,
) -> tuple[Path, list[Any]]:
    """Writes :func:`failure_figure`; returns the file and the set patches drawn (the failing
    set last)."""
    fig, drawn = failure_figure(diag, scenario, rollouts)
    path.parent.mkdir(parents=True, exist_ok=True)
    save_figure(fig, path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return path, drawn


def bound_caption(cert: Certificate) -> str:
    """The caption every figure of a certificate carries: what the sets and the bound are."""
    b = cert.bound
    value = "none" if b.value is None else f"{b.value:.4f}"
    sets = (
        "proven enclosures (convex hull of the pieces' interval boxes)"
        if b.kind is BoundKind.PROVEN
        else "ε-RandUP estimates (certifying re-run)"
    )
    return f"Sets: {sets}. Bound {value} ({b.kind.value}): {b.kind.meaning}."


EDGE = re.compile(r"^(\s*)(q\d+) -> (q\d+)( \[(.*)\])?;\s*$")


def highlighted_dot(doc: Certificate | Diagnosis) -> str:
    """The DOT text of the task's automaton with the certified path highlighted: every edge a
    leg of the strategy takes (``q -> q'``, a prefix leg's self-loop) and its states drawn thick
    in red, and a graph label saying so; a diagnosis' DOT text unchanged but for the label."""
    taken = {(f"q{leg.from_state}", f"q{leg.to_state}") for leg in doc.strategy}
    states = {q for pair in taken for q in pair}
    out = []
    for line in doc.dot().splitlines():
        m = EDGE.match(line)
        if m and (m.group(2), m.group(3)) in taken:
            attrs = m.group(5) or ""
            extra = f'color="{PATH_COLOUR}", fontcolor="{PATH_COLOUR}", penwidth=2.5'
            attrs = f"{attrs}, {extra}" if attrs else extra
            line = f"{m.group(1)}{m.group(2)} -> {m.group(3)} [{attrs}];"
        else:
            node = re.match(r"^(\s*)(q\d+) \[(.*)\];\s*$", line)
            if node and node.group(2) in states:
                line = (
                    f'{node.group(1)}{node.group(2)} [{node.group(3)}, color="{PATH_COLOUR}", '
                    "penwidth=2.5];"
                )
        out.append(line)
    label = "certified path in red" if doc.strategy else "not verified: no certified path"
    close = max(i for i, line in enumerate(out) if line.strip() == "}")
    out.insert(close, f'  label="{label}"; labelloc=b; fontsize=10;')
    return "\n".join(out) + "\n"


def dfa_drawing(doc: Certificate | Diagnosis, path: Path) -> Path:
    """The DFA via Graphviz ``dot``, the certified path highlighted (:func:`highlighted_dot`;
    the DOT text itself when Graphviz is missing)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    dot = highlighted_dot(doc)
    exe = shutil.which("dot")
    if exe is None:
        return write_atomic(path.with_suffix(".dot"), dot)
    drawn = subprocess.run(
        [exe, "-T" + path.suffix.lstrip(".")], input=dot.encode(), check=True, capture_output=True
    )
    return write_atomic(path, drawn.stdout)


def report(
    doc: Certificate | Diagnosis, files: list[Path], out: Path, stats: RolloutStats | None = None
) -> Path:
    """A short Markdown report."""
    from skillweave.certificate import Certificate

    t = doc.task
    scen = doc.scenario
    p = doc.parameters
    lines = [
        f"# skillweave verification: {t.name or t.formula}",
        "",
        f"- scenario: `{scen.name}` (hash `{scen.hash[:12]}`)",
        f"- formula: `{t.formula}`, initial set `{t.init}`",
        f"- verified: **{doc.verified}**",
        f"- parameters: num_samples = {p.num_samples}, epsilon = {p.epsilon}, horizon_bound = "
        f"{p.horizon_bound}, mode = {p.mode}, search = {p.search}, seed = {p.seed}, "
        f"precision = {p.precision}, max_runs = {p.max_runs}",
        "",
        "```",
        doc.summary(),
        "```",
        "",
    ]
    if isinstance(doc, Certificate):
        lines += ["## What the bound is", "", bound_caption(doc), "", doc.bound.note, ""]
    lines += ["Time semantics: " + doc.semantics, ""]
    if stats is not None:
        lines += [
            "## Rollouts",
            "",
            f"{stats.robots} rollouts ({stats.noise} noise): {stats.accepted} accepted, "
            f"{stats.violations} task violations, {stats.collisions} collisions, "
            f"{stats.outside_sets} left a certified set. "
            + (
                "The sets are proven for every noise sequence within V; rollouts only illustrate."
                if isinstance(doc, Certificate) and doc.bound.kind is BoundKind.PROVEN
                else "i.i.d. noise is what the sets were estimated from; `skillweave validate "
                "--noise adversarial` measures worst-case noise."
            ),
            "",
        ]
    lines += ["## Figures", ""] + [f"![{f.name}]({f.name})" for f in files]
    return write_atomic(out / "report.md", "\n".join(lines) + "\n")


def write_all(
    doc: Certificate | Diagnosis,
    scenario: Scenario,
    out: str | Path,
    trajectories: Sequence[F64] | None = None,
    stats: RolloutStats | None = None,
    rollouts: Sequence[F64] | None = None,
) -> list[Path]:
    """Every figure (one per moving leg of a certificate, the failing leg's of a diagnosis with
    its ``rollouts``), the DFA drawing and the report; returns the paths."""
    from skillweave.certificate import Certificate

    out = Path(out)
    files: list[Path] = [dfa_drawing(doc, out / "dfa.svg")]
    if isinstance(doc, Certificate):
        for k, leg in enumerate(doc.strategy):
            if leg.skill is not None:
                files.append(transition_plot(doc, scenario, k, out / f"leg{k}.png", trajectories))
    elif doc.failed_leg is not None:
        files.append(failure_plot(doc, scenario, out / "failed_leg.png", rollouts)[0])
    files.append(report(doc, files, out, stats))
    return files
