"""The ``precision`` option ("f64" default, "f32" as torch evaluates the network): the shipped
skills agree in both precisions and with torch's float32 forward pass, the option reaches the
composer, the certificate (old documents read as f64) and ``check``, step mode refuses f32, and bad
values are clear errors in the API and the CLI."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch
from safetensors.numpy import load as load_tensors

from skillweave import Certificate, check, verify
from skillweave._core import (
    ComposeSkill,
    GoToPoint,
    ReachError,
    ReachSet,
    Scenario,
    Skill,
    SkillError,
    VerificationError,
    load_skill,
    reach,
)
from skillweave.cli import main
from skillweave.verification import Document

SKILLS = Path(__file__).resolve().parents[1] / "agents" / "skills" / "paper"


@pytest.fixture(scope="module")
def paper() -> Scenario:
    return Scenario.builtin("paper")


def states(sc: Scenario, n: int, seed: int) -> np.ndarray:
    x0, x1, y0, y1 = sc.bounds
    rng = np.random.default_rng(seed)
    return rng.uniform([x0, y0, -4.0], [x1, y1, 4.0], size=(n, 3))


def torch_actions(skill: Skill, obs: np.ndarray) -> np.ndarray:
    """SB3's deterministic predict in float32: VecNormalize (numpy float64), then the network in
    torch float32, then the clip."""
    m = skill.metadata
    norm = m["observation"]["normalize"]  # type: ignore[index]
    x = np.clip(
        (obs - np.asarray(norm["mean"])) / np.sqrt(np.asarray(norm["var"]) + norm["epsilon"]),
        -norm["clip"],
        norm["clip"],
    )
    t = load_tensors(skill.to_bytes())
    n = len(m["layer_sizes"]) - 1  # type: ignore[arg-type]
    h = torch.from_numpy(x.astype(np.float32))
    with torch.no_grad():
        for i in range(n):
            w = torch.from_numpy(t[f"layers.{i}.weight"])
            b = torch.from_numpy(t[f"layers.{i}.bias"])
            h = torch.nn.functional.linear(h, w, b)
            if i + 1 < n:
                h = torch.relu(h)
    act = m["action"]  # type: ignore[index]
    return np.clip(h.numpy().astype(np.float64), act["low"], act["high"])


@pytest.mark.parametrize("name", ["l1", "l2", "l3"])
def test_f32_agrees_with_f64_and_with_torch(paper: Scenario, name: str) -> None:
    skill = load_skill(SKILLS / f"{name}.safetensors")
    assert skill.activation == "relu" and skill.action_kind == "clip"
    x = states(paper, 20_000, 1)
    u_max = (paper.robot.u1_max, paper.robot.u2_max)
    u64 = skill.skill_action(x, u_max)
    u32 = skill.skill_action(x, u_max, precision="f32")
    assert np.array_equal(u64, skill.skill_action(x, u_max, precision="f64"))
    assert np.abs(u64 - u32).max() <= 1e-5 * max(u_max)
    assert not np.array_equal(u64, u32), "f32 really is single precision"
    # Against torch's float32 forward pass of the same weights on the same observations.
    c, s = np.cos(x[:, 2]), np.sin(x[:, 2])
    obs_params = skill.metadata["observation"]["params"]  # type: ignore[index]
    gx, gy = obs_params["goal_x"], obs_params["goal_y"]
    dx, dy = gx - x[:, 0], gy - x[:, 1]
    obs = np.column_stack([x[:, 0], x[:, 1], c, s, c * dx + s * dy, -s * dx + c * dy])
    a32 = skill.evaluate(obs, precision="f32")
    a64 = skill.evaluate(obs)
    ref = torch_actions(skill, obs)
    assert np.abs(a32 - ref).max() <= 1e-5
    assert np.abs(a64 - ref).max() <= 1e-5
    # Deterministic: the same bits on a second call and for a sub-batch.
    assert np.array_equal(a32, skill.evaluate(obs, precision="f32"))
    assert np.array_equal(a32[777:], skill.evaluate(obs[777:], precision="f32"))


def test_bad_precision_values_are_clear_errors(paper: Scenario) -> None:
    skill = load_skill(SKILLS / "l3.safetensors")
    with pytest.raises(SkillError, match='"f16"'):
        skill.evaluate(np.zeros((2, 6)), precision="f16")
    with pytest.raises(SkillError, match='"double"'):
        skill.skill_action(np.zeros((2, 3)), (0.22, 0.15), precision="double")
    cs = ComposeSkill.from_file(SKILLS / "l3.safetensors", paper)
    with pytest.raises(SkillError, match="F32"):
        cs.inputs(np.zeros((1, 3)), precision="F32")
    init = paper.initial_sets["sec5"]
    box = ReachSet.box(init.lower, init.upper)
    with pytest.raises(ReachError, match='"f16"'):
        reach(paper, cs, box, [(["l3"], [])], num_samples=100, precision="f16")
    with pytest.raises(ReachError, match="step mode"):
        reach(paper, cs, box, [(["l3"], [])], num_samples=100, mode="step", precision="f32")
    with pytest.raises(VerificationError, match="f16"):
        verify(paper, "sec5", samples=100, progress=False, precision="f16")  # type: ignore[arg-type]
    with pytest.raises(VerificationError, match="step mode"):
        verify(paper, "sec5", samples=100, mode="step", progress=False, precision="f32")


def test_reach_with_f32_law(paper: Scenario) -> None:
    init = paper.initial_sets["sec5"]
    box = ReachSet.box(init.lower, init.upper)
    guards = ([(["l3"], ["l1", "l4", "l5"])], [([], ["l1", "l4", "l5"])])
    path = SKILLS / "l3.safetensors"
    r64 = reach(paper, path, box, *guards, num_samples=3000, horizon=20, seed=3)
    r32 = reach(paper, path, box, *guards, num_samples=3000, horizon=20, seed=3, precision="f32")
    assert r64.verified and r32.verified
    # The same samples and noise, inputs within 1e-5 relative: the sets nearly coincide.
    v64, v32 = r64.steps[0].vertices, r32.steps[0].vertices
    assert abs(np.ptp(v64, axis=0) - np.ptp(v32, axis=0)).max() < 1e-6
    # A hand-written law has no network: the precision changes nothing.
    law = GoToPoint(paper.region("l3").centroid)
    g64 = reach(paper, law, box, *guards, num_samples=2000, horizon=20)
    g32 = reach(paper, law, box, *guards, num_samples=2000, horizon=20, precision="f32")
    assert np.array_equal(g64.steps[-1].vertices, g32.steps[-1].vertices)


def test_certificate_records_and_check_reuses_the_precision(
    paper: Scenario, tmp_path: Path
) -> None:
    doc = verify(paper, "sec5", samples=2000, progress=False, precision="f32")
    assert isinstance(doc, Certificate)
    assert doc.parameters.precision == "f32"
    rep = check(doc, scenario=paper)
    assert rep.checks, rep.message
    d64 = verify(paper, "sec5", samples=2000, progress=False)
    assert isinstance(d64, Certificate)
    assert d64.parameters.precision == "f64"
    # A document without the field reads as f64, but does not check: every field is compared.
    data = json.loads(d64.to_json())
    del data["parameters"]["precision"]
    old = tmp_path / "old.json"
    old.write_text(json.dumps(data))
    assert Document.load(old).parameters.precision == "f64"
    r = check(old, scenario=paper)
    assert not r.checks and r.field == "parameters.precision"
    # The CLI writes the precision and checks the certificate again in it.
    out = tmp_path / "cli"
    fast = ["--samples", "2000", "--quiet", "--rollouts", "0"]
    assert main(["verify", "--task", "sec5", "--precision", "f32", "--out", str(out), *fast]) == 0
    cert = out / "certificate.json"
    assert json.loads(cert.read_text())["parameters"]["precision"] == "f32"
    assert main(["check", str(cert)]) == 0


def test_cli_rejects_bad_precisions(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as e:
        main(["verify", "--task", "sec5", "--precision", "f16"])
    assert e.value.code == 2
    assert "f16" in capsys.readouterr().err
    rc = main(["verify", "--task", "sec5", "--mode", "step", "--precision", "f32", "--quiet"])
    assert rc == 2
    assert "step mode" in capsys.readouterr().err
