"""ONNX import: a feed-forward policy graph read with the ``onnx`` package, validated node by
node, converted to the skill format, and written only if it passes the parity gate of
:mod:`agents.skill_gate` against ``onnxruntime``.

What is accepted is what stable-baselines3's documented export produces (an ``OnnxableSB3Policy``
wrapper calling ``policy(observation, deterministic=True)``, exported by ``torch.onnx.export``)
and hand-built graphs of the same shape: one float input ``(batch, 6)`` (``goal_relative_v1``
observations), then

* optional input normalisation: ``Sub``/``Add``/``Mul``/``Div`` by constants, then ``Clip(-c, c)``
  (stored as the skill's ``observation.normalize``);
* affine layers: ``Gemm`` (``transA = 0``) or ``MatMul`` + ``Add``, each hidden one followed by the
  same ``Relu`` or ``Tanh``;
* optional output processing: ``Clip(low, high)`` (action ``clip``), or ``Tanh`` then optional
  ``Mul``/``Add`` scaling (action ``tanh_squash`` with the box it maps to); ``Mul``/``Add`` right
  after the last layer are folded into it. A graph without any (SB3's export returns the Gaussian
  mean, which ``predict`` clips) gets the action ``clip`` to ``[-1, 1]²``, and the gate compares
  against the ONNX output clipped the same way;
* shape plumbing that leaves the batch tensor unchanged: ``Identity``, ``Cast`` to float,
  ``Flatten(axis=1)``, ``Reshape`` to ``(batch, width)``, ``Expand`` to its own shape, adding a
  constant zero; constant sub-graphs (``Constant``, ``Shape``, ``ConstantOfShape``, arithmetic on
  constants) are folded.

Only the nodes that the chosen output (default: the first, SB3's actions) depends on are
converted; the others (the value head and log-probability of SB3's export) are listed in the
metadata as ignored. Every node of the graph must still be a known default-domain ONNX operator
without sub-graphs, and the graph must be acyclic. Before any tensor is decoded its declared size
(dims × element size, from the protobuf metadata) is checked against :data:`MAX_TENSOR_BYTES`;
tensors stored outside the file (external data) are refused, as are non-finite values.
"""

from __future__ import annotations

import dataclasses
import hashlib
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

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
from skillweave._types import F64

MAX_FILE_BYTES: int = 256 * 2**20
"""Largest ONNX file read (the whole file is parsed in memory)."""

MAX_TENSOR_BYTES: int = 64 * 2**20
"""Largest declared tensor (dims × element size) decoded; skills are far smaller."""

OBSERVATION_DIM: int = 6
"""Width of ``goal_relative_v1`` observations, the network input."""

ACTION_DIM: int = 2
"""Width of the action output."""

# ONNX TensorProto element types that may appear, with their sizes in bytes.
_ELEM_SIZE: dict[int, int] = {1: 4, 2: 1, 3: 1, 5: 2, 6: 4, 7: 8, 9: 1, 10: 2, 11: 8, 16: 2}
_FLOAT_TYPES = (1, 11)  # FLOAT, DOUBLE
_FOLDABLE = {
    "Add": np.add,
    "Sub": np.subtract,
    "Mul": np.multiply,
    "Div": np.divide,
    "Pow": np.power,
}
_FOLDABLE_UNARY: dict[str, Callable[[Any], Any]] = {
    "Neg": np.negative,
    "Exp": np.exp,
    "Log": np.log,
    "Sqrt": np.sqrt,
    "Abs": np.abs,
    "Reciprocal": np.reciprocal,
    "Identity": lambda x: x,
}


def _onnx() -> Any:
    try:
        import onnx
    except ImportError as e:  # pragma: no cover - exercised only without the extra
        raise InteropError(
            "ONNX support needs the `onnx` extra: pip install 'skillweave[onnx]'"
        ) from e
    return onnx


# --- tensors -----------------------------------------------------------------------------------


def _declared_bytes(t: Any, where: str) -> int:
    dims = list(t.dims)
    if any(d < 0 for d in dims):
        raise InteropError(f"{where}: negative dimension in {dims}")
    size = _ELEM_SIZE.get(int(t.data_type))
    if size is None:
        raise InteropError(f"{where}: unsupported element type {t.data_type}")
    return int(np.prod(dims, dtype=object)) * size


