"""Clearance to the avoided regions and the walls, and the potential-based shaping built on it.

Owns :class:`ClearanceField`: ``d(x)``, the distance from a position to the nearest avoided
region inflated by the robot radius or to the workspace border shrunk by it (when leaving the
workspace is a collision); negative in collision. It is computed once at the nodes of a
:class:`agents.grid.WorkspaceGrid` from the core's ``Region.signed_distance`` (the regions'
geometry is the core's; the border of the rectangular workspace is ``min(x − x0, x1 − x, y − y0,
y1 − y)``) and read by bilinear interpolation.

:meth:`ClearanceField.potential` is the shaping potential ``Φ(x) = −k·max(0, c − d(x))``: zero
farther than ``c`` from every obstacle and wall, falling linearly to ``−k·c`` at contact. The
training reward adds ``γ·Φ(x') − Φ(x)`` per step (Ng, Harada and Russell 1999, "Policy invariance
under reward transformations", ICML: a potential-based term leaves the optimal policies of the
MDP unchanged); it tells the policy at once, step by step, that it is closing in on an obstacle,
instead of only at the collision.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from agents.grid import WorkspaceGrid
from skillweave._core import Scenario
from skillweave._types import F64


class ClearanceField:
    """Clearance ``d(x)`` (m) to the avoided regions and walls (see the module docs).

    ``avoid``: the regions that count as collisions (default: the scenario's obstacles).
    """

    def __init__(
        self,
        scenario: Scenario,
        avoid: Sequence[str] | None = None,
        resolution: float = 0.025,
    ) -> None:
        self.grid = WorkspaceGrid(scenario, resolution)
        names = (
            [r.name for r in scenario.regions if r.kind == "obstacle"]
            if avoid is None
            else list(avoid)
        )
        pts = self.grid.points()
        x0, x1, y0, y1 = scenario.bounds
        d = np.full(len(pts), float(np.hypot(x1 - x0, y1 - y0)))  # finite with nothing avoided
        for name in names:
            region = scenario.region(name)
            sd = region.signed_distances(pts)
            d = np.minimum(d, sd)
        if scenario.outside_is_collision:
            border = np.min(
                np.column_stack([pts[:, 0] - x0, x1 - pts[:, 0], pts[:, 1] - y0, y1 - pts[:, 1]]),
                axis=1,
            )
            d = np.minimum(d, border)
        self.values: F64 = (d - scenario.robot.radius).reshape(self.grid.shape)

    def __call__(self, positions: npt.ArrayLike) -> F64:
        """(M, >=2) positions -> (M,) clearances (bilinear; clamped to the grid)."""
        return self.grid.interpolate(self.values, positions)

    def potential(self, positions: npt.ArrayLike, scale: float, margin: float) -> F64:
        """``Φ = −scale·max(0, margin − d)`` at the (M, >=2) positions."""
        return -float(scale) * np.maximum(0.0, float(margin) - self(positions))
