"""The PPO fine-tuning variants of the provable l1 skill measured in docs/proven.md ("PPO
fine-tuning of the provable l1"): one named variant trained into one skill file.

    python scripts/finetune_variants.py VARIANT OUT [--eval-states 300]
    python scripts/finetune_variants.py P4 /tmp/P4.safetensors

Each variant is :class:`agents.provable_finetune.FinetuneConfig` (seed 0, one torch thread) with the
overrides of :data:`VARIANTS`, started from the shipped provable l1 (``E``) or the paper's ξ1;
measure the file with ``scripts/bench_finetune.py`` and ``scripts/bench_proven.py --skills-l1``.
"""

from __future__ import annotations

import argparse
import json
from dataclasses import replace
from pathlib import Path
from typing import Any

from agents.provable_finetune import AnchorLeg, FinetuneConfig, finetune_provable_skill
from skillweave._core import Scenario

ROOT = Path(__file__).resolve().parents[1]
E = str(ROOT / "agents/skills/provable/l1.safetensors")
XI1 = str(ROOT / "agents/skills/paper/l1.safetensors")
SEC5_LEG = (AnchorLeg("sec5", str(ROOT / "agents/skills/paper/l3.safetensors"), 7),)
STRONG = {"learning_rate": 3e-4, "log_std_init": -1.0, "steps": 1_500_000}
RL_ONLY = {"deepz_weight": 0.0, "rollout_deepz": 0.0, "anchor_weight": 0.0, "reg_steps": 0}
"""No regulariser and no anchor: PPO for Table-1 success alone (a fallback for the law in the
tubes, docs/proven.md "A better fallback")."""

VARIANTS: dict[str, tuple[str, str | None, dict[str, Any]]] = {
    # name: (start file, anchor_from, FinetuneConfig overrides)
    "P1": (E, None, {}),
    "P2": (E, None, STRONG),
    "P3": (E, None, {**STRONG, "rollout_deepz": 0.0, "anchor_weight": 10.0}),
    "P4": (
        E,
        None,
        {
            **STRONG,
            "rollout_deepz": 0.0,
            "anchor_weight": 10.0,
            "anchor_legs": SEC5_LEG,
            "leg_weight": 8.0,
        },
    ),
    "P5": (
        E,
        None,
        {
            **STRONG,
            "deepz_weight": 1.0,
            "anchor_weight": 10.0,
            "anchor_legs": SEC5_LEG,
            "leg_weight": 8.0,
        },
    ),
    "Q1": (
        XI1,
        E,
        {"learning_rate": 1e-4, "log_std_init": -1.5, "rollout_deepz": 0.3, "anchor_weight": 10.0},
    ),
    "Q3": (
        XI1,
        None,
        {"rollout_deepz": 0.0, "deepz_weight": 1.0, "anchor_legs": SEC5_LEG, "leg_weight": 8.0},
    ),
    "Q5": (
        XI1,
        E,
        {
            "rollout_deepz": 0.0,
            "deepz_weight": 1.0,
            "anchor_weight": 10.0,
            "anchor_legs": SEC5_LEG,
            "anchor_others": False,
        },
    ),
    "F1": (XI1, None, RL_ONLY),
    "F2": (XI1, None, {**RL_ONLY, "steps": 3_000_000}),
    "F3": (XI1, None, {**RL_ONLY, **STRONG, "steps": 3_000_000}),
}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("variant", choices=sorted(VARIANTS))
    ap.add_argument("out", type=Path)
    ap.add_argument("--eval-states", type=int, default=300)
    a = ap.parse_args(argv)
    start, anchor_from, overrides = VARIANTS[a.variant]
    config = replace(FinetuneConfig(), **overrides)
    fit = finetune_provable_skill(
        Scenario.builtin("paper"),
        "l1",
        start,
        a.out,
        config,
        progress=True,
        eval_states=a.eval_states,
        anchor_from=anchor_from,
    )
    print(json.dumps({"variant": a.variant, **fit}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
