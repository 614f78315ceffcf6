"""The examples/ scripts run as a user would run them, from a folder outside the repository,
with small budgets: examples/own_workspace.py goes from examples/lab.toml to skills, a verified,
checked and validated certificate and a monitored episode of the composite policy."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def test_own_workspace_runs_end_to_end(tmp_path: Path) -> None:
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    cmd = [
        sys.executable,
        str(REPO / "examples" / "own_workspace.py"),
        "--out",
        "ws",
        "--timesteps",
        "60000",
        "--episodes",
        "50",
        "--samples",
        "2000",
        "--rollouts",
        "300",
    ]
    r = subprocess.run(cmd, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    ws = tmp_path / "ws"
    skills = sorted(p.name for p in (ws / "skills").glob("*.safetensors"))
    assert skills == ["desk.safetensors", "dock.safetensors", "sink.safetensors"]
    assert (ws / "skills" / "table1.md").is_file() and (ws / "cert" / "certificate.json").is_file()
    cert = json.loads((ws / "cert" / "certificate.json").read_text())
    goal = {sk["name"]: sk["goal"] for sk in cert["skills"]}
    assert cert["verified"] and [goal[leg["skill"]] for leg in cert["strategy"]] == ["desk"]
    assert "certificate checks: every field regenerated" in r.stdout
    assert "300 rollouts, noise iid: 0 task violations, 0 left a certified set -> OK" in r.stdout
    assert "accepted: True, monitor alarm: None" in r.stdout
