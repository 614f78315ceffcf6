"""The batch runner's typed errors: a bad jobs file (:class:`JobsFileError`, naming the field)
and a backend that cannot start (:class:`BackendError`, naming the backend or the address).

Both subclass :class:`skillweave.SkillweaveError` (a ``ValueError``), so the console script
reports them like the core's own errors, with exit status 2, before any job runs.
"""

from __future__ import annotations

from skillweave._core import SkillweaveError


class BatchError(SkillweaveError):
    """Base class of the batch runner's errors."""


class JobsFileError(BatchError):
    """A jobs file that cannot be expanded into jobs: an unknown key, a value of the wrong type,
    an empty product, a scenario that does not load, a task that does not parse. ``field`` is
    the offending entry (``samples[2]``, ``scenarios[0]``, ...)."""

    def __init__(self, field: str, message: str, source: str = "<jobs>") -> None:
        self.field = field
        self.source = source
        super().__init__(f"{source}: {field}: {message}")


class BackendError(BatchError):
    """A backend that cannot run jobs: an unknown name, Ray not installed, an unreachable Ray
    address (``address`` holds it)."""

    def __init__(self, message: str, address: str | None = None) -> None:
        self.address = address
        super().__init__(message)
