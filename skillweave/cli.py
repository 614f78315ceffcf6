"""The ``skillweave`` console script.

* ``skillweave verify --scenario paper --task <name or LTL> [--init NAME] [--samples M --eps E
  --mode segment|step|trajectory --search paper|complete|best --seed S --horizon H
  --precision f64|f32 --skills DIR --out DIR]``: exit status 0 iff verified; writes the
  certificate (or diagnosis), per-transition plots, the DFA drawing and a Markdown report into
  ``--out``.
* ``skillweave check CERT [--seed S]``: re-runs a certificate (in its recorded precision); exit 0
  iff it checks.
* ``skillweave validate CERT --rollouts N [--seed S]``: Monte-Carlo rollouts; exit 0 iff zero
  violations.
* ``skillweave verify --automaton FILE.hoa --init NAME ...``: the same with a deterministic HOA v1
  automaton (a user's own monitor) instead of a formula (docs/interop.md).
* ``skillweave dfa "<formula>" --out f.svg [--scenario paper]``: draws the task's DFA;
  ``--format hoa`` writes it as HOA v1 (to ``--out`` or stdout).
* ``skillweave import-skill MODEL --scenario S --goal G --out DIR`` and ``skillweave export-skill
  SKILL --onnx OUT``: ONNX / torch skills in and out through a parity gate
  (:mod:`skillweave.interop_cli`).
* ``skillweave batch JOBS.toml --out DIR [--backend local|ray ...]`` and ``skillweave
  batch-train``: sweeps and parallel training (:mod:`skillweave.batch.command`).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path

from skillweave._core import SkillweaveError


def _parser() -> argparse.ArgumentParser:
    from skillweave.verify import DEFAULT_SAMPLES

    p = argparse.ArgumentParser(prog="skillweave", description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="command", required=True)
    v = sub.add_parser("verify", help="verify a task with the scenario's skills")
    v.add_argument("--scenario", default="paper", help="built-in name or TOML path")
    task = v.add_mutually_exclusive_group(required=True)
    task.add_argument("--task", help="a task name of the scenario or LTL text")
    task.add_argument("--automaton", help="a deterministic HOA v1 automaton file instead")
    v.add_argument("--init", default=None, help="initial set name (default: the task's)")
    v.add_argument(
        "--samples",
        type=int,
        default=None,
        help=f"M, samples per set (default {DEFAULT_SAMPLES:,})",
    )
    v.add_argument("--eps", type=float, default=0.03, help="padding ε")
    v.add_argument("--mode", default="segment", choices=["segment", "step", "trajectory"])
    v.add_argument("--search", default="paper", choices=["paper", "complete", "best"])
    v.add_argument("--seed", type=int, default=0)
    v.add_argument("--horizon", type=int, default=50, help="H̄, the horizon bound per leg")
    v.add_argument(
        "--precision",
        default="f64",
        choices=["f64", "f32"],
        help="arithmetic of the skills' networks: f64 (default), or f32 as torch evaluates them "
        "(faster; segment and trajectory modes only: step mode's finite-sample bound needs the "
        "exact f64 map); recorded in the certificate",
    )
    v.add_argument("--skills", default=None, help="folder of .safetensors skills, or 'goto'")
    v.add_argument("--out", default=None, help="output folder (certificate, plots, report)")
    v.add_argument("--rollouts", type=int, default=20, help="rollouts overlaid on the plots")
    v.add_argument("--quiet", action="store_true", help="no progress lines")
    c = sub.add_parser("check", help="re-run a certificate")
    c.add_argument("cert")
    c.add_argument("--seed", type=int, default=None, help="another seed (default: certified)")
    c.add_argument("--skills", default=None)
    c.add_argument("--scenario", default=None, help="default: the certificate's (built-in) one")
    val = sub.add_parser("validate", help="Monte-Carlo rollouts of a certificate")
    val.add_argument("cert")
    val.add_argument("--rollouts", type=int, default=10_000)
    val.add_argument("--seed", type=int, default=0)
    val.add_argument("--skills", default=None)
    val.add_argument("--scenario", default=None, help="default: the certificate's (built-in) one")
    d = sub.add_parser("dfa", help="draw a formula's DFA (Graphviz) or write it as HOA")
    d.add_argument("formula")
    d.add_argument("--out", default=None, help=".svg/.png/.pdf/.dot (hoa: file, else stdout)")
    d.add_argument("--format", default="draw", choices=["draw", "hoa"], help="output kind")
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
    return p


def _verify(a: argparse.Namespace) -> int:
    from skillweave import plots
    from skillweave.verify import DEFAULT_SAMPLES, Certificate, as_scenario, validate, verify

    sc = as_scenario(a.scenario)
    task = a.task if a.task is not None else Path(a.automaton).read_text()
    doc = verify(
        sc,
        task,
        init=a.init,
        samples=DEFAULT_SAMPLES if a.samples is None else a.samples,
        eps=a.eps,
        mode=a.mode,
        search=a.search,
        seed=a.seed,
        horizon=a.horizon,
        precision=a.precision,
        progress=not a.quiet,
        skills=a.skills,
    )
    print(doc.summary())
    if a.out is not None:
        out = Path(a.out)
        name = "certificate.json" if doc.verified else "diagnosis.json"
        path = doc.save(out / name)
        print(f"wrote {path}")
        trajectories = None
        if isinstance(doc, Certificate) and a.rollouts > 0:
            stats = validate(
                doc, rollouts=a.rollouts, seed=a.seed, scenario=sc, skills=a.skills, keep=a.rollouts
            )
            trajectories = stats["trajectories"]
        for p in plots.write_all(doc, sc, out, trajectories=trajectories):
            print(f"wrote {p}")
    return 0 if doc.verified else 1


def _check(a: argparse.Namespace) -> int:
    from skillweave.verify import check

    report = check(a.cert, scenario=a.scenario, skills=a.skills, seed=a.seed)
    print(json.dumps({k: v for k, v in report.items() if k != "bound"}, indent=2))
    print(f"bound: {report['bound']['value']} ({report['bound']['kind']})")
    print("certificate checks" + (" (identical re-run)" if report["identical"] else ""))
    return 0


def _validate(a: argparse.Namespace) -> int:
    from skillweave.verify import validate

    s = validate(a.cert, rollouts=a.rollouts, seed=a.seed, scenario=a.scenario, skills=a.skills)
    s.pop("trajectories", None)
    print(json.dumps(s, indent=2))
    return 0 if s["violations"] == 0 else 1


def _dfa(a: argparse.Namespace) -> int:
    from skillweave import ltl
    from skillweave._core import to_dfa
    from skillweave.verify import as_scenario

    sc = as_scenario(a.scenario) if a.scenario else None
    if a.format == "hoa":
        names = list(sc.region_names) if sc is not None else None
        text = to_dfa(a.formula, None, names).to_hoa(names, a.formula)
        if a.out is None:
            print(text, end="")
        else:
            Path(a.out).write_text(text)
            print(f"wrote {a.out}")
        return 0
    if a.out is None:
        raise SkillweaveError("dfa: --out is required to draw (or use --format hoa)")
    dfa = ltl.to_dfa(a.formula, scenario=sc)
    dfa.render(a.out)
    print(f"wrote {a.out} ({dfa.num_states} states)")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; returns the exit status."""
    from skillweave.batch.command import batch, batch_train

    args = list(sys.argv[1:] if argv is None else argv)
    if args[:1] == ["batch-train"]:  # takes agents.train's options: parses its own arguments
        return batch_train(args[1:])
    a = _parser().parse_args(args)
    commands = {"verify": _verify, "check": _check, "validate": _validate, "dfa": _dfa}
    commands["batch"] = batch
    from agents.skill_gate import InteropError
    from skillweave.interop_cli import export_skill, import_skill

    commands.update({"import-skill": import_skill, "export-skill": export_skill})
    try:
        return commands[a.command](a)
    except (SkillweaveError, FileNotFoundError, InteropError) as e:
        print(f"skillweave {a.command}: {type(e).__name__}: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
