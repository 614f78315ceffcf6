"""Departures from the certified sets under i.i.d. and worst-case bounded noise: the three paper
tasks (Sec. V ``sec5``, Appendix B ``appendix_b``, the hardware task ``hardware``) verified in
segment, trajectory and step modes (default M = 600,000, ε = 0.03), each certificate validated
with N rollouts (default 20,000) under ``iid``, ``switching`` and ``adversarial`` noise
(``skillweave.validate``), against the certified tube or (``--tubes search``) the search's own,
its legs re-run from their recorded seeds. Prints one Markdown row per task × mode × tube, as soon
as it is measured.

Each noise cell reads ``outside / task violations`` (robots that left a certified set / robots
that violated the task), then the first step a robot was outside and the largest departures
beyond the padded sets: ``d`` in the 3-D set (scaled coordinates; with the default scaling,
metres and radians), ``θ`` outside the set's heading range (rad), ``p`` outside its position
projection (m); ``-`` when none.

Usage: ``python scripts/noise_table.py [--samples 600000] [--rollouts 20000] [--seed 0]
[--tasks sec5 appendix_b hardware] [--modes segment trajectory step] [--tubes certified search]
[--noises iid switching adversarial] [--init NAME] [--save DIR]`` (tasks may also be LTL text,
with ``--init``)
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from pathlib import Path

from skillweave.certificate import Departures, RolloutStats
from skillweave.verification import MODES, Certificate, validate, verify

NOISES = ("iid", "switching", "adversarial")
TUBES = ("certified", "search")


def cell(s: RolloutStats) -> str:
    """``outside / violations`` with the first step and the largest departures."""

    def largest(d: Departures) -> str:
        return f"{d.max_distance:.4f}" if d.robots else "-"

    d = s.set_departures
    first = "" if d.first_step is None else f"t ≥ {d.first_step}, "
    return (
        f"{s.outside_sets} / {s.violations} ({first}d {largest(d)}, "
        f"θ {largest(s.heading_departures)}, p {largest(s.position_departures)})"
    )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=600_000)
    ap.add_argument("--eps", type=float, default=0.03)
    ap.add_argument("--rollouts", type=int, default=20_000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--tasks", nargs="+", default=["sec5", "appendix_b", "hardware"])
    ap.add_argument("--modes", nargs="+", default=["segment", "trajectory", "step"], choices=MODES)
    ap.add_argument("--tubes", nargs="+", default=["certified"], choices=TUBES)
    ap.add_argument("--noises", nargs="+", default=list(NOISES), choices=NOISES)
    ap.add_argument("--init", default=None, help="initial set for tasks given as LTL text")
    ap.add_argument("--save", type=Path, default=None, help="write each certificate into DIR")
    a = ap.parse_args(argv)
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(
        f"# M = {a.samples:,}, ε = {a.eps}, {a.rollouts:,} rollouts per cell, seed {a.seed}; "
        f"{platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, load {load:.2f}"
    )
    noises = a.noises
    print("| task | mode | tube | bound (kind) | " + " | ".join(noises) + " |")
    print("|---|---|---|---|" + "---|" * len(noises))
    for task in a.tasks:
        for mode in a.modes:
            t0 = time.monotonic()
            doc = verify(
                "paper",
                task,
                init=a.init,
                samples=a.samples,
                eps=a.eps,
                mode=mode,
                seed=a.seed,
                progress=False,
            )
            if not isinstance(doc, Certificate):
                why = doc.reasons()[-1] if doc.reasons() else ""
                dashes = " | ".join("-" for _ in noises)
                print(f"| {task} | {mode} | - | not verified | {dashes} |")
                print(f"<!-- {task} {mode}: {why[:300]} -->", flush=True)
                continue
            if a.save is not None:
                doc.save(a.save / f"{task.replace(' ', '_')[:40]}_{mode}.json")
            b = doc.bound
            bound = "none" if b.value is None else f"{b.value:.4f}"
            for tube in a.tubes:
                cells = [
                    cell(validate(doc, rollouts=a.rollouts, seed=a.seed, noise=nz, tube=tube))
                    for nz in noises
                ]
                secs = time.monotonic() - t0
                print(
                    f"| {task} | {mode} | {tube} | {bound} ({b.kind.value}) | "
                    + " | ".join(cells)
                    + " |",
                    flush=True,
                )
                print(f"<!-- {task} {mode} {tube}: {secs:.0f} s -->", flush=True)
                t0 = time.monotonic()
    return 0


if __name__ == "__main__":
    sys.exit(main())
