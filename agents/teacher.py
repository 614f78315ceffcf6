"""The analytic teachers that provable skills are distilled from (:mod:`agents.provable`).

Owns :class:`Teacher` (which law) and :class:`TeacherLaw` (its actions). Every teacher has the
go-to-point law's form — a target vector ``w(p)`` in the world frame, turned into the robot's
frame ``(f, l) = R(−θ) w``, then ``u1 = clip(f − k_turn·|l|, 0, u1_max)`` and
``u2 = clip(k_ang·l, −u2_max, u2_max)`` — and they differ in ``w``:

- ``GO_TO_POINT``: ``w = g − p``, straight at the goal's centroid (``skillweave.GoToPoint`` with
  ``k_turn = 0``; obstacle-blind).
- ``GEODESIC``: ``w = D(p)·n(p)`` with ``D`` the geodesic distance field around the obstacles
  (:class:`agents.geodesic.GeodesicField`, its routes kept ``margin`` from obstacles and walls
  where they can) and ``n`` the unit vector along ``−∇D`` (the field smoothed over a few cells
  first, so the direction turns smoothly). Inside the convex, obstacle-free goal it equals
  ``g − p`` up to the grid.
- ``LAW_OR_ROUTE``: the ``GO_TO_POINT`` law (with its gains) wherever the law's own noise-free
  closed loop from the state reaches the goal within ``law_horizon`` steps keeping
  ``law_clearance`` from every obstacle and wall beyond the robot radius
  (:meth:`TeacherLaw.law_is_safe`), so that it is the provable law on every route the law
  itself gets through (the Sec. V leg into l1 from l3 among them); elsewhere a
  route follower: the same law with ``w`` of the route's length along the direction to the
  first node of the shortest route around the obstacles inflated by ``route_offset``
  (:class:`agents.visibility.VisibilityRoute`; where that node is the goal, ``w = g − p``), its
  speed also capped at ``u1_max·clip((cos e − cos route_angle)/(1 − cos route_angle), 0, 1)``
  for the heading error ``e`` to that node, so that it turns on the spot rather than sweep an
  arc into a wall or an obstacle. Where the goal is in sight the two differ only in that cap
  (the heading command is the law's). Once the law is safe from a state it stays safe along
  its own loop, so the follower hands over for good.
- ``LAW_OR_TURN``: ``LAW_OR_ROUTE`` with the walls alone counted (the obstacles ignored, as by
  the law): the law wherever its own loop keeps ``law_clearance`` from the walls, else the law
  with the follower's speed cap toward the goal. Its heading command is the law's everywhere;
  only the speed differs, where the law's full-speed arc would reach a wall.

- ``LAW_IN_TUBES``: ``LAW_OR_TURN`` inside the tubes of the legs a proof needs, a given skill
  (the fallback, e.g. the paper's obstacle-aware ξ1) everywhere else, blended in between:
  ``a = w·law + (1 − w)·fallback`` with ``w`` 1 within ``tube_inner`` of the nearest tube state
  and 0 beyond ``tube_outer`` (a smoothstep between), the distance measured in
  ``(x, y, s·cos θ, s·sin θ)`` with ``s = heading_scale`` metres per radian (so a heading off by
  ``d`` rad counts about ``s·d`` m). The tube states are given
  (:func:`agents.provable.tube_states`: the law's own noisy loops from the ends of the prefix legs
  of the tasks). Where the proofs run the net then only has to be the law; elsewhere it keeps the
  fallback's avoidance (``docs/proven.md``, "Law in the tubes").

``k_turn > 0`` slows the robot while its heading is off the target direction (it turns more on
the spot), so that it does not sweep wide arcs into walls.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum

import numpy as np
import numpy.typing as npt
from scipy.ndimage import gaussian_filter
from scipy.spatial import cKDTree

from agents.clearance import ClearanceField
from agents.evaluate import in_goal
from agents.geodesic import GeodesicField
from agents.unicycle import unicycle_step
from agents.visibility import VisibilityRoute
from skillweave._core import Scenario, Skill
from skillweave._types import F64

TUBE_CELL = 0.02
"""Cell (m) of the lattice the tube states are thinned to (``LAW_IN_TUBES``)."""


def _smoothstep(d: F64, inner: float, outer: float) -> F64:
    """1 for ``d <= inner``, 0 for ``d >= outer`` (infinite included), a smoothstep between."""
    t = np.clip((outer - d) / (outer - inner), 0.0, 1.0)
    return np.asarray(t * t * (3 - 2 * t), dtype=np.float64)


class Teacher(Enum):
    """Which target vector the law follows (see the module docs)."""

    GO_TO_POINT = "go_to_point"
    GEODESIC = "geodesic"
    LAW_OR_ROUTE = "law_or_route"
    LAW_OR_TURN = "law_or_turn"
    LAW_IN_TUBES = "law_in_tubes"


@dataclass
class TeacherLaw:
    """The teacher for ``goal`` of ``scenario`` (see the module docs)."""

    scenario: Scenario
    goal: str
    teacher: Teacher = Teacher.GO_TO_POINT
    k_ang: float = 1.0
    k_turn: float = 0.0
    smoothing: float = 0.1
    """Standard deviation (m) of the Gaussian smoothing of the geodesic field (``GEODESIC``)."""
    margin: float = 0.25
    """Clearance (m) the geodesic routes keep from obstacles and walls where they can."""
    law_clearance: float = 0.05
    """Clearance (m, beyond the radius) the law's own loop must keep (``LAW_OR_ROUTE``)."""
    law_horizon: int = 60
    """Steps within which the law's own loop must reach the goal (``LAW_OR_ROUTE``)."""
    route_offset: float = 0.25
    """Inflation (m) of the obstacles for the route follower's graph (``LAW_OR_ROUTE``)."""
    route_angle: float = 0.6
    """Heading error (rad) beyond which the route follower turns on the spot (``LAW_OR_ROUTE``)."""
    fallback: Skill | None = None
    """The skill taught outside the tubes (``LAW_IN_TUBES``)."""
    tubes: F64 | None = None
    """(K, 3) states of the tubes (``LAW_IN_TUBES``)."""
    tube_inner: float = 0.25
    """Distance (m) to the nearest tube state within which the law alone teaches."""
    tube_outer: float = 0.5
    """Distance (m) beyond which the fallback alone teaches."""
    tube_radii: F64 | None = None
    """(K, 2) per tube state its own ``(tube_inner, tube_outer)`` (None: those two for all; the
    law's weight is then the largest over the states' groups of equal radii)."""
    heading_scale: float = 0.5
    """Metres per radian of heading in that distance."""
    goal_band: tuple[float, float] | None = (0.3, 0.6)
    """``LAW_IN_TUBES``: the law also teaches within the first distance (m) of the goal region,
    blended out by the second (None: the tubes only), so that the blend's rim, where the two
    controllers can cancel, lies away from the goal."""
    tube_obstacles: bool = True
    """``LAW_IN_TUBES``: the law teaches in the tubes only where its own noise-free loop also
    keeps ``law_clearance`` from the obstacles (the fallback elsewhere: near a tube but heading
    into an obstacle)."""
    _grad: tuple[F64, F64] | None = field(default=None, init=False, repr=False)
    _field: GeodesicField | None = field(default=None, init=False, repr=False)
    _clear: ClearanceField | None = field(default=None, init=False, repr=False)
    _route: VisibilityRoute | None = field(default=None, init=False, repr=False)
    _trees: list[tuple[cKDTree, float, float]] = field(default_factory=list, init=False, repr=False)
    _clear_all: ClearanceField | None = field(default=None, init=False, repr=False)

    def __post_init__(self) -> None:
        if self.teacher is Teacher.LAW_IN_TUBES:
            if self.fallback is None or self.tubes is None or len(self.tubes) == 0:
                raise ValueError(
                    f"the {Teacher.LAW_IN_TUBES.value} teacher needs a fallback and tubes"
                )
            if self.fallback.goal != self.goal:
                raise ValueError(
                    f"fallback skill's goal is {self.fallback.goal!r}, the teacher's {self.goal!r}"
                )
            tubes = np.asarray(self.tubes, dtype=np.float64)
            if self.tube_radii is None:
                radii = np.tile([self.tube_inner, self.tube_outer], (len(tubes), 1))
            else:
                radii = np.asarray(self.tube_radii, dtype=np.float64)
                if radii.shape != (len(tubes), 2):
                    raise ValueError(
                        f"tube_radii has shape {radii.shape}, expected ({len(tubes)}, 2) "
                        "(one (inner, outer) per tube state)"
                    )
            for inner, outer in np.unique(radii, axis=0):
                if not 0 <= inner < outer:
                    raise ValueError(
                        f"tube_inner {inner} must be >= 0 and below tube_outer {outer}"
                    )
                # The group's states thinned to one per cell of TUBE_CELL m (the distance off by
                # at most TUBE_CELL): the loops from a small initial set repeat each other
                # closely, and a tree over near-duplicates is slow to query.
                group = tubes[(radii[:, 0] == inner) & (radii[:, 1] == outer)]
                cells = np.unique(np.round(self._embed(group) / TUBE_CELL), axis=0)
                self._trees.append((cKDTree(cells * TUBE_CELL), float(inner), float(outer)))
            if self.tube_obstacles:
                self._clear_all = ClearanceField(self.scenario)
        if self.teacher in (Teacher.LAW_OR_ROUTE, Teacher.LAW_OR_TURN, Teacher.LAW_IN_TUBES):
            avoid: list[str] | None = [] if self.teacher is not Teacher.LAW_OR_ROUTE else None
            self._clear = ClearanceField(self.scenario, avoid)
            self._route = VisibilityRoute(
                self.scenario, self.goal, self.route_offset, see=self.law_clearance, avoid=avoid
            )
        if self.teacher is Teacher.GEODESIC:
            f = GeodesicField(self.scenario, self.goal, margin=self.margin)
            smooth = gaussian_filter(f.values, self.smoothing / f.h, mode="nearest")
            gx, gy = np.gradient(smooth, f.h)
            self._field, self._grad = f, (gx, gy)

    def target(self, states: F64) -> F64:
        """(N, 2) target vectors ``w`` in the world frame at the (N, >=2) states (the law's
        for ``LAW_OR_ROUTE``)."""
        g = np.asarray(self.scenario.region(self.goal).centroid, dtype=np.float64)
        if self._field is None or self._grad is None:
            return g[None, :] - states[:, :2]
        f = self._field
        gx = f.grid.interpolate(self._grad[0], states)
        gy = f.grid.interpolate(self._grad[1], states)
        norm = np.maximum(np.hypot(gx, gy), 1e-9)
        d = f(states)
        return np.column_stack([-d * gx / norm, -d * gy / norm])

    def actions(self, states: F64) -> F64:
        """(N, 2) actions in ``[−1, 1]²`` (the inputs over ``u_max``) at the (N, 3) states."""
        return self.split(states)[0]

    def split(self, states: F64) -> tuple[F64, npt.NDArray[np.bool_]]:
        """:meth:`actions` and, per state, whether they are the law's (always, but for
        ``LAW_OR_ROUTE`` where the route follower takes over)."""
        if self._trees:
            return self._blend(states)
        if self._route is None:
            a = self._law(states)
            return a, np.ones(len(a), dtype=np.bool_)
        return self._law_or_follow(states)

    def _law_or_follow(self, states: F64) -> tuple[F64, npt.NDArray[np.bool_]]:
        """The law where :meth:`law_is_safe`, the route follower elsewhere, and where the law
        is safe (``LAW_OR_ROUTE``, ``LAW_OR_TURN``, and ``LAW_IN_TUBES`` in its tubes)."""
        a = self._law(states)
        safe = self.law_is_safe(states)
        if not safe.all():
            a[~safe] = self._follow(states[~safe])
        return a, safe

    def _embed(self, states: F64) -> F64:
        """(N, 4) points ``(x, y, s·cos θ, s·sin θ)`` of the tube distance."""
        s = self.heading_scale
        th = states[:, 2]
        return np.column_stack([states[:, 0], states[:, 1], s * np.cos(th), s * np.sin(th)])

    def tube_weight(self, states: F64) -> F64:
        """(N,) the law's weight ``w`` at the (N, 3) states (``LAW_IN_TUBES``; module docs)."""
        if not self._trees:
            raise ValueError(f"tube_weight needs the {Teacher.LAW_IN_TUBES.value} teacher")
        e = self._embed(states)
        w = np.zeros(len(states))
        for tree, inner, outer in self._trees:
            d, _ = tree.query(e, k=1, distance_upper_bound=outer)
            w = np.maximum(w, _smoothstep(d, inner, outer))
        if self.goal_band is not None:
            xy = np.ascontiguousarray(states[:, :2], dtype=np.float64)
            dg = np.maximum(self.scenario.region(self.goal).signed_distances(xy), 0.0)
            w = np.maximum(w, _smoothstep(dg, *self.goal_band))
        return w

    def _blend(self, states: F64) -> tuple[F64, npt.NDArray[np.bool_]]:
        """``LAW_IN_TUBES``' actions and whether the law's weight is above one half."""
        assert self.fallback is not None
        r = self.scenario.robot
        u_max = (r.u1_max, r.u2_max)
        x = np.ascontiguousarray(states, dtype=np.float64)
        a = self.fallback.skill_action(x, u_max) / np.array(u_max)
        w = self.tube_weight(x)
        near = w > 0
        if not near.any():
            return a, np.asarray(w > 0.5)
        if self._clear_all is None:
            law, _ = self._law_or_follow(x[near])
        else:
            # Safe with the obstacles counted implies safe with the walls alone (the same loop,
            # a clearance field nowhere larger on the same grid), so the states the law keeps
            # need no follower: the law itself.
            w[near] *= self.law_is_safe(x[near], self._clear_all)
            near = w > 0
            law = self._law(x[near])
        wn = w[near][:, None]
        a[near] = wn * law + (1 - wn) * a[near]
        return a, np.asarray(w > 0.5)

    def law_is_safe(
        self, states: F64, clear: ClearanceField | None = None
    ) -> npt.NDArray[np.bool_]:
        """(N,) whether the law's noise-free loop from each (N, 3) state reaches the goal (shrunk
        by the radius) within ``law_horizon`` steps keeping ``law_clearance`` from obstacles and
        walls (``LAW_OR_ROUTE``; the clearance is read from a grid, ``agents.clearance``; ``clear``:
        another clearance field than the teacher's)."""
        clear = self._clear if clear is None else clear
        if clear is None:
            raise ValueError(f"law_is_safe needs the {Teacher.LAW_OR_ROUTE.value} teacher")
        r = self.scenario.robot
        u_max = np.array([r.u1_max, r.u2_max])
        x = np.array(states, dtype=np.float64)
        ok = clear(x) >= self.law_clearance
        done = in_goal(self.scenario, self.goal, x)
        zero = np.zeros_like(x)
        for _ in range(self.law_horizon):
            live = ok & ~done
            if not live.any():
                break
            xs = unicycle_step(x[live], self._law(x[live]) * u_max, zero[live], r.tau)
            x[live] = xs
            ok[live] = clear(xs) >= self.law_clearance
            done[live] = in_goal(self.scenario, self.goal, xs)
        return np.asarray(ok & done)

    def _follow(self, states: F64) -> F64:
        """The route follower's actions (see the module docs)."""
        if self._route is None:
            raise ValueError(f"the route follower needs the {Teacher.LAW_OR_ROUTE.value} teacher")
        v, length = self._route.waypoints(states)
        d = v - states[:, :2]
        e = np.arctan2(d[:, 1], d[:, 0]) - states[:, 2]
        e = (e + np.pi) % (2 * np.pi) - np.pi
        w = length[:, None] * d / np.maximum(np.hypot(d[:, 0], d[:, 1]), 1e-9)[:, None]
        a = self._law(states, w)
        c0 = np.cos(self.route_angle)
        a[:, 0] = np.minimum(a[:, 0], np.clip((np.cos(e) - c0) / (1 - c0), 0.0, 1.0))
        return a

    def _law(self, states: F64, w: F64 | None = None) -> F64:
        """The law's actions for the target vectors ``w`` (default :meth:`target`)."""
        r = self.scenario.robot
        w = self.target(states) if w is None else w
        c, s = np.cos(states[:, 2]), np.sin(states[:, 2])
        fwd = c * w[:, 0] + s * w[:, 1]
        lat = -s * w[:, 0] + c * w[:, 1]
        u1 = np.clip(fwd - self.k_turn * np.abs(lat), 0.0, r.u1_max)
        u2 = np.clip(self.k_ang * lat, -r.u2_max, r.u2_max)
        return np.stack([u1 / r.u1_max, u2 / r.u2_max], axis=1)
