"""A training start distribution biased toward the obstacles and the walls (a curriculum term).

Owns :class:`NearStarts`, a pool of start states near the avoided regions,
:class:`FailureStarts`, a pool of the start states from which the current policy fails
(refreshed during training by :class:`FailureRefresh`), and :class:`StartMix`, a ``ReachCore``
wrapper that restarts a fraction of the episodes from such a pool instead of the core's uniform
draw.

Near means: free (not in collision for the robot radius ``r``) and not in the goal (shrunk by
``r``), but in collision for the radius ``r + margin``, i.e. within ``margin`` of an avoided region
inflated by ``r`` or of the workspace border shrunk by ``r`` (when leaving the workspace is a
collision). Both tests are the core's (``Scenario.sample_free`` and ``Scenario.in_collision`` of
the scenario with the larger radius, :func:`agents.evaluate.with_radius`), so no geometry is
written here. The pool is drawn uniformly over that band by rejection from ``sample_free``,
headings uniform; with a seed it is reproducible.

Why: the Table 1 failures of the uniformly trained skills are collisions from start states close
to an obstacle or a wall, a small share of the uniform starts; drawing a fraction of the training
episodes from the band shows the policy more of them. The failure pool goes further: it follows
the policy during training and shows it the very start states it currently fails from (most of
them in the band, some behind obstacles); for the shipped skills this is what lifted every skill
above 95% (agents/skills/paper/README.md).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any, cast

import numpy as np
import numpy.typing as npt
from stable_baselines3.common.callbacks import BaseCallback

from agents.evaluate import rollout, with_radius
from skillweave._core import Scenario, Skill
from skillweave._types import F64

POOL_SIZE = 65_536
"""Default number of states in the pool (drawn once per env)."""


class NearStarts:
    """``size`` free states within ``margin`` of an avoided region or a wall (see the module docs).

    ``avoid``: the regions that count as collisions (default: the scenario's obstacles);
    ``goal``: the region excluded from the starts.
    """

    def __init__(
        self,
        scenario: Scenario,
        goal: str,
        margin: float,
        seed: int,
        avoid: Sequence[str] | None = None,
        size: int = POOL_SIZE,
    ) -> None:
        if not (np.isfinite(margin) and margin > 0):
            raise ValueError(f"margin must be positive and finite, got {margin}")
        if int(size) < 1:
            raise ValueError(f"size must be at least 1, got {size}")
        avoid_list = None if avoid is None else list(avoid)
        wide = with_radius(scenario, scenario.robot.radius + float(margin))
        parts: list[F64] = []
        have, batch = 0, max(4 * int(size), 4096)
        for round_ in range(64):
            cand = scenario.sample_free(
                batch, int(seed) * 64 + round_, avoid=avoid_list, exclude=[goal]
            )
            near = cand[wide.in_collision(np.ascontiguousarray(cand[:, :2]), avoid_list)]
            parts.append(near)
            have += len(near)
            if have >= size:
                break
        if have == 0:
            raise ValueError(f"no free state lies within {margin} m of an obstacle or a wall")
        self.states: F64 = np.concatenate(parts)[: int(size)]
        self.margin = float(margin)

    def __len__(self) -> int:
        return int(len(self.states))

    def draw(self, rng: np.random.Generator, n: int) -> F64:
        """``n`` states of the pool, uniformly with replacement."""
        return self.states[rng.integers(0, len(self.states), size=int(n))]


class _Actor:
    """The ``goal`` / ``evaluate`` face of a Python policy, for :func:`agents.evaluate.rollout`."""

    def __init__(self, goal: str, act: Callable[[F64], F64]) -> None:
        self.goal = goal
        self.evaluate = act


class FailureStarts:
    """Start states from which the current policy fails (a curriculum pool; see the module docs).

    :meth:`refresh` rolls the policy (deterministic, noise on, ``steps`` steps) from ``probes``
    fresh start states (half uniform over the free workspace outside the goal, half from
    ``near`` when given) and keeps those that do not succeed (collision or not reached in time).
    Until the first refresh with a failure the pool is ``near``'s states (or uniform ones). The
    probe starts and noise are drawn from ``seed`` and the refresh count: reproducible.
    """

    def __init__(
        self,
        scenario: Scenario,
        goal: str,
        seed: int,
        avoid: Sequence[str] | None = None,
        near: NearStarts | None = None,
        probes: int = 2048,
        steps: int = 40,
    ) -> None:
        if int(probes) < 2 or int(steps) < 1:
            raise ValueError(f"probes must be >= 2 and steps >= 1, got {probes}, {steps}")
        self.scenario = scenario
        self.goal = goal
        self.avoid = None if avoid is None else list(avoid)
        self.near = near
        self.probes = int(probes)
        self.steps = int(steps)
        self.seed = int(seed)
        self.refreshes = 0
        self.failure_rate = float("nan")
        """Share of the last refresh's probes that failed."""
        self.states: F64 = (
            near.states
            if near is not None
            else scenario.sample_free(self.probes, self._seed(), self.avoid, [goal])
        )

    def _seed(self) -> int:
        return self.seed * 1_000_003 + 7_919 * self.refreshes + 1

    def __len__(self) -> int:
        return int(len(self.states))

    def refresh(self, act: Callable[[F64], F64]) -> npt.NDArray[np.bool_]:
        """Rolls ``act`` ((M, 6) observations -> (M, 2) normalised actions) from new probe
        starts; the failing ones become the pool (the pool is kept when none fails). Returns
        the (probes,) failure flags of the probe starts."""
        self.refreshes += 1
        seed = self._seed()
        n_near = self.probes // 2 if self.near is not None else 0
        starts = self.scenario.sample_free(
            self.probes - n_near, seed, avoid=self.avoid, exclude=[self.goal]
        )
        if self.near is not None:
            rng = np.random.default_rng(seed)
            starts = np.concatenate([starts, self.near.draw(rng, n_near)])
        actor = cast(Skill, _Actor(self.goal, act))
        result = rollout(actor, self.scenario, starts, self.steps, avoid=self.avoid, seed=seed)
        failed = ~result.success
        self.failure_rate = float(failed.mean())
        if failed.any():
            self.states = starts[failed]
        return failed

    def draw(self, rng: np.random.Generator, n: int) -> F64:
        """``n`` states of the pool, uniformly with replacement."""
        return self.states[rng.integers(0, len(self.states), size=int(n))]


class FailureRefresh(BaseCallback):
    """Refreshes a :class:`FailureStarts` pool every ``every`` rollouts with the model's
    deterministic policy (observations normalised by the training ``VecNormalize``)."""

    def __init__(self, pool: FailureStarts, every: int) -> None:
        super().__init__()
        if int(every) < 1:
            raise ValueError(f"every must be at least 1, got {every}")
        self.pool = pool
        self.every = int(every)
        self.rollouts = 0

    def act(self, obs: F64) -> F64:
        """The model's deterministic action for raw observations."""
        env = self.model.get_vec_normalize_env()
        x = env.normalize_obs(obs) if env is not None else obs
        actions, _ = self.model.predict(x, deterministic=True)
        return np.asarray(actions, dtype=np.float64)

    def _on_rollout_end(self) -> None:
        self.rollouts += 1
        if self.rollouts % self.every == 0:
            self.pool.refresh(self.act)

    def _on_step(self) -> bool:
        return True


class StartMix:
    """A ``ReachCore`` whose restarts come from ``pool`` with probability ``fraction``.

    ``reset()`` (no states given) and every episode that ends in ``step`` (the core restarts it in
    the same call with its uniform draw) are redrawn: each with probability ``fraction`` the
    episode is restarted with ``reset_one`` from a pool state and its first observation replaces
    the core's in ``obs``. The per-episode Python work is over the redrawn episodes only (a few per
    step, like the adapter's info dicts). Everything else is delegated to the wrapped core.
    """

    def __init__(
        self, core: Any, pool: NearStarts | FailureStarts, fraction: float, seed: int
    ) -> None:
        if not 0.0 <= fraction <= 1.0:
            raise ValueError(f"fraction must be in [0, 1], got {fraction}")
        self._core = core
        self._pool = pool
        self._fraction = float(fraction)
        self._rng = np.random.default_rng(int(seed))

    def __getattr__(self, name: str) -> Any:
        return getattr(self._core, name)

    def _redraw(self, obs: F64, candidates: npt.NDArray[np.intp]) -> F64:
        pick = candidates[self._rng.random(len(candidates)) < self._fraction]
        if len(pick):
            obs = obs.copy()
            for i, x in zip(pick.tolist(), self._pool.draw(self._rng, len(pick)), strict=True):
                obs[i] = self._core.reset_one(i, x)
        return obs

    def reset(self, states: Any = None) -> F64:
        """The core's reset; without ``states`` a ``fraction`` of the starts from the pool."""
        obs: F64 = self._core.reset(states)
        if states is not None:
            return obs
        return self._redraw(obs, np.arange(len(obs)))

    def step(self, actions: npt.ArrayLike) -> tuple[Any, ...]:
        """The core's step; the episodes restarted in it redrawn (see the class docs)."""
        obs, reward, terminated, truncated, final_obs, reached, collided = self._core.step(actions)
        obs = self._redraw(obs, np.flatnonzero(terminated | truncated))
        return obs, reward, terminated, truncated, final_obs, reached, collided
