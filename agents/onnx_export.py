"""ONNX export: a skill file as an ONNX graph (opset 17), written only if ``onnxruntime`` on the
graph matches skillweave's Rust evaluation of the skill (the parity gate of
:mod:`agents.skill_gate`): the skill in ``f64`` against the graph's function, evaluated by
onnxruntime in float64. The network runs in float64 by default (the skill's ``f64`` semantics
exactly, the verifier's default) or in float32 (``dtype="float32"``, what some deployment tools
want); for a float32 graph the gate runs on its float64 widening, and the differences between
the float32 graph as it is and the skill in ``f32`` / ``f64`` are measured and stored in the
model's metadata (``skillweave.float32_max_abs_error_vs_skill_*``): two float32
implementations round differently, by about 2e-6 on the shipped 40x40 skills.

The graph, with a symbolic batch dimension ``batch``:

* input ``observation`` ``(batch, 6)``, the ``goal_relative_v1`` observation; or, with
  ``include_observation``, input ``state`` ``(batch, 3)`` float64, ``(x, y, θ)``, and the
  transform computed in float64 inside the graph (``Slice``, ``Cos``, ``Sin``, ``Concat``);
* the VecNormalize statistics when the skill has them, in float64 as skillweave computes them:
  ``Sub`` mean, ``Div`` ``sqrt(var + ε)``, ``Clip(-c, c)``; then the cast to the network's type;
* one ``Gemm`` (``transB = 1``, the skill's float32 weights, exactly) per layer, ``Relu``/``Tanh``
  after each hidden one;
* the action post-processing: ``Clip(low, high)`` (``clip`` with one bound for all components;
  ``Min``/``Max`` otherwise), or ``Tanh``, ``Mul``, ``Add`` (``tanh_squash``: ``c + a·tanh z`` with
  ``a = (high − low)/2``, ``c = low + a``);
* output ``action`` ``(batch, 2)``, the action in the box (as SB3's ``predict``).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np
from safetensors.numpy import load as load_tensors

from agents.onnx_import import ort_run, widen_to_double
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
from skillweave._types import F64, Precision

OPSET = 17
IR_VERSION = 9


def skill_layers(skill: Skill) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """The float32 weights ``(out, in)`` and biases of a loaded skill."""
    tensors = load_tensors(bytes(skill.to_bytes()))
    n = len(skill.layer_sizes) - 1
    return (
        [tensors[f"layers.{i}.weight"] for i in range(n)],
        [tensors[f"layers.{i}.bias"] for i in range(n)],
    )


DTYPES = ("float32", "float64")
"""The network arithmetic of an exported graph."""


def skill_to_onnx(skill: Skill, include_observation: bool = False, dtype: str = "float64") -> Any:
    """The skill as an ONNX ``ModelProto`` (see the module docs)."""
    from onnx import TensorProto, helper, numpy_helper

    if dtype not in DTYPES:
        raise InteropError(f"dtype {dtype!r} is not one of {DTYPES}")
    net_np = np.float32 if dtype == "float32" else np.float64
    net_onnx = TensorProto.FLOAT if dtype == "float32" else TensorProto.DOUBLE

    nodes: list[Any] = []
    inits: list[Any] = []
    counter = [0]

    def const(name: str, value: Any, dtype: Any = np.float32) -> str:
        counter[0] += 1
        full = f"{name}_{counter[0]}"
        inits.append(numpy_helper.from_array(np.asarray(value, dtype=dtype), full))
        return full

    def node(op: str, inputs: list[str], **attrs: Any) -> str:
        counter[0] += 1
        out = f"{op.lower()}_{counter[0]}"
        nodes.append(helper.make_node(op, inputs, [out], name=f"{op}_{counter[0]}", **attrs))
        return out

    meta: dict[str, Any] = skill.metadata
    if include_observation:
        gx, gy = meta["observation"]["params"]["goal_x"], meta["observation"]["params"]["goal_y"]
        inp = helper.make_tensor_value_info("state", TensorProto.DOUBLE, ["batch", 3])

        def column(k: int) -> str:
            return node(
                "Slice",
                [
                    "state",
                    const("start", [k], np.int64),
                    const("end", [k + 1], np.int64),
                    const("axis", [1], np.int64),
                ],
            )

        x, y, th = column(0), column(1), column(2)
        c, s = node("Cos", [th]), node("Sin", [th])
        dx = node("Sub", [const("goal_x", [[gx]], np.float64), x])
        dy = node("Sub", [const("goal_y", [[gy]], np.float64), y])
        gxb = node("Add", [node("Mul", [c, dx]), node("Mul", [s, dy])])
        gyb = node("Sub", [node("Mul", [c, dy]), node("Mul", [s, dx])])
        h = node("Concat", [x, y, c, s, gxb, gyb], axis=1)
    else:
        inp = helper.make_tensor_value_info("observation", net_onnx, ["batch", 6])
        h = "observation"
    norm = meta["observation"].get("normalize")
    if norm is not None:
        if not include_observation and dtype == "float32":
            h = node("Cast", [h], to=TensorProto.DOUBLE)
        std = np.sqrt(np.asarray(norm["var"]) + norm["epsilon"])
        h = node("Sub", [h, const("obs_mean", norm["mean"], np.float64)])
        h = node("Div", [h, const("obs_std", std, np.float64)])
        c_ = float(norm["clip"])
        h = node(
            "Clip",
            [h, const("obs_clip_low", -c_, np.float64), const("obs_clip_high", c_, np.float64)],
        )
    if dtype == "float32" and (norm is not None or include_observation):
        h = node("Cast", [h], to=TensorProto.FLOAT)
    weights, biases = skill_layers(skill)
    act = "Relu" if skill.activation == "relu" else "Tanh"
    for i, (w, b) in enumerate(zip(weights, biases, strict=True)):
        h = node(
            "Gemm",
            [h, const(f"layers.{i}.weight", w, net_np), const(f"layers.{i}.bias", b, net_np)],
            transB=1,
        )
        if i + 1 < len(weights):
            h = node(act, [h])
    low = np.asarray(meta["action"]["low"], dtype=np.float64)
    high = np.asarray(meta["action"]["high"], dtype=np.float64)
    if skill.action_kind == "clip":
        if (low == low[0]).all() and (high == high[0]).all():
            lo, hi = const("action_low", low[0], net_np), const("action_high", high[0], net_np)
            h = node("Clip", [h, lo, hi])
        else:
            h = node("Min", [h, const("action_high", high, net_np)])
            h = node("Max", [h, const("action_low", low, net_np)])
    else:
        a = 0.5 * (high - low)
        h = node("Mul", [node("Tanh", [h]), const("half_range", a, net_np)])
        h = node("Add", [h, const("mid", low + a, net_np)])
    nodes.append(helper.make_node("Identity", [h], ["action"], name="action"))
    out = helper.make_tensor_value_info("action", net_onnx, ["batch", 2])
    graph = helper.make_graph(nodes, f"skillweave_skill_{skill.goal}", [inp], [out], inits)
    model = helper.make_model(
        graph,
        opset_imports=[helper.make_opsetid("", OPSET)],
        producer_name="skillweave",
        ir_version=IR_VERSION,
    )
    props = {"skillweave.goal": skill.goal, "skillweave.scenario_hash": skill.scenario_hash}
    helper.set_model_props(model, props)
    return model


def export_onnx(
    skill_path: str | os.PathLike[str],
    scenario: Scenario,
    out: str | os.PathLike[str],
    *,
    include_observation: bool = False,
    dtype: str = "float64",
    states: int = MIN_STATES,
    seed: int = 0,
    tolerance: float = TOLERANCE,
) -> tuple[Path, ParityReport]:
    """Writes the skill at ``skill_path`` (trained for ``scenario``) as ONNX to ``out`` once
    ``onnxruntime`` on the graph matches the Rust skill in the graph's precision on ``states``
    workspace states; returns the path and the report."""
    import onnx
    import onnxruntime as ort

    skill = Skill.load(skill_path, scenario.hash)
    model = skill_to_onnx(skill, include_observation, dtype)
    try:
        onnx.checker.check_model(model, full_check=True)
    except onnx.checker.ValidationError as e:  # pragma: no cover - a bug of this writer
        raise InteropError(f"the exported graph does not validate: {e}") from e
    st, obs = gate_states(scenario, skill.goal, states, seed)
    name = "state" if include_observation else "observation"
    x = st if include_observation else obs

    def run(m: Any, dt: Any) -> F64:
        return ort_run(m.SerializeToString(), name, "action", x.astype(dt), None)

    def got(p: Precision) -> F64:
        if include_observation:
            return np.asarray(skill.skill_action(st, (1.0, 1.0), precision=p))
        return skill_actions(skill, obs, p)

    # The gate: the skill in f64 against the graph's function (widened to float64).
    report = check_parity(
        f"{skill_path} -> ONNX ({dtype})",
        got("f64"),
        run(widen_to_double(model), np.float64),
        st,
        reference=f"onnxruntime {ort.__version__} (graph widened to float64)",
        seed=seed,
        precision="f64",
        tolerance=tolerance,
    )
    props = {p.key: p.value for p in model.metadata_props}
    props.update(
        {
            "skillweave.parity_reference": report.reference,
            "skillweave.parity_max_abs_error": repr(report.max_abs_error),
            "skillweave.parity_tolerance": repr(report.tolerance),
            "skillweave.parity_states": str(report.states),
            "skillweave.parity_seed": str(seed),
        }
    )
    if dtype == "float32":  # measured, not gated: float32 rounding of two implementations
        in_dt = np.float64 if include_observation else np.float32
        want32 = run(model, in_dt)
        precisions: tuple[Precision, ...] = ("f32", "f64")
        for p in precisions:
            err = float(np.abs(got(p) - want32).max())
            props[f"skillweave.float32_max_abs_error_vs_skill_{p}"] = repr(err)
    onnx.helper.set_model_props(model, props)
    return write_atomic(out, model.SerializeToString()), report
