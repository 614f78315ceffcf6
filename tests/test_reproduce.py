"""Smoke test of ``skillweave reproduce --quick`` (about 5 s): every section and figure is
written, the nominal rollouts never fire the monitor, and every slipping rollout that collides
without the monitor was warned before the collision."""

from __future__ import annotations

import re
from pathlib import Path

from skillweave.paper.reproduce import main

ROOT = Path(__file__).resolve().parents[1]


def test_quick_run_writes_the_report(tmp_path: Path) -> None:
    assert main(["--quick", "--out", str(tmp_path)]) == 0
    report = (tmp_path / "report.md").read_text()
    for png in ["fig4_sec5", "fig5_tradeoff", "sweep", "appendix_b", "fig7_hardware", "fig10_slip"]:
        assert (tmp_path / f"{png}.png").stat().st_size > 1000, png
    assert "skillweave" in report and "settings: quick" in report
    headings = [line for line in report.splitlines() if line.startswith("## ")]
    for title in ["Section V", "trade-off", "Sweep", "Appendix B", "Hardware", "Table 1", "wheel"]:
        assert any(title in h for h in headings), title
    # The three paper tasks verify, and their validation rollouts show no violation.
    sections = {
        h: body for h, body in re.findall(r"^## (.+?)\n(.*?)(?=^## |\Z)", report, re.M | re.S)
    }
    for title in [
        "Section V: the task",
        "Appendix B: three-region sequence",
        "Hardware experiment in simulation",
    ]:
        body = sections[title]
        assert "verified: **True**" in body, title
        m = re.search(r"validation: (\d+) rollouts, (\d+) accepted, (\d+) violations", body)
        assert m is not None, title
        assert int(m.group(1)) == int(m.group(2)) > 0 and int(m.group(3)) == 0, title
    assert "0 left a certified set, 0 collided" in sections["Hardware experiment in simulation"]
    # The paper's order at the small M and ε = 0.1: the second transition fails on l4.
    trade = sections["The conservatism trade-off"]
    assert "as in the paper, the first transition verifies and the second fails" in trade
    assert re.search(r"leg 2 \(ξ1\): failed at step \d+: .* in l4", trade), trade
    # The ε escalation: one row per task and ε of the quick settings.
    assert len(re.findall(r"^\| (sec5|hardware|appendix_b) \| 0\.\d+ \| ", report, re.M)) == 6
    # The sweep table has one row per (M, ε) of the quick settings.
    assert len(re.findall(r"^\| \d+ \| 0\.\d+ \|", report, re.M)) == 4
    rows = {
        m.group(1): [int(m.group(i)) for i in range(2, 6)]
        for m in re.finditer(
            r"^\| (nominal|slipping) \| (\d+) \| (\d+) \| (\d+) \| (\d+) \|", report, re.M
        )
    }
    n, fired, collided, warned = rows["nominal"]
    assert n >= 200 and fired == 0
    n, fired, collided, warned = rows["slipping"]
    assert n >= 200 and fired > 0 and warned == collided


def test_layout_study_reads_a_candidate_file(tmp_path: Path) -> None:
    """:mod:`skillweave.paper.layout_study` on the shipped layout (as a candidate file) and
    skills: the Sec. V task verifies and every leg reports its clearance from both obstacles,
    which the certified sets never touch; a larger ε leaves less clearance on the second leg."""
    from skillweave.paper.layout_study import study

    candidate = tmp_path / "candidate.toml"
    candidate.write_text((ROOT / "rust_core" / "scenarios" / "paper.toml").read_text())
    lines = study(
        candidate, ROOT / "agents" / "skills" / "paper", False, [(5000, 0.03), (5000, 0.1)]
    )
    assert lines[0].startswith(f"candidate `{candidate}`")
    outcomes = [line for line in lines if line.startswith("- M = ")]
    assert len(outcomes) == 2 and all("verified (" in line for line in outcomes)
    gaps = [
        {k: float(v) for k, v in re.findall(r"(l[45]) (-?[\d.]+) m", line)}
        for line in lines
        if line.startswith("  - leg 2")
    ]
    assert len(gaps) == 2 and all(g.keys() == {"l4", "l5"} for g in gaps)
    assert all(v > 0 for g in gaps for v in g.values())
    assert gaps[1]["l4"] < gaps[0]["l4"]


