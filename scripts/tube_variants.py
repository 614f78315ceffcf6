"""The law-in-tubes variants of the provable l1 skill measured in docs/proven.md ("The law in the
tubes"): one named variant distilled into one skill file.

    python scripts/tube_variants.py VARIANT OUT [--fallback FILE] [--as-controller] [--seed N]
    python scripts/tube_variants.py T5 /tmp/T5.safetensors

Each variant is :class:`agents.provable.ProvableConfig` with the teacher ``law_in_tubes`` (the
walls-only law in the tubes of the paper tasks' legs into l1 that the variant names, the paper's
ξ1 elsewhere; seed 0, one torch thread) and the overrides of :data:`VARIANTS`; measure the file
with ``python scripts/bench_finetune.py FILE --starts 1200 --tasks sec5,appendix_b,hardware
--alone`` (``--second`` for a second l1 after the set's, as T24-T31: the hardware leg's own).
``--seed N`` refits with another seed (0 by default). ``--fallback FILE`` replaces the variant's
fallback (and, with ``init_from_fallback``, the net's start) by another l1 skill file;
``--as-controller`` writes nothing and measures the variant's teacher itself, and its fallback
alone, as controllers in one NumPy loop (the 1,200 Table-1 starts, noise on, 200 steps).
"""

from __future__ import annotations

import argparse
import json
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from agents.evaluate import TEST_SEED, in_goal, test_states
from agents.provable import ProvableConfig, TubeLeg, teacher_law, train_provable_skill
from agents.teacher import Teacher, TeacherLaw
from agents.unicycle import unicycle_step
from skillweave._core import Scenario

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "agents/skills/paper"
XI1, XI2, XI3 = (str(PAPER / f"l{k}.safetensors") for k in (1, 2, 3))
PAPER_TUBES = (
    TubeLeg("sec5", ((XI3, 7),)),
    TubeLeg("appendix_b", ((XI3, 9), (XI2, 10))),
    TubeLeg("hardware", ((XI2, 15),)),
)
"""The legs into l1 of Sec. V, Appendix B and hardware: their prefixes at the proven horizons."""
BASE = ProvableConfig(
    teacher=Teacher.LAW_IN_TUBES,
    fallback=XI1,
    tube_legs=PAPER_TUBES,
    route_deepz_factor=0.05,
    law_weight=3.0,
    dagger_at=(0.5,),
)
HARDWARE_DENSE = (
    *PAPER_TUBES[:2],
    TubeLeg("hardware", ((XI2, 15),), rollouts=3000, noise=(1.0, 3.0, 5.0)),
)
"""The tubes with the hardware leg's law loops 3,000 per noise scale at 1, 3 and 5 × V (4.5 times
its states, wider in the noise)."""
HARDWARE_WIDE = (*PAPER_TUBES[:2], TubeLeg("hardware", ((XI2, 15),), radii=(0.6, 1.0)))
"""The tubes with the hardware leg's radii 0.6 / 1.0 m (the others at the config's)."""
HARDWARE_MID = (*PAPER_TUBES[:2], TubeLeg("hardware", ((XI2, 15),), radii=(0.5, 0.85)))
"""The tubes with the hardware leg's radii 0.5 / 0.85 m."""
SEC5_DENSE_HARDWARE_WIDE = (
    TubeLeg("sec5", ((XI3, 7),), rollouts=3000),
    *HARDWARE_WIDE[1:],
)
"""``HARDWARE_WIDE`` with the Sec. V leg's law loops 3,000 per noise scale (3 times its states)."""
HARDWARE_WIDE_START = (
    *PAPER_TUBES,
    TubeLeg("hardware", ((XI2, 15),), steps=15, radii=(0.6, 1.0)),
)
"""The tubes of T10 plus the hardware leg a second time with its law loops 15 steps long and radii
0.6 / 1.0 m: wide only where that leg turns and starts, not on the approach it shares with
Sec. V."""
HARDWARE_WIDE_APPROACH = (
    *PAPER_TUBES,
    TubeLeg("hardware", ((XI2, 15),), radii=(0.6, 1.0), skip=15),
)
"""The tubes of T10 plus the hardware leg's law loops from their step 15 on (to 35) with radii
0.6 / 1.0 m: wide only on that leg's approach, the complement of ``HARDWARE_WIDE_START``."""
HARDWARE_WIDE_MIDDLE = (
    *PAPER_TUBES,
    TubeLeg("hardware", ((XI2, 15),), steps=22, radii=(0.6, 1.0), skip=8),
)
"""The tubes of T10 plus the hardware leg's law loops over their steps 8-21 with radii 0.6 /
1.0 m: wide from the speed ramp to before the goal, where the Sec. V leg's approach is."""
HARDWARE_INNER = (*PAPER_TUBES[:2], TubeLeg("hardware", ((XI2, 15),), radii=(0.6, 0.75)))
"""The tubes with the hardware leg's radii 0.6 / 0.75 m (T13's inner radius, a narrow blend)."""
HARDWARE_OUTER = (*PAPER_TUBES[:2], TubeLeg("hardware", ((XI2, 15),), radii=(0.45, 1.0)))
"""The tubes with the hardware leg's radii 0.45 / 1.0 m (T13's outer radius, a wide blend)."""
HARDWARE_OUTER_MID = (*PAPER_TUBES[:2], TubeLeg("hardware", ((XI2, 15),), radii=(0.45, 0.9)))
"""The tubes with the hardware leg's radii 0.45 / 0.9 m (T21's with less of the fallback's
region given up)."""
HARDWARE_ALONE_OUTER = (TubeLeg("hardware", ((XI2, 15),), radii=(0.45, 1.0)),)
"""The hardware leg's tube alone, T21's radii 0.45 / 1.0 m: a second l1 for that leg only (the
first l1 keeps the Sec. V and Appendix B proofs), F2 wherever else Table 1 starts."""
HARDWARE_ALONE_WIDE = (TubeLeg("hardware", ((XI2, 15),), radii=(0.6, 1.0)),)
"""The hardware leg's tube alone, T13's radii 0.6 / 1.0 m."""
APPENDIX_B_HARDWARE_OUTER = HARDWARE_OUTER[1:]
"""T21's tubes without the Sec. V leg's."""
SEC5_HARDWARE_OUTER = (HARDWARE_OUTER[0], HARDWARE_OUTER[2])
"""T21's tubes without the Appendix B leg's."""


