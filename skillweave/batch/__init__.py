"""Batch certification: a TOML grid of verifications run on a process pool or a Ray cluster,
resumable, with a results table, a Markdown summary and verdict plots (``skillweave batch``).

* :mod:`~skillweave.batch.spec`: the jobs file and its expansion into content-addressed jobs;
* :mod:`~skillweave.batch.payload`: scenario and skills shipped to workers as bytes;
* :mod:`~skillweave.batch.execute`: one job in a worker (canonical certificate, run metadata);
* :mod:`~skillweave.batch.store`: the output folder and its atomic writes;
* :mod:`~skillweave.batch.local_backend`, :mod:`~skillweave.batch.ray_backend`: the backends;
* :mod:`~skillweave.batch.progress`, :mod:`~skillweave.batch.report`,
  :mod:`~skillweave.batch.plots`: the progress bar and the results;
* :mod:`~skillweave.batch.train`: the skills of a scenario trained in parallel, one task per goal.

See ``docs/batch.md``. Ray is imported only by the ``ray`` backend.
"""

from __future__ import annotations

from skillweave.batch.errors import BackendError, BatchError, JobsFileError
from skillweave.batch.run import BatchResult, run_batch
from skillweave.batch.spec import Job, JobsSpec

__all__ = [
    "BackendError",
    "BatchError",
    "BatchResult",
    "Job",
    "JobsFileError",
    "JobsSpec",
    "run_batch",
]
