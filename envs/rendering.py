"""Matplotlib drawings of a scenario: workspace, named regions, robot pose and trajectory.

Owns every picture the envs and scripts produce. Regions are filled by kind (targets green,
obstacles red, others grey) and labelled with their names; the robot is a disc of the robot radius
(at least :data:`MIN_DISC_FRACTION` of the workspace width, so a point robot stays visible) with a
heading arrow; the trajectory is a line through the visited positions.

:class:`ScenarioRenderer` serves the envs' ``render()``: ``"rgb_array"`` draws off-screen with the
Agg canvas (no pyplot, no global state) and returns an (H, W, 3) uint8 array; ``"human"`` draws into
a pyplot window and refreshes it with ``plt.pause``. :func:`save_trajectory_png` writes a PNG for
scripts.
"""

from __future__ import annotations

from collections.abc import Sequence
from os import PathLike
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from skillweave._core import Scenario

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

# matplotlib is imported where a picture is made, so that importing the envs (e.g. in training
# workers that never render) does not pay for it.

KIND_COLOURS: dict[str | None, str] = {"target": "#2ca02c", "obstacle": "#d62728", None: "#8c8c8c"}
"""Fill colour of a region by its kind (any unknown kind is drawn like ``None``)."""

REGION_ALPHA = 0.55
"""Opacity of region fills (the background is white)."""

ROBOT_COLOUR = "#1f3fbf"
"""Fill of the robot disc."""

TRAJECTORY_COLOUR = "#ff7f0e"
"""Colour of the trajectory line."""

MIN_DISC_FRACTION = 0.02
"""Smallest drawn robot radius, as a fraction of the workspace width."""

RENDER_MODES: tuple[str, ...] = ("human", "rgb_array")
"""The render modes every env of this package supports."""


def region_colour(kind: str | None) -> str:
    """Fill colour of a region of the given kind."""
    return KIND_COLOURS.get(kind, KIND_COLOURS[None])


def drawn_radius(scenario: Scenario) -> float:
    """Radius of the drawn robot disc: the robot radius, or a visible minimum."""
    xmin, xmax, _, _ = scenario.bounds
    return max(scenario.robot.radius, MIN_DISC_FRACTION * (xmax - xmin))


def draw_scene(ax: Axes, scenario: Scenario, *, label_regions: bool = True) -> None:
    """Draws the static part of a picture: workspace border and regions (filled, named)."""
    from matplotlib.patches import Polygon, Rectangle

    xmin, xmax, ymin, ymax = scenario.bounds
    ax.add_patch(
        Rectangle((xmin, ymin), xmax - xmin, ymax - ymin, fill=False, edgecolor="black", lw=1.5)
    )
    for region in scenario.regions:
        colour = region_colour(region.kind)
        ax.add_patch(
            Polygon(
                np.asarray(region.vertices),
                closed=True,
                facecolor=colour,
                edgecolor=colour,
                alpha=REGION_ALPHA,
                lw=1.0,
            )
        )
        if label_regions:
            cx, cy = region.centroid
            ax.text(cx, cy, region.name, ha="center", va="center", fontsize=8, color="black")
    pad = 0.02 * max(xmax - xmin, ymax - ymin)
    ax.set_xlim(xmin - pad, xmax + pad)
    ax.set_ylim(ymin - pad, ymax + pad)
    ax.set_aspect("equal")


class RobotArtist:
    """The moving part of a picture: trajectory line, robot disc and heading arrow."""

    def __init__(self, ax: Axes, radius: float) -> None:
        from matplotlib.patches import Circle, FancyArrowPatch

        self.radius = radius
        (self.line,) = ax.plot([], [], color=TRAJECTORY_COLOUR, lw=1.5, zorder=3)
        self.disc = Circle((0.0, 0.0), radius, facecolor=ROBOT_COLOUR, edgecolor="black", zorder=4)
        self.arrow = FancyArrowPatch(
            (0.0, 0.0), (radius, 0.0), arrowstyle="-|>", mutation_scale=10, color="black", zorder=5
        )
        ax.add_patch(self.disc)
        ax.add_patch(self.arrow)
        self.set(None)

    def set(self, trajectory: npt.ArrayLike | None) -> None:
        """Shows a (T, 3) trajectory and the robot at its last state (hidden if empty)."""
        traj = np.empty((0, 3)) if trajectory is None else np.asarray(trajectory, dtype=float)
        traj = traj.reshape(-1, 3)
        self.line.set_data(traj[:, 0], traj[:, 1])
        visible = len(traj) > 0
        self.disc.set_visible(visible)
        self.arrow.set_visible(visible)
        if visible:
            x, y, theta = traj[-1]
            self.disc.center = (x, y)
            tip = 2.5 * self.radius
            self.arrow.set_positions((x, y), (x + tip * np.cos(theta), y + tip * np.sin(theta)))


