"""The options of a run, one frozen class each, defined by the Rust core: :class:`ReachParams`
(one transition, :func:`skillweave._core.reach`) and :class:`VerifyOptions` (a verification:
:meth:`Verifier.verify`, :func:`skillweave.verify`, ``skillweave verify``). Their defaults are the
core's ``Default`` (``VerifyOptions()`` shows them; nothing is restated here) and every entry
point builds them the same way: a base with keyword overrides, checked by the core
(``ParameterError`` naming the field). One name per parameter: ``num_samples`` (M) and
``epsilon`` (ε); ``samples`` and ``eps`` are read as aliases, and the CLI's ``--samples`` and
``--epsilon`` (alias ``--eps``) are defined once here (:func:`add_verify_arguments`) and turned
into overrides by :func:`options_from_args`.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from enum import Enum
from typing import Any

from skillweave._core import ReachParams, VerifyOptions


class Mode(str, Enum):
    """Propagation modes (``VerifyOptions.mode``; the core parses the name)."""

    SEGMENT = "segment"
    TRAJECTORY = "trajectory"
    STEP = "step"
    PROVEN = "proven"


class Search(str, Enum):
    """Searches (``VerifyOptions.search``)."""

    PAPER = "paper"
    COMPLETE = "complete"
    BEST = "best"


class Precision(str, Enum):
    """The skills' network arithmetic (``VerifyOptions.precision``)."""

    F64 = "f64"
    F32 = "f32"


class Lipschitz(str, Enum):
    """Step mode's Lipschitz constant for Theorem 2 (``VerifyOptions.lipschitz``): the skills'
    global bound over the workspace, or a local bound over each sampled set."""

    GLOBAL = "global"
    LOCAL = "local"


DEFAULTS: VerifyOptions = VerifyOptions()
"""The core's defaults."""


def add_verify_arguments(
    parser: argparse.ArgumentParser, count: Callable[[str], int] = int
) -> None:
    """``--samples`` (M; parsed by ``count``) and ``--epsilon`` (ε,
    alias ``--eps``), defaults shown from the core; unset, they take the core's default
    (:func:`options_from_args`)."""
    parser.add_argument(
        "--samples",
        dest="num_samples",
        type=count,
        default=None,
        help=f"M, samples per set (default {DEFAULTS.num_samples:,})",
    )
    parser.add_argument(
        "--epsilon",
        "--eps",
        dest="epsilon",
        type=float,
        default=None,
        help=f"padding ε (default {DEFAULTS.epsilon:g})",
    )


def options_from_args(args: argparse.Namespace, **more: Any) -> VerifyOptions:
    """The :class:`VerifyOptions` of parsed arguments (``num_samples``, ``epsilon``, and every
    other :class:`VerifyOptions` field present in ``args`` or given in ``more``); unset values
    take the core's defaults, bad ones raise ``ParameterError``."""
    fields = (
        "num_samples",
        "epsilon",
        "horizon",
        "mode",
        "search",
        "seed",
        "precision",
        "proof_grid",
        "proof_max_pieces",
        "proof_max_errors",
        "lipschitz",
        "lipschitz_grid",
        "lipschitz_refine",
    )
    given = {f: getattr(args, f) for f in fields if getattr(args, f, None) is not None}
    return VerifyOptions(**given, **more)


__all__ = [
    "DEFAULTS",
    "Lipschitz",
    "Mode",
    "Precision",
    "ReachParams",
    "Search",
    "VerifyOptions",
    "add_verify_arguments",
    "options_from_args",
]
