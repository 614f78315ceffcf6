"""Pickling and deep-copying the envs, whose Rust cores cannot be pickled themselves.

Owns one protocol: an env remembers its constructor arguments (:func:`remember`), and pickles as
"construct again with them, then restore the episode": the generator state of ``np_random`` and,
when an episode is running, its current states (restored by a reset to exactly those states, the
generator state then put back). A copy therefore continues from the same states and the same
generator; the core's noise stream is re-drawn from the restored generator at the next reset.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from skillweave._core import RewardConfig

REWARD_FIELDS = (
    "progress",
    "reach_bonus",
    "collision_penalty",
    "time_penalty",
    "stay_bonus",
    "terminate_on_goal",
)


def remember(env: Any, **kwargs: Any) -> None:
    """Stores the constructor arguments of ``env`` (a ``RewardConfig`` as the dict of its fields,
    so that it pickles)."""
    reward = kwargs.get("reward_config")
    if isinstance(reward, RewardConfig):
        kwargs["reward_config"] = {f: getattr(reward, f) for f in REWARD_FIELDS}
    env._init_kwargs = kwargs


def reduce_env(env: Any, states: Callable[[], np.ndarray | None]) -> tuple[Any, ...]:
    """The ``__reduce__`` tuple of ``env``; ``states`` gives its running episode's states (or
    ``None`` before the first reset)."""
    rng = getattr(env, "_np_random", None)
    return (
        rebuild,
        (type(env), env._init_kwargs, None if rng is None else rng.bit_generator.state, states()),
    )


def rebuild(
    cls: type, kwargs: dict[str, Any], rng_state: dict[str, Any] | None, states: Any
) -> Any:
    """Constructs ``cls(**kwargs)`` and restores the generator and the episode's states."""
    env = cls(**kwargs)
    if states is not None:
        env.reset(options={"state": np.asarray(states)})
    if rng_state is not None:
        rng = np.random.default_rng()
        rng.bit_generator.state = rng_state
        env._np_random = rng
    return env
