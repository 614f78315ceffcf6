"""``skillweave train`` and ``skillweave evaluate-skills``: skills for a scenario of one's own.

* ``skillweave train --scenario S --out DIR [--goals G ...] [--timesteps N --seed S --episodes E
  --horizon H --n-envs K --threads T --no-progress]``: trains one skill per target region of the
  scenario (``--goals`` narrows the list) with the recipe of the shipped skills
  (:mod:`agents.recipe`; no option is needed to reproduce them), merges them into
  ``DIR/skills.toml`` (skills trained earlier into the folder stay listed) and ends with the
  Table-1-style evaluation of every skill of the folder, printed and written to
  ``DIR/table1.md``. ``--timesteps`` is the step budget per skill (small ones for tests and CI).
  ``--provable-finetune STEPS [--provable-from FILE]`` trains provable skills instead (the
  distillation of ``python -m agents.train --provable``, or the given skill file) and fine-tunes
  each by PPO with the DeepZ term (:mod:`agents.provable_finetune`).
* ``skillweave evaluate-skills --skills DIR [--scenario S --episodes N --horizon H --seed S
  --out FILE]``: the same table for the skills of any folder (:mod:`agents.skills_table`).

Every input is checked before anything is written: a scenario that does not load, a goal that is
not a target (the targets are named), an ``--out`` that is a file, a skills folder without
``skills.toml`` or of another scenario (the difference is named) are each a
:class:`WorkspaceError` (exit status 2).
"""

from __future__ import annotations

import argparse
import os
import shlex
import time
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

from agents.manifest import (
    MANIFEST_NAME,
    Manifest,
    ManifestError,
    manifest_scenario,
    read_manifest,
)
from agents.skills_table import DEFAULT_EPISODES, DEFAULT_HORIZON, EvalSettings
from skillweave._core import Scenario, SkillweaveError
from skillweave.outputs import write_atomic

if TYPE_CHECKING:
    from agents.train import TrainConfig


class WorkspaceError(SkillweaveError):
    """Bad input to ``skillweave train`` / ``evaluate-skills``; the message names it."""


