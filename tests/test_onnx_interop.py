"""Skills in and out as ONNX and torch: SB3's documented ONNX export imported through the
parity gate (a tiny PPO; the shipped PPO with its VecNormalize all the way to a certificate that
checks), shipped skills exported and re-imported, ``nn.Sequential`` modules and state dicts, and
adversarial ONNX files refused with typed errors, nothing written and nothing large allocated."""

from __future__ import annotations

import json
import pickle
import subprocess
import sys
import tracemalloc
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

onnx = pytest.importorskip("onnx")  # the `onnx` extra (in dev, so CI runs these)
ort = pytest.importorskip("onnxruntime")
torch = pytest.importorskip("torch")

from onnx import TensorProto, helper, numpy_helper  # noqa: E402
from stable_baselines3 import PPO  # noqa: E402

import envs  # noqa: E402, F401  (registers the envs)
import skillweave  # noqa: E402
from agents.onnx_export import export_onnx, skill_layers  # noqa: E402
from agents.onnx_import import MAX_TENSOR_BYTES, import_onnx  # noqa: E402
from agents.skill_gate import InteropError, ParityError, check_parity  # noqa: E402
from agents.torch_skill import import_sequential  # noqa: E402
from skillweave._core import ObservationTransform, Scenario  # noqa: E402
from skillweave.cli import main  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SKILLS = ROOT / "agents" / "skills" / "paper"
torch.set_num_threads(1)


@pytest.fixture(scope="module")
def paper() -> Scenario:
    return Scenario.builtin("paper")


class OnnxableSB3Policy(torch.nn.Module):
    """SB3's documented export wrapper (docs/guide/export.rst), optionally with the
    VecNormalize statistics in front (a user exporting a normalised model adds them)."""

    def __init__(self, policy: Any, vec_normalize: Any = None) -> None:
        super().__init__()
        self.policy = policy
        self.norm = vec_normalize is not None
        if self.norm:
            rms = vec_normalize.obs_rms
            self.register_buffer("mean", torch.tensor(rms.mean, dtype=torch.float32))
            std = np.sqrt(rms.var + vec_normalize.epsilon)
            self.register_buffer("std", torch.tensor(std, dtype=torch.float32))
            self.clip = float(vec_normalize.clip_obs)

    def forward(self, observation: torch.Tensor) -> Any:
        if self.norm:
            observation = torch.clamp((observation - self.mean) / self.std, -self.clip, self.clip)
        return self.policy(observation, deterministic=True)


def sb3_to_onnx(policy: Any, path: Path, vec_normalize: Any = None) -> Path:
    # torch >= 2.9 defaults to the torch.export-based exporter, which fails on SB3's policy
    # (aten._is_all_true); SB3's recipe then needs the TorchScript exporter.
    torch.onnx.export(
        OnnxableSB3Policy(policy, vec_normalize),
        torch.randn(1, 6),
        str(path),
        opset_version=17,
        input_names=["input"],
        dynamo=False,
    )
    return path


def test_tiny_ppo_through_sb3_recipe(tmp_path: Path, paper: Scenario) -> None:
    env = gym.make("skillweave/UnicycleReach-v0", scenario="paper", goal="l2")
    model = PPO(
        "MlpPolicy",
        env,
        n_steps=128,
        batch_size=64,
        n_epochs=2,
        policy_kwargs={"net_arch": [32, 32]},
        seed=3,
        device="cpu",
    )
    model.learn(256)
    src = sb3_to_onnx(model.policy, tmp_path / "ppo.onnx")
    path, report = import_onnx(src, paper, "l2", tmp_path / "skills")
    assert path == tmp_path / "skills" / "l2.safetensors"
    assert report.states >= 10_000 and report.max_abs_error <= 1e-6
    skill = skillweave.load_skill(path, paper.hash)
    meta = skill.metadata["training"]
    assert meta["parity"]["tolerance"] == 1e-6
    assert meta["parity"]["max_abs_error"] == report.max_abs_error
    f32 = meta["parity"]["float32_graph"]
    assert 0 < f32["max_abs_error_vs_skill_f32"] < 1e-5
    assert meta["source"]["clip_added"] is True  # SB3's export returns the unclipped mean
    ignored = " ".join(meta["source"]["ignored_nodes"])
    assert "ReduceSum" in ignored and "Log" in ignored  # the log-probability output
    assert skill.layer_sizes == [6, 32, 32, 2] and skill.activation == "tanh"
    # The imported skill is what SB3's predict does with the same model.
    obs = ObservationTransform(paper, "l2")(np.random.default_rng(0).uniform(0, 5, (500, 3)))
    want, _ = model.predict(obs.astype(np.float32), deterministic=True)
    np.testing.assert_allclose(skill.evaluate(obs), want, rtol=0, atol=1e-5)