def tensor_value(t: Any, where: str) -> np.ndarray:
    """Decodes a TensorProto after checking its declared size, storage and finiteness."""
    onnx = _onnx()
    if t.data_location == onnx.TensorProto.EXTERNAL or len(t.external_data) > 0:
        raise InteropError(f"{where}: stored as external data; only self-contained files are read")
    declared = _declared_bytes(t, where)
    if declared > MAX_TENSOR_BYTES:
        raise InteropError(
            f"{where}: declares {declared:,} bytes (dims {list(t.dims)}), over the limit of "
            f"{MAX_TENSOR_BYTES:,}"
        )
    count = int(np.prod(list(t.dims), dtype=np.int64))
    size = _ELEM_SIZE[int(t.data_type)]
    if t.raw_data:
        stored = len(t.raw_data)
        if stored != declared:
            raise InteropError(f"{where}: declares {declared:,} bytes but stores {stored:,}")
    else:
        fields = {
            1: t.float_data,
            11: t.double_data,
            7: t.int64_data,
            6: t.int32_data,
            9: t.int32_data,
            10: t.int32_data,
            16: t.int32_data,
            2: t.int32_data,
            3: t.int32_data,
            5: t.int32_data,
        }
        stored = len(fields[int(t.data_type)])
        if stored != count:
            raise InteropError(f"{where}: declares {count:,} values but stores {stored:,}")
    del size
    arr = onnx.numpy_helper.to_array(t)
    if arr.dtype.kind == "f" and not np.isfinite(arr).all():
        idx = tuple(int(i) for i in np.argwhere(~np.isfinite(arr))[0])
        raise InteropError(f"{where}: non-finite value {arr[idx]} at index {list(idx)}")
    return np.asarray(arr)


# --- the abstract values of the conversion -----------------------------------------------------


@dataclass(frozen=True)
class Const:
    """A constant tensor."""

    value: np.ndarray


@dataclass(frozen=True)
class ShapeOf:
    """The shape of the batch tensor, ``(batch, width)`` (``batch`` symbolic: -1)."""

    dims: tuple[int, ...]


@dataclass(frozen=True)
class Flow:
    """The batch tensor: the network built so far, applied to the input."""

    width: int
    scale: tuple[float, ...]  # input affine x * scale + shift, before any layer
    shift: tuple[float, ...]
    in_clip: float | None = None
    weights: tuple[np.ndarray, ...] = ()
    biases: tuple[np.ndarray, ...] = ()
    activations: tuple[str, ...] = ()  # after each hidden layer
    pending: str | None = None  # activation after the last layer (hidden or output squash)
    out_scale: tuple[float, ...] | None = None  # after an output tanh: y * out_scale + out_shift
    out_shift: tuple[float, ...] | None = None
    out_clip: tuple[float, float] | None = None

    @property
    def has_layers(self) -> bool:
        return bool(self.weights)

    @property
    def linear_open(self) -> bool:
        """The last layer's output, with nothing applied after it yet."""
        return self.has_layers and self.pending is None and self.out_clip is None


@dataclass
class ConvertedNetwork:
    """The network of a graph in skill terms."""

    weights: list[np.ndarray]
    biases: list[np.ndarray]
    activation: str
    normalize: dict[str, Any] | None
    action_kind: str
    action_low: list[float]
    action_high: list[float]
    clip_added: bool
    input_name: str
    input_dtype: int
    batch: int | None
    output_name: str
    converted_nodes: list[str] = field(default_factory=list)
    ignored_nodes: list[str] = field(default_factory=list)


def _node_name(node: Any, i: int) -> str:
    return f"node {node.name or '#' + str(i)!r} ({node.op_type})"


def _attrs(node: Any) -> dict[str, Any]:
    onnx = _onnx()
    out = {}
    for a in node.attribute:
        if a.type == onnx.AttributeProto.TENSOR:
            out[a.name] = a.t
        else:
            out[a.name] = onnx.helper.get_attribute_value(a)
    return out


def _vector(c: np.ndarray, width: int, where: str) -> np.ndarray:
    """A constant broadcast along the feature axis: shape (), (w,), (1, w)."""
    v = np.asarray(c, dtype=np.float64)
    if v.ndim == 0 or v.shape in ((1,), (1, 1)):
        return np.full(width, float(v.reshape(-1)[0]))
    if v.shape in ((width,), (1, width)):
        return v.reshape(width)
    raise InteropError(
        f"{where}: constant of shape {list(v.shape)} does not broadcast to (batch, {width})"
    )


