"""The progress bar over a batch's jobs (both backends): done / running / failed and the ETA.

A ``tqdm`` bar on stderr: the count of finished jobs (skipped finished jobs of an earlier run
included, so the bar starts where that run stopped), the rate and ETA of this run's jobs, and
``done=… running=… failed=…`` after it. ``running`` is what the backend reports: the jobs handed
to a worker process (local) or to the cluster, at most its CPU count (Ray).
"""

from __future__ import annotations

import sys
from typing import IO


class JobProgress:
    """Counts and draws the progress of ``total`` jobs, ``skipped`` of which were finished."""

    def __init__(
        self, total: int, skipped: int = 0, enabled: bool = True, file: IO[str] | None = None
    ) -> None:
        from tqdm import tqdm

        self.done = skipped
        self.failed = 0
        self.running = 0
        self.bar = tqdm(
            total=total,
            initial=skipped,
            unit="job",
            desc="batch",
            file=file if file is not None else sys.stderr,
            disable=not enabled,
            mininterval=0.2,
            dynamic_ncols=True,
        )
        self._show()

    def _show(self) -> None:
        self.bar.set_postfix_str(
            f"done={self.done} running={self.running} failed={self.failed}", refresh=True
        )

    def set_running(self, running: int) -> None:
        """The number of jobs in flight."""
        if running != self.running:
            self.running = running
            self._show()

    def finished(self, status: str) -> None:
        """One job ended with ``status`` (``failed`` counts as failed, anything else as done)."""
        if status == "failed":
            self.failed += 1
        else:
            self.done += 1
        self.bar.update(1)
        self._show()

    def close(self) -> None:
        """Draws the final state and releases the bar."""
        self._show()
        self.bar.close()
