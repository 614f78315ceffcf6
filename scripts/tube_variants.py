"""The law-in-tubes variants of the provable l1 skill measured in docs/proven.md ("The law in the
tubes"): one named variant distilled into one skill file.

    python scripts/tube_variants.py VARIANT OUT
    python scripts/tube_variants.py T5 /tmp/T5.safetensors

Each variant is :class:`agents.provable.ProvableConfig` with the teacher ``law_in_tubes`` (the
walls-only law in the tubes of the three paper tasks' legs into l1, the paper's ξ1 elsewhere;
seed 0, one torch thread) and the overrides of :data:`VARIANTS`; measure the file with
``python scripts/bench_finetune.py FILE --starts 1200 --tasks sec5,appendix_b,hardware --alone``.
"""

from __future__ import annotations

import argparse
import json
from dataclasses import replace
from pathlib import Path
from typing import Any

from agents.provable import ProvableConfig, TubeLeg, train_provable_skill
from agents.teacher import Teacher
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
FROM_XI1 = {"init_from_fallback": True, "learning_rate": 1e-3}
PLAIN = {"goal_band": None, "tube_obstacles": False}
"""The teacher as first measured: the tubes alone, the law's loop not checked for obstacles."""
WIDE = {"tube_inner": 0.4, "tube_outer": 0.7, "saturation_aware": True}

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
    "T10": {
        **FROM_XI1,
        **PLAIN,
        **WIDE,
        "law_weight": 1.0,
        "batches": 10000,
        "dagger_at": (0.2, 0.4, 0.6, 0.8, 0.9),
    },
}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("variant", choices=sorted(VARIANTS))
    ap.add_argument("out", type=Path)
    a = ap.parse_args(argv)
    config = replace(BASE, **VARIANTS[a.variant])
    fit = train_provable_skill(Scenario.builtin("paper"), "l1", a.out, config, progress=True)
    print(json.dumps({"variant": a.variant, "out": str(a.out), "fit": fit}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