def sec5_approach(skip: int) -> tuple[TubeLeg, ...]:
    """T21's tubes with the Sec. V leg's law states from its step ``skip`` on only (from 13:
    west of l4, heading north to l1, the approach it shares with the hardware leg)."""
    return (TubeLeg("sec5", ((XI3, 7),), skip=skip), *HARDWARE_OUTER[1:])


SEC5_NARROW = (TubeLeg("sec5", ((XI3, 7),), radii=(0.35, 0.6)), *PAPER_TUBES[1:])
"""T10's tubes with the Sec. V leg's radii 0.35 / 0.6 m (less of F2's region near l4 given up)."""
FIRST_TWO = PAPER_TUBES[:2]
"""The Sec. V and Appendix B legs' tubes (T10's) without the hardware leg's."""
FROM_XI1 = {"init_from_fallback": True, "learning_rate": 1e-3}
PLAIN = {"goal_band": None, "tube_obstacles": False}
"""The teacher as first measured: the tubes alone, the law's loop not checked for obstacles."""
WIDE = {"tube_inner": 0.4, "tube_outer": 0.7, "saturation_aware": True}

T10: dict[str, Any] = {
    **FROM_XI1,
    **PLAIN,
    **WIDE,
    "law_weight": 1.0,
    "batches": 10000,
    "dagger_at": (0.2, 0.4, 0.6, 0.8, 0.9),
}
"""T10's recipe (T8 with more batches and DAgger rounds), which the later variants change."""

