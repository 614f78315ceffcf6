"""The controller a certificate describes: :class:`CompositePolicy` runs the strategy's skills in
order, switching after each leg's horizon ``H_k`` (paper Sec. IV: the verified temporal
composition). It works on single states (the ``UnicycleTask-v0`` env, via ``info["state"]``) and
on batches; :func:`run_episode` drives one env episode and returns the infos, whose
``dfa_state`` can be compared with the certified run.

With ``monitor=`` (a :class:`skillweave._core.CertifiedTube`, or ``monitor=True`` in
:meth:`CompositePolicy.from_certificate` for the certificate's own sets) the policy runs under
runtime assurance: at every step the states are checked against the certified set of that step
and a robot that left its set gets the fallback, stop (zero action), from then on
(:mod:`agents.monitor`).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from skillweave._core import (
    CertifiedTube,
    ComposeSkill,
    Monitor,
    Scenario,
    certificate_admitted_states,
)
from skillweave._types import F64

if TYPE_CHECKING:
    from skillweave.certificate import Document


def admitted_states(cert: Document) -> list[frozenset[int]]:
    """The DFA states a certificate admits after reading ``L(x_0..x_t)``, ``t = 0..F``
    (``docs/semantics.md``): an edge leg's source state during its steps ``1..H-1`` (with its
    target too when the edge's rule is ``settling``), exactly its target at ``H``. Computed by the
    Rust core (``Certificate::admitted_states``, the same function the validator uses)."""
    return [
        frozenset({state} if early is None else {state, early})
        for state, early in certificate_admitted_states(cert.to_dict())
    ]


class CompositePolicy:
    """Skills in sequence: leg ``k`` runs its skill for ``H_k`` steps; then the robot stops.

    ``expected_states[t]`` is the set of DFA states the certificate admits at step ``t``
    (:func:`admitted_states`)."""

    def __init__(
        self,
        legs: list[tuple[ComposeSkill | None, int]],
        u_max: tuple[float, float],
        expected_states: list[frozenset[int]] | None = None,
        monitor: CertifiedTube | None = None,
    ) -> None:
        self.legs = legs
        self.u_max = u_max
        self.expected_states = expected_states
        self.t = 0
        self.tube: CertifiedTube | None = monitor
        self.monitor: Monitor | None = None

    @classmethod
    def from_certificate(
        cls,
        cert: Any,
        scenario: Scenario | str | Path | None = None,
        skills: Any = None,
        monitor: bool = False,
    ) -> CompositePolicy:
        """The policy of a :class:`skillweave.Certificate` (or a path to one), in the
        scenario it carries (``scenario``: an override with the recorded hash) with the skills of
        its recorded folder (or ``skills``: :mod:`skillweave.world`); with ``monitor`` under
        runtime assurance over the certificate's recorded sets."""
        from skillweave.verification import Certificate, Document
        from skillweave.world import certificate_scenario, certificate_skills

        c = cert if isinstance(cert, Certificate) else Document.load(cert)
        if not isinstance(c, Certificate):
            raise ValueError("a diagnosis has no strategy to run")
        sc = certificate_scenario(c, scenario)
        by_name = {s.name: s for s in certificate_skills(c, sc, skills)}
        legs: list[tuple[ComposeSkill | None, int]] = []
        for k, leg in enumerate(c.strategy):
            name = leg.skill
            if name is not None and name not in by_name:
                raise ValueError(f"strategy[{k}].skill {name!r} is not among the skills given")
            legs.append((by_name[name] if name is not None else None, leg.horizon))
        robot = sc.robot
        expected = admitted_states(c)
        tube = CertifiedTube.from_certificate(c.to_dict()) if monitor else None
        return cls(legs, (robot.u1_max, robot.u2_max), expected, monitor=tube)

    @property
    def total_horizon(self) -> int:
        """F = Σ H_k."""
        return sum(h for _, h in self.legs)

    def reset(self) -> None:
        """Back to the first leg (and a fresh monitor)."""
        self.t = 0
        self.monitor = None

    @property
    def alarm_steps(self) -> npt.NDArray[np.int64] | None:
        """With a monitor: (N,) step of each robot's first departure (-1: none); else None."""
        return None if self.monitor is None else self.monitor.alarm_steps

    def skill_at(self, t: int) -> ComposeSkill | None:
        """The skill run at step ``t`` (0-based; ``None`` after the strategy)."""
        for skill, h in self.legs:
            if skill is None:
                continue
            if t < h:
                return skill
            t -= h
        return None

    def actions(self, states: npt.ArrayLike, t: int) -> F64:
        """Normalised actions in [-1, 1]² for ``(N, 3)`` states at step ``t``."""
        x = np.asarray(states, dtype=np.float64).reshape(-1, 3)
        skill = self.skill_at(t)
        if skill is None:
            a = np.zeros((len(x), 2))
        else:
            a = np.clip(skill.inputs(x) / np.asarray(self.u_max), -1.0, 1.0)
        if self.tube is None:
            return a
        # Steps come in order from 0; step 0 (or another batch size) starts a new episode.
        if self.monitor is None or t == 0 or self.monitor.num_robots != len(x):
            self.monitor = Monitor(self.tube, len(x))
        self.monitor.observe(t, x)
        return self.monitor.fallback(a)

    def act(self, state: npt.ArrayLike) -> F64:
        """The action for one state at the policy's own clock (advanced by one)."""
        a = self.actions(np.asarray(state).reshape(1, 3), self.t)[0]
        self.t += 1
        return np.asarray(a, dtype=np.float64)


def run_episode(env: Any, policy: CompositePolicy, seed: int | None = None) -> list[dict[str, Any]]:
    """One episode of ``UnicycleTask-v0`` under ``policy`` for ``F`` steps (or until it ends);
    returns the infos (reset's first)."""
    policy.reset()
    _, info = env.reset(seed=seed)
    infos = [info]
    for _ in range(policy.total_horizon):
        _, _, terminated, truncated, info = env.step(policy.act(info["state"]))
        infos.append(info)
        if terminated or truncated:
            break
    return infos
