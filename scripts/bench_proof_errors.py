"""Proven mode against the number of error symbols per piece: verdict, largest piece count and
wall time of ``skillweave.verify(..., mode="proven")`` per case (docs/proven.md, "The default
number of error symbols").

    python scripts/bench_proof_errors.py CASE ERRORS PIECES
    python scripts/bench_proof_errors.py sec5-provable 24,32,48,64,96 2000

CASE: sec5-provable, appendix_b-provable, hardware-provable, leg0-paper, sec5-paper, leg0-best;
ERRORS: comma-separated counts;
PIECES: the piece budget per leg.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

from skillweave import Certificate, verify
from skillweave._core import Scenario

ROOT = Path(__file__).resolve().parents[1]
LEG0 = "F l3 & (!(l4 | l5) U l3)"
CASES: dict[str, dict[str, Any]] = {
    "sec5-provable": {"task": "sec5", "skills": str(ROOT / "agents/skills/provable")},
    "appendix_b-provable": {"task": "appendix_b", "skills": str(ROOT / "agents/skills/provable")},
    "hardware-provable": {"task": "hardware", "skills": str(ROOT / "agents/skills/provable")},
    "leg0-paper": {"task": LEG0, "init": "sec5"},
    "sec5-paper": {"task": "sec5"},
    "leg0-best": {"task": LEG0, "init": "sec5", "search": "best"},
}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("case", choices=sorted(CASES))
    ap.add_argument("errors", help="comma-separated error symbol counts")
    ap.add_argument("pieces", type=int, help="piece budget per leg")
    a = ap.parse_args(argv)
    paper = Scenario.builtin("paper")
    kw = dict(CASES[a.case])
    task = kw.pop("task")
    for e in (int(x) for x in a.errors.split(",")):
        t = time.monotonic()
        d = verify(
            paper,
            task,
            mode="proven",
            progress=False,
            proof_max_errors=e,
            proof_max_pieces=a.pieces,
            **kw,
        )
        wall = time.monotonic() - t
        if isinstance(d, Certificate):
            legs = " ".join(f"{leg.skill}:H={leg.horizon}" for leg in d.strategy)
            most = max(s.pieces or 0 for leg in d.strategy for s in leg.steps)
            what = f"proven {legs} | max pieces {most}"
        else:
            what = "diagnosis " + "; ".join(a.verdict.reason or "" for a in d.attempts)[:300]
        print(f"{a.case} errors={e} pieces={a.pieces} -> {what} | {wall:.2f} s", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
