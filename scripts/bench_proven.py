"""Proven tubes of the paper's task strategies (arXiv 2311.10863) on pieces
(``rust_core/src/proof/``), side by side with the sampled extents (i.i.d. uniform noise) per step:
Sec. V (ξ3 into ℓ3, then the ℓ1 skill into ℓ1) with the shipped skills and with the provable
set, and (``--tasks``) Appendix B (ξ3, ξ2, then ℓ1) and the hardware task (ξ2, then ℓ1) with the
provable set.

    python scripts/bench_proven.py [--samples 20000] [--max-pieces 20000] [--max-errors 64]
        [--skills-l1 PATH] [--only paper|provable] [--tasks sec5,appendix_b,hardware]

Prints the CPU, per leg and step the proven and sampled widths (x, y, θ), pieces and straddling
neurons, the time per stage, the excess growth per step, and the verdict. ``docs/proven.md``
quotes its output.
"""

from __future__ import annotations

import argparse
import platform
import time
from pathlib import Path

import numpy as np

import skillweave
from skillweave import _core
from skillweave._core import Scenario

ROOT = Path(__file__).resolve().parents[1]
AVOID = ["l4", "l5"]


def cpu() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                flags = Path("/proc/cpuinfo").read_text()
                simd = "avx512" if "avx512f" in flags else "avx2" if "avx2" in flags else "sse"
                return f"{line.split(':', 1)[1].strip()} ({simd}; the proof engine is scalar f64)"
    except OSError:
        pass
    return platform.processor() or "unknown"


TASK_LEGS: dict[str, list[tuple[str, list[str]]]] = {
    "sec5": [("l3", ["l1", *AVOID]), ("l1", AVOID)],
    "appendix_b": [("l3", ["l1", "l2", "l4", "l5"]), ("l2", ["l1", "l4", "l5"]), ("l1", AVOID)],
    "hardware": [("l2", ["l1", "l4", "l5", "l6"]), ("l1", ["l4", "l5", "l6"])],
}
"""Per task (also the name of its initial set): the legs of its strategy as (goal, regions the
leg must not touch), the goals in the order of the paper's flows (``agents.evaluate``)."""


def legs(task: str, h0: int, h1: int) -> list:
    """The legs for ``prove_strategy``: skill ``k`` for leg ``k``, reach guard ``goal & !avoid``,
    stay guard ``!avoid``; the last leg bounded by ``h1`` steps, the others by ``h0``."""
    plan = TASK_LEGS[task]
    return [
        (k, [([goal], avoid)], [([], avoid)], h1 if k + 1 == len(plan) else h0)
        for k, (goal, avoid) in enumerate(plan)
    ]


def sampled(sc, skills, horizons, n: int, seed: int, task: str = "sec5") -> list[np.ndarray]:
    """Per leg, (H + 1, 3) widths of the sampled states (i.i.d. uniform noise)."""
    rng = np.random.default_rng(seed)
    init = sc.initial_sets[task]
    x = rng.uniform(init.lower, init.upper, size=(n, 3))
    r = sc.robot
    out = []
    for skill, h in zip(skills, horizons, strict=True):
        widths = [x.max(0) - x.min(0)]
        for _ in range(h):
            u = skill.skill_action(x, (r.u1_max, r.u2_max))
            z = 0.5 * u[:, 1] * r.tau
            length = u[:, 0] * r.tau * np.sinc(z / np.pi)
            x = x + np.column_stack(
                [length * np.cos(x[:, 2] + z), length * np.sin(x[:, 2] + z), r.tau * u[:, 1]]
            )
            x = x + rng.uniform(-r.noise_bound, r.noise_bound, size=x.shape)
            widths.append(x.max(0) - x.min(0))
        out.append(np.array(widths))
    return out


