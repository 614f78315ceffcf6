"""The hints of a diagnosis: each hint the Rust core derives from the failure data (a typed enum
there, tagged by ``kind`` in the document: :class:`HintKind`) as a frozen :class:`Hint`, rendered
as the command-line option to change, the value worth a try, and why."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from enum import Enum
from typing import Any


class HintKind(Enum):
    """The kinds of hint, with the ``skillweave verify`` option each one changes."""

    SEARCH = "search"
    HORIZON = "horizon"
    RESOLUTION = "resolution"
    MODE = "mode"
    PROOF = "proof"
    MAX_RUNS = "max_runs"


@dataclass(frozen=True)
class Hint:
    """One hint: its kind, the suggested values (``search``, ``horizon``, ``epsilon`` with
    ``samples``, ``mode``, ``max_pieces`` with ``max_errors`` and ``grid`` in proven mode, or
    ``max_runs``, by kind) and why (``because``)."""

    kind: HintKind
    because: str
    values: Mapping[str, Any] = field(default_factory=dict)

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> Hint:
        """From the core's hint."""
        values = {k: v for k, v in d.items() if k not in ("kind", "because")}
        return cls(HintKind(d["kind"]), str(d["because"]), values)

    def option(self) -> str:
        """The option(s) with the suggested value, as typed on the command line (``max_runs``
        is a keyword of :func:`skillweave.verify`)."""
        v = self.values
        if self.kind is HintKind.SEARCH:
            return f"--search {v['search']}"
        if self.kind is HintKind.HORIZON:
            return f"--horizon {v['horizon']}"
        if self.kind is HintKind.RESOLUTION:
            return f"--epsilon {v['epsilon']:g} --samples {v['samples']}"
        if self.kind is HintKind.MODE:
            return f"--mode {v['mode']}"
        if self.kind is HintKind.PROOF:
            grid = ",".join(str(g) for g in v["grid"])
            return (
                f"--proof-pieces {v['max_pieces']} --proof-errors {v['max_errors']} "
                f"--proof-grid {grid}"
            )
        return f"max_runs={v['max_runs']}"

    def render(self) -> str:
        """One line: ``try --search best: <why>``."""
        return f"try {self.option()}: {self.because}"


def render(hint: Hint) -> str:
    """One line: ``try --search best: <why>`` (:meth:`Hint.render`)."""
    return hint.render()