class ScenarioRenderer:
    """Renders a scenario with one robot, for ``Env.render`` in ``rgb_array`` or ``human`` mode."""

    def __init__(
        self,
        scenario: Scenario,
        render_mode: str,
        *,
        size: tuple[int, int] = (480, 480),
        dpi: int = 100,
        fps: float = 10.0,
        title: str | None = None,
    ) -> None:
        if render_mode not in RENDER_MODES:
            raise ValueError(f"render_mode must be one of {RENDER_MODES}, got {render_mode!r}")
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        self.render_mode = render_mode
        self.fps = fps
        figsize = (size[0] / dpi, size[1] / dpi)
        if render_mode == "human":
            import matplotlib.pyplot as plt

            self.figure: Figure = plt.figure(figsize=figsize, dpi=dpi)
        else:
            self.figure = Figure(figsize=figsize, dpi=dpi)
            FigureCanvasAgg(self.figure)
        top = 0.94 if title else 0.98  # room for the title above the workspace
        self.ax = self.figure.add_axes((0.01, 0.01, 0.98, top))
        self.ax.set_axis_off()
        draw_scene(self.ax, scenario)
        if title:
            self.figure.text(0.5, 0.99, title, ha="center", va="top", fontsize=9)
        self.robot = RobotArtist(self.ax, drawn_radius(scenario))

    def world_to_pixel(self, x: float, y: float) -> tuple[int, int]:
        """(row, column) of the ``rgb_array`` pixel showing the workspace point (x, y)."""
        self.figure.canvas.draw()
        dx, dy = self.ax.transData.transform((x, y))
        height = int(round(self.figure.bbox.height))
        return int(height - dy), int(dx)

    def render(self, trajectory: npt.ArrayLike | None) -> npt.NDArray[np.uint8] | None:
        """Draws a (T, 3) trajectory; returns the frame (``rgb_array``) or shows it (``human``)."""
        self.robot.set(trajectory)
        canvas = self.figure.canvas
        canvas.draw()
        if self.render_mode == "rgb_array":
            rgba = np.asarray(canvas.buffer_rgba(), dtype=np.uint8)  # type: ignore[attr-defined]
            frame: npt.NDArray[np.uint8] = rgba[..., :3].copy()
            return frame
        self._show()
        return None

    def _show(self) -> None:
        import matplotlib.pyplot as plt

        if _interactive_backend():
            plt.pause(1.0 / self.fps)
        else:  # headless: keep the figure up to date without the non-interactive-backend warning
            self.figure.canvas.flush_events()

    def close(self) -> None:
        """Releases the figure (closes the window in ``human`` mode)."""
        if self.render_mode == "human":
            import matplotlib.pyplot as plt

            plt.close(self.figure)


def _interactive_backend() -> bool:
    import matplotlib

    backend = str(matplotlib.get_backend()).lower()
    try:
        from matplotlib.backends import (  # type: ignore[attr-defined]
            BackendFilter,
            backend_registry,
        )

        non_interactive = backend_registry.list_builtin(  # type: ignore[no-untyped-call]
            BackendFilter.NON_INTERACTIVE
        )
    except ImportError:  # matplotlib < 3.9
        non_interactive = ["agg", "cairo", "pdf", "pgf", "ps", "svg", "template"]
    return backend not in non_interactive


def save_trajectory_png(
    path: str | PathLike[str],
    scenario: Scenario,
    trajectory: npt.ArrayLike,
    *,
    title: str | None = None,
    size: tuple[int, int] = (800, 800),
    dpi: int = 100,
    marks: Sequence[tuple[float, float, str]] = (),
) -> Path:
    """Writes a PNG of ``trajectory`` (T, 3) in ``scenario`` to ``path``; returns the path.

    ``marks`` are extra labelled points (x, y, text), e.g. where a region was first entered. The
    picture has axes in workspace units and an optional title.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D

    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    figure = Figure(figsize=(size[0] / dpi, size[1] / dpi), dpi=dpi)
    FigureCanvasAgg(figure)
    ax = figure.add_subplot()
    draw_scene(ax, scenario)
    traj = np.asarray(trajectory, dtype=float).reshape(-1, 3)
    RobotArtist(ax, drawn_radius(scenario)).set(traj)
    if len(traj):
        ax.plot(traj[0, 0], traj[0, 1], "o", color="black", ms=4, zorder=6, label="start")
    for x, y, text in marks:
        ax.plot(x, y, "x", color="black", ms=6, zorder=6)
        ax.annotate(text, (x, y), textcoords="offset points", xytext=(4, 4), fontsize=8)
    handles: list[Any] = [
        Line2D([], [], color=TRAJECTORY_COLOUR, lw=1.5, label="trajectory"),
        Line2D([], [], marker="o", ls="", color=ROBOT_COLOUR, label="robot (final pose)"),
    ]
    ax.legend(handles=handles, loc="upper right", fontsize=8)
    ax.set_xlabel("x1 [m]")
    ax.set_ylabel("x2 [m]")
    if title:
        ax.set_title(title, fontsize=10)
    figure.savefig(out, bbox_inches="tight")
    return out
