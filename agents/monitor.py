"""Runtime assurance for batch policies: :class:`MonitoredPolicy` wraps any time-indexed batch
policy ``(t, states) -> inputs`` (the composite policy of a certificate, a single skill, a
hand-written law) with the Rust :class:`skillweave._core.Monitor`: at step ``t`` every robot's
state is checked against the certified set of that step, and from its first departure on the robot
gets the fallback, stop (zero inputs).

:func:`monitored_rollout` runs such a policy in a batch simulator
(:class:`skillweave._core.Simulator` or :class:`skillweave._core.SlipSimulator`) and returns the
trajectories and the alarms; the loop in Python is over time steps only, every step is one batched
call per stage.

``agents.CompositePolicy`` (the composer's policy) takes this class through its ``monitor=``
option once it lands; until then wrap it: ``MonitoredPolicy(composite.inputs, tube, N)``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol, TypeAlias

import numpy as np
import numpy.typing as npt

from envs.wrappers import CertifiedSets, as_tube
from skillweave._core import CertifiedTube, Monitor
from skillweave._types import F64

BatchPolicy: TypeAlias = Callable[[int, F64], npt.ArrayLike]
"""``policy(t, states)``: (N, 3) states at step t -> (N, 2) physical inputs."""


class BatchSimulator(Protocol):
    """What :func:`monitored_rollout` needs of a simulator (``Simulator``, ``SlipSimulator``)."""

    @property
    def num_robots(self) -> int: ...
    @property
    def states(self) -> F64: ...
    def set_states(self, states: F64) -> None: ...
    def step(self, inputs: F64, noise: bool = True) -> F64: ...


class MonitoredPolicy:
    """A batch policy of ``num_robots`` robots under runtime assurance (see the module docs).

    Call it as the policy itself: ``inputs = monitored(t, states)`` checks the states at step ``t``
    (steps must be given in order from 0 after :meth:`reset`) and returns the policy's inputs with
    the rows of fired robots set to zero.
    """

    def __init__(
        self, policy: BatchPolicy, certified_sets: CertifiedSets, num_robots: int = 1
    ) -> None:
        self.policy: BatchPolicy = policy
        self.tube: CertifiedTube = as_tube(certified_sets)
        self.monitor: Monitor = Monitor(self.tube, num_robots)

    @property
    def num_robots(self) -> int:
        """N."""
        return self.monitor.num_robots

    @property
    def fired(self) -> npt.NDArray[np.bool_]:
        """(N,) whether each robot has fired."""
        return self.monitor.fired

    @property
    def alarm_steps(self) -> npt.NDArray[np.int64]:
        """(N,) step of each robot's first departure, -1 when not fired."""
        return self.monitor.alarm_steps

    @property
    def alarm_distances(self) -> F64:
        """(N,) distance outside at the first departure (scaled coordinates), NaN when not fired."""
        return self.monitor.alarm_distances

    def reset(self) -> None:
        """Clears every alarm (a new episode)."""
        self.monitor.reset()

    def __call__(self, t: int, states: npt.ArrayLike) -> F64:
        x = np.asarray(states, dtype=np.float64)
        self.monitor.observe(t, x)
        return self.monitor.fallback(self.policy(t, x))


@dataclass(frozen=True)
class MonitoredRun:
    """What :func:`monitored_rollout` returns."""

    trajectories: F64
    """(N, steps + 1, 3) states, x_0 first."""
    alarm_steps: npt.NDArray[np.int64]
    """(N,) first departure step, -1 when the monitor never fired."""
    alarm_distances: F64
    """(N,) distance outside at the first departure, NaN when it never fired."""
    monitored: bool
    """Whether the fallback was applied (otherwise the alarms are only recorded)."""


def monitored_rollout(
    policy: BatchPolicy,
    certified_sets: CertifiedSets,
    simulator: BatchSimulator,
    initial_states: npt.ArrayLike,
    steps: int,
    *,
    apply_fallback: bool = True,
    noise: bool = True,
) -> MonitoredRun:
    """Runs ``policy`` for ``steps`` steps from ``initial_states`` (N, 3) in ``simulator``.

    With ``apply_fallback`` the fired robots stop; without it the monitor only records (the same
    alarms as an offline check of the resulting trajectories), which shows what would have
    happened without runtime assurance.
    """
    if steps < 0:
        raise ValueError(f"steps must be >= 0, got {steps}")
    x0 = np.asarray(initial_states, dtype=np.float64)
    if x0.ndim != 2 or x0.shape != (simulator.num_robots, 3):
        raise ValueError(
            f"initial_states must have shape ({simulator.num_robots}, 3), got {x0.shape}"
        )
    run = MonitoredPolicy(policy, certified_sets, simulator.num_robots)
    simulator.set_states(x0)
    out = np.empty((x0.shape[0], steps + 1, 3), dtype=np.float64)
    out[:, 0] = x0
    x = x0
    for t in range(steps):
        u = run(t, x) if apply_fallback else _observe_only(run, t, x)
        x = simulator.step(np.asarray(u, dtype=np.float64), noise)
        out[:, t + 1] = x
    run.monitor.observe(steps, x)
    return MonitoredRun(out, run.alarm_steps, run.alarm_distances, apply_fallback)


def _observe_only(run: MonitoredPolicy, t: int, x: F64) -> npt.ArrayLike:
    run.monitor.observe(t, x)
    return run.policy(t, x)
