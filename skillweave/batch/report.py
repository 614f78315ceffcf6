"""The results of a batch: one table row per job, written as CSV and Parquet, a Markdown summary
and the verdict plots (:mod:`skillweave.batch.plots`).

Columns: the job's inputs (id, scenario, task, formula, initial set, skills, mode, search, M, ε,
seed, horizon, precision), its ``status`` (verified, not_verified, failed, missing), the bound
(``bound``, ``bound_kind``, ``F`` = Σ H_k), the strategy (skills and horizons), the leg runs of
the search, the times (``search_seconds`` of the core, ``job_seconds`` in the worker), the host
and, for a failed job, its error. Parquet needs ``pyarrow`` (``pip install 'skillweave[batch]'``);
without it the CSV and the summary are written and the summary says that Parquet was skipped.
"""

from __future__ import annotations

import csv
import io
from collections import Counter, defaultdict
from pathlib import Path
from typing import Any

from skillweave.batch.plots import write_plots
from skillweave.batch.spec import Job
from skillweave.batch.store import Store
from skillweave.certificate import Document
from skillweave.outputs import write_atomic

COLUMNS = (
    "job_id",
    "scenario",
    "scenario_hash",
    "task",
    "formula",
    "init",
    "skills",
    "mode",
    "search",
    "samples",
    "eps",
    "seed",
    "horizon",
    "precision",
    "status",
    "verified",
    "bound",
    "bound_kind",
    "F",
    "strategy",
    "horizons",
    "leg_runs",
    "search_seconds",
    "job_seconds",
    "host",
    "error",
)


def row(job: Job, stored: dict[str, Any]) -> dict[str, Any]:
    """The table row of ``job`` from what the store holds for it."""
    doc, run, err = stored["document"], stored["run"] or {}, stored["error"]
    out: dict[str, Any] = dict.fromkeys(COLUMNS)
    out.update(job.row())
    out["status"] = stored["status"]
    out["verified"] = stored["status"] == "verified" if doc is not None else None
    if doc is not None:
        typed = Document.from_dict(doc)
        out["bound"] = typed.bound.value
        out["bound_kind"] = typed.bound.kind.value
        out["F"] = typed.bound.total_horizon
        legs = typed.strategy
        out["strategy"] = " ".join(leg.skill or "(jump)" for leg in legs) or None
        out["horizons"] = " ".join(str(leg.horizon) for leg in legs) or None
        out["leg_runs"] = typed.timings.runs
    if stored["status"] != "missing":
        out["search_seconds"] = run.get("search_seconds")
        out["job_seconds"] = run.get("wall_seconds")
        out["host"] = run.get("host")
    if err is not None:
        out["error"] = f"{err['type']}: {err['message']}".splitlines()[0]
    return out


def rows(jobs: list[Job], store: Store) -> list[dict[str, Any]]:
    """Every job's row, in job order."""
    return [row(j, store.load(j.id)) for j in jobs]


def write_csv(table: list[dict[str, Any]], path: Path) -> Path:
    """The table as CSV (empty cells for missing values)."""
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=COLUMNS, lineterminator="\n")
    w.writeheader()
    for r in table:
        w.writerow({k: "" if v is None else v for k, v in r.items()})
    return write_atomic(path, buf.getvalue())


def write_parquet(table: list[dict[str, Any]], path: Path) -> Path | None:
    """The table as Parquet, or None when pyarrow is not installed."""
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return None
    columns = {k: [r[k] for r in table] for k in COLUMNS}
    tmp = path.with_name(f".{path.name}.tmp")
    pq.write_table(pa.table(columns), tmp)
    tmp.replace(path)
    return path


def _cell(statuses: list[str], bounds: list[float]) -> str:
    c = Counter(statuses)
    done = c["verified"] + c["not_verified"]
    text = f"{c['verified']}/{done}" if done else "–"
    if bounds:
        text += f" ({min(bounds):.4f})"
    if c["failed"]:
        text += f", {c['failed']} failed"
    return text


def summary(
    table: list[dict[str, Any]],
    title: str,
    backend: str,
    ran: int,
    skipped: int,
    seconds: float,
    plots: list[Path],
    parquet: Path | None,
    root: Path,
) -> str:
    """The Markdown summary."""
    c = Counter(r["status"] for r in table)
    lines = [
        f"# Batch: {title}" if title else "# Batch",
        "",
        f"- jobs: {len(table)} ({c['verified']} verified, {c['not_verified']} not verified, "
        f"{c['failed']} failed, {c['missing']} missing)",
        f"- this run: {ran} run, {skipped} skipped as finished, {seconds:.1f} s",
        f"- backend: {backend}",
        "- tables: results.csv"
        + (", results.parquet" if parquet is not None else "")
        + ("" if parquet is not None else " (Parquet skipped: pyarrow is not installed)"),
        "",
        "Verdict per task over M × ε: verified / finished jobs over the other dimensions, with "
        "the smallest bound of the verified ones.",
    ]
    by_task: dict[tuple[str, str], list[dict[str, Any]]] = defaultdict(list)
    for r in table:
        by_task[r["scenario"], r["task"]].append(r)
    for (scenario, task), group in sorted(by_task.items()):
        es = sorted({r["eps"] for r in group})
        ms = sorted({r["samples"] for r in group})
        lines += ["", f"## {scenario}: `{task}`", ""]
        lines += ["| M \\ ε | " + " | ".join(f"{e:g}" for e in es) + " |"]
        lines += ["|---" * (len(es) + 1) + "|"]
        for m in ms:
            cells = []
            for e in es:
                sel = [r for r in group if r["samples"] == m and r["eps"] == e]
                bounds = [r["bound"] for r in sel if r["verified"] and r["bound"] is not None]
                cells.append(_cell([r["status"] for r in sel], bounds))
            lines.append(f"| {m:,} | " + " | ".join(cells) + " |")
    failed = [r for r in table if r["status"] == "failed"]
    if failed:
        lines += ["", "## Failed jobs", ""]
        lines += [
            f"- `{r['job_id']}` ({r['task']}, M = {r['samples']}, ε = {r['eps']}, "
            f"mode {r['mode']}): {r['error']}"
            for r in failed
        ]
    if plots:
        lines += ["", "## Plots", ""]
        lines += [f"![{p.stem}]({p.relative_to(root).as_posix()})" for p in plots]
    return "\n".join(lines) + "\n"


def write_report(
    jobs: list[Job],
    store: Store,
    title: str,
    backend: str,
    ran: int,
    skipped: int,
    seconds: float,
) -> dict[str, Any]:
    """Writes results.csv, results.parquet (with pyarrow), plots/ and summary.md under the
    store's folder; returns the table and the paths."""
    table = rows(jobs, store)
    root = store.root
    csv_path = write_csv(table, root / "results.csv")
    parquet = write_parquet(table, root / "results.parquet")
    plots = write_plots(table, root / "plots")
    text = summary(table, title, backend, ran, skipped, seconds, plots, parquet, root)
    md = write_atomic(root / "summary.md", text)
    return {"table": table, "csv": csv_path, "parquet": parquet, "plots": plots, "summary": md}
