"""The verdict plots of a batch: per task, the verdict over the M × ε grid.

One figure per (scenario, task), one panel per combination of the other grid dimensions (initial
set, skills, mode, search); a cell is M (rows, ascending) × ε (columns, ascending), coloured by
the share of its jobs (over the seeds) that verified, from red (none) to green (all); grey when
every job of the cell failed with an error, white when none has run. Each cell is labelled
``verified/finished`` with ``!`` per failed job.
"""

from __future__ import annotations

import re
from collections import defaultdict
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from skillweave.outputs import save_figure  # noqa: E402

RED = np.array([0.839, 0.153, 0.157])
GREEN = np.array([0.173, 0.627, 0.173])
GREY = np.array([0.55, 0.55, 0.55])
WHITE = np.array([1.0, 1.0, 1.0])
PANEL_KEYS = ("init", "skills", "mode", "search")


def cell_colour(statuses: list[str]) -> np.ndarray:
    """The RGB colour of a cell whose jobs have ``statuses`` (see the module docs)."""
    finished = [s for s in statuses if s in ("verified", "not_verified")]
    if finished:
        share = sum(s == "verified" for s in finished) / len(finished)
        return np.asarray((1 - share) * RED + share * GREEN)
    if any(s == "failed" for s in statuses):
        return GREY
    return WHITE


def verdict_figure(rows: list[dict[str, Any]]) -> Figure:
    """The figure of one task's rows (table rows of :mod:`skillweave.batch.report`)."""
    panels: dict[tuple[Any, ...], list[dict[str, Any]]] = defaultdict(list)
    for r in rows:
        panels[tuple(r[k] for k in PANEL_KEYS)].append(r)
    ms = sorted({r["samples"] for r in rows})
    es = sorted({r["eps"] for r in rows})
    n = len(panels)
    fig, axes = plt.subplots(
        1, n, figsize=(1.2 + 1.1 * len(es) * n, 1.0 + 0.5 * len(ms)), squeeze=False
    )
    ordered = sorted(panels.items(), key=lambda kv: str(kv[0]))
    for ax, (key, group) in zip(axes[0], ordered, strict=True):
        cells: dict[tuple[int, float], list[str]] = defaultdict(list)
        for r in group:
            cells[r["samples"], r["eps"]].append(r["status"])
        rgb = np.ones((len(ms), len(es), 3))
        for i, m in enumerate(ms):
            for j, e in enumerate(es):
                st = cells.get((m, e), [])
                rgb[i, j] = cell_colour(st)
                done = [s for s in st if s in ("verified", "not_verified")]
                label = f"{sum(s == 'verified' for s in done)}/{len(done)}" if done else "-"
                label += "!" * sum(s == "failed" for s in st)
                ax.text(j, i, label, ha="center", va="center", fontsize=8)
        ax.imshow(rgb, origin="lower", aspect="auto", interpolation="nearest")
        ax.set_xticks(range(len(es)), [f"{e:g}" for e in es])
        ax.set_yticks(range(len(ms)), [f"{m:,}" for m in ms])
        ax.set_xlabel("ε")
        ax.set_ylabel("M")
        parts = [f"{k}={v}" for k, v in zip(PANEL_KEYS, key, strict=True)]
        ax.set_title(", ".join(parts[:2]) + "\n" + ", ".join(parts[2:]), fontsize=8)
    first = rows[0]
    fig.suptitle(
        f"{first['scenario']}: {first['task']} (verified / finished over seeds)", fontsize=9
    )
    fig.tight_layout()
    return fig


def slug(text: str) -> str:
    """A file-name-safe form of a task name or formula."""
    s = re.sub(r"[^A-Za-z0-9_.-]+", "_", text).strip("_")
    return s[:60] or "task"


def write_plots(rows: list[dict[str, Any]], folder: Path) -> list[Path]:
    """One PNG per (scenario, task) under ``folder``; returns the paths."""
    tasks: dict[tuple[str, str], list[dict[str, Any]]] = defaultdict(list)
    for r in rows:
        tasks[r["scenario"], r["task"]].append(r)
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for k, ((scenario, task), group) in enumerate(sorted(tasks.items())):
        fig = verdict_figure(group)
        path = folder / f"verdict_{k:02d}_{slug(Path(scenario).stem)}_{slug(task)}.png"
        save_figure(fig, path, dpi=100)
        plt.close(fig)
        paths.append(path)
    return paths
