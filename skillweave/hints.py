"""The hints of a diagnosis as text: each hint the Rust core derives from the failure data (a
typed enum there, tagged by ``kind`` in the JSON: :class:`HintKind`) rendered as the command-line
option to change, the value worth a try, and why."""

from __future__ import annotations

from enum import Enum
from typing import Any


class HintKind(Enum):
    """The kinds of hint, with the ``skillweave verify`` option each one changes."""

    SEARCH = "search"
    HORIZON = "horizon"
    RESOLUTION = "resolution"
    MODE = "mode"
    MAX_RUNS = "max_runs"

    def option(self, hint: dict[str, Any]) -> str:
        """The option(s) with the suggested value, as typed on the command line (``max_runs``
        is a keyword of :func:`skillweave.verify.verify`)."""
        if self is HintKind.SEARCH:
            return f"--search {hint['search']}"
        if self is HintKind.HORIZON:
            return f"--horizon {hint['horizon']}"
        if self is HintKind.RESOLUTION:
            return f"--eps {hint['epsilon']:g} --samples {hint['samples']}"
        if self is HintKind.MODE:
            return f"--mode {hint['mode']}"
        return f"max_runs={hint['max_runs']}"


def render(hint: dict[str, Any]) -> str:
    """One line: ``try --search best: <why>``."""
    return f"try {HintKind(hint['kind']).option(hint)}: {hint['because']}"