VARIANTS: dict[str, dict[str, Any]] = {
    "T1": {**FROM_XI1, **PLAIN},
    "T3": {**FROM_XI1, **PLAIN, "saturation_aware": True},
    "T4": {**FROM_XI1, **PLAIN, "saturation_aware": True, "law_weight": 10.0},
    "T5": {**FROM_XI1, **PLAIN, **WIDE},
    "T6": {**FROM_XI1, **WIDE},
    "T7": {**FROM_XI1, **WIDE, "batches": 6000, "dagger_at": (0.3, 0.6, 0.85)},
    "T8": {
        **FROM_XI1,
        **PLAIN,
        **WIDE,
        "law_weight": 1.0,
        "batches": 6000,
        "dagger_at": (0.3, 0.6, 0.85),
    },
    "T9": {**FROM_XI1, **WIDE, "tube_obstacles": False},
    "T10": T10,
    "T11": {**T10, "batches": 16000, "dagger_at": (0.2, 0.35, 0.5, 0.65, 0.8, 0.9)},
    "T12": {**T10, "tube_legs": HARDWARE_DENSE},
    "T13": {**T10, "tube_legs": HARDWARE_WIDE},
    "T14": {**T10, "tube_legs": HARDWARE_MID},
    "T15": {**T10, "tube_legs": SEC5_DENSE_HARDWARE_WIDE},
    "T16": {**T10, "tube_legs": HARDWARE_WIDE_START},
    "T17": {**T10, "dagger_legs": ("hardware",)},
    "T18": {**T10, "tube_legs": HARDWARE_WIDE_APPROACH},
    "T19": {**T10, "tube_legs": HARDWARE_WIDE_MIDDLE},
    "T20": {**T10, "tube_legs": HARDWARE_INNER},
    "T21": {**T10, "tube_legs": HARDWARE_OUTER},
    "T22": {**T10, "tube_legs": HARDWARE_OUTER_MID},
    "T23": {**T10, "tube_legs": HARDWARE_OUTER, "dagger_legs": ("hardware",)},
    "T24": {**T10, "tube_legs": HARDWARE_ALONE_OUTER},
    "T25": {**T10, "tube_legs": HARDWARE_ALONE_WIDE},
    "T26": {**T10, "tube_legs": APPENDIX_B_HARDWARE_OUTER},
    "T27": {**T10, "tube_legs": SEC5_HARDWARE_OUTER},
    "T28": {**T10, "tube_legs": sec5_approach(13)},
    "T29": {**T10, "tube_legs": sec5_approach(16)},
    "T30": {**T10, "tube_legs": sec5_approach(14)},
    "T31": {**T10, "tube_legs": sec5_approach(15)},
    "T32": {**T10, "tube_legs": FIRST_TWO},
    "T33": {**T10, "tube_legs": SEC5_NARROW},
}


def closed_loop(scenario: Scenario, law: TeacherLaw, fallback_only: bool) -> dict[str, float]:
    """Success and collision rates of the teacher (or its fallback alone) as a controller from
    the 1,200 Table-1 starts of l1 (noise uniform within the robot's bound, seed 0, 200 steps;
    a run ends at its first collision or arrival)."""
    r = scenario.robot
    u_max = np.array([r.u1_max, r.u2_max])
    x = test_states(scenario, "l1", 1200, TEST_SEED)
    rng = np.random.default_rng(0)
    done = in_goal(scenario, "l1", x)
    hit = np.zeros(len(x), dtype=bool)
    for _ in range(200):
        live = ~done & ~hit
        if not live.any():
            break
        xs = np.ascontiguousarray(x[live])
        if fallback_only:
            assert law.fallback is not None
            u = law.fallback.skill_action(xs, (r.u1_max, r.u2_max))
        else:
            u = law.actions(xs) * u_max
        v = r.noise_bound
        x[live] = unicycle_step(xs, u, rng.uniform(-v, v, (int(live.sum()), 3)), r.tau)
        hit[live] = scenario.in_collision(np.ascontiguousarray(x[live, :2]))
        done |= ~hit & in_goal(scenario, "l1", x)
    return {"success": float(done.mean()), "collisions": float(hit.mean())}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("variant", choices=sorted(VARIANTS))
    ap.add_argument("out", type=Path)
    ap.add_argument("--fallback", type=Path, help="another l1 skill file as the fallback")
    ap.add_argument("--as-controller", action="store_true", help="measure the teacher, no fit")
    ap.add_argument("--seed", type=int, default=0, help="the fit's seed (its states, batches)")
    a = ap.parse_args(argv)
    config = replace(BASE, **VARIANTS[a.variant], seed=a.seed)
    if a.fallback is not None:
        if not a.fallback.is_file():
            ap.error(f"--fallback {a.fallback}: no such file")
        config = replace(config, fallback=str(a.fallback))
    paper = Scenario.builtin("paper")
    if a.as_controller:
        law = teacher_law(paper, "l1", config)
        rates = {
            f"{k}: {m}": v
            for k in ("teacher", "fallback")
            for m, v in closed_loop(paper, law, k == "fallback").items()
        }
        print(json.dumps({"variant": a.variant, "fallback": config.fallback, **rates}))
        return 0
    fit = train_provable_skill(paper, "l1", a.out, config, progress=True)
    print(json.dumps({"variant": a.variant, "out": str(a.out), "fit": fit}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
