"""Friendly front end to the co-safe LTL and DFA bindings (``skillweave._core``).

Typical use::

    from skillweave import ltl
    dfa = ltl.to_dfa("F l1 & (!(l4 | l5) U l1)", scenario=scenario)
    for edge in dfa.decompose():
        print(edge.source, "->", edge.target, edge.reach, edge.candidates)

``scenario`` may be any object with a ``region_names`` attribute (the allowed propositions) and
a ``realisable_labels()`` method (the label sets some workspace point has); the DFA is then
pruned to the realisable labels (paper Sec. V: edges needing two disjoint regions at once go).
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Protocol

from skillweave._core import Dfa, Formula, FormulaError, Guard, ReachAvoidEdge, Unrolled
from skillweave._core import parse as _parse
from skillweave._core import to_dfa as _to_dfa

__all__ = [
    "Dfa",
    "Formula",
    "FormulaError",
    "Guard",
    "ReachAvoidEdge",
    "ScenarioLike",
    "Unrolled",
    "parse",
    "reach_avoid",
    "to_dfa",
]

Label = Iterable[str]


class ScenarioLike(Protocol):
    """What :func:`to_dfa` needs from a scenario."""

    @property
    def region_names(self) -> list[str]: ...

    def realisable_labels(self) -> list[frozenset[str]]: ...


def parse(
    text: str,
    propositions: Iterable[str] | None = None,
    scenario: ScenarioLike | None = None,
) -> Formula:
    """Parses ``text`` (Spot syntax or the paper's Unicode notation).

    With ``propositions`` (or a ``scenario``, whose region names are used), a proposition that is
    not among them raises :class:`FormulaError` naming it and its span.
    """
    if scenario is not None and propositions is None:
        propositions = scenario.region_names
    return _parse(text, None if propositions is None else list(propositions))


def to_dfa(
    formula: str | Formula,
    scenario: ScenarioLike | None = None,
    realisable: Iterable[Label] | None = None,
) -> Dfa:
    """The minimal good-prefix DFA of a co-safe formula.

    With a ``scenario``, propositions are checked against its region names and the DFA is
    pruned to its realisable labels (unless ``realisable`` is given explicitly).
    """
    propositions = None
    if scenario is not None:
        propositions = list(scenario.region_names)
        if realisable is None:
            realisable = scenario.realisable_labels()
    labels = None if realisable is None else [frozenset(label) for label in realisable]
    return _to_dfa(formula, labels, propositions)


def reach_avoid(
    formula: str | Formula,
    scenario: ScenarioLike | None = None,
    realisable: Iterable[Label] | None = None,
) -> list[ReachAvoidEdge]:
    """The reach-avoid edges (paper Sec. III-B) of the (pruned) DFA of ``formula``."""
    return to_dfa(formula, scenario, realisable).decompose()
