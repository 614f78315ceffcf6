"""The README's demo: verify the Section V task of the ``paper`` scenario with the shipped skills
(zero-shot: no training for the task), validate the certificate with Monte-Carlo rollouts, and
write the Fig. 4-style plots, the DFA drawing and a Markdown report.

The skills are the scenario's shipped ones (``agents/skills/paper/``) or those of its
``[skills.*]`` table; a scenario with neither is an error naming where it looked (the go-to-point
stand-ins are used only where asked for, as for the corridor below). ``M`` defaults to 20,000
samples per set (the paper uses 600,000) so that the demo stays within about three minutes on a
two-core machine; pass ``--samples`` to change it. When nothing verifies, the diagnosis (every leg
tried and why it failed) is written and printed instead.

The demo then runs the whole pipeline once more on the hand-made built-in ``corridor`` scenario
(``rust_core/scenarios/corridor.toml``, go-to-point stand-in skills, ``best`` search), on
its ``detour`` task, where a composition verifies only thanks to the completeness extension (a
self-loop prefix through region A before heading for B), and validates that certificate with the
same number of rollouts (``DIR/corridor/``).

Usage: ``skillweave demo --out DIR [--task sec5] [--search best] [--rollouts 10000]`` (``make
demo`` runs it into ``out/demo``).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from skillweave import plots
from skillweave.paper.commands import add_demo_arguments
from skillweave.verification import Certificate, load_skills, validate, verify
from skillweave.world import as_scenario

CORRIDOR = "corridor"
"""The built-in scenario of the demo's second run."""


def demo(a: argparse.Namespace) -> int:
    """Runs the demo with the options of
    :func:`~skillweave.paper.commands.add_demo_arguments`; 1 when a validation failed."""
    t0 = time.monotonic()
    rc = run(a, a.scenario, a.task, a.out, None, a.samples, a.eps, a.search)
    print("\n--- corridor scenario (hand-made, stand-in skills) ---")
    rc = max(rc, run(a, CORRIDOR, "detour", a.out / "corridor", "goto", 3000, 0.01, "best"))
    print(f"demo finished in {time.monotonic() - t0:.1f} s; reports: {a.out / 'report.md'}")
    return rc


def main(argv: list[str] | None = None) -> int:
    """``python -m skillweave.paper.demo``: the same as ``skillweave demo``."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_demo_arguments(p)
    return demo(p.parse_args(argv))


def run(
    a: argparse.Namespace,
    scenario: str,
    task: str,
    out: Path,
    skill_spec: str | None,
    samples: int,
    eps: float,
    search: str,
) -> int:
    """Verifies, validates and plots one task; returns 1 on a validation violation."""
    sc = as_scenario(scenario)
    skills = load_skills(sc, skill_spec)
    print(
        f"scenario {sc.name}: {len(skills)} skills "
        + ("(go-to-point stand-ins, asked for)" if skill_spec == "goto" else "(shipped)")
        + ": "
        + ", ".join(f"{s.name} -> {s.goal}" for s in skills)
    )
    doc = verify(
        sc,
        task,
        samples=samples,
        eps=eps,
        search=search,
        seed=a.seed,
        skills=skills,
        horizon=30 if skill_spec else 50,
        progress=False,
    )
    print(doc.summary())
    out.mkdir(parents=True, exist_ok=True)
    path = doc.save(out / ("certificate.json" if doc.verified else "diagnosis.json"))
    stats = None
    trajectories = None
    if isinstance(doc, Certificate):
        stats = validate(doc, rollouts=a.rollouts, seed=a.seed, scenario=sc, skills=skills, keep=20)
        trajectories = list(stats.trajectories)
        print(
            f"validation: {stats.robots} rollouts, {stats.accepted} accepted, "
            f"{stats.violations} violations, {stats.outside_sets} outside a certified set"
        )
    files = plots.write_all(doc, sc, out, trajectories=trajectories, stats=stats)
    print(f"wrote {path}")
    for f in files:
        print(f"wrote {f}")
    return 0 if stats is None or stats.ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
