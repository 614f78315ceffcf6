"""The interchange subcommands of the ``skillweave`` console script (docs/interop.md):

* ``skillweave import-skill MODEL --scenario S --goal G --out DIR``: an ONNX policy
  (``.onnx``) or a ``torch.nn.Sequential`` ``state_dict`` (``.pt``/``.pth``, with
  ``--activation``) converted to a skill, written only after the parity gate and registered in
  the folder's ``skills.toml`` (merged, as ``reach_GOAL``), so that the folder is a skills folder
  for ``--skills``;
* ``skillweave export-skill SKILL --onnx OUT [--include-observation] [--dtype float64|float32]``:
  a skill as ONNX, with the same gate through ``onnxruntime``.

Both need the ``onnx`` extra (``pip install 'skillweave[onnx]'``); nothing else imports it.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any


def add_parsers(sub: Any) -> None:
    """Adds ``import-skill`` and ``export-skill`` to the subparsers ``sub``."""
    from agents.skill_gate import MIN_STATES, TOLERANCE

    imp = sub.add_parser("import-skill", help="ONNX or torch Sequential -> skill (parity-gated)")
    imp.add_argument("model", help=".onnx file, or .pt/.pth state_dict of an nn.Sequential")
    imp.add_argument("--scenario", default="paper", help="built-in name or TOML path")
    imp.add_argument("--goal", required=True, help="the region the skill reaches")
    imp.add_argument("--out", required=True, help="folder (writes GOAL.safetensors) or file")
    imp.add_argument("--output", default=None, help="ONNX output holding the action (first)")
    imp.add_argument("--activation", choices=["relu", "tanh"], help="for a state_dict")
    imp.add_argument("--squash", action="store_true", help="state_dict ends in Tanh")
    imp.add_argument("--states", type=int, default=MIN_STATES, help="parity-gate states")
    imp.add_argument("--seed", type=int, default=0, help="seed of the gate's states")
    imp.add_argument("--tolerance", type=float, default=TOLERANCE, help="largest |difference|")
    exp = sub.add_parser("export-skill", help="skill -> ONNX (parity-gated)")
    exp.add_argument("skill", help="a .safetensors skill")
    exp.add_argument("--onnx", required=True, help="output .onnx file")
    exp.add_argument("--scenario", default="paper", help="the skill's scenario")
    exp.add_argument(
        "--include-observation",
        action="store_true",
        help="graph input is the state (x, y, θ), the observation transform inside the graph",
    )
    exp.add_argument(
        "--dtype",
        default="float64",
        choices=["float64", "float32"],
        help="network arithmetic (float64: the skill's f64 semantics exactly; float32: gated "
        "against the skill in f32)",
    )
    exp.add_argument("--states", type=int, default=MIN_STATES)
    exp.add_argument("--seed", type=int, default=0)
    exp.add_argument("--tolerance", type=float, default=TOLERANCE)


def _print_report(path: Path, report: Any) -> None:
    x, y, th = report.worst_state
    print(
        f"wrote {path}: parity with {report.reference} on {report.states:,} states "
        f"(skill in {report.precision}): max |difference| {report.max_abs_error:.3e} <= "
        f"{report.tolerance:.0e} (worst at x={x:.4f}, y={y:.4f}, θ={th:.4f})"
    )


def import_skill(a: argparse.Namespace) -> int:
    """``skillweave import-skill``."""
    from skillweave.verification import as_scenario

    sc = as_scenario(a.scenario)
    model = Path(a.model)
    if not model.exists():
        raise FileNotFoundError(f"{model}: no such file")
    folder = Path(a.out) if Path(a.out).suffix != ".safetensors" else Path(a.out).parent
    _fits_folder(folder, sc)  # before anything is written
    options = {"states": a.states, "seed": a.seed, "tolerance": a.tolerance}
    if model.suffix == ".onnx":
        from agents.onnx_import import import_onnx

        path, report = import_onnx(model, sc, a.goal, a.out, output=a.output, **options)
    else:
        import torch

        from agents.skill_gate import InteropError
        from agents.torch_skill import import_sequential

        state = torch.load(model, map_location="cpu", weights_only=True)
        if not isinstance(state, dict):
            raise InteropError(f"{model}: expected a state_dict, found {type(state).__name__}")
        path, report = import_sequential(
            state, sc, a.goal, a.out, activation=a.activation, squash=a.squash, **options
        )
    _print_report(path, report)
    from agents.manifest import merge_manifest

    listed = merge_manifest(
        path.parent,
        scenario=sc.name,
        scenario_hash=sc.hash,
        command=f"skillweave import-skill {model} --goal {a.goal}",
        skills={f"reach_{a.goal}": (a.goal, path.name)},
        scenario_toml=sc.to_toml(),
    )
    print(f"registered {path.name} in {listed}")
    return 0


def _fits_folder(folder: Path, sc: Any) -> None:
    """``InteropError`` when ``folder`` holds the skills of another scenario (its
    ``skills.toml``, which the imported skill is merged into, would refuse it)."""
    from agents.manifest import MANIFEST_NAME, read_manifest
    from agents.skill_gate import InteropError

    if not (folder / MANIFEST_NAME).is_file():
        return
    try:
        m = read_manifest(folder)
    except ValueError as e:
        raise InteropError(str(e)) from None
    if m.scenario_hash != sc.hash:
        raise InteropError(
            f"--out {folder}: its skills.toml lists skills of scenario {m.scenario!r} (hash "
            f"{m.scenario_hash[:12]}…), not of {sc.name!r}: import into another folder"
        )


def export_skill(a: argparse.Namespace) -> int:
    """``skillweave export-skill``."""
    from agents.onnx_export import export_onnx
    from skillweave.verification import as_scenario

    path, report = export_onnx(
        a.skill,
        as_scenario(a.scenario),
        a.onnx,
        include_observation=a.include_observation,
        dtype=a.dtype,
        states=a.states,
        seed=a.seed,
        tolerance=a.tolerance,
    )
    _print_report(path, report)
    return 0
