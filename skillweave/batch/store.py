"""The output folder of a batch and its atomic writes.

Layout of ``DIR``::

    DIR/jobs/<id>/job.json           the job's canonical inputs (its id is their hash)
    DIR/jobs/<id>/certificate.json   or diagnosis.json: the canonical document (finished jobs)
    DIR/jobs/<id>/error.json         a failed job's error (type, message, traceback)
    DIR/jobs/<id>/run.json           run metadata: host, pid, times, the search's timings
    DIR/results.csv, results.parquet, summary.md, plots/   (skillweave.batch.report)

Every file is written to a temporary name in its folder and renamed into place, so a crash
leaves either the whole file or none. A job is *finished* when its certificate or diagnosis
exists; a re-run skips finished jobs and runs the others again (failed ones included). One run
at a time holds ``DIR/.lock`` (an advisory ``flock``, released by the kernel when the process
dies): a second run into the same folder is refused with :class:`BatchError`.
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from skillweave.batch.errors import BatchError
from skillweave.batch.spec import Job
from skillweave.outputs import folder_lock, write_atomic

DOCUMENTS = ("certificate.json", "diagnosis.json")


class Store:
    """The folder ``root`` of a batch."""

    def __init__(self, root: str | Path) -> None:
        self.root = Path(root)

    @contextmanager
    def lock(self) -> Iterator[None]:
        """Holds the folder's lock for a run; :class:`BatchError` when another run holds it."""
        with folder_lock(self.root, lambda d: BatchError(f"another batch run is writing into {d}")):
            yield

    def job_dir(self, job_id: str) -> Path:
        """Where a job's files live."""
        return self.root / "jobs" / job_id

    def document(self, job_id: str) -> Path | None:
        """The finished job's certificate or diagnosis, if any."""
        d = self.job_dir(job_id)
        return next((d / n for n in DOCUMENTS if (d / n).is_file()), None)

    def finished(self, job_id: str) -> bool:
        """Whether the job has its document."""
        return self.document(job_id) is not None

    def prepare(self, jobs: list[Job]) -> None:
        """Writes every job's ``job.json`` (once) and removes temporary files a crash left."""
        for job in jobs:
            d = self.job_dir(job.id)
            for stale in d.glob(".*.tmp") if d.is_dir() else []:
                stale.unlink()
            if not (d / "job.json").is_file():
                write_atomic(d / "job.json", json.dumps(job.inputs(), indent=2, sort_keys=True))

    def record(self, result: dict[str, Any]) -> None:
        """Writes a worker's result: the run metadata, then the document (the commit) or the
        error."""
        d = self.job_dir(result["id"])
        write_atomic(d / "run.json", json.dumps(result["run"], indent=2))
        if result["status"] == "failed":
            write_atomic(d / "error.json", json.dumps(result["error"], indent=2))
            return
        name = "certificate.json" if result["status"] == "verified" else "diagnosis.json"
        write_atomic(d / name, result["document"])
        (d / "error.json").unlink(missing_ok=True)

    def load(self, job_id: str) -> dict[str, Any]:
        """What is on disk for a job: ``status`` (verified, not_verified, failed or missing),
        the parsed document, error and run metadata (None where absent)."""
        d = self.job_dir(job_id)
        doc_path = self.document(job_id)

        def read(name: str) -> Any:
            p = d / name
            return json.loads(p.read_text()) if p.is_file() else None

        doc = json.loads(doc_path.read_text()) if doc_path is not None else None
        error = read("error.json") if doc is None else None
        if doc is not None:
            status = "verified" if doc["verified"] else "not_verified"
        else:
            status = "failed" if error is not None else "missing"
        return {"status": status, "document": doc, "error": error, "run": read("run.json")}
