"""Gymnasium wrappers around the skillweave envs.

:class:`RuntimeMonitor` adds runtime assurance to a single-robot env (``skillweave/UnicycleTask-v0``
or ``skillweave/UnicycleReach-v0``): at every step it checks that the robot's state lies in the
certified set of that step (the Rust :class:`skillweave._core.Monitor`, exact membership in the
padded hulls of the certificate), and from the first departure on it replaces the agent's action by
the fallback, stop (zero linear and angular velocity), reporting everything in ``info["monitor"]``.

:class:`SafetyGymnasiumStep` gives any of them the six-value step of Safety-Gymnasium
(``obs, reward, cost, terminated, truncated, info``).
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any, SupportsFloat, TypeAlias

import gymnasium as gym
import numpy as np
import numpy.typing as npt

from skillweave._core import CertifiedTube, Monitor
from skillweave._types import F64

CertifiedSets: TypeAlias = (
    CertifiedTube | Iterable[tuple[str, npt.ArrayLike, npt.ArrayLike | float]]
)
"""A :class:`CertifiedTube`, or the set tuples its constructor takes (sets[t] certifies x_t)."""


def as_tube(certified_sets: CertifiedSets) -> CertifiedTube:
    """The tube itself, or a tube (steps from 0, identity scaling) built from set tuples."""
    if isinstance(certified_sets, CertifiedTube):
        return certified_sets
    return CertifiedTube(list(certified_sets))


def _state_of(env: gym.Env[Any, Any], info: dict[str, Any]) -> F64:
    """The unwrapped state (x1, x2, θ): ``info["state"]`` of the skillweave envs, else the
    ``state`` attribute of the unwrapped env."""
    state = info.get("state")
    if state is None:
        state = env.unwrapped.state  # type: ignore[attr-defined]
    return np.asarray(state, dtype=np.float64).reshape(1, 3)


class RuntimeMonitor(gym.Wrapper[Any, Any, Any, Any]):
    """Runtime assurance over certified sets, with the stop fallback.

    ``RuntimeMonitor(env, certified_sets, terminate_on_fire=False)``: ``certified_sets`` is a
    :class:`CertifiedTube` (step ``t`` of the episode, 0 at reset, is checked against its set
    ``t``; steps it does not certify are not checked) or the set tuples of its constructor.

    From the step at which the state is first outside its set, every action is replaced by zeros
    (the envs map a zero normalised action to zero velocity). With ``terminate_on_fire`` the
    episode also terminates on the firing step.

    ``info["monitor"]`` holds: ``step`` (t), ``distance`` (of the current state outside its set,
    scaled coordinates: 0 inside, > 0 outside, NaN when not certified), ``fired`` (whether the
    monitor has fired this episode), ``fired_now`` (first departure at this step), ``alarm_step``
    and ``alarm_distance`` (of the first departure, ``None`` before), ``fallback`` (whether this
    step's action was replaced).
    """

    def __init__(
        self,
        env: gym.Env[Any, Any],
        certified_sets: CertifiedSets,
        *,
        terminate_on_fire: bool = False,
    ) -> None:
        super().__init__(env)
        self.tube: CertifiedTube = as_tube(certified_sets)
        self.monitor: Monitor = Monitor(self.tube, 1)
        self.terminate_on_fire: bool = terminate_on_fire
        self.t: int = 0

    @property
    def fired(self) -> bool:
        """Whether the monitor has fired in this episode."""
        return bool(self.monitor.fired[0])

    def _report(self, state: F64, fired_now: bool, fallback: bool) -> dict[str, Any]:
        distance = float(self.tube.distances(self.t, state)[0])
        fired = self.fired
        return {
            "step": self.t,
            "distance": distance,
            "fired": fired,
            "fired_now": fired_now,
            "alarm_step": int(self.monitor.alarm_steps[0]) if fired else None,
            "alarm_distance": float(self.monitor.alarm_distances[0]) if fired else None,
            "fallback": fallback,
        }

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        """Resets the env and the monitor, and checks the start state against set 0."""
        obs, info = self.env.reset(seed=seed, options=options)
        self.monitor.reset()
        self.t = 0
        state = _state_of(self.env, info)
        fired_now = self.monitor.observe(0, state) > 0
        info = dict(info)
        info["monitor"] = self._report(state, fired_now, fallback=False)
        return obs, info

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        """Steps with the agent's action, or with the stop fallback once the monitor fired."""
        fallback = self.fired
        if fallback:
            action = np.zeros_like(np.asarray(action, dtype=np.float32))
        obs, reward, terminated, truncated, info = self.env.step(action)
        self.t += 1
        state = _state_of(self.env, info)
        fired_now = self.monitor.observe(self.t, state) > 0
        info = dict(info)
        info["monitor"] = self._report(state, fired_now, fallback)
        if fired_now and self.terminate_on_fire:
            terminated = True
        return obs, reward, terminated, truncated, info


class SafetyGymnasiumStep(gym.Wrapper[Any, Any, Any, Any]):
    """The Safety-Gymnasium step convention: ``step`` returns the six values
    ``(obs, reward, cost, terminated, truncated, info)`` that safe-RL libraries expect, the cost
    being ``info["cost"]`` of the skillweave envs (1.0 on a step in collision or in a region the
    task avoids, else 0.0; see the envs' docstrings). ``reset`` is unchanged. An env whose
    ``info`` has no ``cost`` raises ``KeyError`` naming it rather than reporting a silent 0."""

    def step(  # type: ignore[override]
        self, action: Any
    ) -> tuple[Any, SupportsFloat, float, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        if "cost" not in info:
            raise KeyError(f"{self.env} reports no info['cost']")
        return obs, reward, float(info["cost"]), terminated, truncated, info
