"""The figures ``skillweave verify --out`` writes (issue 17, item 7), tested on the matplotlib
objects: every leg figure has a legend naming the region roles, X0 and the set statuses, axis
labels with units, X0 drawn (the dashed box of the task's initial set), and a title saying what
the leg is (a prefix leg, a self-loop, titled differently from an edge leg); the failing leg's
figure of a diagnosis the same; the DFA drawing highlights the certified path. Small M."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.patches import Rectangle

from skillweave import Certificate, ComposeSkill, Diagnosis, verify
from skillweave._core import Scenario
from skillweave.certificate import MoveKind
from skillweave.plots import failure_figure, highlighted_dot, transition_figure, write_all

CORRIDOR = Path(__file__).resolve().parents[1] / "rust_core" / "scenarios" / "corridor.toml"
FAST = {"num_samples": 1500, "epsilon": 0.03, "horizon": 30, "progress": False}


@pytest.fixture(scope="module")
def corridor() -> Scenario:
    return Scenario.load(CORRIDOR)


@pytest.fixture(scope="module")
def detour(corridor: Scenario) -> Certificate:
    """A certificate with a self-loop prefix leg before its edge legs (the complete search)."""
    goto = [ComposeSkill.go_to(corridor, r) for r in ("a", "b")]
    doc = verify(corridor, "detour", search="complete", skills=goto, **FAST)
    assert isinstance(doc, Certificate), doc.summary()
    kinds = {leg.move.kind for leg in doc.strategy}
    assert MoveKind.PREFIX in kinds and MoveKind.EDGE in kinds
    return doc


def x0_box(ax: plt.Axes) -> Rectangle:
    (box,) = [p for p in ax.patches if p.get_gid() == "X0"]
    assert isinstance(box, Rectangle)
    return box


def check_axes(ax: plt.Axes, *entries: str) -> list[str]:
    """Axis labels with units, a legend holding ``entries``; returns the legend's texts."""
    assert "[m]" in ax.get_xlabel() and "[m]" in ax.get_ylabel()
    legend = ax.get_legend()
    assert legend is not None
    texts = [t.get_text() for t in legend.get_texts()]
    for e in entries:
        assert any(e in t for t in texts), (e, texts)
    return texts


def test_every_leg_figure_has_legend_x0_units_and_a_title_saying_what_the_leg_is(
    detour: Certificate, corridor: Scenario
) -> None:
    titles = {}
    for k, leg in enumerate(detour.strategy):
        if leg.skill is None:
            continue
        fig = transition_figure(detour, corridor, k, trajectories=[np.zeros((60, 3))])
        (ax,) = fig.axes
        check_axes(ax, "X0 (initial set)", "R̄_t", "rollouts", "region")
        box = x0_box(ax)
        assert np.allclose(box.get_xy(), detour.task.init_lower[:2])
        assert box.get_width() == pytest.approx(
            detour.task.init_upper[0] - detour.task.init_lower[0]
        )
        titles[leg.move.kind] = ax.get_title()
        plt.close(fig)
    prefix, edge = titles[MoveKind.PREFIX], titles[MoveKind.EDGE]
    assert "prefix: stay in q" in prefix and "steps" in prefix and "edge" not in prefix
    assert "edge q" in edge and "->" in edge and "prefix" not in edge


def test_the_failing_leg_figure_has_legend_x0_and_units(corridor: Scenario) -> None:
    goto = [ComposeSkill.go_to(corridor, r) for r in ("a", "b")]
    diag = verify(corridor, "detour", search="paper", skills=goto, **FAST)
    assert isinstance(diag, Diagnosis) and diag.failed_leg is not None
    fig, patches = failure_figure(diag, corridor)
    (ax,) = fig.axes
    check_axes(ax, "X0 (initial set)", "R̄_t", "region to avoid")
    assert ax.get_title().startswith("failed leg (")
    if diag.attempts[diag.failed_leg.attempt].node == 0:
        x0_box(ax)
    assert patches
    plt.close(fig)


def test_the_dfa_drawing_highlights_the_certified_path(
    detour: Certificate, corridor: Scenario, tmp_path: Path
) -> None:
    dot = highlighted_dot(detour)
    red = [line for line in dot.splitlines() if "->" in line and "penwidth" in line]
    taken = {(leg.from_state, leg.to_state) for leg in detour.strategy}
    assert {(int(a[1:]), int(b[1:])) for a, _, b, *_ in (r.split() for r in red)} == taken
    assert "certified path in red" in dot
    files = write_all(detour, corridor, tmp_path)
    svg = next(f for f in files if f.name.startswith("dfa"))
    if svg.suffix == ".svg":  # Graphviz present: the drawing carries the highlight
        assert "#d62728" in svg.read_text()
    assert {f.name for f in files} >= {"report.md"}
