"""Smoke test of ``scripts/reproduce_paper.py --quick`` on its slip experiment: the report is
written with the monitor table, the nominal rollouts never fire the monitor, and every slipping
rollout that collides without the monitor was warned before the collision."""

from __future__ import annotations

import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from scripts.reproduce_paper import main  # noqa: E402


def test_quick_slip_experiment_writes_the_report(tmp_path: Path) -> None:
    assert main(["--quick", "--only", "slip", "--out", str(tmp_path)]) == 0
    report = (tmp_path / "report.md").read_text()
    assert (tmp_path / "fig10_slip.png").stat().st_size > 1000
    assert "skillweave" in report and "settings: quick" in report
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
