"""The paper's Table 1 for the shipped skills, and the closed-loop check of the paper's task legs.

Usage: ``python -m skillweave.paper.table1 [--skills agents/skills/paper] [--n-test 1200]
[--horizon 200] [--out agents/skills/paper/table1.md] [--no-legs]``

Table 1: per skill, the training-set size (env steps, from the skill's metadata), the test-set
size (initial states uniform over the free workspace outside the goal, seed
``agents.evaluate.TEST_SEED``), the success rate (reach the goal within the horizon without
collision, noise on), the collision rate and the steps to the goal, evaluated with batched Rust
rollouts of the exported skill. Legs: for each of the paper's task flows, ``--n-legs`` noisy
rollouts from its initial set, leg after leg (``agents.evaluate.PAPER_FLOWS``). Prints Markdown
and writes it to ``--out``. The table itself is :mod:`agents.skills_table`'s (also ``skillweave
evaluate-skills``, for any scenario).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from agents.evaluate import PAPER_FLOWS, flow_reports
from agents.manifest import MANIFEST_NAME, manifest_scenario, read_manifest
from agents.skills_table import EvalSettings, skills_table
from envs.scenarios import resolve_scenario
from skillweave._core import Scenario, Skill, load_skill
from skillweave.cli_support import run_command
from skillweave.outputs import write_atomic

PAPER_SUCCESS = {"l1": 99.8, "l2": 83.3, "l3": 79.2}
"""Table 1 of the paper (MPC-imitation skills ξ1, ξ2, ξ3), success in %."""


def table1(
    skills: dict[str, Skill], scenario_name: Scenario | str, n_test: int, horizon: int
) -> str:
    """The Markdown Table 1 of ``skills`` (goal -> skill), with the paper's figures beside for
    the ``paper`` scenario."""
    scenario = resolve_scenario(scenario_name)
    named = {f"ξ{g[1:]}" if g[1:].isdigit() else g: s for g, s in skills.items()}
    reference = PAPER_SUCCESS if scenario.name == "paper" else None
    return skills_table(named, scenario, EvalSettings(n_test, horizon), reference=reference)


def legs_table(
    skills: dict[str, Skill], scenario_name: Scenario | str, n: int, horizon: int
) -> str:
    """The Markdown table of the paper's task legs in closed loop."""
    scenario = resolve_scenario(scenario_name)
    lines = [
        f"Task legs (scenario `{scenario.name}`, {n} noisy rollouts from each task's initial set; "
        "a leg's common step H is the first step with every robot in the goal shrunk by r + 0.03; "
        "the next leg starts from the states at H)",
        "",
        "| task | leg | forbidden before H | reached | entered forbidden | H "
        "| spread at H (m) | spread at H+20 (m) | in goal at H+20 |",
        "|---|---|---|---:|---:|---:|---:|---:|---:|",
    ]
    for flow in PAPER_FLOWS:
        for k, rep in enumerate(flow_reports(skills, scenario, flow, n, horizon)):
            lines.append(
                f"| {flow} | {k + 1}: → {rep.goal} | {', '.join(rep.forbidden)} "
                f"| {100 * rep.reach_rate:.1f}% | {100 * rep.forbidden_rate:.1f}% "
                f"| {rep.common_step if rep.common_step >= 0 else 'none'} "
                f"| {rep.spread:.3f} | {rep.spread_later:.3f} | {100 * rep.stays:.1f}% |"
            )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Entry point (the CLI's error reporting and exit statuses: a ManifestError is exit 2)."""
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--skills", default="agents/skills/paper", help="directory with skills.toml")
    p.add_argument("--n-test", type=int, default=1200)
    p.add_argument("--horizon", type=int, default=200)
    p.add_argument("--n-legs", type=int, default=1000)
    p.add_argument("--no-legs", action="store_true")
    p.add_argument("--out", default=None, help="Markdown file (default: SKILLS/table1.md)")
    args = p.parse_args(argv)
    if args.n_test < 1 or args.horizon < 1 or args.n_legs < 1:
        p.error("--n-test, --horizon and --n-legs must be positive")
    return run_command("table1", lambda: write_table1(args))


def write_table1(args: argparse.Namespace) -> int:
    """Table 1 (and the legs) of ``args.skills``, printed and written to ``args.out``."""
    manifest = read_manifest(args.skills)
    scenario = manifest_scenario(manifest, Path(args.skills) / MANIFEST_NAME)
    # The scenario the folder's skills.toml carries (its scenario_toml, else a built-in name):
    # no path it records is opened (a ManifestError above otherwise).
    skills = {
        e.goal: load_skill(e.path, scenario.hash)
        for e in sorted(manifest.skills.values(), key=lambda e: e.goal)
    }
    parts = [table1(skills, scenario, args.n_test, args.horizon)]
    if not args.no_legs and scenario.hash == Scenario.builtin("paper").hash:
        parts.append(legs_table(skills, scenario, args.n_legs, args.horizon))
    text = "\n\n".join(parts) + "\n"
    print(text)
    out = Path(args.out) if args.out else Path(args.skills) / "table1.md"
    write_atomic(out, text)
    print(f"written {out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
