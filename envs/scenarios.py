"""Resolving the ``scenario`` argument of the envs and choosing start states from reset options.

Owns two small operations shared by every env in this package: turning a scenario given as a
built-in name, a TOML path or a loaded :class:`skillweave._core.Scenario` into a ``Scenario``, and
validating the ``options`` of ``reset`` (``{"state": [x1, x2, theta]}`` or ``{"init_set": name}``).
"""

from __future__ import annotations

from collections.abc import Mapping
from os import PathLike
from pathlib import Path
from typing import Any, TypeAlias

import numpy as np

from skillweave._core import Scenario, ShapeError
from skillweave._types import F64

ScenarioLike: TypeAlias = str | PathLike[str] | Scenario
"""What the envs accept as ``scenario``: a built-in name, a path to a TOML file, or a Scenario."""


RESET_OPTION_KEYS: frozenset[str] = frozenset({"state", "init_set"})
"""The ``reset`` options understood by the reach env and the vector envs."""


def resolve_scenario(scenario: ScenarioLike) -> Scenario:
    """Returns ``scenario`` as a loaded :class:`Scenario`.

    A string naming a built-in scenario (``Scenario.builtin_names()``) is that scenario; any other
    string or path is read as a TOML file (errors are ``ScenarioError`` naming the file).
    """
    if isinstance(scenario, Scenario):
        return scenario
    if isinstance(scenario, str) and scenario in Scenario.builtin_names():
        return Scenario.builtin(scenario)
    if isinstance(scenario, str | PathLike):
        return Scenario.load(Path(scenario))
    raise TypeError(
        f"scenario must be a built-in name, a path or a Scenario, got {type(scenario).__name__}"
    )


def as_state(value: Any, name: str = "options['state']") -> F64:
    """Validates one robot state ``[x1, x2, theta]``: a finite float array of shape (3,)."""
    state = np.asarray(value, dtype=np.float64)
    if state.shape != (3,):
        raise ShapeError(f"{name} must have shape (3,) = [x1, x2, theta], got shape {state.shape}")
    if not np.all(np.isfinite(state)):
        raise ShapeError(f"{name} must be finite, got {state.tolist()}")
    return state


def as_states(value: Any, num: int, name: str = "options['state']") -> F64:
    """Validates ``num`` robot states: shape (num, 3), or (3,) broadcast to every robot."""
    states = np.asarray(value, dtype=np.float64)
    if states.shape == (3,):
        states = np.broadcast_to(states, (num, 3)).copy()
    if states.shape != (num, 3):
        raise ShapeError(f"{name} must have shape (3,) or ({num}, 3), got shape {states.shape}")
    if not np.all(np.isfinite(states)):
        raise ShapeError(f"{name} must be finite")
    return states


def as_action(value: Any, shape: tuple[int, ...], name: str = "action") -> F64:
    """The one action-shape rule of every env: ``value`` as float64 of exactly ``shape``
    (``(2,)`` for one robot, ``(N, 2)`` for N), never broadcast; otherwise ``ShapeError`` naming
    the expected shape."""
    try:
        action = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise ShapeError(f"{name} must be a float array of shape {shape}, got {value!r}") from e
    if action.shape != shape:
        raise ShapeError(
            f"{name} must have shape {shape} (normalised (u1, u2) per robot), "
            f"got shape {action.shape}"
        )
    return action


def check_num_envs(num_envs: Any) -> int:
    """``num_envs`` as an int: a positive integer (not a bool, float or string), else
    ``TypeError`` / ``ValueError``."""
    if isinstance(num_envs, bool) or not isinstance(num_envs, int | np.integer):
        raise TypeError(f"num_envs must be a positive int, got {num_envs!r}")
    if int(num_envs) < 1:
        raise ValueError(f"num_envs must be at least 1, got {num_envs}")
    return int(num_envs)


def check_init_set(scenario: Scenario, name: str, what: str = "init_set") -> str:
    """Returns ``name`` if it is an initial set of ``scenario``, else raises ``ValueError``."""
    names = sorted(scenario.initial_sets)
    if name not in names:
        raise ValueError(
            f"{what} {name!r} is not an initial set of scenario {scenario.name!r}: {names}"
        )
    return name


def parse_reset_options(
    scenario: Scenario,
    options: Mapping[str, Any] | None,
    allowed: frozenset[str] = RESET_OPTION_KEYS,
) -> tuple[Any | None, str | None]:
    """Splits reset ``options`` into ``(state, init_set)`` (at most one of them set).

    Unknown keys, both keys at once, and an unknown initial-set name raise ``ValueError``; the state
    is returned as given (callers validate its shape with :func:`as_state` / :func:`as_states`).
    """
    if options is None:
        return None, None
    if not isinstance(options, Mapping):
        raise TypeError(
            f"reset options must be a dict such as {{'init_set': name}}, "
            f"got {type(options).__name__} {options!r}"
        )
    unknown = sorted(set(options) - allowed)
    if unknown:
        raise ValueError(f"unknown reset option(s) {unknown}; allowed: {sorted(allowed)}")
    state = options.get("state")
    init_set = options.get("init_set")
    if state is not None and init_set is not None:
        raise ValueError("reset options 'state' and 'init_set' are exclusive, got both")
    if init_set is not None:
        check_init_set(scenario, str(init_set), "options['init_set']")
        init_set = str(init_set)
    return state, init_set


def draw_seed(rng: np.random.Generator) -> int:
    """A 63-bit seed for a Rust RNG, drawn from a Gymnasium ``np_random`` generator."""
    return int(rng.integers(2**63))
