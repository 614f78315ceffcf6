"""The skill file format from Python: loading, validation errors, evaluation against a numpy
oracle, physical inputs, and the Lipschitz bounds checked by brute force."""

from __future__ import annotations

import copy
import json
import pickle
import re
import struct
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest

import skillweave
from agents.export import write_skill
from agents.skill import SkillPolicy
from skillweave import ShapeError, SkillError, SkillweaveError

GOAL = (1.5, 2.5)
U_MAX = (0.22, 0.15)


def base_meta(sizes: list[int], activation: str = "relu", kind: str = "clip") -> dict[str, Any]:
    return {
        "format_version": 1,
        "activation": activation,
        "layer_sizes": sizes,
        "observation": {
            "id": "goal_relative_v1",
            "dim": sizes[0],
            "params": {"goal_x": GOAL[0], "goal_y": GOAL[1]},
        },
        "action": {"kind": kind, "low": [-1.0, -1.0], "high": [1.0, 1.0]},
        "goal": "xi1",
        "scenario_hash": "0123abcd",
        "training": {"algorithm": "PPO", "steps": 1234, "seed": 5, "success_rate": 0.9},
    }


def random_layers(
    sizes: list[int], seed: int, scale: float = 1.0
) -> tuple[list[np.ndarray], list[np.ndarray]]:
    rng = np.random.default_rng(seed)
    ws = [
        (rng.normal(size=(o, i)) * scale / np.sqrt(i)).astype(np.float32)
        for i, o in zip(sizes[:-1], sizes[1:], strict=True)
    ]
    bs = [(rng.normal(size=o) * 0.1).astype(np.float32) for o in sizes[1:]]
    return ws, bs


def with_normalize(meta: dict[str, Any], seed: int = 3, clip: float = 4.0) -> dict[str, Any]:
    rng = np.random.default_rng(seed)
    d = meta["layer_sizes"][0]
    meta = copy.deepcopy(meta)
    meta["observation"]["normalize"] = {
        "mean": rng.normal(size=d).tolist(),
        "var": rng.uniform(0.05, 3.0, size=d).tolist(),
        "clip": clip,
        "epsilon": 1e-8,
    }
    return meta


def numpy_skill(
    obs: np.ndarray, ws: list[np.ndarray], bs: list[np.ndarray], meta: dict[str, Any]
) -> np.ndarray:
    """The format's semantics written out in float64 numpy: the oracle."""
    x = np.asarray(obs, dtype=np.float64)
    norm = meta["observation"].get("normalize")
    if norm is not None:
        x = np.clip(
            (x - np.array(norm["mean"])) / np.sqrt(np.array(norm["var"]) + norm["epsilon"]),
            -norm["clip"],
            norm["clip"],
        )
    act = np.tanh if meta["activation"] == "tanh" else (lambda v: np.maximum(v, 0.0))
    for k, (w, b) in enumerate(zip(ws, bs, strict=True)):
        x = x @ w.astype(np.float64).T + b.astype(np.float64)
        if k + 1 < len(ws):
            x = act(x)
    lo, hi = np.array(meta["action"]["low"]), np.array(meta["action"]["high"])
    if meta["action"]["kind"] == "clip":
        return np.clip(x, lo, hi)
    return lo + 0.5 * (np.tanh(x) + 1.0) * (hi - lo)


def goal_relative(states: np.ndarray) -> np.ndarray:
    x, y, th = states[:, 0], states[:, 1], states[:, 2]
    c, s = np.cos(th), np.sin(th)
    dx, dy = GOAL[0] - x, GOAL[1] - y
    return np.stack([x, y, c, s, c * dx + s * dy, -s * dx + c * dy], axis=1)