def test_shipped_ppo_to_certificate_that_checks(tmp_path: Path) -> None:
    """SB3 PPO (the shipped l3 model and its VecNormalize) -> ONNX by SB3's recipe ->
    ``skillweave import-skill`` -> ``verify`` (with a HOA task) -> ``check``."""
    model = PPO.load(SKILLS / "l3.zip", device="cpu")
    with open(SKILLS / "l3.vecnormalize.pkl", "rb") as f:
        vec_normalize = pickle.load(f)
    src = sb3_to_onnx(model.policy, tmp_path / "l3.onnx", vec_normalize)
    skills = tmp_path / "skills"
    assert main(["import-skill", str(src), "--goal", "l3", "--out", str(skills)]) == 0
    imported = skillweave.load_skill(skills / "l3.safetensors")
    assert '[skills.reach_l3]\npath = "l3.safetensors"' in (skills / "skills.toml").read_text()
    assert imported.metadata["observation"]["normalize"]["clip"] == pytest.approx(10.0)
    hoa = tmp_path / "task.hoa"
    task = "F l3 & (!(l4 | l5) U l3)"
    assert main(["dfa", task, "--format", "hoa", "--scenario", "paper", "--out", str(hoa)]) == 0
    out = tmp_path / "run"
    verify = ["verify", "--automaton", str(hoa), "--init", "sec5", "--samples", "3000"]
    rc = main([*verify, "--skills", str(skills), "--out", str(out), "--quiet", "--rollouts", "0"])
    assert rc == 0
    cert = json.loads((out / "certificate.json").read_text())
    assert [leg["skill"] for leg in cert["strategy"] if leg["skill"]] == ["l3"]
    assert main(["check", str(out / "certificate.json"), "--skills", str(skills)]) == 0


@pytest.mark.parametrize("include_observation", [False, True])
def test_shipped_skill_export_parity(
    tmp_path: Path, paper: Scenario, include_observation: bool
) -> None:
    src = SKILLS / "l1.safetensors"
    out, report = export_onnx(
        src, paper, tmp_path / "l1.onnx", include_observation=include_observation
    )
    assert report.max_abs_error <= 1e-6
    # Independent of the gate: onnxruntime on the written file against the skill.
    sess = ort.InferenceSession(str(out), providers=["CPUExecutionProvider"])
    skill = skillweave.load_skill(src)
    rng = np.random.default_rng(5)
    states = np.column_stack([rng.uniform(0, 5, (2000, 2)), rng.uniform(-np.pi, np.pi, 2000)])
    if include_observation:
        (got,) = sess.run(["action"], {"state": states})
        want = skill.skill_action(states, (1.0, 1.0))
    else:
        obs = ObservationTransform(paper, "l1")(states)
        (got,) = sess.run(["action"], {"observation": obs})
        want = skill.evaluate(obs)
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-6)
    props = {p.key: p.value for p in onnx.load(str(out)).metadata_props}
    assert float(props["skillweave.parity_max_abs_error"]) == report.max_abs_error
    if not include_observation:
        # Re-import: the same float32 weights and normalisation, the same actions.
        back, _ = import_onnx(out, paper, "l1", tmp_path / "back.safetensors")
        again = skillweave.load_skill(back)
        for a, b in zip(skill_layers(skill)[0], skill_layers(again)[0], strict=True):
            np.testing.assert_array_equal(a, b)
        np.testing.assert_allclose(again.evaluate(obs), want, rtol=0, atol=1e-12)


