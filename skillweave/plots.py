"""Figures and the report of a verification (paper Fig. 4 style).

Per DFA transition of the strategy, the projections of the padded sets R̄_t on the position
plane, coloured as in the paper: **yellow** outside the leg's target, **green** inside it,
**red** hitting a region to avoid; the regions to reach green, those to avoid red, others grey,
all labelled; a few rollouts overlaid. A diagnosis gets the figure of its failing leg
(:func:`failure_plot`). The DFA is drawn through its DOT text (Graphviz), and a
Markdown report ties everything together.
"""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path
from typing import TYPE_CHECKING, Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import numpy.typing as npt  # noqa: E402
from matplotlib.patches import Polygon  # noqa: E402

from skillweave._core import Scenario  # noqa: E402
from skillweave.outputs import save_figure, write_atomic  # noqa: E402

if TYPE_CHECKING:
    from skillweave.verify import Certificate, Diagnosis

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


def padded_outline(polygon: list[list[float]], padding: float, n: int = 24) -> npt.NDArray[Any]:
    """The outline of ``conv(polygon) ⊕ disc(padding)`` (convex hull of offset points)."""
    p = np.asarray(polygon, dtype=float).reshape(-1, 2)
    a = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    disc = padding * np.stack([np.cos(a), np.sin(a)], axis=1)
    pts = (p[:, None, :] + disc[None, :, :]).reshape(-1, 2) if padding > 0 else p
    return _hull(pts)


def _hull(pts: npt.NDArray[Any]) -> npt.NDArray[Any]:
    pts = np.unique(pts, axis=0)
    if len(pts) < 3:
        return pts
    pts = pts[np.lexsort((pts[:, 1], pts[:, 0]))]

    def half(seq: npt.NDArray[Any]) -> list[npt.NDArray[Any]]:
        out: list[npt.NDArray[Any]] = []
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