def random_obs(n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    states = np.column_stack(
        [rng.uniform(0, 5, n), rng.uniform(0, 5, n), rng.uniform(-np.pi, np.pi, n)]
    )
    return goal_relative(states)


def write(tmp: Path, ws: list[Any], bs: list[Any], meta: dict[str, Any], name: str = "s") -> Path:
    return write_skill(tmp / f"{name}.safetensors", ws, bs, meta)


def raw_file(tmp: Path, tensors: dict[str, np.ndarray], meta_text: str | None) -> Path:
    """A safetensors file written by hand (for contents ``write_skill`` refuses to produce)."""
    header: dict[str, Any] = {}
    if meta_text is not None:
        header["__metadata__"] = {"skillweave": meta_text}
    buf = b""
    for name, arr in tensors.items():
        data = np.ascontiguousarray(arr, dtype="<f4").tobytes()
        header[name] = {
            "dtype": "F32",
            "shape": list(arr.shape),
            "data_offsets": [len(buf), len(buf) + len(data)],
        }
        buf += data
    text = json.dumps(header).encode()
    text += b" " * (-len(text) % 8)
    path = tmp / "raw.safetensors"
    path.write_bytes(struct.pack("<Q", len(text)) + text + buf)
    return path


SIZES = [6, 40, 40, 2]


@pytest.fixture
def relu_skill(tmp_path: Path) -> tuple[Path, list[np.ndarray], list[np.ndarray], dict[str, Any]]:
    ws, bs = random_layers(SIZES, 0, scale=2.0)
    meta = with_normalize(base_meta(SIZES))
    return write(tmp_path, ws, bs, meta), ws, bs, meta


# ---------------------------------------------------------------------------------------------
# loading and evaluation


def test_metadata_round_trips_and_properties(relu_skill: Any) -> None:
    path, _, _, meta = relu_skill
    skill = skillweave.load_skill(path)
    assert skill.metadata == meta
    assert skill.layer_sizes == SIZES
    assert (skill.obs_dim, skill.action_dim) == (6, 2)
    assert (skill.activation, skill.action_kind) == ("relu", "clip")
    assert (skill.goal, skill.scenario_hash, skill.observation_id) == (
        "xi1",
        "0123abcd",
        "goal_relative_v1",
    )
    again = skillweave.Skill.from_bytes(skill.to_bytes())
    assert again.metadata == meta
    obs = random_obs(500, 1)
    np.testing.assert_array_equal(again.evaluate(obs), skill.evaluate(obs))


@pytest.mark.parametrize("activation", ["relu", "tanh"])
@pytest.mark.parametrize("kind", ["clip", "tanh_squash"])
@pytest.mark.parametrize("normalize", [False, True])
def test_evaluate_matches_numpy_oracle(
    tmp_path: Path, activation: str, kind: str, normalize: bool
) -> None:
    sizes = [6, 16, 9, 2]
    ws, bs = random_layers(sizes, 7, scale=3.0)
    meta = base_meta(sizes, activation, kind)
    meta["action"] = {"kind": kind, "low": [-0.5, -2.0], "high": [1.0, 1.5]}
    if normalize:
        meta = with_normalize(meta, clip=1.5)
    skill = skillweave.load_skill(write(tmp_path, ws, bs, meta))
    obs = random_obs(5000, 2) * 2.0
    got = skill.evaluate(obs)
    want = numpy_skill(obs, ws, bs, meta)
    assert got.shape == (5000, 2) and got.dtype == np.float64
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)
    lo, hi = np.array([-0.5, -2.0]), np.array([1.0, 1.5])
    assert np.all(got >= lo) and np.all(got <= hi)
    if kind == "clip":  # scale 3 saturates some outputs: the clip is exercised
        assert np.any(got == lo) or np.any(got == hi)


def test_evaluate_large_batch_is_parallel_consistent(relu_skill: Any) -> None:
    path, ws, bs, meta = relu_skill
    skill = skillweave.load_skill(path)
    obs = random_obs(50_000, 4)
    full = skill.evaluate(obs)
    np.testing.assert_allclose(full, numpy_skill(obs, ws, bs, meta), rtol=0, atol=1e-12)
    np.testing.assert_array_equal(skill.evaluate(obs[-7:]), full[-7:])
    np.testing.assert_array_equal(
        skill.evaluate(obs.astype(np.float32)),
        skill.evaluate(obs.astype(np.float32).astype(np.float64)),
    )


def test_skill_action_is_transform_then_evaluate_then_scale(relu_skill: Any) -> None:
    path, ws, bs, meta = relu_skill
    skill = skillweave.load_skill(path)
    rng = np.random.default_rng(5)
    states = np.column_stack(
        [rng.uniform(0, 5, 3000), rng.uniform(0, 5, 3000), rng.uniform(-7, 7, 3000)]
    )
    u = skill.skill_action(states, U_MAX)
    want = numpy_skill(goal_relative(states), ws, bs, meta) * np.array(U_MAX)
    np.testing.assert_allclose(u, want, rtol=0, atol=1e-12)
    assert np.all(np.abs(u) <= np.array(U_MAX) + 1e-15)