def test_float32_export_records_rounding(tmp_path: Path, paper: Scenario) -> None:
    out, report = export_onnx(
        SKILLS / "l2.safetensors", paper, tmp_path / "l2.onnx", dtype="float32"
    )
    model = onnx.load(str(out))
    assert model.graph.input[0].type.tensor_type.elem_type == TensorProto.FLOAT
    props = {p.key: p.value for p in model.metadata_props}
    assert report.max_abs_error <= 1e-6
    # Two float32 implementations round differently; measured and recorded, not hidden.
    assert 0 < float(props["skillweave.float32_max_abs_error_vs_skill_f32"]) < 1e-4


def test_torch_sequential_module_and_state_dict(tmp_path: Path, paper: Scenario) -> None:
    torch.manual_seed(0)
    seq = torch.nn.Sequential(
        torch.nn.Linear(6, 24),
        torch.nn.Tanh(),
        torch.nn.Linear(24, 24),
        torch.nn.Tanh(),
        torch.nn.Linear(24, 2),
    )
    p1, r1 = import_sequential(seq, paper, "l2", tmp_path / "a")
    p2, r2 = import_sequential(seq.state_dict(), paper, "l2", tmp_path / "b", activation="tanh")
    assert r1.max_abs_error <= 1e-6 and r1.max_abs_error == r2.max_abs_error
    assert p1.read_bytes() == p2.read_bytes()
    pt = tmp_path / "seq.pt"
    torch.save(seq.state_dict(), pt)
    cli = ["import-skill", str(pt), "--goal", "l2", "--out", str(tmp_path / "d")]
    assert main([*cli, "--activation", "tanh"]) == 0
    assert (tmp_path / "d" / "l2.safetensors").read_bytes() == p1.read_bytes()
    assert main(cli) == 2  # a state_dict needs --activation
    skill = skillweave.load_skill(p1)
    obs = ObservationTransform(paper, "l2")(np.random.default_rng(1).uniform(0, 5, (300, 3)))
    with torch.no_grad():
        want = seq.double()(torch.as_tensor(obs)).clamp(-1, 1).numpy()
    np.testing.assert_allclose(skill.evaluate(obs), want, rtol=0, atol=1e-6)
    squash = torch.nn.Sequential(
        torch.nn.Linear(6, 8), torch.nn.ReLU(), torch.nn.Linear(8, 2), torch.nn.Tanh()
    )
    p3, _ = import_sequential(squash, paper, "l1", tmp_path / "c")
    assert skillweave.load_skill(p3).action_kind == "tanh_squash"
    for bad, match in [
        (torch.nn.Sequential(torch.nn.Linear(6, 4), torch.nn.ELU(), torch.nn.Linear(4, 2)), "ELU"),
        (torch.nn.Sequential(torch.nn.Linear(5, 2)), "5 inputs"),
        (torch.nn.Sequential(torch.nn.Linear(6, 3)), "3 outputs"),
        ({"0.weight": torch.zeros(2, 6), "x": torch.zeros(1)}, "'x'"),
    ]:
        with pytest.raises(InteropError, match=match):
            import_sequential(bad, paper, "l1", tmp_path / "bad", activation="relu")
    assert not (tmp_path / "bad").exists()


# --- adversarial ONNX files ---------------------------------------------------------------------


