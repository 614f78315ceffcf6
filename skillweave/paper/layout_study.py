"""Evaluate a candidate layout of the ``paper`` scenario for the M/ε trade-off of Sec. V.

Usage::

    python -m agents.train --scenario CANDIDATE.toml --out SKILLS_DIR ...  # the README recipe
    python -m skillweave.paper.layout_study CANDIDATE.toml SKILLS_DIR [--table1]

Runs the Sec. V task (``sec5``) with the candidate's skills at M = 600,000, ε = 0.03 (must verify)
and at M = 50,000 with ε ∈ {0.1, 0.15, 0.2} (the paper: the first transition verifies, the second
fails because the sets hit obstacles), and prints each outcome with the closest approach of every
leg's sets to the obstacles ℓ4 and ℓ5; with ``--table1`` also the skills' Table 1 success rates.
The study of ``docs/layout-study.md`` was made with it.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Sequence
from pathlib import Path

from agents.evaluate import success_report
from skillweave._core import Scenario, load_skill
from skillweave.paper.reproduce import closest_approach, first_failure
from skillweave.verification import Certificate, verify

SETTINGS = ((600_000, 0.03), (50_000, 0.1), (50_000, 0.15), (50_000, 0.2))
"""(M, ε) pairs of the study: the paper's Sec. V setting, then the small M with growing padding."""


def study(
    scenario: Path,
    skills: Path,
    table1: bool,
    settings: Sequence[tuple[int, float]] = SETTINGS,
) -> list[str]:
    """Markdown lines of the study of one candidate (``settings``: the (M, ε) pairs)."""
    sc = Scenario.load(scenario)
    lines = [f"candidate `{scenario}` (hash {sc.hash[:12]}), skills `{skills}`"]
    for m, eps in settings:
        t0 = time.perf_counter()
        doc = verify(sc, "sec5", samples=m, eps=eps, seed=0, progress=False, skills=skills)
        rt = time.perf_counter() - t0
        horizons = f", H = {doc.horizons}" if isinstance(doc, Certificate) else ""
        lines.append(f"- M = {m:,}, ε = {eps}: {first_failure(doc)}{horizons} ({rt:.1f} s)")
        lines += closest_approach(doc, ("l4", "l5"))
    if table1:
        for goal in ("l1", "l2", "l3"):
            r = success_report(load_skill(skills / f"{goal}.safetensors"), sc, 1200, 200)
            lines.append(
                f"- Table 1 {goal}: success {100 * r.success_rate:.1f}%, "
                f"collisions {100 * r.collision_rate:.1f}%"
            )
    return lines


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenario", type=Path, help="candidate scenario TOML")
    ap.add_argument("skills", type=Path, help="folder with the candidate's l1/l2/l3 skills")
    ap.add_argument("--table1", action="store_true", help="also Table 1 (1,200 test states)")
    args = ap.parse_args(argv)
    print("\n".join(study(args.scenario, args.skills, args.table1)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
