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

``k_turn > 0`` slows the robot while its heading is off the target direction (it turns more on
the spot), so that it does not sweep wide arcs into walls.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum

import numpy as np
from scipy.ndimage import gaussian_filter

from agents.geodesic import GeodesicField
from skillweave._core import Scenario
from skillweave._types import F64


class Teacher(Enum):
    """Which target vector the law follows (see the module docs)."""

    GO_TO_POINT = "go_to_point"
    GEODESIC = "geodesic"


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
    _grad: tuple[F64, F64] | None = field(default=None, init=False, repr=False)
    _field: GeodesicField | None = field(default=None, init=False, repr=False)

    def __post_init__(self) -> None:
        if self.teacher is Teacher.GEODESIC:
            f = GeodesicField(self.scenario, self.goal, margin=self.margin)
            smooth = gaussian_filter(f.values, self.smoothing / f.h, mode="nearest")
            gx, gy = np.gradient(smooth, f.h)
            self._field, self._grad = f, (gx, gy)

    def target(self, states: F64) -> F64:
        """(N, 2) target vectors ``w`` in the world frame at the (N, >=2) states."""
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
        r = self.scenario.robot
        w = self.target(states)
        c, s = np.cos(states[:, 2]), np.sin(states[:, 2])
        fwd = c * w[:, 0] + s * w[:, 1]
        lat = -s * w[:, 0] + c * w[:, 1]
        u1 = np.clip(fwd - self.k_turn * np.abs(lat), 0.0, r.u1_max)
        u2 = np.clip(self.k_ang * lat, -r.u2_max, r.u2_max)
        return np.stack([u1 / r.u1_max, u2 / r.u2_max], axis=1)
