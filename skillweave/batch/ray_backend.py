"""The ``ray`` backend: one Ray task per job, on a local or an existing cluster.

Without an address a local cluster of ``workers`` CPUs (default: the CPU count) is started and
stopped at the end; with ``address`` (``HOST:PORT`` of a running head node, ``ray://HOST:PORT``
for Ray Client, or ``auto``) the driver joins that cluster, after a TCP check that fails fast
with :class:`~skillweave.batch.errors.BackendError` when nothing listens there. An already
initialised Ray session (``ray.init`` called by the caller) is used as it is.

Each payload (scenario and skills, as bytes) goes into the object store once (``ray.put``); a
task receives the reference and fetches it only when its worker process has not built that
payload yet. Tasks take ``threads`` CPUs each, run with ``max_retries`` (a task whose worker
process dies is run again, in another process), and release the GIL inside the core as every
call does. At most ``workers`` tasks (default: the cluster's CPUs / ``threads``) are in flight.
Ray is an extra (``pip install 'skillweave[ray]'``) imported only here.
"""

from __future__ import annotations

import os
import socket
from collections import deque
from collections.abc import Callable
from typing import Any

from skillweave.batch.errors import BackendError
from skillweave.batch.execute import execute, failure, limit_threads
from skillweave.batch.payload import Payload
from skillweave.batch.progress import JobProgress
from skillweave.batch.spec import Job

_PAYLOADS: dict[str, Payload] = {}


def _task(job: Job, box: list[Any], threads: int) -> dict[str, Any]:
    """The body of a job's Ray task (``box`` holds the payload's object reference)."""
    import ray

    limit_threads(threads)
    if job.payload not in _PAYLOADS:
        _PAYLOADS[job.payload] = ray.get(box[0])
    return execute(job, _PAYLOADS[job.payload])


def probe(address: str, timeout: float = 3.0) -> None:
    """Raises :class:`BackendError` unless something accepts TCP connections at ``address``
    (``HOST:PORT`` or ``ray://HOST:PORT``; ``auto`` is left to Ray)."""
    if address == "auto":
        return
    hostport = address.removeprefix("ray://")
    host, sep, port = hostport.rpartition(":")
    if not sep or not host or not port.isdigit():
        raise BackendError(f"Ray address {address!r} is not HOST:PORT", address)
    try:
        with socket.create_connection((host, int(port)), timeout=timeout):
            pass
    except OSError as e:
        raise BackendError(f"no Ray cluster reachable at {address!r}: {e}", address) from e


class RayBackend:
    """Ray tasks on a local or an existing cluster."""

    name = "ray"

    def __init__(
        self,
        address: str | None = None,
        workers: int | None = None,
        threads: int = 1,
        max_retries: int = 3,
    ) -> None:
        self.address = address
        self.workers = workers
        self.threads = int(threads)
        self.max_retries = int(max_retries)
        self.started = False

    def connect(self) -> None:
        """Joins (or starts) the cluster; :class:`BackendError` when it cannot."""
        try:
            import ray
        except ImportError as e:
            raise BackendError(
                "the ray backend needs Ray: pip install 'skillweave[ray]'", self.address
            ) from e
        if ray.is_initialized():
            return
        kwargs: dict[str, Any] = {
            "include_dashboard": False,
            "logging_level": "WARNING",
            "runtime_env": {"env_vars": {"RAYON_NUM_THREADS": str(self.threads)}},
        }
        if self.address is None:  # a new local cluster, even when another one runs here
            kwargs["num_cpus"] = int(self.workers or os.cpu_count() or 1) * self.threads
            kwargs["object_store_memory"] = 256 * 2**20
        else:
            probe(self.address)
        try:
            ray.init(address=self.address or "local", **kwargs)
        except Exception as e:  # Ray raises ConnectionError, RuntimeError, ValueError, ...
            where = self.address or "a local cluster"
            raise BackendError(f"cannot start Ray on {where}: {e}", self.address) from e
        self.started = True

    def close(self) -> None:
        """Stops the local cluster this backend started (a joined one is left running)."""
        if self.started:
            import ray

            ray.shutdown()
            self.started = False

    def describe(self) -> str:
        """The backend in words (for the summary)."""
        import ray

        cpus = int(ray.cluster_resources().get("CPU", 0))
        where = self.address or "local cluster"
        return f"ray ({where}), {cpus} CPUs, {self.threads} thread(s) per task"

    def run(
        self,
        jobs: list[Job],
        payloads: dict[str, Payload],
        on_result: Callable[[dict[str, Any]], None],
        progress: JobProgress,
    ) -> None:
        """Runs ``jobs`` as Ray tasks, handing each result to ``on_result`` as it arrives."""
        import ray
        from ray.exceptions import RayError

        refs = {key: ray.put(p) for key, p in payloads.items()}
        remote = ray.remote(_task).options(num_cpus=self.threads, max_retries=self.max_retries)
        cpus = int(ray.cluster_resources().get("CPU", 1))
        limit = int(self.workers or max(1, cpus // self.threads))
        pending = deque(jobs)
        inflight: dict[Any, Job] = {}
        while pending or inflight:
            while pending and len(inflight) < limit:
                job = pending.popleft()
                inflight[remote.remote(job, [refs[job.payload]], self.threads)] = job
            progress.set_running(len(inflight))
            ready, _ = ray.wait(list(inflight), num_returns=1, timeout=1.0)
            for ref in ready:
                job = inflight.pop(ref)
                try:
                    result = ray.get(ref)
                except RayError as e:  # the retries ran out, or the cluster gave up on it
                    result = failure(job.id, type(e).__name__, str(e))
                on_result(result)
        progress.set_running(0)
