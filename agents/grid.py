"""A regular grid over a scenario's workspace, read by bilinear interpolation.

Owns :class:`WorkspaceGrid`: the nodes ``(x0 + i·h, y0 + j·h)`` covering the workspace bounds and
the bilinear reading of a field stored at those nodes (clamped to the grid). The shaping fields
of the training reward (:mod:`agents.geodesic`, :mod:`agents.clearance`) are computed once on
such a grid and read at the robots' positions every step.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from skillweave._core import Scenario
from skillweave._types import F64


class WorkspaceGrid:
    """Grid nodes of spacing ``resolution`` over ``scenario.bounds``."""

    def __init__(self, scenario: Scenario, resolution: float) -> None:
        if not (np.isfinite(resolution) and resolution > 0):
            raise ValueError(f"resolution must be positive, got {resolution}")
        x0, x1, y0, y1 = scenario.bounds
        self.h = float(resolution)
        self.origin = (float(x0), float(y0))
        self.xs: F64 = np.arange(x0, x1 + 0.5 * self.h, self.h)
        self.ys: F64 = np.arange(y0, y1 + 0.5 * self.h, self.h)

    @property
    def shape(self) -> tuple[int, int]:
        """(number of x nodes, number of y nodes)."""
        return (len(self.xs), len(self.ys))

    def points(self) -> F64:
        """(nx·ny, 2) node positions, x-major (reshape to :attr:`shape`)."""
        gx, gy = np.meshgrid(self.xs, self.ys, indexing="ij")
        return np.ascontiguousarray(np.column_stack([gx.ravel(), gy.ravel()]))

    def node(self, x: float, y: float) -> tuple[int, int]:
        """Indices of the node nearest to ``(x, y)``."""
        return round((x - self.origin[0]) / self.h), round((y - self.origin[1]) / self.h)

    def interpolate(self, values: F64, positions: npt.ArrayLike) -> F64:
        """(M, >=2) positions -> (M,) bilinear reading of the node ``values`` (clamped)."""
        p = np.asarray(positions, dtype=np.float64)
        nx, ny = values.shape
        u = np.clip((p[:, 0] - self.origin[0]) / self.h, 0.0, nx - 1.0)
        v = np.clip((p[:, 1] - self.origin[1]) / self.h, 0.0, ny - 1.0)
        i = np.minimum(u.astype(np.int64), nx - 2)
        j = np.minimum(v.astype(np.int64), ny - 2)
        fu, fv = u - i, v - j
        d = values
        return np.asarray(
            d[i, j] * (1 - fu) * (1 - fv)
            + d[i + 1, j] * fu * (1 - fv)
            + d[i, j + 1] * (1 - fu) * fv
            + d[i + 1, j + 1] * fu * fv,
            dtype=np.float64,
        )
