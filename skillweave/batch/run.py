"""Running a batch: validate the jobs file, connect the backend, run the unfinished jobs, write
the results.

Everything that can be checked is checked before the first job runs: the jobs file (every key,
value, scenario, task and skill set), then the backend (Ray installed, its address reachable).
Then every job's ``job.json`` is written, the finished jobs are skipped, the others run on the
backend with a progress bar, and each result is written as it arrives (so a killed run loses at
most the jobs in flight); at the end the table, summary and plots cover every job of the file.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from skillweave.batch.errors import BackendError
from skillweave.batch.local_backend import LocalBackend
from skillweave.batch.progress import JobProgress
from skillweave.batch.report import write_report
from skillweave.batch.spec import Job, JobsSpec
from skillweave.batch.store import Store

BACKENDS = ("local", "ray")


@dataclass
class BatchResult:
    """What a run did: the jobs of the file, how many ran / were skipped / failed, and the
    report (``table``, ``csv``, ``parquet``, ``plots``, ``summary``)."""

    jobs: list[Job]
    ran: list[str]
    skipped: list[str]
    failed: list[str]
    seconds: float
    report: dict[str, Any]


def make_backend(
    backend: str,
    workers: int | None = None,
    address: str | None = None,
    threads: int = 1,
    max_retries: int | None = None,
) -> Any:
    """The backend object (not yet connected); :class:`BackendError` for an unknown name or an
    address given to the local backend."""
    if workers is not None and workers < 1:
        raise BackendError(f"workers must be >= 1, got {workers}")
    if threads < 1:
        raise BackendError(f"threads per job must be >= 1, got {threads}")
    if backend == "local":
        if address is not None:
            raise BackendError("--address is for the ray backend (the local one has none)", address)
        return LocalBackend(workers, threads, 2 if max_retries is None else max_retries)
    if backend == "ray":
        from skillweave.batch.ray_backend import RayBackend

        return RayBackend(address, workers, threads, 3 if max_retries is None else max_retries)
    raise BackendError(f"unknown backend {backend!r}: one of {list(BACKENDS)}")


def run_batch(
    jobs_file: str | Path | JobsSpec,
    out: str | Path,
    backend: str = "local",
    workers: int | None = None,
    address: str | None = None,
    threads: int = 1,
    max_retries: int | None = None,
    progress: bool = True,
) -> BatchResult:
    """Runs the jobs of ``jobs_file`` (a path or a :class:`JobsSpec`) into ``out`` (see the
    module docs); raises :class:`~skillweave.batch.errors.JobsFileError` or
    :class:`BackendError` before any job runs."""
    spec = jobs_file if isinstance(jobs_file, JobsSpec) else JobsSpec.load(jobs_file)
    jobs, payloads = spec.jobs()
    runner = make_backend(backend, workers, address, threads, max_retries)
    runner.connect()
    store = Store(out)
    try:
        with store.lock():
            return _run(spec, jobs, payloads, runner, store, progress)
    finally:
        runner.close()


def _run(
    spec: JobsSpec,
    jobs: list[Job],
    payloads: dict[str, Any],
    runner: Any,
    store: Store,
    progress: bool,
) -> BatchResult:
    """The run proper, holding the folder's lock."""
    store.prepare(jobs)
    todo = [j for j in jobs if not store.finished(j.id)]
    skipped = [j.id for j in jobs if store.finished(j.id)]
    bar = JobProgress(len(jobs), len(skipped), enabled=progress)
    ran: list[str] = []
    failed: list[str] = []

    def on_result(result: dict[str, Any]) -> None:
        store.record(result)
        ran.append(result["id"])
        if result["status"] == "failed":
            failed.append(result["id"])
        bar.finished(result["status"])

    t0 = time.perf_counter()
    try:
        runner.run(todo, payloads, on_result, bar)
    finally:
        bar.close()
    seconds = time.perf_counter() - t0
    name = spec.scalars["name"] or Path(spec.source).stem
    report = write_report(jobs, store, name, runner.describe(), len(ran), len(skipped), seconds)
    if progress:
        print(f"batch: wrote {report['summary']}", file=sys.stderr)
    return BatchResult(jobs, ran, skipped, failed, seconds, report)
