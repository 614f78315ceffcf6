"""A plain ``torch.nn.Sequential`` of ``Linear`` and ``ReLU``/``Tanh`` layers as a skill, from the
module or from its ``state_dict``, through the parity gate of :mod:`agents.skill_gate` (torch's
float32 forward pass is the reference).

The module maps ``goal_relative_v1`` observations (6) to actions (2): ``Linear, act, Linear, act,
..., Linear``, optionally ending in ``Tanh`` (``squash``: the action is ``tanh`` of the last
layer, action ``tanh_squash`` over ``[-1, 1]²``). Without the final ``Tanh`` the output is taken as
SB3's Gaussian mean and clipped to ``[-1, 1]²`` (action ``clip``), in the skill and in the
reference alike. A ``state_dict`` (keys ``"<index>.weight"`` / ``"<index>.bias"``, as
``nn.Sequential`` names them) carries no activations: give ``activation`` (and ``squash``).
The weights are stored as float32 (the skill format), so a float64 module is rounded first.
"""

from __future__ import annotations

import os
import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn

from agents.export import ActorLayers, TrainingInfo, _affine_chain, skill_bytes, skill_metadata
from agents.skill_gate import (
    MIN_STATES,
    TOLERANCE,
    InteropError,
    ParityReport,
    check_parity,
    gate_states,
    skill_actions,
    write_atomic,
)
from skillweave._core import Scenario, Skill

_ACT = {"relu": nn.ReLU, "tanh": nn.Tanh}


def sequential_from_state_dict(
    state_dict: Mapping[str, Any], activation: str, squash: bool = False
) -> nn.Sequential:
    """Rebuilds the ``nn.Sequential`` a ``state_dict`` came from (Linear layers at the indices of
    its keys, ``activation`` between them, ``Tanh`` at the end with ``squash``)."""
    if activation not in _ACT:
        raise InteropError(f"activation {activation!r} is not one of {sorted(_ACT)}")
    layers: dict[int, dict[str, torch.Tensor]] = {}
    for key, value in state_dict.items():
        m = re.fullmatch(r"(\d+)\.(weight|bias)", key)
        if m is None:
            raise InteropError(f"state_dict key {key!r} is not '<index>.weight' or '<index>.bias'")
        layers.setdefault(int(m.group(1)), {})[m.group(2)] = torch.as_tensor(value)
    if not layers:
        raise InteropError("the state_dict holds no layers")
    mods: list[nn.Module] = []
    for pos, idx in enumerate(sorted(layers)):
        entry = layers[idx]
        if "weight" not in entry:
            raise InteropError(f"state_dict has {idx}.bias but no {idx}.weight")
        w = entry["weight"]
        if w.ndim != 2:
            raise InteropError(f"{idx}.weight has shape {list(w.shape)}, expected (out, in)")
        lin = nn.Linear(w.shape[1], w.shape[0], bias="bias" in entry)
        with torch.no_grad():
            lin.weight.copy_(w)
            if "bias" in entry:
                if entry["bias"].shape != (w.shape[0],):
                    raise InteropError(
                        f"{idx}.bias has shape {list(entry['bias'].shape)}, expected [{w.shape[0]}]"
                    )
                lin.bias.copy_(entry["bias"])
        if pos:
            mods.append(_ACT[activation]())
        mods.append(lin)
    if squash:
        mods.append(nn.Tanh())
    return nn.Sequential(*mods)


def _split(module: nn.Module) -> tuple[list[nn.Linear], str, bool]:
    if not isinstance(module, nn.Sequential):
        raise InteropError(f"expected torch.nn.Sequential, got {type(module).__name__}")
    mods = [m for m in module if not isinstance(m, nn.Identity)]
    squash = bool(mods) and isinstance(mods[-1], nn.Tanh)
    if squash:
        mods = mods[:-1]
    if not mods or not isinstance(mods[-1], nn.Linear):
        raise InteropError("the module must end with a Linear layer (optionally then Tanh)")
    try:
        hidden, act = _affine_chain(mods[:-1], "module")
    except ValueError as e:
        raise InteropError(str(e)) from e
    return [*hidden, mods[-1]], act or "relu", squash


