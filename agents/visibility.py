"""Shortest routes to a goal among convex obstacles (a visibility graph), for the teachers.

Owns :class:`VisibilityRoute` and the segment geometry it needs
(:func:`segment_polygon_distance`). The obstacles (the scenario's avoided regions, all convex
polygons) are inflated by ``offset`` (the robot radius plus a route clearance): the graph's nodes
are the inflated polygons' vertices (the intersections of the edges moved out by ``offset``)
that keep ``offset`` from every obstacle and the walls, and the goal's centroid; two nodes are
joined when the segment between them keeps ``offset`` from every obstacle. The distances from
every node to the goal are computed once (Dijkstra on the few nodes).

For a batch of positions, :meth:`VisibilityRoute.clearance` is how far the straight segment to the
goal passes from the obstacles beyond the robot radius, and :meth:`VisibilityRoute.waypoints`
the first node of the shortest route through the graph (and the route's length), among the
nodes a position sees (the segment to them keeps the robot radius plus ``see`` from every
obstacle). The loops run over obstacles and nodes (a handful), never over positions.
"""

from __future__ import annotations

import heapq
from collections.abc import Sequence

import numpy as np

from skillweave._core import Scenario
from skillweave._types import F64


def _point_segment_distance(p: F64, a: F64, b: F64) -> F64:
    """(N,) distances from the (N, 2) points ``p`` to the segments ``a``–``b`` ((N, 2) or (2,))."""
    ab = b - a
    ap = p - a
    den = np.maximum(np.sum(ab * ab, axis=-1), 1e-300)
    t = np.clip(np.sum(ap * ab, axis=-1) / den, 0.0, 1.0)
    d = ap - t[..., None] * ab
    return np.asarray(np.hypot(d[..., 0], d[..., 1]), dtype=np.float64)


def _cross(o: F64, a: F64, b: F64) -> F64:
    return np.asarray(
        (a[..., 0] - o[..., 0]) * (b[..., 1] - o[..., 1])
        - (a[..., 1] - o[..., 1]) * (b[..., 0] - o[..., 0]),
        dtype=np.float64,
    )


def segment_polygon_distance(a: F64, b: F64, polygon: F64) -> F64:
    """(N,) distances from the segments ``a``–``b`` ((N, 2) each, or (2,)) to the convex
    ``polygon`` (K, 2) (its interior included: 0 where a segment meets it)."""
    a, b = np.broadcast_arrays(np.asarray(a, np.float64), np.asarray(b, np.float64))
    a, b = np.atleast_2d(a), np.atleast_2d(b)
    poly = np.asarray(polygon, dtype=np.float64)
    k = len(poly)
    d = np.full(len(a), np.inf)
    hit = np.zeros(len(a), dtype=np.bool_)
    # Inside: the same side of every edge (either orientation of the vertices).
    side = np.stack([_cross(poly[i], poly[(i + 1) % k], a) for i in range(k)], axis=1)
    hit |= np.all(side >= 0, axis=1) | np.all(side <= 0, axis=1)
    for i in range(k):
        c, e = poly[i], poly[(i + 1) % k]
        d1, d2 = _cross(a, b, c[None, :]), _cross(a, b, e[None, :])
        d3, d4 = _cross(c[None, :], e[None, :], a), _cross(c[None, :], e[None, :], b)
        hit |= (d1 * d2 < 0) & (d3 * d4 < 0)
        d = np.minimum(d, _point_segment_distance(a, c, e))
        d = np.minimum(d, _point_segment_distance(b, c, e))
        d = np.minimum(d, _point_segment_distance(np.broadcast_to(c, a.shape), a, b))
    return np.where(hit, 0.0, d)


def inflate_convex(polygon: F64, offset: float) -> F64:
    """The vertices of the convex ``polygon`` with its edges moved out by ``offset``."""
    poly = np.asarray(polygon, dtype=np.float64)
    k = len(poly)
    area = 0.5 * sum(
        poly[i, 0] * poly[(i + 1) % k, 1] - poly[(i + 1) % k, 0] * poly[i, 1] for i in range(k)
    )
    sign = 1.0 if area > 0 else -1.0  # outward normal of edge (u, v): sign·(dy, −dx)
    out = np.empty_like(poly)
    for i in range(k):
        prev, cur, nxt = poly[i - 1], poly[i], poly[(i + 1) % k]
        normals = []
        for u, v in ((prev, cur), (cur, nxt)):
            t = v - u
            n = sign * np.array([t[1], -t[0]])
            normals.append(n / np.hypot(*n))
        n1, n2 = normals
        out[i] = cur + offset * (n1 + n2) / (1.0 + float(n1 @ n2))
    return out


