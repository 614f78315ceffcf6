"""Python-side skill wrapper over the Rust core (``skillweave._core.Skill``).

:class:`SkillPolicy` gives a loaded skill the interface of a stable-baselines3 model
(``predict(obs, deterministic=True) -> (actions, None)``) so that code written for SB3 models, such
as the closed-loop rollouts of the environments, can run the exported skill instead; it also maps
unicycle states to physical inputs and exposes the skill's metadata and Lipschitz bound.
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np
import numpy.typing as npt

from skillweave import _core
from skillweave._types import F64


class SkillPolicy:
    """A skill file loaded and validated by the Rust core, evaluated in batches there."""

    def __init__(self, skill: _core.Skill) -> None:
        self.skill = skill

    @classmethod
    def load(
        cls,
        path: str | os.PathLike[str],
        scenario: Any = None,
        scenario_hash: str | None = None,
    ) -> SkillPolicy:
        """Loads a skill; with ``scenario`` (a ``Scenario``) or ``scenario_hash`` it must have been
        trained for that scenario (``SkillError`` otherwise)."""
        if scenario is not None:
            if scenario_hash is not None and scenario_hash != scenario.hash:
                raise ValueError("scenario and scenario_hash disagree")
            scenario_hash = scenario.hash
        return cls(_core.load_skill(path, scenario_hash))

    @property
    def metadata(self) -> dict[str, Any]:
        """The metadata document."""
        return self.skill.metadata

    @property
    def goal(self) -> str:
        """Name of the region the skill reaches."""
        return self.skill.goal

    @property
    def obs_dim(self) -> int:
        """Observation size."""
        return self.skill.obs_dim

    def evaluate(self, observations: npt.ArrayLike) -> F64:
        """(M, obs_dim) raw observations -> (M, 2) actions in the action box."""
        return self.skill.evaluate(observations)

    def predict(
        self,
        observation: npt.ArrayLike,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[F64, None]:
        """SB3-style ``predict`` on raw observations (a single one or a batch). The skill is
        deterministic; ``deterministic=False`` is rejected rather than silently ignored."""
        if not deterministic:
            raise ValueError("exported skills are deterministic: use deterministic=True")
        obs = np.asarray(observation, dtype=np.float64)
        if obs.ndim == 1:
            return self.skill.evaluate(obs[None, :])[0], None
        return self.skill.evaluate(obs), None

    def inputs(self, states: npt.ArrayLike, u_max: tuple[float, float]) -> F64:
        """(M, 3) unicycle states -> (M, 2) physical inputs ``a * (u1_max, u2_max)``."""
        return self.skill.skill_action(states, u_max)

    def lipschitz_bound(
        self,
        workspace: tuple[float, float, float, float] | None = None,
        u_max: tuple[float, float] | None = None,
    ) -> float:
        """Sound Lipschitz bound: observation -> action, or state (positions in ``workspace``)
        -> physical input when ``workspace`` and ``u_max`` are given (docs/lipschitz.md)."""
        return self.skill.lipschitz_bound(workspace, u_max)

    def lipschitz_in(self, scenario: Any) -> float:
        """State -> physical input bound over a scenario's workspace box (``scenario.bounds``)
        with its robot's input bounds (``scenario.robot.u1_max``, ``u2_max``)."""
        robot = scenario.robot
        return self.skill.lipschitz_bound(tuple(scenario.bounds), (robot.u1_max, robot.u2_max))

    def __repr__(self) -> str:
        return f"SkillPolicy({self.skill!r})"
