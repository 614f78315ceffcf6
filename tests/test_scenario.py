"""Scenario loading through Python: malformed TOML is rejected naming the field, and the built-in
``paper`` scenario holds the paper's three experiments and survives a TOML round trip."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from skillweave._core import Scenario, ScenarioError

VALID = """\
name = "tiny"
description = "two regions"

[workspace]
xmin = 0.0
xmax = 5.0
ymin = 0.0
ymax = 4.0

[robot]
radius = 0.1

[[regions]]
name = "goal"
kind = "target"
rect = [1.0, 2.0, 1.0, 2.0]

[[regions]]
name = "wall"
kind = "obstacle"
polygon = [[3.0, 1.0], [4.0, 1.0], [3.5, 2.0]]

[initial_sets.start]
lower = [0.2, 0.2, 0.0]
upper = [0.5, 0.5, 0.1]

[tasks.reach]
formula = "F goal"
init = "start"
"""


def variant(old: str, new: str) -> str:
    assert old in VALID, old
    return VALID.replace(old, new, 1)


def test_the_base_document_is_valid() -> None:
    scenario = Scenario.from_toml(VALID, "base.toml")
    assert scenario.name == "tiny"
    assert scenario.region_names == ["goal", "wall"]
    assert scenario.bounds == (0.0, 5.0, 0.0, 4.0)
    assert scenario.robot.radius == 0.1
    assert scenario.tasks["reach"].init == "start"


MALFORMED = {
    "inverted box": (
        variant("upper = [0.5, 0.5, 0.1]", "upper = [0.5, 0.1, 0.1]"),
        "initial_sets.start",
    ),
    "empty box component count": (
        variant("lower = [0.2, 0.2, 0.0]", "lower = [0.2, 0.2]"),
        "initial_sets.start.lower",
    ),
    "non-convex polygon": (
        variant(
            "polygon = [[3.0, 1.0], [4.0, 1.0], [3.5, 2.0]]",
            "polygon = [[3.0, 1.0], [4.0, 1.0], [3.5, 1.2], [4.0, 2.0], [3.0, 2.0]]",
        ),
        "regions[1].polygon",
    ),
    "self-intersecting polygon": (
        variant(
            "polygon = [[3.0, 1.0], [4.0, 1.0], [3.5, 2.0]]",
            "polygon = [[3.0, 1.0], [4.0, 2.0], [4.0, 1.0], [3.0, 2.0]]",
        ),
        "regions[1].polygon",
    ),
    "region outside the workspace": (
        variant("rect = [1.0, 2.0, 1.0, 2.0]", "rect = [4.5, 5.5, 1.0, 2.0]"),
        "regions[0].rect",
    ),
    "unknown field": (variant("radius = 0.1", "radius = 0.1\ncolour = 'red'"), "robot.colour"),
    "unknown top-level field": ("obstacles = 3\n" + VALID, "obstacles"),
    "negative radius": (variant("radius = 0.1", "radius = -0.1"), "robot.radius"),
    "negative input bound": (
        variant("radius = 0.1", "radius = 0.1\nu1_max = -0.2"),
        "robot.u1_max",
    ),
    "duplicate region names": (variant('name = "wall"', 'name = "goal"'), "regions[1].name"),
    "wrong type": (variant("xmax = 5.0", 'xmax = "five"'), "workspace.xmax"),
    "missing field": (variant("ymax = 4.0\n", ""), "workspace.ymax"),
    "inverted workspace": (variant("xmax = 5.0", "xmax = -5.0"), "workspace"),
    "rect with three numbers": (
        variant("rect = [1.0, 2.0, 1.0, 2.0]", "rect = [1.0, 2.0, 1.0]"),
        "regions[0].rect",
    ),
    "unknown kind": (variant('kind = "target"', 'kind = "lava"'), "regions[0].kind"),
    "task with an unknown initial set": (variant('init = "start"', 'init = "nowhere"'), "init"),
}


@pytest.mark.parametrize("case", sorted(MALFORMED))
def test_malformed_scenarios_name_the_field(case: str) -> None:
    text, field = MALFORMED[case]
    with pytest.raises(ScenarioError) as raised:
        Scenario.from_toml(text, "bad.toml")
    message = str(raised.value)
    assert field in message, f"{case}: {message!r} does not name {field!r}"
    assert "bad.toml" in message, f"{case}: {message!r} does not name the file"


def test_syntax_errors_give_the_line() -> None:
    text = variant("xmax = 5.0", "xmax = = 5.0")
    line = text.splitlines().index("xmax = = 5.0") + 1
    with pytest.raises(ScenarioError, match=rf"bad\.toml:{line}:"):
        Scenario.from_toml(text, "bad.toml")


def test_load_names_the_file(tmp_path: Path) -> None:
    path = tmp_path / "negative.toml"
    path.write_text(variant("radius = 0.1", "radius = -0.1"))
    with pytest.raises(ScenarioError, match="negative.toml"):
        Scenario.load(path)
    with pytest.raises(ScenarioError, match="missing.toml"):
        Scenario.load(tmp_path / "missing.toml")


# ---------------------------------------------------------------------------------------------
# the built-in paper scenario

PAPER_BOXES = {
    # (x1, x2, theta) lower and upper corners from the paper: Sec. V, App. B, hardware
    "sec5": ([3.2, 3.2, 4.24], [3.3, 3.3, 4.26]),
    "appb": ([3.7, 3.5, 4.02], [3.8, 3.6, 4.04]),
    "hardware": ([2.95, 2.95, 3.92], [3.05, 3.05, 3.94]),
}


@pytest.fixture(scope="module")
def paper() -> Scenario:
    assert "paper" in Scenario.builtin_names()
    return Scenario.builtin("paper")


def test_paper_has_the_three_initial_sets_and_tasks(paper: Scenario) -> None:
    boxes = {
        name: (box.lower.tolist(), box.upper.tolist()) for name, box in paper.initial_sets.items()
    }
    assert len(boxes) == 3 and len(paper.tasks) == 3
    assert sorted(boxes.values()) == sorted(PAPER_BOXES.values())
    for task in paper.tasks.values():
        assert task.init in paper.initial_sets
        assert task.formula.strip()
        for region in ("l1", "l3") if task.init == "sec5" else ():
            assert region in task.formula
    regions = set(paper.region_names)
    assert {"l1", "l3", "l4", "l5", "l6"} <= regions
    assert paper.region("l1").kind == "target" and paper.region("l4").kind == "obstacle"
    assert paper.robot.u1_max == 0.22 and paper.robot.u2_max == 0.15


def test_paper_initial_sets_are_free_and_l3_lies_ahead(paper: Scenario) -> None:
    box = next(b for b in paper.initial_sets.values() if b.lower.tolist() == PAPER_BOXES["sec5"][0])
    corners = np.array(
        [[x, y] for x in (box.lower[0], box.upper[0]) for y in (box.lower[1], box.upper[1])]
    )
    assert not paper.in_collision(corners).any()
    # l3 lies a few steps ahead along the Section V heading (the design rule)
    x, y = box.lower[:2] + 0.5 * (box.upper[:2] - box.lower[:2])
    theta = 0.5 * (box.lower[2] + box.upper[2])
    cx, cy = paper.region("l3").centroid
    distance = math.hypot(cx - x, cy - y)
    bearing = math.atan2(cy - y, cx - x)
    assert abs((bearing - theta + math.pi) % (2 * math.pi) - math.pi) < math.pi / 4
    assert distance / paper.robot.u1_max < 25


def test_round_trip_keeps_the_hash(paper: Scenario) -> None:
    again = Scenario.from_toml(paper.to_toml(), "roundtrip.toml")
    assert again.hash == paper.hash
    assert again.region_names == paper.region_names
    assert again.to_toml() == paper.to_toml()
    tiny = Scenario.from_toml(VALID, "a.toml")
    assert Scenario.from_toml(tiny.to_toml(), "b.toml").hash == tiny.hash
    assert tiny.hash != paper.hash
    moved = Scenario.from_toml(variant("radius = 0.1", "radius = 0.12"), "c.toml")
    assert moved.hash != tiny.hash