def test_tradeoff_paper_order_fails_on_the_second_transition() -> None:
    """The M/ε trade-off of Sec. V with the shipped skills, in the paper's order (ξ3 into ℓ3, then
    ξ1 into ℓ1): at M = 50,000 the padding ε = 0.1 lets the first transition verify and makes the
    second fail because its sets meet ℓ4, both through the composer (the task with the order made
    part of it) and leg by leg; at M = 600,000 with ε = 0.03 both transitions verify."""
    from skillweave.paper.reproduce import PAPER_ORDER, paper_order_chain
    from skillweave.verification import Certificate, Diagnosis, as_scenario, verify

    sc = as_scenario("paper")
    doc = verify(sc, PAPER_ORDER, init="sec5", samples=50_000, eps=0.1, progress=False)
    assert isinstance(doc, Diagnosis)
    outcomes = [(d.skill, d.verdict) for d in doc.attempts]
    names = [s.name for s in doc.skills]
    assert [names[k] for k, _ in outcomes] == ["l3", "l1"], outcomes
    assert outcomes[0][1].kind.value == "verified"
    assert outcomes[1][1].kind.value == "failed" and outcomes[1][1].regions == ("l4",)
    chain = paper_order_chain(sc, 50_000, 0.1, 0)
    assert [r.verified for r in chain] == [True, False]
    assert chain[1].verdict["kind"] == "failed" and "l4" in chain[1].verdict["regions"]
    assert min(s.clearances["l4"] for s in chain[1].steps[1:]) <= 0.0
    ok = verify(sc, PAPER_ORDER, init="sec5", samples=600_000, eps=0.03, progress=False)
    assert isinstance(ok, Certificate) and ok.skill_names == ["l3", "l1"]


def test_reproduction_figures_have_legends_axis_labels_and_titles() -> None:
    """The figures of ``skillweave reproduce`` as matplotlib objects: every axis labelled with
    its unit, a title, and a legend naming X0, each leg (what it is) and the trajectories."""
    import matplotlib.pyplot as plt
    import numpy as np

    from skillweave.paper.reproduce import (
        chain_scene,
        paper_order_chain,
        scene_figure,
        sweep_figure,
    )
    from skillweave.verification import Certificate, verify
    from skillweave.world import as_scenario

    sc = as_scenario("paper")
    doc = verify(sc, "sec5", samples=2000, progress=False)
    assert isinstance(doc, Certificate)
    rollouts = [np.array([[3.25, 3.25, 4.25], [3.0, 3.0, 4.25]])] * 2
    fig = scene_figure(sc, doc, "sec5", rollouts, title="Sec. V task", what="rollouts")
    (ax,) = fig.axes
    assert ax.get_xlabel() == "position x₁ (m)" and ax.get_ylabel() == "position x₂ (m)"
    assert ax.get_title() == "Sec. V task"
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels == [
        "X0 (initial set sec5)",
        "leg 1: l3, edge q0→q2 (certified sets, projected)",
        "leg 2: l1, edge q2→q3 (certified sets, projected)",
        "2 rollouts",
    ]
    plt.close(fig)
    chain = paper_order_chain(sc, 2000, 0.1, 0)
    fig = chain_scene(sc, chain, "the paper's order", ["ξ3", "ξ1"])
    (ax,) = fig.axes
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels[0] == "X0 (initial set sec5)" and labels[1].startswith("leg 1: ξ3 (")
    assert ax.get_xlabel().endswith("(m)") and ax.get_title() == "the paper's order"
    plt.close(fig)
    grid = {(m, e): (m > 1000, m / 1000) for m in (1000, 5000) for e in (0.03, 0.1)}
    fig = sweep_figure(grid, (1000, 5000), (0.03, 0.1))
    (ax,) = fig.axes
    assert ax.get_xlabel().startswith("M, samples per set") and ax.get_ylabel().endswith("(s)")
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels == ["padding ε = 0.03 m", "padding ε = 0.1 m", "verified"]
    assert ax.get_title()
    plt.close(fig)
