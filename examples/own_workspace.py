"""Your own workspace, end to end: the commands of docs/guide.md, run one after the other.

Usage: ``python examples/own_workspace.py --out DIR [--timesteps N] [--task NAME] [--samples M]
[--rollouts N]``

Copies ``examples/lab.toml`` (a 4 m × 4 m lab: three targets, a table and a rotated shelf) into
``DIR`` and runs, with ``DIR`` as the working directory:

1. ``skillweave train --scenario lab.toml --out skills`` (every target; ``--timesteps`` is the
   step budget per skill, default the recipe's 3,000,000: about ten minutes on two cores);
2. ``skillweave verify --scenario lab.toml --task TASK --out cert`` (the skills come from the
   scenario's ``[skills.*]`` tables; the certificate records their folder);
3. ``skillweave check cert/certificate.json`` and ``skillweave validate cert/certificate.json``;
4. one episode of ``skillweave/UnicycleTask-v0`` under the certified composite policy with the
   runtime monitor (:meth:`agents.composite.CompositePolicy.from_certificate`).

Exit status 0 iff every step succeeded. ``tests/test_examples.py`` runs it with a small budget.
"""

from __future__ import annotations

import argparse
import os
import shutil
from pathlib import Path

HERE = Path(__file__).resolve().parent


def step(argv: list[str]) -> None:
    """Runs ``skillweave ARGV`` as the console script would; stops the example on failure."""
    from skillweave.cli import main

    print(f"\n$ skillweave {' '.join(argv)}", flush=True)
    rc = main(argv)
    if rc != 0:
        raise SystemExit(f"skillweave {argv[0]} exited with {rc}")


def episode(task: str, seed: int) -> None:
    """One monitored episode of the certified policy; fails unless the task is accepted with
    no alarm."""
    import gymnasium

    import envs  # noqa: F401  (registers the envs)
    from agents.composite import CompositePolicy, run_episode
    from skillweave._core import Scenario

    scenario = Scenario.load("lab.toml")
    policy = CompositePolicy.from_certificate(
        "cert/certificate.json", scenario=scenario, monitor=True
    )
    env = gymnasium.make("skillweave/UnicycleTask-v0", scenario=scenario, task=task)
    infos = run_episode(env, policy, seed=seed)
    env.close()
    last = infos[-1]
    alarms = policy.alarm_steps
    alarm = None if alarms is None or alarms[0] < 0 else int(alarms[0])
    print(
        f"\nepisode (seed {seed}): {len(infos) - 1} steps, DFA state {last['dfa_state']}, "
        f"accepted: {last['accepted']}, monitor alarm: {alarm}"
    )
    if not last["accepted"] or alarm is not None:
        raise SystemExit("the monitored episode did not satisfy the task")


def main(argv: list[str] | None = None) -> int:
    """Entry point."""
    from agents.recipe import RECIPE_STEPS

    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--out", required=True, help="the workspace folder (created)")
    p.add_argument("--timesteps", type=int, default=RECIPE_STEPS, help="env steps per skill")
    p.add_argument("--task", default="visit_desk", help="a task of lab.toml")
    p.add_argument("--samples", type=int, default=None, help="verify --samples (default its own)")
    p.add_argument("--rollouts", type=int, default=10_000, help="validate --rollouts")
    p.add_argument("--episodes", type=int, default=1200, help="test episodes per skill")
    args = p.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(HERE / "lab.toml", out / "lab.toml")
    os.chdir(out)
    budget = ["--timesteps", str(args.timesteps), "--episodes", str(args.episodes)]
    step(["train", "--scenario", "lab.toml", "--out", "skills", *budget])
    samples = [] if args.samples is None else ["--samples", str(args.samples)]
    # the skills come from lab.toml's [skills.*] tables; the certificate records their folder
    step(["verify", "--scenario", "lab.toml", "--task", args.task, "--out", "cert", *samples])
    step(["check", "cert/certificate.json"])
    step(["validate", "cert/certificate.json", "--rollouts", str(args.rollouts)])
    episode(args.task, seed=0)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
