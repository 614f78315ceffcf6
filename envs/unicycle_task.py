"""``skillweave/UnicycleTask-v0``: the task env for zero-shot evaluation of composed controllers.

Owns the Gymnasium face of the Rust :class:`skillweave._core.TaskCore` (one robot, no built-in
goal): task selection (a named task of the scenario or LTL text), start states, the label and
collision information, and rendering. The DFA progress of the task is added by the LTL issue at the
hook marked ``LTL-HOOK`` below.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
import numpy.typing as npt
from gymnasium.error import ResetNeeded

from envs.pickling import reduce_env, remember
from envs.rendering import RENDER_MODES, ScenarioRenderer
from envs.scenarios import (
    ScenarioLike,
    as_action,
    as_state,
    check_init_set,
    draw_seed,
    parse_reset_options,
    resolve_scenario,
)
from envs.spaces import action_space, task_observation_space
from skillweave import ltl
from skillweave._core import Dfa, Scenario, TaskCore
from skillweave._types import F64

KIND_RULES: dict[str | None, str] = {"target": "reach", "obstacle": "avoid", None: "exact"}
"""How the robot radius enters the label, by region kind (as in ``TaskCore.step``): targets
shrunk by it, obstacles inflated by it, regions without a kind exact."""


def label_by_kind(scenario: Scenario, x: float, y: float) -> frozenset[str]:
    """``L(x)`` with the radius applied by region kind (see :data:`KIND_RULES`)."""
    by_rule = {rule: scenario.label(x, y, rule=rule) for rule in set(KIND_RULES.values())}
    return frozenset(
        r.name for r in scenario.regions if r.name in by_rule[KIND_RULES.get(r.kind, "exact")]
    )


TASK_RESET_OPTION_KEYS: frozenset[str] = frozenset({"state", "init_set", "task"})
"""Reset options of the task env: a start (``state`` or ``init_set``) and/or a ``task``."""


def task_observation(state: F64) -> F64:
    """``[x1, x2, cos θ, sin θ]`` of a state (x1, x2, θ)."""
    return np.array([state[0], state[1], np.cos(state[2]), np.sin(state[2])], dtype=np.float64)


class UnicycleTaskEnv(gym.Env[npt.NDArray[Any], npt.NDArray[Any]]):
    """Run a controller on an LTL task of a skillweave scenario (zero-shot evaluation).

    ## Description

    The same unicycle as ``skillweave/UnicycleReach-v0`` (the paper's exact-discretised ground
    robot with bounded noise), in a scenario with named regions, but with no goal of its own: the
    task is a co-safe LTL formula over the region names, either a named task of the scenario
    (``task="sec5"``) or LTL text. The env reports, at every step, the set of regions the robot is
    in (its label ``L(x)``: targets shrunk and obstacles inflated by the robot radius), from which
    a monitor of the formula decides progress.

    ## Action Space

    ``Box(-1, 1, (2,), float32)``: normalised (linear, angular) velocity commands, clipped and
    scaled by the Rust core to the input bounds (u1_max, u2_max).

    ## Observation Space

    ``Box`` float64 of shape (4,): ``[x1, x2, cos θ, sin θ]``; positions bounded by the workspace
    widened by one maximal step.

    ## Rewards

    1 on the step the task's DFA accepts, else 0.

    ## Starting State

    Uniform in the initial set ``init_set`` (default: the initial set of the named task, else the
    free workspace). ``reset(options={"state": [x1, x2, θ]})`` starts at an exact state,
    ``reset(options={"init_set": name})`` samples from a named initial set, and
    ``reset(options={"task": ...})`` switches the task from this episode on.

    ## Episode End

    Terminated on a collision (an obstacle region inflated by the robot radius, or leaving the
    workspace when that counts as a collision); truncated by the registered time limit (500
    steps), and terminated on acceptance of the task.

    ## Arguments

    ``gymnasium.make("skillweave/UnicycleTask-v0", scenario="paper", task=None, init_set=None,
    noise=True, render_mode=None)``

    * ``scenario``: built-in name, TOML path or ``Scenario``.
    * ``task``: a task name of the scenario or LTL text (default: the first task name in sorted
      order).
    * ``init_set``: initial set for resets (overrides the task's own).
    * ``noise``: whether the bounded noise is applied.
    * ``render_mode``: ``"rgb_array"`` or ``"human"``.

    ``info`` holds ``state`` (unwrapped θ), ``label`` (frozenset of region names), ``collided``,
    ``dfa_state`` (the task DFA's state after reading the labels so far, starting from q0 with
    ``L(x_0)``; ``None`` after a letter the pruned DFA has no edge for), ``accepted`` and ``cost``,
    the Safety-Gymnasium cost signal: 1.0 on a step in collision or in a region the task avoids
    (the step's label takes the DFA from a state that can still accept to one that cannot, or off
    the pruned DFA), else 0.0. :class:`envs.wrappers.SafetyGymnasiumStep` returns it as the
    six-value step ``(obs, reward, cost, terminated, truncated, info)``.

    ## Version History

    * v0: initial version (label, DFA state, reward 1 and termination on acceptance).
    """

    metadata: dict[str, Any] = {"render_modes": list(RENDER_MODES), "render_fps": 10}

    _init_kwargs: dict[str, Any]
    """The constructor's arguments (:func:`envs.pickling.remember`), pickled with the task."""

    def __init__(
        self,
        scenario: ScenarioLike = "paper",
        task: str | None = None,
        init_set: str | None = None,
        noise: bool = True,
        render_mode: str | None = None,
    ) -> None:
        if render_mode is not None and render_mode not in RENDER_MODES:
            raise ValueError(
                f"render_mode must be None or one of {RENDER_MODES}, got {render_mode!r}"
            )
        remember(
            self,
            scenario=scenario,
            task=task,
            init_set=init_set,
            noise=noise,
            render_mode=render_mode,
        )
        self.scenario: Scenario = resolve_scenario(scenario)
        if init_set is not None:
            check_init_set(self.scenario, init_set)
        self._init_set_arg = init_set
        self.render_mode = render_mode
        self.core = TaskCore(self.scenario, seed=0, noise=noise)
        self.observation_space = task_observation_space(self.scenario)
        self.action_space = action_space()
        self.task_name: str | None = None
        self.formula: str = ""
        self.init_set: str | None = None
        self._set_task(task)
        self._state: F64 = np.zeros(3)
        self._trajectory: list[F64] = []
        self._renderer: ScenarioRenderer | None = None

    def __reduce__(self) -> tuple[Any, ...]:
        """Pickles as the constructor arguments (with the current task), the generator and the
        current state."""
        self._init_kwargs["task"] = self.formula or self._init_kwargs["task"]
        return reduce_env(self, lambda: self._state.copy() if self._trajectory else None)

    def _set_task(self, task: str | None) -> None:
        """Selects a task: a scenario task name, LTL text, or ``None`` (the first named task)."""
        tasks = self.scenario.tasks
        if task is None and tasks:
            task = sorted(tasks)[0]
        if task is not None and task in tasks:
            self.task_name = task
            self.formula = tasks[task].formula
            default_init: str | None = tasks[task].init
        else:
            self.task_name = None
            self.formula = "" if task is None else task
            default_init = None
        # LTL-HOOK: the task's DFA, pruned to the scenario's realisable labels exactly as the
        # verifier prunes it (so DFA state numbers agree with certificates). Empty text: no task.
        self.dfa: Dfa | None = (
            ltl.to_dfa(self.formula, scenario=self.scenario) if self.formula else None
        )
        self.dfa_state: int | None = None
        self.init_set = self._init_set_arg if self._init_set_arg is not None else default_init

    @property
    def state(self) -> F64:
        """The current unwrapped state (x1, x2, θ) (a copy)."""
        return np.array(self._state, dtype=np.float64)

    def _start_state(self, state: Any, init_set: str | None) -> F64:
        if state is not None:
            return as_state(state)
        name = init_set if init_set is not None else self.init_set
        if name is not None:
            starts = self.scenario.initial_sets[name].sample(1, draw_seed(self.np_random))
        else:
            starts = self.scenario.sample_free(1, draw_seed(self.np_random))
        return np.asarray(starts[0], dtype=np.float64)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[F64, dict[str, Any]]:
        """Starts an episode; seeds the core's noise from ``self.np_random``."""
        super().reset(seed=seed)
        if options is not None and not isinstance(options, Mapping):
            parse_reset_options(self.scenario, options)  # raises the TypeError naming the type
        options = dict(options or {})
        if "task" in options:
            self._set_task(options.pop("task"))
        state, init_set = parse_reset_options(self.scenario, options, TASK_RESET_OPTION_KEYS)
        self.core.seed(draw_seed(self.np_random))
        start = self._start_state(state, init_set)
        self._state = np.array(self.core.reset(start), dtype=np.float64)
        self._trajectory = [self._state.copy()]
        label = label_by_kind(self.scenario, float(self._state[0]), float(self._state[1]))
        # LTL-HOOK: the DFA starts in q0 and reads L(x_0) first (docs/semantics.md).
        if self.dfa is not None:
            self.dfa_state = self.dfa.step(self.dfa.initial, label)
        violated = self.dfa is not None and not self._live(self.dfa_state)
        info = {
            "state": self._state.copy(),
            "label": frozenset(label),
            "collided": False,
            "dfa_state": self.dfa_state,
            "accepted": self._accepted(),
            "cost": 1.0 if violated else 0.0,
        }
        if self.render_mode == "human":
            self.render()
        return task_observation(self._state), info

    def step(self, action: npt.ArrayLike) -> tuple[F64, SupportsFloat, bool, bool, dict[str, Any]]:
        """Applies one normalised action; returns the Gymnasium 5-tuple."""
        if not self._trajectory:
            raise ResetNeeded("step() before reset(): call reset() first")
        state, label, collided = self.core.step(as_action(action, (2,)))
        self._state = np.array(state, dtype=np.float64)
        self._trajectory.append(self._state.copy())
        # LTL-HOOK: advance the DFA on the label; reward 1 and terminate on acceptance.
        was_live = self._live(self.dfa_state)
        if self.dfa is not None and self.dfa_state is not None:
            self.dfa_state = self.dfa.step(self.dfa_state, label)
        violated = was_live and not self._live(self.dfa_state)
        accepted = self._accepted()
        reward = 1.0 if accepted else 0.0
        terminated = bool(collided) or accepted
        info = {
            "state": self._state.copy(),
            "label": frozenset(label),
            "collided": bool(collided),
            "dfa_state": self.dfa_state,
            "accepted": accepted,
            "cost": 1.0 if collided or violated else 0.0,
        }
        if self.render_mode == "human":
            self.render()
        return task_observation(self._state), reward, terminated, False, info

    def _live(self, q: int | None) -> bool:
        """Whether the task can still be accepted from DFA state ``q`` (``None``: off the DFA)."""
        return self.dfa is not None and q is not None and self.dfa.is_live(q)

    def _accepted(self) -> bool:
        """Whether the DFA is in an accepting state."""
        return (
            self.dfa is not None
            and self.dfa_state is not None
            and self.dfa_state in self.dfa.accepting
        )

    def render(self) -> npt.NDArray[np.uint8] | None:
        """The scene with the robot and this episode's trajectory (see ``render_mode``)."""
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass one to gymnasium.make")
            return None
        if self._renderer is None:
            title = f"task {self.task_name}" if self.task_name else self.formula
            self._renderer = ScenarioRenderer(
                self.scenario, self.render_mode, fps=self.metadata["render_fps"], title=title
            )
        return self._renderer.render(np.asarray(self._trajectory))

    def close(self) -> None:
        """Closes the render window, if any (safe to call twice)."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
