"""Running one job inside a worker (either backend): verify, canonicalise, report.

The result is a plain dict (:func:`execute`): the job id, its status (``verified``,
``not_verified`` or ``failed``), the certificate or diagnosis as JSON text, the error of a
failed job (type, message, traceback) and the run metadata (host, process id, start and end
times, wall and CPU seconds of the worker process, the search's own timings). The driver
writes it to disk (:mod:`skillweave.batch.store`), so workers on other machines need no shared
file system.

**Canonical documents.** The Rust core records wall-clock seconds in a document
(``timings.total_seconds`` and each strategy leg's ``timings``). Batch documents carry 0.0 and
``null`` there instead, and the measured values go to the run metadata (``run.json``), so a
job's certificate is a function of its inputs alone: byte-identical across backends, hosts and
re-runs. Everything else is the core's document unchanged (``skillweave check`` accepts it). Each
job gets a fresh :class:`~skillweave._core.Verifier`, so the cache counters in ``timings`` do
not depend on which jobs shared a worker.
"""

from __future__ import annotations

import json
import os
import socket
import time
import traceback
from pathlib import Path
from typing import Any

from skillweave._core import Verifier, certificate_to_json
from skillweave.batch.payload import Payload, materialise
from skillweave.batch.spec import Job

HOOK_ENV = "SKILLWEAVE_BATCH_HOOK"
"""Test hook (a folder): each job start writes ``<id>.<attempt>.pid`` there, and a job with a
``<id>.block`` file waits on its first attempt until ``<id>.release`` appears, so a test can
kill the job's process in the middle of the job."""


def limit_threads(threads: int) -> None:
    """Sets the core's thread count for this worker process (before its first parallel call):
    each job runs on ``threads`` threads, so N workers use N × ``threads`` cores."""
    os.environ["RAYON_NUM_THREADS"] = str(int(threads))


def canonical(text: str, folder: str | None = None) -> tuple[str, dict[str, Any]]:
    """The core's document text with its wall-clock fields zeroed (module docs) and the skills
    folder recorded (as ``verify`` records it), and those timings."""
    doc = json.loads(text)
    if folder is not None:
        doc["skills_folder"] = folder
    legs = doc.get("strategy") or []
    timings = {
        "search_seconds": doc["timings"]["total_seconds"],
        "legs": [leg.get("timings") for leg in legs],
    }
    doc["timings"]["total_seconds"] = 0.0
    for leg in legs:
        leg["timings"] = None
    return json.dumps(doc, indent=2), timings


def _hook(job_id: str) -> None:
    folder = os.environ.get(HOOK_ENV)
    if not folder:
        return
    d = Path(folder)
    attempt = len(list(d.glob(f"{job_id}.*.pid")))
    tmp = d / f".{job_id}.{os.getpid()}.tmp"
    tmp.write_text(str(os.getpid()))
    tmp.replace(d / f"{job_id}.{attempt}.pid")
    if attempt == 0 and (d / f"{job_id}.block").exists():
        deadline = time.monotonic() + 120.0
        while not (d / f"{job_id}.release").exists() and time.monotonic() < deadline:
            time.sleep(0.05)


def execute(job: Job, payload: Payload) -> dict[str, Any]:
    """Runs ``job`` with ``payload``'s scenario and skills; never raises for a failing job (its
    error is in the result)."""
    started = time.time()
    t0, c0 = time.perf_counter(), time.process_time()
    result: dict[str, Any] = {"id": job.id, "document": None, "error": None}
    timings: dict[str, Any] = {}
    try:
        _hook(job.id)
        sc, skills = materialise(payload)
        text = certificate_to_json(Verifier(sc, skills).verify(job.task, **job.verify_kwargs()))
        result["document"], timings = canonical(text, payload.folder)
        verified = json.loads(result["document"])["verified"]
        result["status"] = "verified" if verified else "not_verified"
    except Exception as e:  # a failing job records its error; the others go on
        result["status"] = "failed"
        result["error"] = {
            "type": type(e).__name__,
            "message": str(e),
            "traceback": traceback.format_exc(),
        }
    result["run"] = {
        "host": socket.gethostname(),
        "pid": os.getpid(),
        "started": started,
        "finished": time.time(),
        "wall_seconds": time.perf_counter() - t0,
        "cpu_seconds": time.process_time() - c0,
        **timings,
    }
    return result


def failure(job_id: str, kind: str, message: str) -> dict[str, Any]:
    """The result of a job whose worker never returned one (a process that died past the
    retries, a task the cluster gave up on)."""
    now = time.time()
    return {
        "id": job_id,
        "status": "failed",
        "document": None,
        "error": {"type": kind, "message": message, "traceback": ""},
        "run": {
            "host": socket.gethostname(),
            "pid": None,
            "started": now,
            "finished": now,
            "wall_seconds": None,
            "cpu_seconds": None,
        },
    }
