"""Building the Rust :class:`skillweave._core.ReachCore` behind every reach env and choosing its
start states on ``reset``.

Owns the set-up shared by the single env (:mod:`envs.unicycle_reach`), the native vector env
(:mod:`envs.vector`) and the SB3 adapter (:mod:`envs.sb3`): argument checks, the scenario, the
reward, the core and its spaces (:func:`build_reach_core`), and the start states that the
``reset`` options ask for (:func:`start_states`). Each env keeps its own seeding protocol (Gymnasium
or SB3) and passes the generator it draws from.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np

from envs.scenarios import (
    ScenarioLike,
    as_states,
    check_init_set,
    check_num_envs,
    draw_seed,
    resolve_scenario,
)
from envs.spaces import action_space, reach_observation_space
from skillweave._core import ReachCore, RewardConfig, Scenario
from skillweave._types import F64


def resolve_reward(reward_config: RewardConfig | Mapping[str, Any] | None) -> RewardConfig:
    """A :class:`RewardConfig` from ``None`` (defaults), a mapping of its fields, or itself."""
    if reward_config is None:
        return RewardConfig()
    if isinstance(reward_config, RewardConfig):
        return reward_config
    return RewardConfig(**dict(reward_config))


@dataclass(frozen=True)
class ReachSetup:
    """What :func:`build_reach_core` makes: the scenario, the core (seeded with 0; the env
    reseeds it) and the spaces of one episode."""

    scenario: Scenario
    core: ReachCore
    observation_space: gym.spaces.Box
    action_space: gym.spaces.Box


def build_reach_core(
    scenario: ScenarioLike,
    goal: str,
    num_envs: int,
    avoid: Sequence[str] | None,
    reward_config: RewardConfig | Mapping[str, Any] | None,
    noise: bool,
    init_set: str | None,
    max_steps: int,
) -> ReachSetup:
    """``num_envs`` reach episodes toward ``goal`` truncated by the core after ``max_steps``.

    Raises ``TypeError`` for a ``num_envs`` that is not an int, ``ValueError`` for ``num_envs``
    or ``max_steps`` below 1 or an unknown ``init_set``, ``LimitError`` for more environments than
    the memory budget holds, and the core's typed errors for an unknown goal or avoided region.
    """
    num_envs = check_num_envs(num_envs)
    if int(max_steps) < 1:
        raise ValueError(f"max_episode_steps must be at least 1, got {max_steps}")
    resolved = resolve_scenario(scenario)
    if init_set is not None:
        check_init_set(resolved, init_set)
    core = ReachCore(
        resolved,
        goal,
        int(num_envs),
        seed=0,
        max_steps=int(max_steps),
        avoid=None if avoid is None else list(avoid),
        reward=resolve_reward(reward_config),
        noise=noise,
        init_set=init_set,
    )
    return ReachSetup(
        resolved, core, reach_observation_space(resolved, core.transform), action_space()
    )


def start_states(
    scenario: Scenario,
    num_envs: int,
    state: Any | None,
    init_set: str | None,
    rng: np.random.Generator,
) -> F64 | None:
    """The start states of a reset from its parsed options
    (:func:`envs.scenarios.parse_reset_options`): the given state(s) as ``(num_envs, 3)``, a
    sample of the named initial set (seeded by one draw from ``rng``), or ``None`` for the
    core's own starts."""
    if state is not None:
        return as_states(state, num_envs)
    if init_set is not None:
        return scenario.initial_sets[init_set].sample(num_envs, draw_seed(rng))
    return None