class VisibilityRoute:
    """Shortest routes to ``goal``'s centroid around the avoided regions (see the module docs).

    ``avoid``: the regions that count (default: the scenario's obstacles); ``offset``: the
    inflation of the graph (m); ``see``: the clearance beyond the robot radius that a position's
    segment to a node must keep for the node to count as seen.
    """

    def __init__(
        self,
        scenario: Scenario,
        goal: str,
        offset: float,
        *,
        see: float = 0.0,
        avoid: Sequence[str] | None = None,
    ) -> None:
        if not (np.isfinite(offset) and offset > scenario.robot.radius):
            raise ValueError(f"offset must exceed the robot radius, got {offset}")
        names = (
            [r.name for r in scenario.regions if r.kind == "obstacle"]
            if avoid is None
            else list(avoid)
        )
        self.radius = float(scenario.robot.radius)
        self.see = float(see)
        self.polygons = [np.asarray(scenario.region(n).vertices, dtype=np.float64) for n in names]
        self.goal = np.asarray(scenario.region(goal).centroid, dtype=np.float64)
        x0, x1, y0, y1 = scenario.bounds
        cand = [v for p in self.polygons for v in inflate_convex(p, offset)]
        tol = 1e-9
        nodes = []
        for v in cand:
            wall = min(v[0] - x0, x1 - v[0], v[1] - y0, y1 - v[1])
            if scenario.outside_is_collision and wall < offset:
                continue
            if all(segment_polygon_distance(v, v, p)[0] >= offset - 1e-6 for p in self.polygons):
                nodes.append(v)
        self.nodes = np.array(nodes + [self.goal]).reshape(-1, 2)
        m = len(self.nodes)
        length = np.full((m, m), np.inf)
        for i in range(m):
            a = np.broadcast_to(self.nodes[i], (m, 2))
            clear = np.ones(m, dtype=np.bool_)
            for p in self.polygons:
                clear &= segment_polygon_distance(a, self.nodes, p) >= offset * (1 - 1e-6) - tol
            length[i, clear] = np.hypot(*(self.nodes - self.nodes[i]).T)[clear]
        dist = np.full(m, np.inf)
        dist[-1] = 0.0
        heap = [(0.0, m - 1)]
        while heap:
            d, i = heapq.heappop(heap)
            if d > dist[i]:
                continue
            for j in np.flatnonzero(np.isfinite(length[i])):
                if d + length[i, j] < dist[j]:
                    dist[j] = d + length[i, j]
                    heapq.heappush(heap, (float(dist[j]), int(j)))
        self.to_goal: F64 = dist
        """Route length from each node to the goal (the last node)."""

    def _clearance_to(self, positions: F64, ends: F64) -> F64:
        d = np.full(len(positions), np.inf)
        for p in self.polygons:
            d = np.minimum(d, segment_polygon_distance(positions, ends, p))
        return np.asarray(d - self.radius, dtype=np.float64)

    def clearance(self, positions: F64) -> F64:
        """(N,) distance beyond the robot radius from the segment (position, goal) to the
        nearest obstacle (negative: the segment passes within the radius)."""
        p = np.asarray(positions, dtype=np.float64)[:, :2]
        return self._clearance_to(p, np.broadcast_to(self.goal, p.shape))

    def waypoints(self, positions: F64) -> tuple[F64, F64]:
        """The (N, 2) first node of the shortest route from each position (among the nodes it
        sees, the goal included) and the (N,) route lengths. A position that sees no node with
        a finite route heads for the nearest node with one."""
        p = np.asarray(positions, dtype=np.float64)[:, :2]
        m = len(self.nodes)
        cost = np.empty((len(p), m))
        for j in range(m):
            end = np.broadcast_to(self.nodes[j], p.shape)
            seen = self._clearance_to(p, end) >= self.see
            cost[:, j] = np.where(seen, np.hypot(*(self.nodes[j] - p).T) + self.to_goal[j], np.inf)
        best = np.argmin(cost, axis=1)
        total = cost[np.arange(len(p)), best]
        lost = ~np.isfinite(total)
        if lost.any():
            near = np.hypot(
                p[lost, None, 0] - self.nodes[None, :, 0], p[lost, None, 1] - self.nodes[None, :, 1]
            ) + np.where(np.isfinite(self.to_goal), 0.0, np.inf)
            best[lost] = np.argmin(near, axis=1)
            total[lost] = near[np.arange(lost.sum()), best[lost]] + self.to_goal[best[lost]]
        return self.nodes[best], total