def transition_plot(
    cert: Certificate,
    scenario: Scenario,
    leg_index: int,
    path: Path,
    trajectories: list[list[list[float]]] | None = None,
) -> Path:
    """The Fig. 4-style plot of one leg; returns the file written."""
    leg = cert.strategy[leg_index]
    edges = cert.data["dfa"]["edges"]
    kind = leg["kind"]
    if kind["kind"] == "edge":
        e = edges[kind["edge"]]
        reach, _ = guard_regions(e["reach"])
        _, avoid = guard_regions(e["stay"])
    else:
        stays = [e["stay"] for e in edges if e["source"] == leg["from_state"] and e["stay"]]
        reach, avoid = set(), guard_regions(stays[0] if stays else None)[1]
    goal = {s["name"]: s["goal"] for s in cert.data["skills"]}.get(leg["skill"] or "")
    fig, ax = plt.subplots(figsize=(6, 6))
    x0, x1, y0, y1 = scenario.bounds
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    for r in scenario.regions:
        colour = "#2ca02c" if r.name in reach else "#d62728" if r.name in avoid else "#999999"
        ax.add_patch(Polygon(r.vertices, closed=True, fc=colour, ec="k", alpha=0.35, lw=1))
        cx, cy = r.centroid
        ax.annotate(r.name, (cx, cy), ha="center", va="center", fontsize=11, weight="bold")
    for s in leg["steps"]:
        outline = padded_outline(s["polygon"], s["padding"])
        if len(outline) >= 3:
            c = STATUS_COLOURS[s["status"]]
            ax.add_patch(Polygon(outline, closed=True, fc=c, ec="k", alpha=0.55, lw=0.5))
    if trajectories:
        start = sum(int(lg["horizon"]) for lg in cert.strategy[:leg_index])
        stop = start + int(leg["horizon"])
        for tr in trajectories:
            seg = np.asarray(tr[start : stop + 1])
            if len(seg):
                ax.plot(seg[:, 0], seg[:, 1], "-", color="#1f77b4", lw=0.6, alpha=0.7)
    title = f"leg {leg_index}: q{leg['from_state']} → q{leg['to_state']}"
    if leg["skill"]:
        title += f" with {leg['skill']}" + (f" (→ {goal})" if goal else "")
    ax.set_title(f"{title}, H = {leg['horizon']}")
    fig.text(0.01, 0.0, bound_caption(cert), fontsize=7, wrap=True, va="top")
    ax.set_xlabel("x1 [m]")
    ax.set_ylabel("x2 [m]")
    path.parent.mkdir(parents=True, exist_ok=True)
    save_figure(fig, path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return path


def failure_plot(
    diag: Diagnosis,
    scenario: Scenario,
    path: Path,
    rollouts: list[npt.NDArray[Any]] | None = None,
) -> tuple[Path, list[Any]]:
    """The figure of a diagnosis' failing leg (:attr:`Diagnosis.failed_leg`): its sets coloured
    by status, the set that failed outlined thick in its status colour, the regions the failure
    names (those it may touch) red, the others grey, and ``rollouts``
    (:meth:`Diagnosis.rollouts`) overlaid. Returns the file and the set patches drawn (the
    failing set last)."""
    failed = diag.failed_leg
    if failed is None:
        raise ValueError("the diagnosis has no failed leg (nothing was tried)")
    attempt = diag.attempts[failed["attempt"]]
    verdict = attempt["verdict"]
    touched = set(verdict.get("regions", []))
    fail_step = verdict.get("step", failed["steps"][-1]["step"] if failed["steps"] else None)
    fig, ax = plt.subplots(figsize=(6, 6))
    x0, x1, y0, y1 = scenario.bounds
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    for r in scenario.regions:
        colour = STATUS_COLOURS["violates"] if r.name in touched else "#999999"
        ax.add_patch(Polygon(r.vertices, closed=True, fc=colour, ec="k", alpha=0.35, lw=1))
        cx, cy = r.centroid
        ax.annotate(r.name, (cx, cy), ha="center", va="center", fontsize=11, weight="bold")
    drawn: list[Any] = []
    last = None
    for s in failed["steps"]:
        outline = padded_outline(s["polygon"], s["padding"])
        if len(outline) < 3:
            continue
        c = STATUS_COLOURS[s["status"]]
        if s["step"] == fail_step:
            last = Polygon(outline, closed=True, fc=c, ec=c, alpha=0.9, lw=2.5)
        else:
            patch = Polygon(outline, closed=True, fc=c, ec="k", alpha=0.4, lw=0.5)
            drawn.append(ax.add_patch(patch))
    if last is not None:
        drawn.append(ax.add_patch(last))
    for tr in rollouts or []:
        ax.plot(tr[:, 0], tr[:, 1], "-", color="#1f77b4", lw=0.6, alpha=0.7)
    ax.set_title(f"{diag.attempt_name(attempt)}\n{diag.outcome(attempt)}", fontsize=9, wrap=True)
    ax.set_xlabel("x1 [m]")
    ax.set_ylabel("x2 [m]")
    path.parent.mkdir(parents=True, exist_ok=True)
    save_figure(fig, path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return path, drawn


def bound_caption(cert: Certificate) -> str:
    """The caption every figure of a certificate carries: what the sets and the bound are."""
    from skillweave.verify import BOUND_MEANING

    b = cert.bound
    value = "none" if b["value"] is None else f"{b['value']:.4f}"
    sets = (
        "proven enclosures (convex hull of the pieces' interval boxes)"
        if b["kind"] == "proven"
        else "ε-RandUP estimates (certifying re-run)"
    )
    return f"Sets: {sets}. Bound {value} ({b['kind']}): {BOUND_MEANING.get(b['kind'], b['kind'])}."


def dfa_drawing(doc: Certificate | Diagnosis, path: Path) -> Path:
    """The DFA via Graphviz ``dot`` (the DOT text itself when Graphviz is missing)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    dot = doc.dot()
    exe = shutil.which("dot")
    if exe is None:
        return write_atomic(path.with_suffix(".dot"), dot)
    drawn = subprocess.run(
        [exe, "-T" + path.suffix.lstrip(".")], input=dot.encode(), check=True, capture_output=True
    )
    return write_atomic(path, drawn.stdout)


def report(
    doc: Certificate | Diagnosis, files: list[Path], out: Path, stats: dict[str, Any] | None = None
) -> Path:
    """A short Markdown report."""
    from skillweave.verify import Certificate

    t = doc.task
    scen = doc.data["scenario"]
    lines = [
        f"# skillweave verification: {t['name'] or t['formula']}",
        "",
        f"- scenario: `{scen['name']}` (hash `{scen['hash'][:12]}`)",
        f"- formula: `{t['formula']}`, initial set `{t['init']}`",
        f"- verified: **{doc.verified}**",
        "- parameters: "
        + ", ".join(f"{k} = {v}" for k, v in doc.parameters.items() if k != "prefix_lengths"),
        "",
        "```",
        doc.summary(),
        "```",
        "",
    ]
    if isinstance(doc, Certificate):
        b = doc.bound
        lines += [
            "## What the bound is",
            "",
            bound_caption(doc),
            "",
            b["note"],
            "",
        ]
    lines += [
        "Time semantics: " + doc.data["semantics"],
        "",
    ]
    if stats is not None:
        lines += [
            "## Rollouts",
            "",
            f"{stats['robots']} rollouts ({stats['noise']} noise): {stats['accepted']} accepted, "
            f"{stats['violations']} task violations, {stats['collisions']} collisions, "
            f"{stats['outside_sets']} left a certified set. "
            + (
                "The sets are proven for every noise sequence within V; rollouts only illustrate."
                if isinstance(doc, Certificate) and doc.bound["kind"] == "proven"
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
    trajectories: list[list[list[float]]] | None = None,
    stats: dict[str, Any] | None = None,
    rollouts: list[npt.NDArray[Any]] | None = None,
) -> list[Path]:
    """Every figure (one per moving leg of a certificate, the failing leg's of a diagnosis with
    its ``rollouts``), the DFA drawing and the report; returns the paths."""
    from skillweave.verify import Certificate

    out = Path(out)
    files: list[Path] = [dfa_drawing(doc, out / "dfa.svg")]
    if isinstance(doc, Certificate):
        for k, leg in enumerate(doc.strategy):
            if leg["skill"] is not None:
                files.append(transition_plot(doc, scenario, k, out / f"leg{k}.png", trajectories))
    elif doc.failed_leg is not None:
        files.append(failure_plot(doc, scenario, out / "failed_leg.png", rollouts)[0])
    files.append(report(doc, files, out, stats))
    return files