def report(name: str, sc, skills, args, task: str = "sec5") -> None:
    init = sc.initial_sets[task]
    t0 = time.perf_counter()
    rep = _core.prove_strategy(
        sc,
        skills,
        (tuple(init.lower), tuple(init.upper)),
        legs(task, 20, args.h1),
        max_pieces=args.max_pieces,
        max_errors=args.max_errors,
    )
    wall = time.perf_counter() - t0
    horizons = [len(leg["steps"]) for leg in rep["legs"]]
    samp = sampled(sc, skills[: len(horizons)], horizons, args.samples, 0, task)
    print(
        f"\n## {task}, {name}: {rep['verdict']} in {wall:.2f} s wall "
        f"({args.max_errors} error symbols, {args.max_pieces} pieces at most)"
    )
    if rep["failure"]:
        print(f"failure: {rep['failure']}")
    for k, leg in enumerate(rep["legs"]):
        t = leg["times"]
        print(
            f"\nleg {k} ({leg['skill']}): H = {leg['horizon']}, splits {leg['splits']}, "
            f"{leg['seconds']:.2f} s wall; CPU s per stage: "
            + ", ".join(f"{s} {v:.2f}" for s, v in t.items())
        )
        print("| step | pieces | straddling | proven x / y / θ | sampled x / y / θ | ratio x, y |")
        print("|---|---|---|---|---|---|")
        ratios = []
        for s in leg["steps"]:
            w = np.asarray(s["upper"]) - np.asarray(s["lower"])
            ws = samp[k][s["step"]]
            ratio = w[:2] / ws[:2]
            ratios.append(ratio.mean())
            print(
                f"| {s['step']} | {s['pieces']} | {s['straddling']:.1f} | "
                f"{w[0]:.4f} / {w[1]:.4f} / {w[2]:.4f} | {ws[0]:.4f} / {ws[1]:.4f} / {ws[2]:.4f} | "
                f"{ratio[0]:.2f}, {ratio[1]:.2f} |"
            )
        if len(ratios) >= 2:
            growth = (ratios[-1] / ratios[0]) ** (1 / (len(ratios) - 1)) - 1
            print(
                "excess growth per step (geometric mean of the ratio's growth): "
                f"{100 * growth:+.1f} %"
            )


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--samples", type=int, default=20_000)
    p.add_argument("--max-pieces", type=int, default=20_000)
    p.add_argument(
        "--max-errors",
        type=int,
        default=skillweave.VerifyOptions().proof_max_errors,
        help="error symbols kept per piece, the rest boxed (default: the engine's)",
    )
    p.add_argument("--h1", type=int, default=40, help="step bound of the second leg")
    p.add_argument("--skills-l1", default=str(ROOT / "agents/skills/provable/l1.safetensors"))
    p.add_argument("--only", choices=["paper", "provable"], default=None)
    p.add_argument(
        "--tasks",
        default="sec5",
        help="comma-separated tasks of the paper scenario (sec5, appendix_b, hardware); the "
        "ones besides sec5 run with the provable set only",
    )
    args = p.parse_args()
    tasks = [t.strip() for t in args.tasks.split(",") if t.strip()]
    if unknown := sorted(set(tasks) - set(TASK_LEGS)):
        p.error(f"--tasks: unknown {unknown} (known: {sorted(TASK_LEGS)})")
    print(f"CPU: {cpu()}")
    sc = Scenario.builtin("paper")
    paper = {g: ROOT / f"agents/skills/paper/{g}.safetensors" for g in ("l1", "l2", "l3")}
    for task in tasks:
        goals = [goal for goal, _ in TASK_LEGS[task]]
        if task == "sec5" and args.only in (None, "paper"):
            shipped = [skillweave.load_skill(paper[g]) for g in goals]
            report("paper skills (ξ3, ξ1)", sc, shipped, args, task)
        if args.only in (None, "provable") and Path(args.skills_l1).exists():
            prov = [skillweave.load_skill(args.skills_l1 if g == "l1" else paper[g]) for g in goals]
            label = ", ".join("ξ" + g[1:] for g in goals[:-1])
            report(
                f"{label}, then the provable l1 skill ({Path(args.skills_l1).name})",
                sc,
                prov,
                args,
                task,
            )


if __name__ == "__main__":
    main()
