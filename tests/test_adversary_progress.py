"""Adversarial validation reports while the adversary plans (robots planned per phase, through
the same progress callback as the search tube's re-run) and stops on Ctrl-C during planning, on
the hand-made corridor scenario with a small-M certificate."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from skillweave import Certificate, validate, verify
from skillweave._core import Scenario

ROOT = Path(__file__).resolve().parents[1]
CORRIDOR = ROOT / "rust_core" / "scenarios" / "corridor.toml"
FAST = {"samples": 3000, "eps": 0.01, "horizon": 30, "progress": False}
PHASES = ("adversary: robots planned, per leg", "adversary: robots planned, whole strategy")


@pytest.fixture(scope="module")
def corridor() -> Scenario:
    return Scenario.load(CORRIDOR)


@pytest.fixture(scope="module")
def cert(corridor: Scenario) -> Certificate:
    doc = verify(corridor, "a_then_b", search="best", skills="goto", **FAST)
    assert isinstance(doc, Certificate)
    return doc


def test_adversarial_validation_reports_robots_planned(
    corridor: Scenario, cert: Certificate
) -> None:
    seen: list[tuple[str, int, int]] = []

    def progress(what: str, step: int, horizon: int) -> bool:
        seen.append((what, step, horizon))
        return True

    n = 70
    s = validate(
        cert,
        rollouts=n,
        seed=3,
        scenario=corridor,
        skills="goto",
        noise="adversarial",
        progress=progress,
    )
    assert s["noise"] == "adversarial" and s["robots"] == n
    assert [w for w, _, _ in seen] == sorted((w for w, _, _ in seen), key=PHASES.index)
    for what in PHASES:
        counts = [step for w, step, total in seen if w == what and total == n]
        assert len(counts) >= 2 and counts[0] == 0 and counts[-1] == n, (what, seen)
        assert counts == sorted(set(counts)), counts
    # i.i.d. noise plans nothing, so it reports nothing.
    seen.clear()
    validate(cert, rollouts=n, seed=3, scenario=corridor, skills="goto", progress=progress)
    assert seen == []


def test_ctrl_c_stops_the_adversary_while_it_plans(cert: Certificate, tmp_path: Path) -> None:
    path = cert.save(tmp_path / "cert.json")
    code = textwrap.dedent(
        f"""
        import sys
        from skillweave import validate
        def progress(what, step, horizon):
            if step > 0:
                print("planning", what, step, horizon, flush=True)
            return True
        try:
            validate({str(path)!r}, rollouts=20_000, scenario={str(CORRIDOR)!r}, skills="goto",
                     noise="adversarial", progress=progress)
            print("finished", flush=True)
        except KeyboardInterrupt:
            print("interrupted", flush=True)
            sys.exit(3)
        """
    )
    p = subprocess.Popen(
        [sys.executable, "-c", code],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "RAYON_NUM_THREADS": "2", "PYTHONPATH": str(ROOT)},
    )
    assert p.stdout is not None
    line = p.stdout.readline()
    assert line.startswith(f"planning {PHASES[0]}"), (line, p.stderr.read() if p.stderr else "")
    t = time.perf_counter()
    os.kill(p.pid, signal.SIGINT)
    try:
        out, err = p.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        p.kill()
        raise
    dt = time.perf_counter() - t
    assert p.returncode == 3 and "interrupted" in out and "finished" not in out, (out, err[-1500:])
    # Planning 20,000 robots takes minutes; the interrupt stops it within one robot's search.
    assert dt < 5, dt