def test_skill_policy_wrapper(relu_skill: Any) -> None:
    path, ws, bs, meta = relu_skill
    pol = SkillPolicy.load(path, scenario_hash="0123abcd")
    obs = random_obs(10, 6)
    actions, state = pol.predict(obs)
    assert state is None
    np.testing.assert_allclose(actions, numpy_skill(obs, ws, bs, meta), rtol=0, atol=1e-12)
    single, _ = pol.predict(obs[3])
    np.testing.assert_array_equal(single, actions[3])
    assert pol.goal == "xi1" and pol.obs_dim == 6 and pol.metadata == meta
    fake = SimpleNamespace(
        bounds=(0.0, 5.0, 0.0, 5.0), robot=SimpleNamespace(u1_max=0.22, u2_max=0.15)
    )
    assert pol.lipschitz_in(fake) == pol.lipschitz_bound((0.0, 5.0, 0.0, 5.0), U_MAX)
    restored = pickle.loads(pickle.dumps(pol.skill))
    np.testing.assert_array_equal(restored.evaluate(obs), actions)
    assert restored.metadata == meta
    with pytest.raises(ValueError, match="deterministic"):
        pol.predict(obs, deterministic=False)
    with pytest.raises(SkillError, match="expected scenario hash ffff"):
        SkillPolicy.load(path, scenario_hash="ffff")


# ---------------------------------------------------------------------------------------------
# loader validation: each error a SkillError naming the tensor or field


def test_error_hierarchy() -> None:
    assert issubclass(SkillError, SkillweaveError) and issubclass(SkillError, ValueError)


def test_unknown_activation(tmp_path: Path) -> None:
    ws, bs = random_layers(SIZES, 0)
    meta = base_meta(SIZES)
    meta["activation"] = "gelu"
    with pytest.raises(SkillError, match=r"unknown activation `gelu`.*`activation`"):
        skillweave.load_skill(write(tmp_path, ws, bs, meta))


def test_layer_shape_mismatch_names_both_tensors(tmp_path: Path) -> None:
    ws, bs = random_layers(SIZES, 0)
    ws[2] = np.zeros((2, 39), np.float32)
    with pytest.raises(SkillError, match=r"`layers\.1\.weight`.*\[40, 40\].*`layers\.2\.weight`"):
        skillweave.load_skill(write(tmp_path, ws, bs, base_meta(SIZES)))


def test_bias_shape_and_layer_sizes_mismatch(tmp_path: Path) -> None:
    ws, bs = random_layers(SIZES, 0)
    bs[1] = np.zeros(41, np.float32)
    with pytest.raises(SkillError, match=r"`layers\.1\.bias` has shape \[41\]"):
        skillweave.load_skill(write(tmp_path, ws, bs, base_meta(SIZES)))
    ws, bs = random_layers(SIZES, 0)
    meta = base_meta([6, 40, 30, 2])
    with pytest.raises(
        SkillError, match=r"`layers\.1\.weight` has shape \[40, 40\], expected \[30, 40\]"
    ):
        skillweave.load_skill(write(tmp_path, ws, bs, meta))


@pytest.mark.parametrize("missing", ["layers.0.bias", "layers.2.weight"])
def test_missing_tensor(tmp_path: Path, missing: str) -> None:
    ws, bs = random_layers(SIZES, 0)
    tensors = {f"layers.{i}.weight": w for i, w in enumerate(ws)}
    tensors.update({f"layers.{i}.bias": b for i, b in enumerate(bs)})
    del tensors[missing]
    path = raw_file(tmp_path, tensors, json.dumps(base_meta(SIZES)))
    with pytest.raises(SkillError, match=rf"tensor `{missing}` is missing"):
        skillweave.load_skill(path)


def test_unexpected_tensor(tmp_path: Path) -> None:
    ws, bs = random_layers(SIZES, 0)
    tensors = {f"layers.{i}.weight": w for i, w in enumerate(ws)}
    tensors.update({f"layers.{i}.bias": b for i, b in enumerate(bs)})
    tensors["log_std"] = np.zeros(2, np.float32)
    with pytest.raises(SkillError, match=r"unexpected tensor `log_std`"):
        skillweave.load_skill(raw_file(tmp_path, tensors, json.dumps(base_meta(SIZES))))


