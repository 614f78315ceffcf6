"""A hand-written go-to-region controller in the ``paper`` scenario (no learning, no verification).

Rolls ``gymnasium.make("skillweave/UnicycleTask-v0")`` from the ``sec5`` initial set with a simple
controller (no learning) that visits ``l3`` and then ``l1``: it plans a shortest path around the
obstacles (inflated by the robot radius and a clearance) on their visibility graph, then follows
the waypoints by turning towards the next one and driving forward, turning in place while the
heading error exceeds 0.5 rad and slowing down below that. Prints a summary (steps, regions
visited, collisions) and writes ``DIR/trajectory.png``. Exit status 0 only if the robot visited
the regions in order without a collision.

Usage: ``python scripts/go_to_region.py --out DIR [--seed 0]``
"""

from __future__ import annotations

import argparse
import heapq
import itertools
import math
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import cast

import gymnasium
import numpy as np
import numpy.typing as npt

import envs
from envs.rendering import save_trajectory_png
from envs.scenarios import resolve_scenario
from envs.unicycle_task import UnicycleTaskEnv
from skillweave._core import Region, Scenario
from skillweave._types import F64

Point = tuple[float, float]

TURN_IN_PLACE = 0.5
"""Heading error (rad) above which the controller turns without driving."""


def wrap(angle: float) -> float:
    """``angle`` wrapped to [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


class WaypointPlanner:
    """Shortest paths among convex obstacles: visibility graph over their inflated corners."""

    def __init__(self, obstacles: Sequence[Region], margin: float) -> None:
        self.obstacles = list(obstacles)
        self.margin = margin
        self.corners: list[Point] = []
        for region in self.obstacles:
            vertices = np.asarray(region.vertices)
            centroid = vertices.mean(axis=0)
            for vx, vy in vertices:  # push each corner out along its bisector-ish direction
                away = np.array([vx, vy]) - centroid
                away /= np.linalg.norm(away)
                corner = np.array([vx, vy]) + 1.5 * margin * away
                self.corners.append((float(corner[0]), float(corner[1])))
        self.corners = [c for c in self.corners if self._free(c)]

    def _free(self, point: Point) -> bool:
        return all(r.signed_distance(*point) > self.margin for r in self.obstacles)

    def _visible(self, a: Point, b: Point) -> bool:
        length = math.dist(a, b)
        samples = max(2, int(length / (0.25 * self.margin)) + 1)
        for t in np.linspace(0.0, 1.0, samples):
            p = (a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]))
            if any(r.signed_distance(*p) <= self.margin for r in self.obstacles):
                return False
        return True

    def plan(self, start: Point, goal: Point) -> list[Point]:
        """Waypoints from ``start`` (excluded) to ``goal`` (included); straight if visible."""
        nodes = [start, goal, *self.corners]
        best = {0: 0.0}
        parent: dict[int, int] = {}
        queue = [(0.0, 0)]
        while queue:
            cost, i = heapq.heappop(queue)
            if i == 1:
                break
            if cost > best.get(i, math.inf):
                continue
            for j in range(1, len(nodes)):
                if j == i:
                    continue
                new = cost + math.dist(nodes[i], nodes[j])
                if new < best.get(j, math.inf) and self._visible(nodes[i], nodes[j]):
                    best[j] = new
                    parent[j] = i
                    heapq.heappush(queue, (new, j))
        if 1 not in parent:
            return [goal]  # no collision-free path found: head straight (the run will say so)
        path = [1]
        while path[-1] != 0:
            path.append(parent[path[-1]])
        return [nodes[k] for k in reversed(path[:-1])]


class GoToRegions:
    """Visits ``sequence`` in order: plan waypoints to each region's centroid, then track them."""

    def __init__(self, scenario: Scenario, sequence: Sequence[str], clearance: float = 0.1) -> None:
        self.scenario = scenario
        self.sequence = list(sequence)
        robot = scenario.robot
        self.u2_max = robot.u2_max * robot.tau
        self.step_length = robot.u1_max * robot.tau
        obstacles = [r for r in scenario.regions if r.kind == "obstacle"]
        self.planner = WaypointPlanner(obstacles, robot.radius + clearance)
        self.index = 0
        self.waypoints: list[Point] = []

    @property
    def done(self) -> bool:
        """Whether every region of the sequence has been visited."""
        return self.index >= len(self.sequence)

    def act(self, state: F64, label: frozenset[str]) -> npt.NDArray[np.float32]:
        """Normalised action for ``state``; advances to the next region once inside this one."""
        while not self.done and self.sequence[self.index] in label:
            self.index += 1
            self.waypoints = []
        if self.done:
            return np.zeros(2, dtype=np.float32)
        x, y, theta = (float(v) for v in state)
        if not self.waypoints:
            goal = self.scenario.region(self.sequence[self.index]).centroid
            self.waypoints = self.planner.plan((x, y), goal)
        while len(self.waypoints) > 1 and math.dist((x, y), self.waypoints[0]) < self.step_length:
            self.waypoints.pop(0)
        wx, wy = self.waypoints[0]
        error = wrap(math.atan2(wy - y, wx - x) - theta)
        turn = float(np.clip(error / self.u2_max, -1.0, 1.0))
        # turn in place while the heading error exceeds TURN_IN_PLACE (driving during a long turn
        # arcs off the planned segment, towards the obstacle whose corner it rounds), then drive
        # slower the larger the error
        speed = max(0.0, math.cos(error)) ** 2 if abs(error) < TURN_IN_PLACE else 0.0
        return np.array([speed, turn], dtype=np.float32)


