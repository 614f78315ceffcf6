"""Geodesic distance to a goal's centroid around the avoided regions (a shaping potential).

Owns :class:`GeodesicField`: the shortest-path length from every point of the workspace to the
goal region's centroid through the free space (positions not in collision: avoided regions
inflated by the robot radius, and the workspace border when leaving it is a collision), computed
once by Dijkstra's algorithm on an 8-connected grid (:mod:`agents.grid`) and read by bilinear
interpolation.

Used as the potential of the training reward's progress term: ``progress · (D(x) − D(x'))``
rewards moving along the shortest route around obstacles rather than straight at the goal (the
Euclidean distance to the centroid pulls robots behind an obstacle into it). Inside the convex,
obstacle-free goal it equals the (grid) distance to the centroid, so the term still pulls robots
to the centre. Cells in collision get the free field continued inward (a second Dijkstra pass
through them) so that the potential stays finite and continuous at a colliding step.

The grid metric is the 8-neighbour path length, within 8% of the Euclidean length.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from agents.clearance import ClearanceField
from agents.grid import WorkspaceGrid
from skillweave._core import Scenario
from skillweave._types import F64

_STEPS = [(di, dj, math.hypot(di, dj)) for di in (-1, 0, 1) for dj in (-1, 0, 1) if di or dj]


def _dijkstra(dist: F64, allowed: npt.NDArray[np.bool_], h: float) -> None:
    """Relaxes ``dist`` in place from its finite entries through ``allowed`` cells."""
    nx, ny = dist.shape
    heap = [(float(dist[i, j]), i, j) for i, j in zip(*np.nonzero(np.isfinite(dist)), strict=True)]
    heapq.heapify(heap)
    while heap:
        d, i, j = heapq.heappop(heap)
        if d > dist[i, j]:
            continue
        for di, dj, w in _STEPS:
            a, b = i + di, j + dj
            if 0 <= a < nx and 0 <= b < ny and allowed[a, b]:
                nd = d + w * h
                if nd < dist[a, b]:
                    dist[a, b] = nd
                    heapq.heappush(heap, (nd, a, b))


class GeodesicField:
    """Shortest free-space path length to ``goal``'s centroid (see the module docs);
    ``margin`` > 0 also counts positions within ``margin`` of a collision as blocked (the field
    is continued into them like into the cells in collision)."""

    def __init__(
        self,
        scenario: Scenario,
        goal: str,
        avoid: Sequence[str] | None = None,
        resolution: float = 0.025,
        margin: float = 0.0,
    ) -> None:
        self.grid = WorkspaceGrid(scenario, resolution)
        g = self.grid
        self.h = g.h
        self.origin = g.origin
        free = ~scenario.in_collision(g.points(), None if avoid is None else list(avoid))
        free = free.reshape(g.shape)
        if margin > 0:
            # Paths keep ``margin`` (m) of clearance where they can (agents.teacher).
            free &= ClearanceField(scenario, avoid, resolution).values > margin
        cx, cy = scenario.region(goal).centroid
        ci, cj = g.node(cx, cy)
        if not free[ci, cj]:
            raise ValueError(f"the centroid of {goal!r} is in collision")
        dist = np.full(g.shape, np.inf)
        dist[ci, cj] = math.hypot(g.xs[ci] - cx, g.ys[cj] - cy)
        _dijkstra(dist, free, self.h)
        inward = dist.copy()
        _dijkstra(inward, np.ones_like(free), self.h)  # continue into the cells in collision
        # Only blocked (or cut-off) cells take the continued values: relaxed through every
        # cell, a free cell's distance would otherwise shrink along paths through obstacles.
        self.values = np.where(free & np.isfinite(dist), dist, inward)
        self.free = free

    def __call__(self, positions: npt.ArrayLike) -> F64:
        """(M, >=2) positions -> (M,) distances (bilinear; clamped to the grid)."""
        return self.grid.interpolate(self.values, positions)