def test_observation_dim_mismatch(tmp_path: Path) -> None:
    sizes = [5, 40, 2]
    ws, bs = random_layers(sizes, 0)
    with pytest.raises(
        SkillError, match=r"observation.dim is 5 but transform `goal_relative_v1` produces 6"
    ):
        skillweave.load_skill(write(tmp_path, ws, bs, base_meta(sizes)))
    # The metadata says 6 but the first weight reads 5 inputs.
    meta = base_meta([6, 40, 2])
    with pytest.raises(SkillError, match=r"layers\.0\.weight is 5 but transform"):
        skillweave.load_skill(write(tmp_path, ws, bs, meta))


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_weights_name_tensor_and_index(tmp_path: Path, bad: float) -> None:
    ws, bs = random_layers(SIZES, 0)
    ws[1][7, 12] = bad
    with pytest.raises(SkillError, match=r"`layers\.1\.weight` has non-finite value .* \[7, 12\]"):
        skillweave.load_skill(write(tmp_path, ws, bs, base_meta(SIZES)))
    ws, bs = random_layers(SIZES, 0)
    bs[2][1] = bad
    with pytest.raises(SkillError, match=r"`layers\.2\.bias` has non-finite value .* \[1\]"):
        skillweave.load_skill(write(tmp_path, ws, bs, base_meta(SIZES)))


def test_scenario_mismatch(relu_skill: Any) -> None:
    path = relu_skill[0]
    assert skillweave.load_skill(path, scenario_hash="0123abcd").goal == "xi1"
    with pytest.raises(SkillError, match=r"expected scenario hash beef, file has 0123abcd"):
        skillweave.load_skill(path, scenario_hash="beef")


@pytest.mark.parametrize(
    "field", ["goal", "scenario_hash", "observation.params.goal_y", "action.kind", "training.seed"]
)
def test_missing_metadata_field(tmp_path: Path, field: str) -> None:
    ws, bs = random_layers(SIZES, 0)
    meta = base_meta(SIZES)
    *parents, last = field.split(".")
    node = meta
    for p in parents:
        node = node[p]
    del node[last]
    with pytest.raises(SkillError, match=rf"metadata field `{field}` is missing"):
        skillweave.load_skill(write(tmp_path, ws, bs, meta))


@pytest.mark.parametrize(
    ("field", "value", "shown"),
    [
        ("observation.normalize.clip", -1.0, "-1.0"),
        ("action.low", "wide", '"wide"'),
        ("training.success_rate", 2.0, "2.0"),
        ("layer_sizes", [6], "[6]"),
    ],
)
def test_bad_metadata_field(tmp_path: Path, field: str, value: Any, shown: str) -> None:
    ws, bs = random_layers(SIZES, 0)
    meta = with_normalize(base_meta(SIZES))
    *parents, last = field.split(".")
    node = meta
    for p in parents:
        node = node[p]
    node[last] = value
    with pytest.raises(SkillError, match=rf"`{field}` = {re.escape(shown)} is invalid"):
        skillweave.load_skill(write(tmp_path, ws, bs, meta))


def test_missing_or_broken_metadata_document(tmp_path: Path) -> None:
    ws, bs = random_layers([6, 2], 0)
    tensors = {"layers.0.weight": ws[0], "layers.0.bias": bs[0]}
    with pytest.raises(SkillError, match=r"`__metadata__\.skillweave` is missing"):
        skillweave.load_skill(raw_file(tmp_path, tensors, None))
    with pytest.raises(SkillError, match=r"not valid JSON"):
        skillweave.load_skill(raw_file(tmp_path, tensors, "{oops"))
    meta = base_meta([6, 2])
    meta["action"]["kind"] = "softmax"
    with pytest.raises(SkillError, match=r"unknown action kind `softmax`"):
        skillweave.load_skill(raw_file(tmp_path, tensors, json.dumps(meta)))


def test_truncated_file(relu_skill: Any, tmp_path: Path) -> None:
    data = relu_skill[0].read_bytes()
    header_len = struct.unpack("<Q", data[:8])[0]
    cuts = [0, 3, 8, 20, 8 + header_len - 1, 8 + header_len, 8 + header_len + 100, len(data) - 1]
    for cut in cuts:
        path = tmp_path / f"cut{cut}.safetensors"
        path.write_bytes(data[:cut])
        with pytest.raises(SkillError, match=r"truncated skill file|malformed safetensors header"):
            skillweave.load_skill(path)
    path = tmp_path / "cut.safetensors"
    path.write_bytes(data[:-1])
    with pytest.raises(SkillError, match=r"truncated skill file: data of tensor"):
        skillweave.load_skill(path)
    with pytest.raises(SkillError, match=r"cannot read skill file .*nope\.safetensors"):
        skillweave.load_skill(tmp_path / "nope.safetensors")