class _Converter:
    def __init__(self, graph: Any, output: str | None) -> None:
        self.graph = graph
        onnx = _onnx()
        self.onnx = onnx
        self.values: dict[str, Any] = {}
        inits = {t.name for t in graph.initializer}
        if len(graph.sparse_initializer) > 0:
            raise InteropError("sparse initializers are not supported")
        for t in graph.initializer:
            self.values[t.name] = Const(tensor_value(t, f"initializer {t.name!r}"))
        inputs = [i for i in graph.input if i.name not in inits]
        if len(inputs) != 1:
            raise InteropError(
                f"the graph has {len(inputs)} inputs {[i.name for i in inputs]}; a policy has one"
            )
        inp = inputs[0]
        tt = inp.type.tensor_type
        if tt.elem_type not in _FLOAT_TYPES:
            raise InteropError(f"input {inp.name!r}: element type {tt.elem_type} is not float")
        dims = list(tt.shape.dim)
        if len(dims) != 2:
            raise InteropError(
                f"input {inp.name!r} has rank {len(dims)}; expected (batch, {OBSERVATION_DIM})"
            )
        width = dims[1].dim_value if dims[1].HasField("dim_value") else None
        if width != OBSERVATION_DIM:
            raise InteropError(
                f"input {inp.name!r} has {width if width is not None else 'a symbolic number of'} "
                f"features; goal_relative_v1 observations have {OBSERVATION_DIM}"
            )
        self.batch = dims[0].dim_value if dims[0].HasField("dim_value") else None
        self.input_name = inp.name
        self.input_dtype = int(tt.elem_type)
        self.values[inp.name] = Flow(
            width=OBSERVATION_DIM,
            scale=(1.0,) * OBSERVATION_DIM,
            shift=(0.0,) * OBSERVATION_DIM,
        )
        if len(graph.output) == 0:
            raise InteropError("the graph has no outputs")
        names = [o.name for o in graph.output]
        if output is None:
            output = names[0]
        elif output not in names:
            raise InteropError(f"output {output!r} is not a graph output (outputs: {names})")
        self.output = output

    # -- structure ------------------------------------------------------------------------------

    def order(self) -> list[int]:
        """Topological order of all nodes (Kahn); refuses cycles, undefined inputs, unknown ops."""
        nodes = list(self.graph.node)
        producer: dict[str, int] = {}
        for i, n in enumerate(nodes):
            if n.domain not in ("", "ai.onnx"):
                raise InteropError(
                    f"{_node_name(n, i)}: custom domain {n.domain!r} is not supported"
                )
            if not self.onnx.defs.has(n.op_type):
                raise InteropError(f"{_node_name(n, i)}: unknown operator {n.op_type!r}")
            for a in n.attribute:
                if a.type in (self.onnx.AttributeProto.GRAPH, self.onnx.AttributeProto.GRAPHS):
                    raise InteropError(
                        f"{_node_name(n, i)}: control flow (sub-graph attribute {a.name!r}) is "
                        "not a feed-forward policy"
                    )
            for o in n.output:
                if not o:
                    continue
                if o in producer or o in self.values:
                    raise InteropError(f"{_node_name(n, i)}: tensor {o!r} is produced twice")
                producer[o] = i
        deps: list[set[int]] = []
        for i, n in enumerate(nodes):
            d = set()
            for x in n.input:
                if not x:
                    continue
                if x in producer:
                    d.add(producer[x])
                elif x not in self.values:
                    raise InteropError(f"{_node_name(n, i)}: input {x!r} is never defined")
            deps.append(d)
        users: list[list[int]] = [[] for _ in nodes]
        for i, d in enumerate(deps):
            for j in d:
                users[j].append(i)
        pending = [len(d) for d in deps]
        ready = [i for i, p in enumerate(pending) if p == 0]
        order: list[int] = []
        while ready:
            i = ready.pop()
            order.append(i)
            for u in users[i]:
                pending[u] -= 1
                if pending[u] == 0:
                    ready.append(u)
        if len(order) != len(nodes):
            stuck = [_node_name(nodes[i], i) for i, p in enumerate(pending) if p > 0]
            raise InteropError(f"the graph has a cycle through {', '.join(stuck[:4])}")
        if self.output not in producer and self.output not in self.values:
            raise InteropError(f"output {self.output!r} is never computed")
        # The cone of the chosen output.
        cone: set[int] = set()
        stack = [producer[self.output]] if self.output in producer else []
        while stack:
            i = stack.pop()
            if i in cone:
                continue
            cone.add(i)
            stack.extend(deps[i])
        self.producer = producer
        return [i for i in order if i in cone]

    # -- conversion -----------------------------------------------------------------------------

    def run(self) -> ConvertedNetwork:
        order = self.order()
        nodes = list(self.graph.node)
        for i in order:
            n = nodes[i]
            where = _node_name(n, i)
            args = [self.values.get(x) if x else None for x in n.input]
            outs = self.apply(n, args, where)
            for name, v in zip(n.output, outs, strict=False):
                if name:
                    self.values[name] = v
        result = self.values[self.output]
        converted = [_node_name(nodes[i], i) for i in order]
        ignored = [_node_name(n, i) for i, n in enumerate(nodes) if i not in set(order)]
        return self.finish(result, converted, ignored)

    def apply(self, n: Any, args: list[Any], where: str) -> list[Any]:
        op = n.op_type
        at = _attrs(n)
        flows = [a for a in args if isinstance(a, Flow)]
        if op == "Constant":
            if "value" not in at:
                raise InteropError(f"{where}: only the `value` form of Constant is supported")
            return [Const(tensor_value(at["value"], where))]
        if not flows:
            return [self.fold(op, n, at, args, where)]
        f = flows[0]
        if len(flows) > 1:
            raise InteropError(f"{where}: combines two batch tensors; not a feed-forward chain")
        if args[0] is not f and op not in ("Add", "Mul", "Expand"):
            raise InteropError(f"{where}: the batch tensor must be the first input")
        if op in ("Identity", "Dropout"):
            return [f]
        if op == "Cast":
            if int(at.get("to", 0)) not in _FLOAT_TYPES:
                raise InteropError(f"{where}: cast of the batch tensor to type {at.get('to')}")
            return [f]
        if op == "Flatten":
            if int(at.get("axis", 1)) != 1:
                raise InteropError(f"{where}: Flatten with axis {at.get('axis')} (only 1)")
            return [f]
        if op == "Shape":
            return [ShapeOf((-1, f.width))]
        if op == "Reshape":
            shape = self.const(args, 1, where).astype(np.int64).tolist()
            if len(shape) != 2 or shape[1] != f.width or shape[0] not in (-1, 0, self.batch or -2):
                raise InteropError(f"{where}: reshape of (batch, {f.width}) to {shape}")
            return [f]
        if op == "Expand":
            target = args[1]
            dims = (
                target.dims
                if isinstance(target, ShapeOf)
                else tuple(self.const(args, 1, where).astype(np.int64).tolist())
            )
            if tuple(dims[-1:]) not in ((f.width,), (1,)) or len(dims) > 2:
                raise InteropError(f"{where}: expand of (batch, {f.width}) to {list(dims)}")
            return [f]
        if op in ("Gemm", "MatMul"):
            return [self.layer(op, f, at, args, where)]
        if op in ("Relu", "Tanh"):
            if not f.linear_open:
                raise InteropError(f"{where}: {op} must follow an affine layer")
            return [dataclasses.replace(f, pending=op.lower())]
        if op in ("Add", "Sub", "Mul", "Div"):
            other = args[1] if args[0] is f else args[0]
            if not isinstance(other, Const):
                raise InteropError(f"{where}: the other operand must be a constant")
            if op in ("Sub", "Div") and args[0] is not f:
                raise InteropError(f"{where}: constant {op.lower()} batch tensor is not supported")
            return [self.arith(op, f, _vector(other.value, f.width, where), where)]
        if op == "Clip":
            lo, hi = self.clip_bounds(n, at, args, where)
            return [self.clip(f, lo, hi, where)]
        raise InteropError(f"{where}: operator {op} is not supported on the batch tensor")

    def const(self, args: list[Any], k: int, where: str) -> np.ndarray:
        if k >= len(args) or not isinstance(args[k], Const):
            raise InteropError(f"{where}: input {k} must be a constant")
        return np.asarray(args[k].value)

    def fold(self, op: str, n: Any, at: dict[str, Any], args: list[Any], where: str) -> Any:
        if any(isinstance(a, ShapeOf) for a in args):
            if op == "ConstantOfShape":
                dims = args[0].dims
                fill = tensor_value(at["value"], where) if "value" in at else np.zeros(1)
                shape = tuple(1 if d < 0 else d for d in dims)
                return Const(np.full(shape, np.asarray(fill).reshape(-1)[0]))
            if op == "Identity":
                return args[0]
            raise InteropError(f"{where}: operator {op} on a shape is not supported")
        vals: list[Any] = [None if a is None else np.asarray(a.value) for a in args]
        try:
            if op in _FOLDABLE:
                return Const(_FOLDABLE[op](vals[0], vals[1]))
            if op in _FOLDABLE_UNARY:
                return Const(_FOLDABLE_UNARY[op](vals[0]))
            if op == "Cast":
                dt = self.onnx.helper.tensor_dtype_to_np_dtype(int(at["to"]))
                return Const(vals[0].astype(dt))
            if op == "Shape":
                return Const(np.array(vals[0].shape, dtype=np.int64))
            if op == "ConstantOfShape":
                sizes = [int(d) for d in vals[0].reshape(-1)]
                if int(np.prod(sizes, dtype=object)) * 8 > MAX_TENSOR_BYTES:
                    raise InteropError(f"{where}: constant of shape {sizes} is too large")
                fill = tensor_value(at["value"], where) if "value" in at else np.zeros(1)
                return Const(np.full(sizes, np.asarray(fill).reshape(-1)[0]))
            if op == "Unsqueeze":
                axes = vals[1] if len(vals) > 1 and vals[1] is not None else at.get("axes")
                return Const(
                    np.expand_dims(vals[0], tuple(int(a) for a in np.ravel(np.asarray(axes))))
                )
            if op == "Concat":
                return Const(np.concatenate(vals, axis=int(at.get("axis", 0))))
            if op == "Reshape":
                return Const(vals[0].reshape([int(d) for d in vals[1]]))
        except InteropError:
            raise
        except (ValueError, TypeError, KeyError, IndexError) as e:
            raise InteropError(f"{where}: cannot fold constant {op}: {e}") from e
        raise InteropError(f"{where}: operator {op} is not supported")

    def layer(self, op: str, f: Flow, at: dict[str, Any], args: list[Any], where: str) -> Flow:
        if f.has_layers and (f.pending is None or f.out_clip is not None):
            raise InteropError(
                f"{where}: an affine layer must follow the input or a hidden activation"
            )
        if f.out_scale is not None:
            raise InteropError(f"{where}: output scaling before a further layer")
        b_mat = self.const(args, 1, where).astype(np.float64)
        if b_mat.ndim != 2:
            raise InteropError(f"{where}: weight of shape {list(b_mat.shape)} is not a matrix")
        if op == "Gemm":
            if int(at.get("transA", 0)) != 0:
                raise InteropError(f"{where}: transA = 1 is not supported")
            w = b_mat if int(at.get("transB", 0)) == 1 else b_mat.T  # (out, in)
            w = w * float(at.get("alpha", 1.0))
            if len(args) > 2 and args[2] is not None:
                bias = _vector(self.const(args, 2, where), w.shape[0], where)
                bias = bias * float(at.get("beta", 1.0))
            else:
                bias = np.zeros(w.shape[0])
        else:
            w = b_mat.T
            bias = np.zeros(w.shape[0])
        if w.shape[1] != f.width:
            raise InteropError(
                f"{where}: weight expects {w.shape[1]} inputs but the batch tensor has {f.width}"
            )
        acts = f.activations + ((f.pending,) if f.has_layers else ())
        return dataclasses.replace(
            f,
            width=int(w.shape[0]),
            weights=(*f.weights, w),
            biases=(*f.biases, bias),
            activations=tuple(a for a in acts if a is not None),
            pending=None,
        )

    def arith(self, op: str, f: Flow, k: np.ndarray, where: str) -> Flow:
        if op in ("Add", "Sub") and not k.any():
            return f
        if op in ("Mul", "Div") and (k == 1).all():
            return f
        if op == "Div":
            if (k == 0).any():
                raise InteropError(f"{where}: division by zero")
            op, k = "Mul", 1.0 / k
        if op == "Sub":
            op, k = "Add", -k
        if not f.has_layers and f.in_clip is None:
            scale, shift = np.array(f.scale), np.array(f.shift)
            if op == "Add":
                shift = shift + k
            else:
                scale, shift = scale * k, shift * k
            return dataclasses.replace(f, scale=tuple(scale), shift=tuple(shift))
        if f.linear_open:
            w, b = f.weights[-1], f.biases[-1]
            if op == "Add":
                b = b + k
            else:
                w, b = w * k[:, None], b * k
            return dataclasses.replace(f, weights=(*f.weights[:-1], w), biases=(*f.biases[:-1], b))
        if f.pending == "tanh" and f.out_clip is None:
            scale = np.array(f.out_scale if f.out_scale is not None else (1.0,) * f.width)
            shift = np.array(f.out_shift if f.out_shift is not None else (0.0,) * f.width)
            if op == "Add":
                shift = shift + k
            else:
                scale, shift = scale * k, shift * k
            return dataclasses.replace(f, out_scale=tuple(scale), out_shift=tuple(shift))
        raise InteropError(f"{where}: {op} at this point of the network is not supported")

    def clip_bounds(
        self, n: Any, at: dict[str, Any], args: list[Any], where: str
    ) -> tuple[float, float]:
        if "min" in at or "max" in at:
            return float(at.get("min", -np.inf)), float(at.get("max", np.inf))
        lo = (
            float(self.const(args, 1, where).reshape(-1)[0])
            if len(args) > 1 and args[1]
            else -np.inf
        )
        hi = (
            float(self.const(args, 2, where).reshape(-1)[0])
            if len(args) > 2 and args[2]
            else np.inf
        )
        return lo, hi

    def clip(self, f: Flow, lo: float, hi: float, where: str) -> Flow:
        if not lo < hi:
            raise InteropError(f"{where}: empty clip interval [{lo}, {hi}]")
        if not f.has_layers:
            if f.in_clip is not None or not (np.isfinite(hi) and lo == -hi):
                raise InteropError(
                    f"{where}: input clipping must be one symmetric Clip(-c, c) after the "
                    f"normalisation (found [{lo}, {hi}])"
                )
            return dataclasses.replace(f, in_clip=float(hi))
        if f.out_clip is not None or f.pending == "relu":
            raise InteropError(f"{where}: Clip at this point of the network is not supported")
        if f.pending is None and not (np.isfinite(lo) and np.isfinite(hi)):
            raise InteropError(f"{where}: an output Clip needs finite bounds, got [{lo}, {hi}]")
        return dataclasses.replace(f, out_clip=(lo, hi))

    def finish(self, f: Any, converted: list[str], ignored: list[str]) -> ConvertedNetwork:
        if not isinstance(f, Flow) or not f.has_layers:
            raise InteropError(
                f"output {self.output!r} is not computed by affine layers of the input"
            )
        if f.width != ACTION_DIM:
            raise InteropError(
                f"output {self.output!r} has {f.width} components; skills output {ACTION_DIM}"
            )
        acts = set(f.activations)
        if len(acts) > 1:
            raise InteropError(f"hidden layers mix activations {sorted(acts)}; the format has one")
        activation = acts.pop() if acts else "relu"
        clip_added = False
        if f.pending == "relu":
            raise InteropError("a Relu on the output is not an action post-processing")
        if f.pending == "tanh":
            a = np.array(f.out_scale if f.out_scale is not None else (1.0,) * ACTION_DIM)
            c = np.array(f.out_shift if f.out_shift is not None else (0.0,) * ACTION_DIM)
            if (a <= 0).any():
                raise InteropError("output scaling after Tanh must be positive per component")
            kind, low, high = "tanh_squash", c - a, c + a
            if f.out_clip is not None and (f.out_clip[0] > low.min() or f.out_clip[1] < high.max()):
                raise InteropError(
                    f"output Clip {list(f.out_clip)} cuts the squashed range [{low}, {high}]"
                )
        elif f.out_clip is not None:
            kind = "clip"
            low = np.full(ACTION_DIM, f.out_clip[0])
            high = np.full(ACTION_DIM, f.out_clip[1])
        else:
            kind, low, high, clip_added = "clip", -np.ones(ACTION_DIM), np.ones(ACTION_DIM), True
        normalize = None
        scale, shift = np.array(f.scale), np.array(f.shift)
        if f.in_clip is not None or (scale != 1).any() or (shift != 0).any():
            if (scale <= 0).any():
                i = int(np.argmax(scale <= 0))
                raise InteropError(f"input scaling of component {i} by {scale[i]} is not positive")
            inv2 = 1.0 / scale**2
            eps = min(1e-8, 0.5 * float(inv2.min()))
            normalize = {
                "mean": (-shift / scale).tolist(),
                "var": (inv2 - eps).tolist(),
                "clip": float(f.in_clip)
                if f.in_clip is not None
                else float(np.finfo(np.float32).max),
                "epsilon": eps,
            }
        return ConvertedNetwork(
            weights=[np.asarray(w, dtype=np.float32) for w in f.weights],
            biases=[np.asarray(b, dtype=np.float32) for b in f.biases],
            activation=activation,
            normalize=normalize,
            action_kind=kind,
            action_low=[float(x) for x in low],
            action_high=[float(x) for x in high],
            clip_added=clip_added,
            input_name=self.input_name,
            input_dtype=self.input_dtype,
            batch=self.batch,
            output_name=self.output,
            converted_nodes=converted,
            ignored_nodes=ignored,
        )