def policy_graph(
    nodes: list[Any] | None = None,
    inits: list[Any] | None = None,
    in_dim: int = 6,
    extra_inputs: list[Any] | None = None,
) -> Any:
    """A valid 6 -> 4 -> 2 Relu policy, or the given nodes and initialisers."""
    rng = np.random.default_rng(0)
    if inits is None:
        inits = [
            numpy_helper.from_array(rng.normal(size=(4, in_dim)).astype(np.float32), "w0"),
            numpy_helper.from_array(np.zeros(4, np.float32), "b0"),
            numpy_helper.from_array(rng.normal(size=(2, 4)).astype(np.float32), "w1"),
            numpy_helper.from_array(np.zeros(2, np.float32), "b1"),
        ]
    if nodes is None:
        nodes = [
            helper.make_node("Gemm", ["obs", "w0", "b0"], ["h0"], name="fc0", transB=1),
            helper.make_node("Relu", ["h0"], ["r0"], name="relu0"),
            helper.make_node("Gemm", ["r0", "w1", "b1"], ["act"], name="fc1", transB=1),
        ]
    inputs = [helper.make_tensor_value_info("obs", TensorProto.FLOAT, ["batch", in_dim])]
    inputs += extra_inputs or []
    graph = helper.make_graph(
        nodes, "g", inputs, [helper.make_tensor_value_info("act", TensorProto.FLOAT, None)], inits
    )
    return helper.make_model(graph, opset_imports=[helper.make_opsetid("", 17)], ir_version=9)


def write_model(model: Any, path: Path) -> Path:
    path.write_bytes(model.SerializeToString())
    return path


def test_valid_hand_built_graph_imports(tmp_path: Path, paper: Scenario) -> None:
    path, report = import_onnx(
        write_model(policy_graph(), tmp_path / "ok.onnx"), paper, "l1", tmp_path
    )
    assert path.is_file() and report.max_abs_error <= 1e-6


def adversarial_cases() -> list[Any]:
    base = policy_graph()
    cases = []
    m = policy_graph()
    m.graph.node[1].op_type = "FancyActivation"
    cases.append(("unknown op", m, r"relu0.*unknown operator 'FancyActivation'"))
    m = policy_graph()
    m.graph.node[1].op_type = "Sigmoid"
    cases.append(("unsupported op", m, r"relu0.*Sigmoid is not supported"))
    m = policy_graph()
    m.graph.node[0].input[0] = "act"  # fc0 reads fc1's output: a cycle
    cases.append(("cycle", m, r"cycle through .*fc0"))
    cases.append(("wrong input dims", policy_graph(in_dim=7), r"7 features; .* have 6"))
    m = policy_graph()
    w1 = np.random.default_rng(1).normal(size=(2, 5)).astype(np.float32)
    m.graph.initializer[2].CopyFrom(numpy_helper.from_array(w1, "w1"))
    cases.append(("wrong layer dims", m, r"fc1.*expects 5 inputs but the batch tensor has 4"))
    m = policy_graph()
    w0 = numpy_helper.to_array(base.graph.initializer[0]).copy()
    w0[2, 3] = np.nan
    m.graph.initializer[0].CopyFrom(numpy_helper.from_array(w0, "w0"))
    cases.append(
        ("nan initialiser", m, r"initializer 'w0'.*non-finite value nan at index \[2, 3\]")
    )
    m = policy_graph()
    huge = TensorProto(name="w0", data_type=TensorProto.FLOAT, dims=[2**19, 2**10])  # 2 GiB
    huge.raw_data = b"\0" * 16
    m.graph.initializer[0].CopyFrom(huge)
    cases.append(("2 GB declared tensor", m, r"'w0': declares 2,147,483,648 bytes"))
    m = policy_graph()
    ext = m.graph.initializer[0]
    ext.ClearField("raw_data")
    ext.ClearField("float_data")
    ext.data_location = TensorProto.EXTERNAL
    ext.external_data.add(key="location", value="weights.bin")
    cases.append(("external data", m, r"'w0': stored as external data"))
    extra = [helper.make_tensor_value_info("goal", TensorProto.FLOAT, ["batch", 2])]
    cases.append(("two inputs", policy_graph(extra_inputs=extra), r"2 inputs"))
    m = policy_graph()
    m.graph.node[1].domain = "com.example"
    cases.append(("custom domain", m, r"custom domain 'com.example'"))
    return [pytest.param(name, model, match, id=name) for name, model, match in cases]