def test_random_bytes_never_crash(tmp_path: Path) -> None:
    rng = np.random.default_rng(0)
    for _ in range(200):
        blob = rng.integers(0, 256, size=int(rng.integers(0, 64)), dtype=np.uint8).tobytes()
        with pytest.raises(SkillError):
            skillweave.Skill.from_bytes(blob)


def test_input_shape_errors(relu_skill: Any) -> None:
    skill = skillweave.load_skill(relu_skill[0])
    with pytest.raises(ShapeError, match=r"`observations` has shape \[4, 5\], expected \(M, 6\)"):
        skill.evaluate(np.zeros((4, 5)))
    with pytest.raises(ShapeError, match=r"shape \[6\]"):
        skill.evaluate(np.zeros(6))
    obs = np.zeros((3, 6))
    obs[2, 4] = np.nan
    with pytest.raises(ShapeError, match=r"row 2, column 4"):
        skill.evaluate(obs)
    with pytest.raises(ShapeError, match=r"`states` has shape"):
        skill.skill_action(np.zeros((2, 6)), U_MAX)
    with pytest.raises(ShapeError, match=r"u_max"):
        skill.skill_action(np.zeros((2, 3)), (0.22, -1.0))
    with pytest.raises(ShapeError, match="position box"):
        skill.lipschitz_bound((1.0, 0.0, 0.0, 1.0), U_MAX)
    assert skill.evaluate(np.zeros((0, 6))).shape == (0, 2)


# ---------------------------------------------------------------------------------------------
# Lipschitz bounds


def _pair_ratios(f: Any, x: np.ndarray, dx: np.ndarray) -> np.ndarray:
    num = np.linalg.norm(f(x + dx) - f(x), axis=1)
    den = np.linalg.norm(dx, axis=1)
    return num / den


@pytest.mark.parametrize("kind", ["clip", "tanh_squash"])
def test_lipschitz_bound_holds_by_brute_force(tmp_path: Path, kind: str) -> None:
    ws, bs = random_layers(SIZES, 11, scale=0.5)
    meta = with_normalize(base_meta(SIZES, "relu", kind), clip=10.0)
    skill = skillweave.load_skill(write(tmp_path, ws, bs, meta))
    rng = np.random.default_rng(0)
    x = random_obs(20_000, 8)
    for step in (1e-4, 1e-2, 1.0):
        dx = rng.normal(size=x.shape) * step
        worst = _pair_ratios(skill.evaluate, x, dx).max()
        assert worst <= skill.lipschitz_bound()
    workspace = (0.0, 5.0, 0.0, 5.0)
    bound = skill.lipschitz_bound(workspace, U_MAX)
    report = skill.lipschitz_report(workspace, U_MAX)
    assert report["total"] == bound
    d = max(np.hypot(GOAL[0] - cx, GOAL[1] - cy) for cx in (0, 5) for cy in (0, 5))
    assert report["observation"] == pytest.approx(np.sqrt(2 + d * d), rel=1e-12)
    assert bound == pytest.approx(report["observation"] * np.prod(report["layers"]), rel=1e-12)
    states = np.column_stack(
        [rng.uniform(0, 5, 20_000), rng.uniform(0, 5, 20_000), rng.uniform(-np.pi, np.pi, 20_000)]
    )
    ds = rng.normal(size=states.shape) * 1e-3
    inside = np.all((states[:, :2] + ds[:, :2] >= 0) & (states[:, :2] + ds[:, :2] <= 5), axis=1)
    ratios = _pair_ratios(lambda s: skill.skill_action(s, U_MAX), states[inside], ds[inside])
    assert ratios.max() <= bound


def test_lipschitz_bound_is_exact_for_a_linear_skill(tmp_path: Path) -> None:
    """One affine layer, clip far from saturation: the map is linear with known norm."""
    rng = np.random.default_rng(1)
    w = (rng.normal(size=(2, 6)) * 0.01).astype(np.float32)
    meta = with_normalize(base_meta([6, 2]), clip=100.0)
    skill = skillweave.load_skill(write(tmp_path, [w], [np.zeros(2, np.float32)], meta))
    norm = meta["observation"]["normalize"]
    d = 1.0 / np.sqrt(np.array(norm["var"]) + norm["epsilon"])
    exact = np.linalg.norm(w.astype(np.float64) * d[None, :], 2)
    assert skill.lipschitz_bound() == pytest.approx(exact, rel=1e-8)
    assert skill.lipschitz_bound() >= exact
    exact_u = np.linalg.norm(np.diag(U_MAX) @ (w.astype(np.float64) * d[None, :]), 2)
    assert skill.lipschitz_bound(None, U_MAX) == pytest.approx(exact_u, rel=1e-8)
    # The top right-singular direction attains it.
    v = np.linalg.svd(w.astype(np.float64) * d[None, :])[2][0]
    x0 = np.array(norm["mean"])[None, :]
    ratio = _pair_ratios(skill.evaluate, x0, 1e-3 * v[None, :])[0]
    assert ratio == pytest.approx(exact, rel=1e-9)


