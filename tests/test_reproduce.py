"""Smoke test of ``scripts/reproduce_paper.py --quick`` (about 20 s): every section and figure is
written, the nominal rollouts never fire the monitor, and every slipping rollout that collides
without the monitor was warned before the collision."""

from __future__ import annotations

import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from scripts.reproduce_paper import main  # noqa: E402


def test_quick_run_writes_the_report(tmp_path: Path) -> None:
    assert main(["--quick", "--out", str(tmp_path)]) == 0
    report = (tmp_path / "report.md").read_text()
    for png in ["fig4_sec5", "fig5_tradeoff", "sweep", "appendix_b", "fig10_slip"]:
        assert (tmp_path / f"{png}.png").stat().st_size > 1000, png
    assert "skillweave" in report and "settings: quick" in report
    headings = [line for line in report.splitlines() if line.startswith("## ")]
    for title in ["Section V", "trade-off", "Sweep", "Appendix B", "Hardware", "Table 1", "wheel"]:
        assert any(title in h for h in headings), title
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
