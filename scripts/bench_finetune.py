"""Measures candidate l1 skills for the provable set (docs/proven.md, "PPO fine-tuning"): Table-1
success and collisions by obstacle, and proven mode on the paper tasks with the candidate as the
set's first l1 (``l1_hardware`` and the paper's l2, l3 as in agents/skills/provable).

    python scripts/bench_finetune.py FILE [FILE ...] [--starts 300] [--tasks sec5] [--pieces 2000]
        [--alone | --second] [--noise-seeds 1,2,3]

Table 1: the first ``--starts`` of the 1,200 test starts (noise on, 200 steps). Proofs:
``skillweave.verify(paper, TASK, mode="proven", skills=DIR, proof_max_pieces=PIECES)``, the other
options the defaults (256 error symbols since 24 Dec 2026; 64 before); DIR is a temporary folder
whose skills.toml lists the candidate first (``--alone``: as the only l1; ``--second``: after the
set's ``l1``, in place of ``l1_hardware``). ``--noise-seeds`` adds Table 1's successes with the
rollouts' noise drawn from those seeds (the same starts).
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from agents.evaluate import TEST_SEED, rollout, test_states
from skillweave import Certificate, load_skill, verify
from skillweave._core import Scenario

ROOT = Path(__file__).resolve().parents[1]
SET = ROOT / "agents/skills/provable"


def skills_dir(candidate: Path, where: Path, alone: bool = False, second: bool = False) -> Path:
    """A folder whose skills.toml lists ``candidate`` first, then the provable set's others
    (``alone``: the candidate as the only l1; ``second``: the set's ``l1``, then the candidate)."""
    rows = [
        ("reach_l1", candidate.resolve(), "l1"),
        ("reach_l1_hardware", SET / "l1_hardware.safetensors", "l1"),
        ("paper_l2", ROOT / "agents/skills/paper/l2.safetensors", "l2"),
        ("paper_l3", ROOT / "agents/skills/paper/l3.safetensors", "l3"),
    ]
    if second:
        rows[:2] = [
            ("reach_l1", SET / "l1.safetensors", "l1"),
            ("candidate", candidate.resolve(), "l1"),
        ]
    elif alone:
        del rows[1]
    head = (SET / "skills.toml").read_text().split("\n[skills.", 1)[0] + "\n\n"
    text = head + "".join(f'[skills.{n}]\npath = "{p}"\ngoal = "{g}"\n\n' for n, p, g in rows)
    (where / "skills.toml").write_text(text)
    return where


def table1(paper: Scenario, path: Path, starts: int, noise_seeds: list[int]) -> str:
    """Success, collisions and collisions by obstacle (or wall) on the first ``starts``; then
    the successes with the noise of each of ``noise_seeds``."""
    skill = load_skill(path, paper.hash)
    x0 = test_states(paper, "l1", 1200, TEST_SEED)[:starts]
    r = rollout(skill, paper, x0, 200)
    others = [int(rollout(skill, paper, x0, 200, seed=s).success.sum()) for s in noise_seeds]
    hit = np.flatnonzero(r.collided & ~r.success)
    xy = r.states[r.collided_at[hit], hit, :2]
    rad = paper.robot.radius
    counts = {}
    left = np.ones(len(hit), dtype=bool)
    for reg in paper.regions:
        if reg.kind != "obstacle":
            continue
        d = reg.signed_distances(np.ascontiguousarray(xy))
        inside = left & (d <= rad + 1e-9)
        counts[reg.name] = int(inside.sum())
        left &= ~inside
    counts["wall"] = int(left.sum())
    by = ", ".join(f"{k} {v}" for k, v in counts.items())
    return (
        f"Table-1 ({starts}): success {100 * r.success.mean():.1f} %, collisions "
        f"{100 * r.collided.mean():.1f} % ({by})"
        + "".join(
            f"; noise seed {s}: {n} of {starts}" for s, n in zip(noise_seeds, others, strict=True)
        )
    )


def proof(paper: Scenario, folder: Path, task: str, pieces: int) -> str:
    t = time.monotonic()
    d = verify(paper, task, mode="proven", progress=False, skills=folder, proof_max_pieces=pieces)
    wall = time.monotonic() - t
    if isinstance(d, Certificate):
        legs = " ".join(f"{leg.skill}:H={leg.horizon}" for leg in d.strategy)
        most = max(s.pieces or 0 for leg in d.strategy for s in leg.steps)
        return f"{task}: proven {legs}, max pieces {most}, {wall:.1f} s"
    # Each skill's last attempt in words (after a first try, the full budget's; a verified leg
    # has no reason of its own).
    last = {d.skills[a.skill].name: a.verdict.describe() for a in d.attempts}
    why = "; ".join(f"{name} {text[:200]}" for name, text in last.items())
    return f"{task}: not proven ({why}), {wall:.1f} s"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("files", nargs="+", type=Path)
    ap.add_argument("--starts", type=int, default=300)
    ap.add_argument("--tasks", default="sec5")
    ap.add_argument("--pieces", type=int, default=2000)
    role = ap.add_mutually_exclusive_group()
    role.add_argument("--alone", action="store_true", help="the candidate as the only l1")
    role.add_argument("--second", action="store_true", help="the candidate after the set's l1")
    ap.add_argument("--noise-seeds", default="", help="e.g. 1,2,3: Table 1 on other noise draws")
    a = ap.parse_args(argv)
    seeds = [int(s) for s in a.noise_seeds.split(",") if s]
    paper = Scenario.builtin("paper")
    for f in a.files:
        print(f"{f}: {table1(paper, f, a.starts, seeds)}", flush=True)
        with tempfile.TemporaryDirectory() as tmp:
            folder = skills_dir(f, Path(tmp), a.alone, a.second)
            for task in filter(None, a.tasks.split(",")):
                print(f"{f}: {proof(paper, folder, task, a.pieces)}", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
