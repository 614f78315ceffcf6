"""``skillweave demo`` and ``skillweave reproduce``: the subcommands of :mod:`skillweave.paper`
(their modules, which need matplotlib, are imported only when one runs)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

DEMO_SAMPLES = 20_000
"""M of the demo's ``paper`` run (samples per set; the paper uses 600,000)."""

EXPERIMENTS = ("sec5", "tradeoff", "sweep", "appendix_b", "hardware", "table1", "slip")
"""The parts of ``skillweave reproduce``, in report order."""


def add_demo_arguments(p: argparse.ArgumentParser) -> None:
    """The options of ``skillweave demo``."""
    p.add_argument("--out", type=Path, required=True, help="output directory")
    p.add_argument("--scenario", default="paper", help="built-in name or TOML path")
    p.add_argument("--task", default="sec5", help="a task name of the scenario or LTL text")
    p.add_argument("--search", default="paper", choices=["paper", "complete", "best"])
    p.add_argument("--samples", type=int, default=DEMO_SAMPLES, help="M, samples per set")
    p.add_argument("--epsilon", "--eps", dest="eps", type=float, default=0.03, help="padding ε")
    p.add_argument("--rollouts", type=int, default=10_000, help="validation rollouts")
    p.add_argument("--seed", type=int, default=0)


def add_reproduce_arguments(p: argparse.ArgumentParser) -> None:
    """The options of ``skillweave reproduce``."""
    p.add_argument("--out", type=Path, default=Path("out/paper"), help="output folder")
    p.add_argument("--quick", action="store_true", help="small settings (CI)")
    p.add_argument("--only", nargs="*", choices=EXPERIMENTS, default=list(EXPERIMENTS))


def add_parsers(sub: Any) -> None:
    """Registers ``demo`` and ``reproduce`` on the ``skillweave`` parser's subparsers."""
    d = sub.add_parser(
        "demo", help="the README's demo: Sec. V with the shipped skills, then the corridor"
    )
    add_demo_arguments(d)
    r = sub.add_parser("reproduce", help="the paper's experiments: report.md and figures")
    add_reproduce_arguments(r)


def demo(a: argparse.Namespace) -> int:
    """``skillweave demo``."""
    from skillweave.paper.demo import demo as run

    rc = run(a)
    a.result.update(out=str(a.out), report=str(a.out / "report.md"))
    return rc


def reproduce(a: argparse.Namespace) -> int:
    """``skillweave reproduce``."""
    from skillweave.paper.reproduce import reproduce as run

    rc = run(a)
    a.result.update(out=str(a.out), report=str(a.out / "report.md"))
    return rc
