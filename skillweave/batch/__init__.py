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

See ``docs/batch.md``. Ray is imported only by the ``ray`` backend; the names below are imported
on first use, so a worker process loads only the modules it runs (no matplotlib, no pandas).
"""

from __future__ import annotations

import importlib
from typing import Any

_WHERE = {
    "BackendError": "errors",
    "BatchError": "errors",
    "JobsFileError": "errors",
    "BatchResult": "run",
    "run_batch": "run",
    "Job": "spec",
    "JobsSpec": "spec",
}

__all__ = sorted(_WHERE)


def __getattr__(name: str) -> Any:
    if name not in _WHERE:
        raise AttributeError(f"module 'skillweave.batch' has no attribute {name!r}")
    return getattr(importlib.import_module(f"skillweave.batch.{_WHERE[name]}"), name)