def test_evaluate_releases_the_gil(relu_skill: Any) -> None:
    """While a long evaluate runs in another thread, this thread keeps running Python code: the
    longest pause it sees is a fraction of the evaluate's duration (it would be all of it if the
    GIL were held)."""
    import threading
    import time

    skill = skillweave.load_skill(relu_skill[0])
    obs = random_obs(1_500_000, 0)
    t0 = time.perf_counter()
    skill.evaluate(obs)
    duration = time.perf_counter() - t0
    worker = threading.Thread(target=skill.evaluate, args=(obs,))
    worker.start()
    gaps, last = [], time.perf_counter()
    while worker.is_alive():
        now = time.perf_counter()
        gaps.append(now - last)
        last = now
    worker.join()
    # The input conversion (GIL held) is a small part; the Rust work itself is GIL-free.
    print(f"longest pause {max(gaps) * 1e3:.1f} ms, evaluate {duration * 1e3:.1f} ms")
    assert max(gaps) < 0.5 * duration, (max(gaps), duration)


def test_the_core_writes_the_format_from_arrays(tmp_path: Path) -> None:
    """``Skill.from_arrays(...).save(...)`` is the format's writer: what it writes loads back to
    the same network (float32-rounded), ``agents.export`` restates no format constant, and the
    constants come from the core."""
    import agents.export as export
    from skillweave import _core

    sizes = [6, 5, 2]
    rng = np.random.default_rng(3)
    weights = [rng.standard_normal((o, i)) for i, o in zip(sizes[:-1], sizes[1:], strict=True)]
    biases = [rng.standard_normal(o) for o in sizes[1:]]
    skill = skillweave.Skill.from_arrays(weights, biases, base_meta(sizes))
    out = skill.save(tmp_path / "deep" / "s.safetensors")
    assert out == tmp_path / "deep" / "s.safetensors" and sorted(
        p.name for p in out.parent.iterdir()
    ) == ["s.safetensors"]
    again = skillweave.load_skill(out)
    obs = rng.standard_normal((7, 6))
    np.testing.assert_array_equal(again.evaluate(obs), skill.evaluate(obs))
    assert again.to_bytes() == skill.to_bytes() == out.read_bytes()
    w32 = [w.astype(np.float32) for w in weights]
    b32 = [b.astype(np.float32) for b in biases]
    assert export.skill_bytes(w32, b32, base_meta(sizes)) == skill.to_bytes()
    assert export.FORMAT_VERSION == _core.SKILL_FORMAT_VERSION == base_meta(sizes)["format_version"]
    assert export.OBSERVATION_DIMS is _core.OBSERVATION_DIMS or export.OBSERVATION_DIMS == {
        "goal_relative_v1": 6
    }
    assert not hasattr(export, "METADATA_KEY") and _core.SKILL_METADATA_KEY == "skillweave"


def test_from_arrays_refuses_bad_layers_and_documents(tmp_path: Path) -> None:
    """A layer of the wrong rank is a ``ShapeError`` naming the tensor; a document the format
    refuses is a ``SkillFileError`` (a ``SkillError``) naming the field; nothing is written."""
    sizes = [6, 5, 2]
    w = [np.zeros((5, 6)), np.zeros((2, 5))]
    b = [np.zeros(5), np.zeros(2)]
    with pytest.raises(ShapeError, match=r"layers\.1\.bias"):
        skillweave.Skill.from_arrays(w, [b[0], np.zeros((2, 1))], base_meta(sizes))
    with pytest.raises(ShapeError, match="2 weight matrices but 1 bias"):
        skillweave.Skill.from_arrays(w, b[:1], base_meta(sizes))
    meta = base_meta(sizes)
    meta["activation"] = "gelu"
    with pytest.raises(skillweave.SkillFileError, match="gelu"):
        skillweave.Skill.from_arrays(w, b, meta)
    with pytest.raises(SkillError, match="layer_sizes|shape"):
        skillweave.Skill.from_arrays(w, b, base_meta([6, 4, 2]))
    assert list(tmp_path.iterdir()) == []
