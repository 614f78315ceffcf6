"""The ``skillweave`` console script.

* ``skillweave verify --scenario paper --task <name or LTL> [--init NAME] [--samples M --epsilon E
  --mode segment|step|trajectory|proven --search paper|complete|best --seed S --horizon H
  --precision f64|f32 --lipschitz global|local --skills DIR --out DIR]``: exit status 0 iff
  verified; writes the certificate (or diagnosis, with its ``hints``: what is worth a try),
  per-transition plots (a diagnosis: the failing leg's, with rollouts), the DFA drawing and a
  Markdown report into
  ``--out``. Skills: ``--skills DIR`` (a folder with ``skills.toml``) or ``--skills goto`` (the
  go-to-point stand-ins, only when asked for), else the scenario's ``[skills.*]`` table, else its
  shipped skills; none found is an error (exit 2) naming where it looked.
* ``skillweave check CERT [--seed S] [--scenario FILE] [--skills DIR]``: regenerates a
  certificate from its recorded inputs (the search and the certifying re-run, in its recorded
  precision) and compares it field by field; exit 0 iff it checks, 1 when it does not (the first
  differing field is named with both values), 2 when the file is unreadable, malformed or of
  another version, or its skills are not found. The certificate carries its scenario and the
  folder of its skills: ``--scenario`` is an override that must have the recorded hash (a
  mismatch names what differs), ``--skills`` one for a moved skills folder.
* ``skillweave validate CERT --rollouts N [--seed S] [--noise iid|corners|switching|adversarial]
  [--tube certified|search]``: Monte-Carlo rollouts under i.i.d. or worst-case bounded noise; exit
  0 iff no task violation and no robot outside a set of the tube (both counted per leg and step);
  ``--tube search`` measures the search's own legs, re-run from their recorded seeds;
  ``--scenario``, ``--skills`` as for ``check``.
* ``skillweave verify --automaton FILE.hoa --init NAME ...``: the same with a deterministic HOA v1
  automaton (a user's own monitor) instead of a formula (docs/interop.md).
* ``skillweave dfa "<formula>" --out f.svg [--scenario paper]``: draws the task's DFA;
  ``--format hoa`` writes it as HOA v1 (to ``--out`` or stdout).
* ``skillweave import-skill MODEL --scenario S --goal G --out DIR`` and ``skillweave export-skill
  SKILL --onnx OUT``: ONNX / torch skills in and out through a parity gate
  (:mod:`skillweave.interop_cli`).
* ``skillweave batch JOBS.toml --out DIR [--backend local|ray ...]`` and ``skillweave
  batch-train``: sweeps and parallel training (:mod:`skillweave.batch.command`).
* ``skillweave train --scenario S --out DIR [--goals ...]`` and ``skillweave evaluate-skills
  --skills DIR``: a scenario's skills with the shipped skills' recipe, and their Table 1
  (:mod:`skillweave.train_cli`).
* ``skillweave demo --out DIR`` and ``skillweave reproduce [--quick] [--out DIR]``: the README's
  demo and the paper's experiments (:mod:`skillweave.paper`).
* ``skillweave --version``.

Every subcommand takes ``--format text|json`` (``json``: one JSON object alone on stdout, the
prose on stderr) and exits 0 ok, 1 on a negative answer (not verified, does not check,
violations), 2 on an error: every bad value, OS error or missing optional dependency is
``error: ...`` with its cause on stderr (:mod:`skillweave.cli_support`, the one place these
conventions are written). ``verify`` without matplotlib (the ``plots`` extra) writes its
documents and says that it skipped the figures. ``verify --out DIR`` holds one run
(:class:`skillweave.outputs.RunFolder`): the folder is checked for writability and locked before
the verification (a second run into it is refused), the earlier run's files are removed, per its
manifest, before the new ones are written, each atomically.
"""

from __future__ import annotations

import argparse
import contextlib
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from skillweave._core import SkillweaveError, read_input, set_limits
from skillweave.cli_support import (
    ExitStatus,
    add_format_option,
    output_format,
    run_command,
)
from skillweave.outputs import RunFolder, write_atomic

if TYPE_CHECKING:
    from skillweave.certificate import RolloutStats


def _grid(text: str) -> tuple[int, int, int]:
    """An argparse type: three positive integers ``NX,NY,NTHETA`` (the proof's grid of X0)."""
    parts = text.split(",")
    try:
        values = tuple(int(p) for p in parts)
    except ValueError:
        values = ()
    if len(values) != 3 or any(v < 1 for v in values):
        raise argparse.ArgumentTypeError(
            f"expected three positive integers NX,NY,NTHETA, got {text!r}"
        )
    return (values[0], values[1], values[2])