def load_model(path: str | os.PathLike[str]) -> Any:
    """Reads an ONNX file (size-checked, external data refused)."""
    onnx = _onnx()
    p = Path(path)
    size = p.stat().st_size
    if size > MAX_FILE_BYTES:
        raise InteropError(f"{p}: {size:,} bytes, over the limit of {MAX_FILE_BYTES:,}")
    try:
        return onnx.load_model(str(p), load_external_data=False)
    except Exception as e:  # protobuf decode errors have no common class
        raise InteropError(f"{p}: not an ONNX model ({type(e).__name__}: {e})") from e


def convert_graph(model: Any, output: str | None = None) -> ConvertedNetwork:
    """The network of an ONNX ``ModelProto`` in skill terms (every node validated)."""
    return _Converter(model.graph, output).run()


def widen_to_double(model: Any) -> Any:
    """A copy of the model computing in float64: float32 initialisers, ``Constant`` and
    ``ConstantOfShape`` values, ``Cast`` targets and declared tensor types widened (exactly:
    every float32 value is a float64 value). onnxruntime on it is the graph's function without
    float32 rounding, the reference of the parity gate."""
    onnx = _onnx()
    from onnx import TensorProto, numpy_helper

    m = onnx.ModelProto()
    m.CopyFrom(model)
    g = m.graph

    def widen(t: Any) -> None:
        if t.data_type == TensorProto.FLOAT:
            arr = numpy_helper.to_array(t).astype(np.float64)
            t.CopyFrom(numpy_helper.from_array(arr, t.name))

    for t in g.initializer:
        widen(t)
    for n in g.node:
        for a in n.attribute:
            if a.type == onnx.AttributeProto.TENSOR:
                widen(a.t)
            if n.op_type == "Cast" and a.name == "to" and a.i == TensorProto.FLOAT:
                a.i = TensorProto.DOUBLE
    for vi in [*g.input, *g.output, *g.value_info]:
        tt = vi.type.tensor_type
        if tt.elem_type == TensorProto.FLOAT:
            tt.elem_type = TensorProto.DOUBLE
    return m