def import_sequential(
    module: nn.Module | Mapping[str, Any],
    scenario: Scenario,
    goal: str,
    out: str | os.PathLike[str],
    *,
    activation: str | None = None,
    squash: bool = False,
    states: int = MIN_STATES,
    seed: int = 0,
    tolerance: float = TOLERANCE,
) -> tuple[Path, ParityReport]:
    """Writes the module (or ``state_dict`` with ``activation``) as a skill reaching ``goal`` once
    the skill in ``f64`` matches the module run in float64 on ``states`` workspace states (the
    float32 forward pass's differences are recorded as ``training.parity.float32_module``).
    The module is left in float32."""
    if isinstance(module, Mapping):
        if activation is None:
            raise InteropError("a state_dict needs `activation` ('relu' or 'tanh')")
        module = sequential_from_state_dict(module, activation, squash)
    linears, act, squash = _split(module)
    module = module.float()
    weights = [m.weight.detach().cpu().numpy().astype(np.float32) for m in linears]
    biases = [
        (m.bias.detach().cpu().numpy() if m.bias is not None else np.zeros(m.out_features)).astype(
            np.float32
        )
        for m in linears
    ]
    if weights[0].shape[1] != 6:
        raise InteropError(
            f"first Linear takes {weights[0].shape[1]} inputs; goal_relative_v1 observations have 6"
        )
    if weights[-1].shape[0] != 2:
        raise InteropError(f"last Linear gives {weights[-1].shape[0]} outputs; skills output 2")
    kind = "tanh_squash" if squash else "clip"
    actor = ActorLayers(weights, biases, act, kind, "torch.nn.Sequential")
    region = scenario.region(goal)

    def build(extra: dict[str, Any]) -> bytes:
        meta = skill_metadata(
            actor,
            goal=goal,
            goal_xy=(float(region.centroid[0]), float(region.centroid[1])),
            scenario_hash=scenario.hash,
            action_low=[-1.0, -1.0],
            action_high=[1.0, 1.0],
            training=TrainingInfo("torch.nn.Sequential", 0, 0, extra=extra),
        )
        return skill_bytes(weights, biases, meta)

    try:
        skill = Skill.from_bytes(build({}), scenario.hash)
    except ValueError as e:
        raise InteropError(f"the module is not a valid skill: {e}") from e
    st, obs = gate_states(scenario, goal, states, seed)
    module = module.eval()
    with torch.no_grad():
        want64 = module.double()(torch.as_tensor(obs, dtype=torch.float64)).numpy()
        want32 = module.float()(torch.as_tensor(obs, dtype=torch.float32)).double().numpy()
    if not squash:
        want64, want32 = np.clip(want64, -1.0, 1.0), np.clip(want32, -1.0, 1.0)
    # The gate: the skill in f64 against the module's function in float64 (the float32 weights
    # widened exactly); the float32 forward pass's differences are measured and recorded.
    report = check_parity(
        "torch.nn.Sequential",
        skill_actions(skill, obs, "f64"),
        want64,
        st,
        reference=f"torch {torch.__version__} (float64)",
        seed=seed,
        precision="f64",
        tolerance=tolerance,
    )
    parity = report.to_json()
    parity["float32_module"] = {
        f"max_abs_error_vs_skill_{p}": float(np.abs(skill_actions(skill, obs, p) - want32).max())
        for p in ("f32", "f64")
    }
    final = build({"source": {"format": "torch.nn.Sequential"}, "parity": parity})
    Skill.from_bytes(final, scenario.hash)
    target = Path(out)
    if target.suffix != ".safetensors":
        target = target / f"{goal}.safetensors"
    return write_atomic(target, final), report