def find_task(scenario: Scenario, init_set: str) -> str | None:
    """The name of the scenario's task that starts from ``init_set``, if any."""
    names = sorted(name for name, task in scenario.tasks.items() if task.init == init_set)
    return names[0] if names else None


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, required=True, help="output directory")
    parser.add_argument("--seed", type=int, default=0, help="reset seed (0)")
    parser.add_argument("--init-set", default="sec5", help="initial set (sec5)")
    parser.add_argument("--visit", default="l3,l1", help="regions to visit in order (l3,l1)")
    args = parser.parse_args(argv)

    sequence = [name.strip() for name in args.visit.split(",") if name.strip()]
    scenario = resolve_scenario("paper")
    task = find_task(scenario, args.init_set)
    env = gymnasium.make(envs.TASK_ID, scenario=scenario, task=task, init_set=args.init_set)
    _, info = env.reset(seed=args.seed)
    controller = GoToRegions(scenario, sequence)
    states = [info["state"]]
    visits: list[tuple[int, str]] = [(0, name) for name in sorted(info["label"])]
    label: frozenset[str] = info["label"]
    collisions = 0
    steps = 0
    for steps in itertools.count(1):
        action = controller.act(states[-1], label)
        if controller.done:
            steps -= 1
            break
        _, _, terminated, truncated, info = env.step(action)
        states.append(info["state"])
        visits += [(steps, name) for name in sorted(info["label"] - label)]
        label = info["label"]
        collisions += int(info["collided"])
        if terminated or truncated:
            break
    env.close()

    order = [name for _, name in visits]
    firsts = [order.index(name) if name in order else -1 for name in sequence]
    in_order = all(i >= 0 for i in firsts) and firsts == sorted(firsts)
    success = in_order and collisions == 0
    trajectory = np.array(states)
    marks = [
        (float(trajectory[t, 0]), float(trajectory[t, 1]), f"{name} @ {t}")
        for t, name in visits
        if name in sequence
    ]
    title = (
        f"paper scenario, start {args.init_set}, visit {' then '.join(sequence)}: "
        f"{'success' if success else 'FAILED'} in {steps} steps"
    )
    png = save_trajectory_png(
        args.out / "trajectory.png", scenario, trajectory, title=title, marks=marks
    )

    formula = cast(UnicycleTaskEnv, env.unwrapped).formula
    print(f"task           : {task or '(none)'}: {formula or '-'}")
    print(f"start          : {np.array2string(trajectory[0], precision=3)} from {args.init_set}")
    print(f"steps          : {steps}")
    print("regions entered: " + (", ".join(f"{n} (step {t})" for t, n in visits) or "none"))
    print(f"collisions     : {collisions}")
    print(
        f"result         : {'SUCCESS' if success else 'FAILURE'}: visit {' then '.join(sequence)}"
    )
    print(f"wrote          : {png}")
    return 0 if success else 1


if __name__ == "__main__":
    sys.exit(main())