def ort_run(
    model_bytes: bytes, input_name: str, output_name: str, x: np.ndarray, batch: int | None
) -> F64:
    """``onnxruntime`` (one thread, CPU) on the rows of ``x``, in chunks of the graph's declared
    batch size when it has a fixed one."""
    try:
        import onnxruntime as ort
    except ImportError as e:  # pragma: no cover
        raise InteropError("the parity gate needs the `onnx` extra (onnxruntime)") from e
    opts = ort.SessionOptions()
    opts.intra_op_num_threads = 1
    opts.inter_op_num_threads = 1
    try:
        sess = ort.InferenceSession(model_bytes, opts, providers=["CPUExecutionProvider"])
    except Exception as e:  # onnxruntime raises its own exception types
        raise InteropError(f"onnxruntime cannot load the graph: {e}") from e
    chunk = batch or len(x)
    outs = []
    for start in range(0, len(x), chunk):
        part = x[start : start + chunk]
        pad = chunk - len(part)
        if pad:
            part = np.concatenate([part, np.repeat(part[-1:], pad, axis=0)])
        (y,) = sess.run([output_name], {input_name: part})
        outs.append(np.asarray(y, dtype=np.float64).reshape(len(part), -1)[: chunk - pad])
    return np.concatenate(outs)


def onnx_reference(model: Any, net: ConvertedNetwork, obs: F64, widen: bool) -> F64:
    """onnxruntime on the observations, the graph widened to float64 (``widen``) or as it is,
    with the clip the importer adds when the graph has no output processing."""
    if widen:
        x, graph = obs.astype(np.float64), widen_to_double(model)
    else:
        x, graph = obs.astype(np.float32 if net.input_dtype == 1 else np.float64), model
    y = ort_run(graph.SerializeToString(), net.input_name, net.output_name, x, net.batch)
    if net.clip_added:
        y = np.clip(y, net.action_low, net.action_high)
    return y


