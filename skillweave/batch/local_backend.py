"""The ``local`` backend (the default): a pool of worker processes on this machine.

``workers`` processes (default: the CPU count) are started with the ``spawn`` method; each gets
every payload once through the pool's initializer and runs jobs on ``threads`` core threads. At
most ``workers`` jobs are in flight. A worker process that dies (killed, out of memory) breaks
the pool: the jobs in flight then go to a fresh pool, each at most ``max_retries`` more times,
after which it is recorded as failed. Ray is not imported here.
"""

from __future__ import annotations

import multiprocessing
import os
from collections import Counter, deque
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Any

from skillweave.batch.execute import execute, failure, limit_threads
from skillweave.batch.payload import Payload
from skillweave.batch.progress import JobProgress
from skillweave.batch.spec import Job

_PAYLOADS: dict[str, Payload] = {}


def _init_worker(payloads: dict[str, Payload], threads: int) -> None:
    limit_threads(threads)
    _PAYLOADS.update(payloads)


def _run(job: Job) -> dict[str, Any]:
    return execute(job, _PAYLOADS[job.payload])


class LocalBackend:
    """A process pool on this machine."""

    name = "local"

    def __init__(self, workers: int | None = None, threads: int = 1, max_retries: int = 2) -> None:
        self.workers = int(workers or os.cpu_count() or 1)
        self.threads = int(threads)
        self.max_retries = int(max_retries)

    def connect(self) -> None:
        """Nothing to connect to."""

    def close(self) -> None:
        """Nothing to release (each run's pool is shut down at its end)."""

    def describe(self) -> str:
        """The backend in words (for the summary)."""
        return f"local, {self.workers} worker processes × {self.threads} thread(s)"

    def run(
        self,
        jobs: list[Job],
        payloads: dict[str, Payload],
        on_result: Callable[[dict[str, Any]], None],
        progress: JobProgress,
    ) -> None:
        """Runs ``jobs``, handing each result to ``on_result`` as it arrives."""
        pending = deque(jobs)
        attempts: Counter[str] = Counter()
        ctx = multiprocessing.get_context("spawn")
        while pending:
            pool = ProcessPoolExecutor(
                self.workers,
                mp_context=ctx,
                initializer=_init_worker,
                initargs=(payloads, self.threads),
            )
            inflight: dict[Future[dict[str, Any]], Job] = {}
            broken = False
            try:
                while (pending or inflight) and not broken:
                    while pending and len(inflight) < self.workers:
                        job = pending.popleft()
                        inflight[pool.submit(_run, job)] = job
                    progress.set_running(len(inflight))
                    done, _ = wait(inflight, return_when=FIRST_COMPLETED)
                    broken = any(isinstance(f.exception(), BrokenProcessPool) for f in done)
                    finished = list(inflight) if broken else list(done)
                    if broken:
                        wait(inflight)  # every other future of a broken pool fails too
                    for f in finished:
                        job = inflight.pop(f)
                        exc = f.exception()
                        if exc is None:
                            on_result(f.result())
                        elif not isinstance(exc, BrokenProcessPool):
                            on_result(failure(job.id, type(exc).__name__, str(exc)))
                        elif attempts[job.id] < self.max_retries:
                            attempts[job.id] += 1
                            pending.appendleft(job)
                        else:
                            message = f"its worker process died {attempts[job.id] + 1} times"
                            on_result(failure(job.id, "WorkerDied", message))
            finally:
                pool.shutdown(wait=True, cancel_futures=True)
        progress.set_running(0)