@pytest.mark.parametrize(("name", "model", "match"), adversarial_cases())
def test_adversarial_onnx_is_a_typed_error(
    tmp_path: Path, paper: Scenario, name: str, model: Any, match: str
) -> None:
    src = write_model(model, tmp_path / "bad.onnx")
    out = tmp_path / "out"
    tracemalloc.start()
    try:
        with pytest.raises(InteropError, match=match):
            import_onnx(src, paper, "l1", out)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak < 32 * 2**20, f"{name}: {peak:,} bytes allocated"
    assert not out.exists()  # nothing written
    assert MAX_TENSOR_BYTES < 2**31


def test_corrupt_bytes_and_failed_gate_write_nothing(
    tmp_path: Path, paper: Scenario, monkeypatch: pytest.MonkeyPatch
) -> None:
    junk = tmp_path / "junk.onnx"
    junk.write_bytes(b"\x08\x07not a protobuf" * 10)
    with pytest.raises(InteropError, match="not an ONNX model"):
        import_onnx(junk, paper, "l1", tmp_path / "out")
    # A reference that disagrees at one state (as a wrong conversion would): refused there.
    import agents.onnx_import as onnx_import
    from agents.skill_gate import gate_states

    true_reference = onnx_import.onnx_reference

    def shifted(*args: Any, **kwargs: Any) -> np.ndarray:
        y = true_reference(*args, **kwargs).copy()
        y[1234, 1] += 1e-3
        return y

    monkeypatch.setattr(onnx_import, "onnx_reference", shifted)
    src = write_model(policy_graph(), tmp_path / "ok.onnx")
    with pytest.raises(ParityError, match=r"differ by 1\.000e-03 > tolerance 1e-06 at state") as e:
        import_onnx(src, paper, "l1", tmp_path / "out")
    states, _ = gate_states(paper, "l1", 10_000, 0)
    np.testing.assert_array_equal(e.value.worst_state, states[1234])
    assert not (tmp_path / "out").exists()
    assert main(["import-skill", str(src), "--goal", "l1", "--out", str(tmp_path / "o")]) == 2
    assert not (tmp_path / "o").exists()


def test_gate_names_the_worst_state() -> None:
    states = np.array([[1.0, 2.0, 0.1], [3.0, 4.0, -0.2], [0.5, 0.5, 0.0]])
    want = np.zeros((3, 2))
    got = want.copy()
    got[1, 0] = 3e-6
    got[2, 1] = 1e-7
    with pytest.raises(ParityError, match=r"3\.000e-06 > tolerance 1e-06 at state \(x=3, y=4") as e:
        check_parity("t", got, want, states, reference="r", seed=0, precision="f64")
    assert e.value.worst_state.tolist() == [3.0, 4.0, -0.2]
    rep = check_parity(
        "t", got[[0, 2]], want[:2], states[[0, 2]], reference="r", seed=0, precision="f64"
    )
    assert rep.max_abs_error == pytest.approx(1e-7) and rep.worst_state == (0.5, 0.5, 0.0)


def test_checking_never_imports_onnx(tmp_path: Path) -> None:
    """``verify`` and ``check`` run without the onnx extra's packages being imported."""
    corridor = str(ROOT / "rust_core" / "scenarios" / "corridor.toml")
    code = f"""
import sys
from skillweave.cli import main
out = {str(tmp_path / "run")!r}
fast = ["--samples", "2000", "--eps", "0.01", "--skills", "goto", "--quiet", "--rollouts", "0"]
assert main(["verify", "--scenario", {corridor!r}, "--task", "a_then_b", "--out", out, *fast]) == 0
cert = out + "/certificate.json"
assert main(["check", cert, "--scenario", {corridor!r}, "--skills", "goto"]) == 0
bad = [m for m in ("onnx", "onnxruntime") if m in sys.modules]
assert not bad, bad
"""
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0, r.stderr[-2000:]
