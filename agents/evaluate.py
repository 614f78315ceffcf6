"""Closed-loop evaluation of exported skills with batched Rust rollouts.

Owns the measurements behind the paper's Table 1 and the leg checks of the paper's task flows:
M robots are stepped together by the Rust ``ReachCore`` and the skill's Rust inference
(``skillweave.load_skill``): per time step one batched ``Skill.evaluate`` and one batched
``ReachCore.step``; there is no Python loop over robots.

Definitions (the env's, ``envs.unicycle_reach``): a robot *reaches* the goal when its position is
in the goal region shrunk by the robot radius, and *collides* when its position is in an avoided
region inflated by the radius or outside the workspace shrunk by it. A rollout *succeeds* when it
reaches the goal within the horizon without colliding before. The test set is drawn uniformly from
the free workspace outside the goal (other target regions included) with :data:`TEST_SEED`.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from skillweave._core import ReachCore, RewardConfig, Scenario, Skill
from skillweave._types import F64, BoolArr

TEST_SEED = 0x5EED_7E57_0000_0001
"""Seed of the Table 1 test states (training seeds are small integers, far from it)."""

NOISE_SEED = 0x5EED_7E57_0000_0002
"""Seed of the process noise of evaluation rollouts."""

VERIFY_EPS = 0.03
"""The verifier's padding ε: a leg ends when a whole reachable set lies in the goal shrunk by the
robot radius and ε (paper, Sec. IV; the scenario notes use 0.03)."""


@dataclass(frozen=True)
class Rollout:
    """A batched closed-loop rollout of ``M`` robots for ``T`` steps.

    ``states[t]`` is the (M, 3) state after ``t`` steps (``states[0]`` the starts); the rows of a
    robot after its collision repeat its colliding state. ``first_reach[i]`` is the first step at
    which robot ``i`` was in the shrunk goal (``-1``: never), ``collided_at[i]`` the step of its
    collision (``-1``: none). ``inside[t, i]``: in the shrunk goal after ``t`` steps.
    """

    states: F64
    inside: BoolArr
    first_reach: npt.NDArray[np.int64]
    collided_at: npt.NDArray[np.int64]

    @property
    def horizon(self) -> int:
        """Number of steps simulated."""
        return int(self.states.shape[0] - 1)

    @property
    def success(self) -> BoolArr:
        """Reached within the horizon with no collision before (or at) reaching."""
        reached = self.first_reach >= 0
        clean = (self.collided_at < 0) | (self.collided_at > self.first_reach)
        return reached & clean

    @property
    def collided(self) -> BoolArr:
        """Collided at some step of the horizon."""
        return self.collided_at >= 0


def rollout(
    skill: Skill,
    scenario: Scenario,
    starts: npt.ArrayLike,
    horizon: int,
    *,
    avoid: Sequence[str] | None = None,
    noise: bool = True,
    seed: int = NOISE_SEED,
) -> Rollout:
    """Rolls ``skill`` from each of the (M, 3) ``starts`` for ``horizon`` steps in the Rust core.

    ``avoid``: the regions that count as collisions (default: the scenario's obstacles). The core
    does not end episodes on reaching (``terminate_on_goal=False``) and not before the horizon, so
    each robot keeps its episode; a colliding robot is frozen at its colliding state.
    """
    x0 = np.ascontiguousarray(starts, dtype=np.float64)
    if x0.ndim != 2 or x0.shape[1] != 3 or len(x0) == 0:
        raise ValueError(f"starts must have shape (M, 3) with M >= 1, got {x0.shape}")
    if int(horizon) < 1:
        raise ValueError(f"horizon must be at least 1, got {horizon}")
    m, steps = len(x0), int(horizon)
    core = ReachCore(
        scenario,
        skill.goal,
        m,
        seed=int(seed),
        max_steps=steps + 1,
        avoid=None if avoid is None else list(avoid),
        reward=RewardConfig(terminate_on_goal=False),
        noise=noise,
    )
    obs = core.reset(x0)
    states = np.empty((steps + 1, m, 3))
    inside = np.zeros((steps + 1, m), dtype=np.bool_)
    states[0] = x0
    inside[0] = in_goal(scenario, skill.goal, x0)
    first = np.where(inside[0], 0, -1).astype(np.int64)
    crash = np.full(m, -1, dtype=np.int64)
    alive = np.ones(m, dtype=np.bool_)
    for t in range(1, steps + 1):
        actions = skill.evaluate(obs)
        obs, _, _, _, final_obs, reached, collided = core.step(actions)
        now = core.states
        hit = collided & alive
        if hit.any():  # the core restarted these robots: keep their colliding position
            prev = states[t - 1, hit, 2]
            turn = np.arctan2(final_obs[hit, 3], final_obs[hit, 2]) - prev
            now[hit, :2] = final_obs[hit, :2]
            now[hit, 2] = prev + (turn + np.pi) % (2 * np.pi) - np.pi  # unwrapped heading
            crash[hit] = t
        now[~alive] = states[t - 1, ~alive]
        states[t] = now
        inside[t] = reached & alive
        first[(first < 0) & inside[t]] = t
        alive &= ~collided
    return Rollout(states, inside, first, crash)


def with_radius(scenario: Scenario, radius: float) -> Scenario:
    """``scenario`` with another robot radius: its ``label_matrix(rule="reach")`` tests the
    regions shrunk by ``radius`` (batched in Rust; used for the verifier's margin r + ε)."""
    text = scenario.to_toml()
    head, sep, tail = text.partition("[robot]")
    tail, n = re.subn(r"(?m)^radius = .*$", f"radius = {float(radius)!r}", tail, count=1)
    if not sep or n != 1:
        raise ValueError("the scenario's canonical TOML has no [robot] radius")
    return Scenario.from_toml(head + sep + tail, f"<{scenario.name} with radius {radius}>")


def in_goal(scenario: Scenario, goal: str, positions: F64) -> BoolArr:
    """(M,) membership of (M, >=2) positions in ``goal`` shrunk by the scenario's radius."""
    col = scenario.region_names.index(goal)
    xy = np.ascontiguousarray(positions[:, :2], dtype=np.float64)
    return scenario.label_matrix(xy, rule="reach")[:, col]


def test_states(
    scenario: Scenario, goal: str, n: int, seed: int = TEST_SEED, avoid: Sequence[str] | None = None
) -> F64:
    """``n`` test initial states uniform over the free workspace outside ``goal`` (other targets
    included), headings uniform."""
    return scenario.sample_free(int(n), int(seed), avoid=avoid, exclude=[goal])


@dataclass(frozen=True)
class SuccessReport:
    """Table 1 figures of one skill."""

    goal: str
    n_test: int
    horizon: int
    success_rate: float
    collision_rate: float
    median_steps: float
    inside_at_end: float
    mean_steps: float = float("nan")
    """Mean steps to the goal over the successful rollouts (NaN: none succeeded)."""


def success_report(
    skill: Skill,
    scenario: Scenario,
    n_test: int = 1200,
    horizon: int = 200,
    *,
    seed: int = TEST_SEED,
    avoid: Sequence[str] | None = None,
    noise_seed: int = NOISE_SEED,
) -> SuccessReport:
    """Success rate of ``skill`` (noise on, from ``noise_seed``) from ``n_test`` uniform free
    start states (drawn with ``seed``)."""
    starts = test_states(scenario, skill.goal, n_test, seed, avoid)
    r = rollout(skill, scenario, starts, horizon, avoid=avoid, seed=noise_seed)
    ok = r.success
    steps = r.first_reach[ok]
    return SuccessReport(
        goal=skill.goal,
        n_test=int(n_test),
        horizon=int(horizon),
        success_rate=float(ok.mean()),
        collision_rate=float(r.collided.mean()),
        median_steps=float(np.median(steps)) if len(steps) else float("nan"),
        inside_at_end=float((r.inside[-1] & ~r.collided).mean()),
        mean_steps=float(steps.mean()) if len(steps) else float("nan"),
    )


@dataclass(frozen=True)
class LegReport:
    """One leg of a task flow, from a set of M states: how the skill's reachable set behaves.

    ``common_step``: first step at which every robot is in the goal shrunk by the radius and
    :data:`VERIFY_EPS` (the verifier's condition; ``-1``: never within the horizon).
    ``spread``: the largest side of the positions' bounding box at that step (m), and
    ``spread_later`` the same ``later`` steps after it; ``stays``: the share of robots still in
    the shrunk goal ``later`` steps after ``common_step``. ``forbidden_rate``: the share that
    entered a forbidden region (inflated by the radius) before the common step (or at any step
    when there is none).
    """

    skill: str
    goal: str
    forbidden: tuple[str, ...]
    n: int
    reach_rate: float
    forbidden_rate: float
    common_step: int
    spread: float
    spread_later: float
    stays: float
    later: int


def _spread(xy: F64) -> float:
    return float(np.max(xy.max(axis=0) - xy.min(axis=0)))


def leg_report(
    skill: Skill,
    scenario: Scenario,
    starts: F64,
    forbidden: Sequence[str],
    horizon: int = 200,
    *,
    later: int = 20,
    seed: int = NOISE_SEED,
    name: str = "",
) -> tuple[LegReport, F64]:
    """Rolls ``skill`` from ``starts`` (noise on) with the scenario's obstacles as collisions and
    checks ``forbidden`` regions (inflated by the radius); returns the report and the states at
    the common step (the start set of the next leg; the last states when there is none)."""
    r = rollout(skill, scenario, starts, horizon + later, seed=seed)
    tight_scenario = with_radius(scenario, scenario.robot.radius + VERIFY_EPS)
    names = scenario.region_names
    cols = [names.index(f) for f in forbidden]
    t_all = horizon + later
    xy = r.states[:, :, :2]
    flat = np.asarray(in_goal(tight_scenario, skill.goal, xy.reshape(-1, 2)))
    tight = np.asarray(flat.reshape(t_all + 1, len(starts)).all(axis=1))
    hits = np.flatnonzero(tight[: horizon + 1])
    common = int(hits[0]) if len(hits) else -1
    end = common if common >= 0 else t_all
    bad = np.zeros(len(starts), dtype=np.bool_)
    if cols:
        labels = scenario.label_matrix(np.ascontiguousarray(xy[: end + 1].reshape(-1, 2)), "avoid")
        bad |= labels[:, cols].any(axis=1).reshape(end + 1, len(starts)).any(axis=0)
    bad |= (r.collided_at >= 0) & (r.collided_at <= end)
    at = common if common >= 0 else t_all
    later_t = min(at + later, t_all)
    report = LegReport(
        skill=name or skill.goal,
        goal=skill.goal,
        forbidden=tuple(forbidden),
        n=len(starts),
        reach_rate=float(r.success.mean()),
        forbidden_rate=float(bad.mean()),
        common_step=common,
        spread=_spread(xy[at]),
        spread_later=_spread(xy[later_t]),
        stays=float(r.inside[later_t].mean()),
        later=later_t - at,
    )
    return report, r.states[at].copy()


PAPER_FLOWS: dict[str, list[tuple[str, tuple[str, ...]]]] = {
    "sec5": [("l3", ("l1", "l4", "l5")), ("l1", ("l4", "l5"))],
    "appendix_b": [("l3", ("l2", "l4", "l5")), ("l2", ("l1", "l4", "l5")), ("l1", ("l4", "l5"))],
    "hardware": [("l2", ("l1", "l4", "l5", "l6")), ("l1", ("l4", "l5", "l6"))],
}
"""The paper's task flows on the ``paper`` scenario: per task (its initial set), the legs as
(goal, regions that must not be entered on the way). Sec. V: ξ3 then ξ1 avoiding l4, l5 (and l1
before l3, so that l3 is the first target met); Appendix B: ξ3, ξ2, ξ1 with !l2 U l3 and !l1 U l2;
hardware: ξ2 then ξ1 avoiding l4, l5, l6 (and l1 before l2)."""


def flow_reports(
    skills: dict[str, Skill],
    scenario: Scenario,
    flow: str,
    n: int = 1000,
    horizon: int = 200,
    *,
    seed: int = TEST_SEED,
    flows: dict[str, list[tuple[str, tuple[str, ...]]]] | None = None,
) -> list[LegReport]:
    """The legs of ``flow`` (a key of ``flows``, default :data:`PAPER_FLOWS`, also the name of
    the initial set) chained: ``n`` noisy rollouts from the initial set, each leg starting from the
    previous leg's states at its common step. ``skills`` maps goal regions to skills."""
    legs = (PAPER_FLOWS if flows is None else flows)[flow]
    states = scenario.initial_sets[flow].sample(int(n), int(seed))
    out: list[LegReport] = []
    for k, (goal, forbidden) in enumerate(legs):
        rep, states = leg_report(
            skills[goal], scenario, states, forbidden, horizon, seed=NOISE_SEED + k, name=goal
        )
        out.append(rep)
        if rep.common_step < 0:
            break
    return out