def _positive(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {value}")
    return value


def _goal_list(values: Sequence[str]) -> list[str]:
    """``--goals a b`` and ``--goals a,b`` alike, in order, without repeats."""
    goals: list[str] = []
    for v in values:
        for g in v.split(","):
            if g.strip() and g.strip() not in goals:
                goals.append(g.strip())
    return goals


def add_parsers(sub: Any) -> None:
    """Registers ``train`` and ``evaluate-skills`` on the ``skillweave`` parser."""
    from agents.recipe import RECIPE_STEPS

    t = sub.add_parser(
        "train",
        help="train a scenario's skills with the shipped skills' recipe",
        description="Trains one skill per target region of the scenario (the recipe of the "
        "shipped skills: agents/recipe.py), merges them into OUT/skills.toml and writes the "
        "evaluation table OUT/table1.md.",
    )
    t.add_argument("--scenario", default="paper", help="built-in name or TOML path")
    t.add_argument("--out", required=True, help="skills folder (created; skills.toml merged)")
    t.add_argument(
        "--goals",
        nargs="+",
        default=None,
        metavar="GOAL",
        help="target regions to train (default: every target region of the scenario)",
    )
    t.add_argument(
        "--timesteps",
        type=_positive,
        default=RECIPE_STEPS,
        help=f"env steps per skill, the first two thirds in the warm-up phase "
        f"(default {RECIPE_STEPS:,}, the recipe's)",
    )
    t.add_argument("--seed", type=int, default=0, help="training seed (default 0, the recipe's)")
    t.add_argument("--n-envs", type=_positive, default=64, help="parallel training episodes")
    t.add_argument("--threads", type=_positive, default=1, help="torch threads")
    _evaluation_options(t)
    t.add_argument("--no-progress", action="store_true", help="no progress bars")
    t.add_argument(
        "--provable-finetune",
        type=_positive,
        default=None,
        metavar="STEPS",
        help="train provable skills instead (python -m agents.train --provable: distillation "
        "with the DeepZ term), each then fine-tuned by PPO for STEPS env steps with the term "
        "(agents.provable_finetune)",
    )
    t.add_argument(
        "--provable-from",
        default=None,
        metavar="FILE",
        help="with --provable-finetune: fine-tune this provable skill file instead of "
        "distilling first",
    )

    e = sub.add_parser(
        "evaluate-skills",
        help="the Table-1-style evaluation of a folder of skills",
        description="Success, collisions and steps to the goal of every skill of a folder.",
    )
    e.add_argument("--skills", required=True, help="folder with skills.toml")
    e.add_argument(
        "--scenario",
        default=None,
        help="built-in name or TOML path (default: the one recorded in skills.toml)",
    )
    _evaluation_options(e)
    e.add_argument(
        "--seed",
        type=int,
        default=None,
        help="seed of the test starts (and seed + 1 of the noise); default: Table 1's fixed seeds",
    )
    e.add_argument("--out", default=None, help="also write the table to this Markdown file")


def _evaluation_options(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--episodes",
        type=_positive,
        default=DEFAULT_EPISODES,
        help=f"test episodes per skill (default {DEFAULT_EPISODES:,})",
    )
    p.add_argument(
        "--horizon",
        type=_positive,
        default=DEFAULT_HORIZON,
        help=f"steps per test episode (default {DEFAULT_HORIZON})",
    )


def load_scenario(ref: str) -> Scenario:
    """The scenario ``ref`` names (a built-in name or a TOML file); a file that is missing or
    does not load is a ``ScenarioError`` naming it."""
    from envs.scenarios import resolve_scenario

    return resolve_scenario(ref)


def scenario_source(ref: str) -> str:
    """The absolute path of ``ref`` when it is a TOML file rather than a built-in name."""
    return "" if ref in Scenario.builtin_names() else str(Path(ref).resolve())


def target_names(scenario: Scenario) -> list[str]:
    """The scenario's target regions, in file order."""
    return [r.name for r in scenario.regions if r.kind == "target"]


def check_goals(scenario: Scenario, goals: Sequence[str] | None) -> list[str]:
    """``goals`` (default: every target), each checked to be a target region."""
    targets = target_names(scenario)
    if not targets:
        raise WorkspaceError(f'scenario {scenario.name!r} has no region of kind "target"')
    if not goals:
        return targets
    for g in goals:
        if g not in targets:
            raise WorkspaceError(
                f"goal {g!r} is not a target region of scenario {scenario.name!r}; "
                f"its targets: {', '.join(targets)}"
            )
    return list(goals)


def check_out_folder(out: Path) -> None:
    """``out`` must be a folder or not exist yet."""
    if out.exists() and not out.is_dir():
        raise WorkspaceError(f"--out {out}: is a file, not a folder")


def _recorded_scenario(manifest: Manifest) -> Scenario | None:
    """The scenario the manifest's skills were trained for, from its recorded canonical TOML or
    built-in name (:func:`agents.manifest.manifest_scenario`; no recorded path is opened), None
    when it carries neither."""
    try:
        return manifest_scenario(manifest, MANIFEST_NAME)
    except ManifestError:
        return None


def check_manifest_scenario(manifest: Manifest, scenario: Scenario, where: Path) -> None:
    """The manifest's skills must have been trained for ``scenario``; the error names what
    differs (``Scenario.difference``) when the manifest records the scenario it was made for."""
    if manifest.scenario_hash == scenario.hash:
        return
    old = _recorded_scenario(manifest)
    change = old.difference(scenario) if old is not None else None
    raise WorkspaceError(
        f"{where}: its skills were trained for scenario {manifest.scenario!r} (hash "
        f"{manifest.scenario_hash[:12]}…), not for {scenario.name!r} (hash "
        f"{scenario.hash[:12]}…){'' if change is None else f'; {change}'}"
    )


def train_command(a: argparse.Namespace, goals: Sequence[str]) -> str:
    """The command line recorded in ``skills.toml``, every option spelled out."""
    words = ["skillweave", "train", "--scenario", a.scenario, "--out", a.out, "--goals", *goals]
    for flag in ("timesteps", "seed", "n_envs", "threads", "episodes", "horizon"):
        words += [f"--{flag.replace('_', '-')}", str(getattr(a, flag))]
    return " ".join(shlex.quote(w) for w in words)


def train_config(a: argparse.Namespace) -> TrainConfig:
    """The recipe (:func:`agents.recipe.recipe_config`) with the options of ``a``."""
    from agents.recipe import recipe_config

    config = recipe_config(a.timesteps, seed=a.seed, threads=a.threads, eval_states=a.episodes)
    return replace(config, n_envs=a.n_envs, eval_horizon=a.horizon)


def train(a: argparse.Namespace) -> int:
    """``skillweave train``."""
    from agents.recipe import goal_margins
    from agents.train import train_all

    scenario = load_scenario(a.scenario)
    goals = check_goals(scenario, _goal_list(a.goals) if a.goals else None)
    out = Path(a.out)
    check_out_folder(out)
    if (out / MANIFEST_NAME).exists():
        check_manifest_scenario(read_manifest(out), scenario, out / MANIFEST_NAME)
    if a.provable_from is not None and a.provable_finetune is None:
        raise WorkspaceError("--provable-from needs --provable-finetune STEPS")
    if a.provable_finetune is not None:
        return train_provable(a, scenario, goals if a.goals else None, out)
    config = train_config(a)
    margins = goal_margins(scenario)
    source = scenario_source(a.scenario)
    command = train_command(a, goals)
    start = time.perf_counter()
    for goal in goals:
        train_all(
            scenario,
            out,
            config,
            [goal],
            progress_bar=not a.no_progress,
            command=command,
            clearance_margins={goal: margins[goal]} if goal in margins else None,
            scenario_source=source,
        )
    print(f"trained {len(goals)} skill(s) in {time.perf_counter() - start:.0f} s -> {out}")
    rc = _table(out, scenario, EvalSettings(a.episodes, a.horizon), out / "table1.md")
    if hint := skills_table_hint(scenario, source, out):
        print(hint)
    return rc


def train_provable(
    a: argparse.Namespace, scenario: Scenario, goals: list[str] | None, out: Path
) -> int:
    """``skillweave train --provable-finetune STEPS [--provable-from FILE]``: provable skills
    (:func:`agents.train.train_provable_all`, the shipped provable skill's distillation recipe),
    each fine-tuned by PPO (:mod:`agents.provable_finetune`), then the folder's table."""
    from agents.provable_finetune import FinetuneConfig
    from agents.train import TrainConfig, train_provable_all

    if a.provable_from is not None and not Path(a.provable_from).is_file():
        raise WorkspaceError(f"--provable-from {a.provable_from}: no such file")
    config = TrainConfig(provable=True, seed=a.seed, threads=a.threads, eval_states=a.episodes)
    finetune = FinetuneConfig(steps=a.provable_finetune, seed=a.seed, threads=a.threads)
    words = ["skillweave", "train", "--scenario", a.scenario, "--out", a.out]
    words += ["--goals", *goals] if goals else []
    words += ["--provable-finetune", str(a.provable_finetune), "--seed", str(a.seed)]
    words += ["--provable-from", a.provable_from] if a.provable_from else []
    start = time.perf_counter()
    try:
        train_provable_all(
            scenario,
            out,
            config,
            goals,
            command=" ".join(shlex.quote(w) for w in words),
            progress=not a.no_progress,
            finetune=finetune,
            start=a.provable_from,
        )
    except ValueError as e:
        raise WorkspaceError(str(e)) from None
    print(f"trained in {time.perf_counter() - start:.0f} s -> {out}")
    return _table(out, scenario, EvalSettings(a.episodes, a.horizon), out / "table1.md")


def skills_table_hint(scenario: Scenario, source: str, out: Path) -> str:
    """For a scenario file whose ``[skills.*]`` tables do not list every skill of ``out``: the
    tables to add, so that ``verify --scenario FILE`` finds them without ``--skills``."""
    if not source:
        return ""
    listed = {Path(p).resolve() for p in scenario.skills.values()}
    base = Path(source).parent
    missing = [e for e in read_manifest(out).skills.values() if e.path.resolve() not in listed]
    if not missing:
        return ""
    lines = [f"to use them with --scenario {source} alone, add to it:"]
    for e in sorted(missing, key=lambda e: e.name):
        rel = Path(os.path.relpath(e.path.resolve(), base.resolve())).as_posix()
        lines += ["", f"[skills.{e.name}]", f'path = "{rel}"', f'goal = "{e.goal}"']
    return "\n".join(lines)


def evaluate_skills(a: argparse.Namespace) -> int:
    """``skillweave evaluate-skills``."""
    folder = Path(a.skills)
    if not folder.is_dir():
        raise WorkspaceError(f"--skills {folder}: not a folder")
    manifest = read_manifest(folder)
    where = folder / MANIFEST_NAME
    scenario = load_scenario(a.scenario) if a.scenario else manifest_scenario(manifest, where)
    settings = EvalSettings(a.episodes, a.horizon, a.seed)
    if a.out and Path(a.out).is_dir():
        raise WorkspaceError(f"--out {a.out}: is a folder, not a file")
    return _table(folder, scenario, settings, Path(a.out) if a.out else None)


def _table(folder: Path, scenario: Scenario, settings: EvalSettings, out: Path | None) -> int:
    from agents.skills_table import load_manifest_skills, skills_table

    manifest = read_manifest(folder)
    check_manifest_scenario(manifest, scenario, folder / MANIFEST_NAME)
    if not manifest.skills:
        raise WorkspaceError(f"{folder / MANIFEST_NAME}: lists no skill")
    text = skills_table(load_manifest_skills(manifest, scenario), scenario, settings) + "\n"
    print(text, end="")
    if out is not None:
        write_atomic(out, text)
        print(f"wrote {out}")
    return 0


def run(a: argparse.Namespace) -> int:
    """Dispatches ``train`` / ``evaluate-skills``; a :class:`ManifestError` is a
    :class:`WorkspaceError` (exit 2, like every ``SkillweaveError`` of the CLI)."""
    command = train if a.command == "train" else evaluate_skills
    try:
        return command(a)
    except ManifestError as e:
        raise WorkspaceError(str(e)) from None