def import_onnx(
    path: str | os.PathLike[str],
    scenario: Scenario,
    goal: str,
    out: str | os.PathLike[str],
    *,
    output: str | None = None,
    states: int = MIN_STATES,
    seed: int = 0,
    tolerance: float = TOLERANCE,
    algorithm: str = "onnx",
) -> tuple[Path, ParityReport]:
    """Converts an ONNX policy to a skill reaching ``goal`` in ``scenario`` and writes it to
    ``out`` (a ``.safetensors`` path, or a folder: ``out/<goal>.safetensors``) if it passes the
    parity gate: the skill in ``f64`` against onnxruntime on the graph widened to float64. For a
    float32 graph, the differences between onnxruntime on the graph as it is and the skill in
    ``f32`` and ``f64`` are measured and recorded too (``training.parity.float32_graph``);
    returns the path and the report."""
    from agents.export import ActorLayers, TrainingInfo, skill_bytes, skill_metadata

    src = Path(path)
    model = load_model(src)
    net = convert_graph(model, output)
    region = scenario.region(goal)
    actor = ActorLayers(net.weights, net.biases, net.activation, net.action_kind, algorithm)
    data = src.read_bytes()
    source = {
        "format": "onnx",
        "file": src.name,
        "sha256": hashlib.sha256(data).hexdigest(),
        "opset": [int(o.version) for o in model.opset_import if o.domain in ("", "ai.onnx")],
        "producer": f"{model.producer_name} {model.producer_version}".strip(),
        "output": net.output_name,
        "converted_nodes": len(net.converted_nodes),
        "ignored_nodes": net.ignored_nodes,
        "clip_added": net.clip_added,
    }

    def build(extra: dict[str, Any]) -> bytes:
        meta = skill_metadata(
            actor,
            goal=goal,
            goal_xy=(float(region.centroid[0]), float(region.centroid[1])),
            scenario_hash=scenario.hash,
            action_low=net.action_low,
            action_high=net.action_high,
            training=TrainingInfo(algorithm=algorithm, steps=0, seed=0, extra=extra),
            normalize=net.normalize,
        )
        return skill_bytes(net.weights, net.biases, meta)

    try:
        skill = Skill.from_bytes(build({"source": source}), scenario.hash)
    except ValueError as e:
        raise InteropError(f"{src}: the converted network is not a valid skill: {e}") from e
    st, obs = gate_states(scenario, goal, states, seed)
    # The gate: the skill in f64 against the graph's own function (widened to float64, so that
    # float32 rounding of either side does not hide or fake a conversion error).
    report = check_parity(
        str(src),
        skill_actions(skill, obs, "f64"),
        onnx_reference(model, net, obs, widen=True),
        st,
        reference=f"{_ort_name()} (graph widened to float64)",
        seed=seed,
        precision="f64",
        tolerance=tolerance,
    )
    parity = report.to_json()
    if net.input_dtype == 1:  # measured, not gated: two float32 implementations' rounding
        want32 = onnx_reference(model, net, obs, widen=False)
        parity["float32_graph"] = {
            f"max_abs_error_vs_skill_{p}": float(
                np.abs(skill_actions(skill, obs, p) - want32).max()
            )
            for p in ("f32", "f64")
        }
    final = build({"source": source, "parity": parity})
    Skill.from_bytes(final, scenario.hash)
    target = Path(out)
    if target.suffix != ".safetensors":
        target = target / f"{goal}.safetensors"
    return write_atomic(target, final), report


def _ort_name() -> str:
    import onnxruntime as ort

    return f"onnxruntime {ort.__version__}"


__all__: Sequence[str] = [
    "MAX_FILE_BYTES",
    "MAX_TENSOR_BYTES",
    "ConvertedNetwork",
    "convert_graph",
    "import_onnx",
    "load_model",
    "onnx_reference",
    "tensor_value",
]