def _count(least: int) -> Callable[[str], int]:
    """An argparse type: an integer of at least ``least`` (argparse then exits 2 naming it)."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
        if value < least:
            raise argparse.ArgumentTypeError(f"must be at least {least}, got {value}")
        return value

    return parse


SEED_MAX = 2**64 - 1


def _seed(text: str) -> int:
    """An argparse type: a seed, an integer in [0, 2^64 - 1] (the core's u64)."""
    value = _count(0)(text)
    if value > SEED_MAX:
        raise argparse.ArgumentTypeError(f"must be at most 2^64 - 1 = {SEED_MAX}, got {value}")
    return value


SCENARIO_OVERRIDE = (
    "default: the scenario the certificate carries (a version-2 one: its built-in scenario); a "
    "file given must have the recorded hash, a mismatch names what differs"
)
SKILLS_OVERRIDE = "default: the skills folder the certificate records; a folder or 'goto'"


def _parser() -> argparse.ArgumentParser:
    from skillweave import __version__
    from skillweave.options import DEFAULTS, Lipschitz, add_verify_arguments

    p = argparse.ArgumentParser(prog="skillweave", description=__doc__.split("\n\n")[0])
    p.add_argument("--version", action="version", version=f"skillweave {__version__}")
    p.add_argument(
        "--max-memory",
        default=None,
        help="memory budget checked before samples, rollouts and environments are allocated "
        "(bytes or e.g. 32G; default half of the machine's memory, see docs/limits.md)",
    )
    sub = p.add_subparsers(dest="command", required=True)
    v = sub.add_parser("verify", help="verify a task with the scenario's skills")
    v.add_argument("--scenario", default="paper", help="built-in name or TOML path")
    task = v.add_mutually_exclusive_group(required=True)
    task.add_argument("--task", help="a task name of the scenario or LTL text")
    task.add_argument("--automaton", help="a deterministic HOA v1 automaton file instead")
    v.add_argument("--init", default=None, help="initial set name (default: the task's)")
    # 0 reaches the core's check (naming num_samples); < 0 is not a u64
    add_verify_arguments(v, count=_count(0))
    v.add_argument(
        "--mode",
        default=None,
        choices=["segment", "step", "trajectory", "proven"],
        help="segment/trajectory/step: sets estimated from samples; proven: every leg proven "
        "on pieces of X0 for every start and every noise sequence within V (bound kind proven: "
        f"probability 1 under the model; --samples and --epsilon are then not used; default "
        f"{DEFAULTS.mode})",
    )
    v.add_argument(
        "--proof-grid",
        type=_grid,
        default=None,
        help="proven mode: the initial split of X0 as NX,NY,NTHETA (default "
        + ",".join(map(str, DEFAULTS.proof_grid))
        + ")",
    )
    v.add_argument(
        "--proof-pieces",
        type=_count(1),
        default=None,
        help="proven mode: the most pieces alive in a leg (bisection budget, default "
        f"{DEFAULTS.proof_max_pieces})",
    )
    v.add_argument(
        "--proof-errors",
        type=_count(0),
        default=None,
        help=f"proven mode: error generators kept per piece (default {DEFAULTS.proof_max_errors})",
    )
    v.add_argument(
        "--lipschitz",
        default=None,
        choices=[c.value for c in Lipschitz],
        help="step mode: the Lipschitz constant of Theorem 2's δ_t, global (default: each "
        "skill's closed-loop bound over the workspace) or local (a sound bound over each sampled "
        "set, docs/lipschitz.md; the same sets, smaller δ_t); recorded in the certificate",
    )
    v.add_argument(
        "--lipschitz-grid",
        type=_grid,
        default=None,
        help="step mode, local constant: the initial covering of each set's bounding box as "
        "NX,NY,NTHETA (default " + ",".join(map(str, DEFAULTS.lipschitz_grid)) + ")",
    )
    v.add_argument(
        "--search",
        default=None,
        choices=["paper", "complete", "best"],
        help=f"default {DEFAULTS.search}",
    )
    v.add_argument("--seed", type=_seed, default=0)
    v.add_argument(
        "--horizon",
        type=_count(0),
        default=None,
        help=f"H̄, the horizon bound per leg (default {DEFAULTS.horizon})",
    )
    v.add_argument(
        "--precision",
        default=None,
        choices=["f64", "f32"],
        help="arithmetic of the skills' networks: f64 (default), or f32 as torch evaluates them "
        "(faster; segment and trajectory modes only: step mode's finite-sample bound needs the "
        "exact f64 map); recorded in the certificate",
    )
    v.add_argument(
        "--skills",
        default=None,
        help="a skills folder (with skills.toml), or 'goto' for go-to-point stand-ins (default: "
        "the scenario's [skills.*] table, else its shipped skills)",
    )
    v.add_argument("--out", default=None, help="output folder (certificate, plots, report)")
    v.add_argument("--rollouts", type=_count(0), default=20, help="rollouts overlaid on the plots")
    v.add_argument("--quiet", action="store_true", help="no progress lines")
    c = sub.add_parser("check", help="re-run a certificate")
    c.add_argument("cert")
    c.add_argument(
        "--seed",
        type=_seed,
        default=None,
        help="also re-run the strategy with this session seed's certifying seeds (reported)",
    )
    c.add_argument("--skills", default=None, help=SKILLS_OVERRIDE)
    c.add_argument("--scenario", default=None, help=SCENARIO_OVERRIDE)
    val = sub.add_parser("validate", help="Monte-Carlo rollouts of a certificate")
    val.add_argument("cert")
    val.add_argument("--rollouts", type=int, default=10_000)
    val.add_argument("--seed", type=_seed, default=0)
    val.add_argument(
        "--noise",
        default="iid",
        choices=["iid", "corners", "switching", "adversarial", "none"],
        help="noise process within the bound V: iid uniform (what the sets were estimated "
        "from), corners held per rollout, switching corners, or adversarial (per robot, box "
        "corners searched through the whole strategy to take the robot farthest outside one "
        "of the sets: a lower bound on the worst case)",
    )
    val.add_argument(
        "--tube",
        default="certified",
        choices=["certified", "search"],
        help="the sets measured: certified (the recorded ones, default) or search (the search's "
        "own legs, re-run from their recorded search seeds; never certified, for audits)",
    )
    val.add_argument("--skills", default=None, help=SKILLS_OVERRIDE)
    val.add_argument("--scenario", default=None, help=SCENARIO_OVERRIDE)
    d = sub.add_parser("dfa", help="draw a formula's DFA (Graphviz) or write it as HOA")
    d.add_argument("formula")
    d.add_argument("--out", default=None, help=".svg/.png/.pdf/.dot (hoa: file, else stdout)")
    d.add_argument(
        "--format",
        default="text",
        choices=["text", "json", "hoa", "draw"],
        help="text (or draw): draw into --out; json: the same, with the JSON object on stdout; "
        "hoa: write the automaton as HOA v1",
    )
    d.add_argument(
        "--scenario",
        default=None,
        help="draw: prune to this scenario's labels; hoa: check the propositions and list all "
        "its regions as APs (unpruned, complete)",
    )
    from skillweave.interop_cli import add_parsers as add_interop_parsers

    add_interop_parsers(sub)
    from skillweave.batch.command import add_parsers as add_batch_parsers

    add_batch_parsers(sub)
    from skillweave.train_cli import add_parsers as add_train_parsers

    add_train_parsers(sub)
    from skillweave.paper import commands as paper_commands

    paper_commands.add_parsers(sub)
    for name, parser in sub.choices.items():
        if name != "dfa":  # dfa's --format also names its drawing kinds
            add_format_option(parser)
    return p


def _plots() -> Any:
    """:mod:`skillweave.plots`, or ``None`` (said on stderr) without matplotlib."""
    try:
        from skillweave import plots
    except ModuleNotFoundError as e:
        if e.name is None or e.name.split(".")[0] != "matplotlib":
            raise
        print(
            "figures skipped: matplotlib is not installed (pip install 'skillweave[plots]')",
            file=sys.stderr,
        )
        return None
    return plots


def _verify(a: argparse.Namespace) -> int:
    from skillweave.options import options_from_args
    from skillweave.verification import (
        Certificate,
        Diagnosis,
        load_skills,
        validate,
        verify,
    )
    from skillweave.world import as_scenario

    sc = as_scenario(a.scenario)
    task = a.task if a.task is not None else read_input(Path(a.automaton), "automaton")
    options = options_from_args(a, proof_max_pieces=a.proof_pieces, proof_max_errors=a.proof_errors)
    doc = verify(sc, task, init=a.init, options=options, progress=not a.quiet, skills=a.skills)
    print(doc.summary())
    files: list[str] = []
    a.result.update(verified=bool(doc.verified), summary=doc.summary(), files=files)
    if a.out is not None:
        out = a.run_folder.begin()  # the earlier run's files go; every file written is listed
        name = "certificate.json" if doc.verified else "diagnosis.json"
        path = doc.save(out / name)
        print(f"wrote {path}")
        files.append(str(path))
        plots = _plots()
        if plots is None:
            return _verdict(doc.verified)
        trajectories, rollouts = None, None
        if isinstance(doc, Diagnosis) and a.rollouts > 0:
            rollouts = doc.rollouts(sc, load_skills(sc, a.skills), n=a.rollouts, seed=a.seed)
        if isinstance(doc, Certificate) and a.rollouts > 0:
            stats = validate(
                doc, rollouts=a.rollouts, seed=a.seed, scenario=sc, skills=a.skills, keep=a.rollouts
            )
            trajectories = list(stats.trajectories)
        for p in plots.write_all(doc, sc, out, trajectories=trajectories, rollouts=rollouts):
            print(f"wrote {p}")
            files.append(str(p))
    return _verdict(doc.verified)


def _verdict(positive: bool) -> int:
    """Exit status 0 for a positive answer, 1 for a negative one."""
    return int(ExitStatus.OK if positive else ExitStatus.NEGATIVE)


def _check(a: argparse.Namespace) -> int:
    from skillweave.verification import check

    r = check(a.cert, scenario=a.scenario, skills=a.skills, seed=a.seed)
    if r.field is not None:
        print(f"field: {r.field}\nfound: {r.found}\nexpected: {r.expected}")
    if r.bound is not None and r.checks:
        print(f"bound: {r.bound.describe()}: {r.bound.kind.meaning}")
        print(f"horizons: {r.horizons}")
    if r.reseeded is not None:
        print(f"re-run with the certifying seeds of session seed {a.seed}: {r.reseeded}")
    print(r.message)
    a.result.update(
        checks=bool(r.checks),
        field=r.field,
        found=r.found,
        expected=r.expected,
        bound=r.bound,
        horizons=r.horizons,
        reseeded=r.reseeded,
        message=r.message,
    )
    return _verdict(bool(r.checks))


def _validate(a: argparse.Namespace) -> int:
    from skillweave.verification import validate

    stats = validate(
        a.cert,
        rollouts=a.rollouts,
        seed=a.seed,
        scenario=a.scenario,
        skills=a.skills,
        noise=a.noise,
        tube=a.tube,
        progress=True,
    )
    record = stats.to_dict()
    record.pop("trajectories", None)
    a.result.update(record)
    print(validation_summary(stats))
    return _verdict(stats.ok)


def validation_summary(s: RolloutStats) -> str:
    """Two lines: the task violations and the departures from the certified sets."""
    parts = []
    for d, what, unit in (
        (s.set_departures, "3-D set", "scaled"),
        (s.position_departures, "position", "m"),
        (s.heading_departures, "heading", "rad"),
    ):
        parts.append(
            f"{what}: {d.robots} robots (first at step {d.first_step}, largest "
            f"{d.max_distance:.4g} {unit} outside)"
        )
    return (
        f"{s.robots} rollouts, noise {s.noise}, {s.tube} tube: "
        f"{s.violations} task violations, {s.outside_sets} left a {s.tube} set "
        f"-> {'OK' if s.ok else 'FAILED'}\n"
        "  " + "; ".join(parts)
    )


def _dfa(a: argparse.Namespace) -> int:
    from skillweave import ltl
    from skillweave._core import to_dfa
    from skillweave.world import as_scenario

    sc = as_scenario(a.scenario) if a.scenario else None
    if a.format == "hoa":
        names = list(sc.region_names) if sc is not None else None
        text = to_dfa(a.formula, None, names).to_hoa(names, a.formula)
        if a.out is None:
            print(text, end="")
        else:
            print(f"wrote {write_atomic(a.out, text)}")
            a.result.update(out=str(a.out))
        return 0
    if a.out is None:
        raise SkillweaveError("dfa: --out is required to draw (or use --format hoa)")
    dfa = ltl.to_dfa(a.formula, scenario=sc)
    dfa.render(a.out)
    print(f"wrote {a.out} ({dfa.num_states} states)")
    a.result.update(out=str(a.out), states=dfa.num_states)
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; returns the exit status (:class:`~skillweave.cli_support.ExitStatus`)."""
    from skillweave.batch.command import batch, batch_train

    args = list(sys.argv[1:] if argv is None else argv)
    if args[:1] == ["batch-train"]:  # takes agents.train's options: parses its own arguments
        return batch_train(args[1:])
    a = _parser().parse_args(args)
    from skillweave.interop_cli import export_skill, import_skill
    from skillweave.paper.commands import demo, reproduce
    from skillweave.train_cli import run as train_or_evaluate

    commands: dict[str, Callable[[argparse.Namespace], int]] = {
        "verify": _verify,
        "check": _check,
        "validate": _validate,
        "dfa": _dfa,
        "batch": batch,
        "import-skill": import_skill,
        "export-skill": export_skill,
        "train": train_or_evaluate,
        "evaluate-skills": train_or_evaluate,
        "demo": demo,
        "reproduce": reproduce,
    }
    a.result = {}  # the command's fields of its --format json object

    def body() -> int:
        # verify's --out is checked for writability and locked before the verification starts
        a.run_folder = RunFolder(a.out) if a.command == "verify" and a.out is not None else None
        if a.max_memory is not None:
            set_limits(max_memory=a.max_memory)
        with a.run_folder.hold() if a.run_folder is not None else contextlib.nullcontext():
            return commands[a.command](a)

    return run_command(a.command, body, output_format(a), a.result)


if __name__ == "__main__":
    sys.exit(main())
