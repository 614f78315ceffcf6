"""The network kernel's SIMD path forced through ``SKILLWEAVE_SIMD`` (read once per process, so
each setting runs in a child interpreter): every path the CPU has gives the shipped skill's
inputs bit for bit in f64 and f32, and a path the CPU lacks or an unknown name is a
``ParameterError`` naming it."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from skillweave._core import SIMD_ENV, simd_path, simd_paths

ROOT = Path(__file__).resolve().parents[1]

CHILD = """
import hashlib, sys
import numpy as np
from skillweave._core import ParameterError, load_skill, simd_path
skill = load_skill(sys.argv[1])
rng = np.random.default_rng(0)
x = np.column_stack([rng.uniform(0, 3, 203), rng.uniform(0, 3, 203), rng.uniform(-3, 3, 203)])
try:
    out = [skill.skill_action(x, (0.22, 0.15), precision=p) for p in ("f64", "f32")]
except ParameterError as e:
    print("ParameterError", e)
    raise SystemExit(0)
print(simd_path(), hashlib.sha256(b"".join(o.tobytes() for o in out)).hexdigest())
"""


def run_child(setting: str | None) -> str:
    env = dict(os.environ)
    env.pop(SIMD_ENV, None)
    if setting is not None:
        env[SIMD_ENV] = setting
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")])
    skill = ROOT / "agents" / "skills" / "paper" / "l3.safetensors"
    done = subprocess.run(
        [sys.executable, "-c", CHILD, str(skill)],
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
        check=True,
    )
    return done.stdout.strip()


def test_every_path_the_cpu_has_gives_the_same_bits_and_others_are_refused() -> None:
    have = simd_paths()
    assert "scalar" in have and simd_path() in have
    default = run_child(None)
    widest = have[-1]
    assert default.split()[0] == widest
    digest = default.split()[1]
    for path in ("scalar", "avx2", "avx512"):
        got = run_child(path)
        if path in have:
            assert got == f"{path} {digest}", (path, got, default)
        else:
            assert got.startswith("ParameterError") and f"`{path}`" in got, got
            assert "lacks" in got, got
    bad = run_child("sse9")
    assert bad.startswith("ParameterError") and SIMD_ENV in bad and "sse9" in bad, bad


def test_the_multiply_add_peak_is_measured_on_the_kernels_path() -> None:
    from skillweave._core import ParameterError, madd_peak

    for precision in ("f64", "f32"):
        p = madd_peak(precision, threads=2, seconds=0.02)
        assert p["path"] == simd_path() and p["precision"] == precision and p["threads"] == 2
        assert len(p["per_thread"]) == 2 and p["seconds"] >= 0.02
        # The total is over the slowest thread's time: at most the sum of the threads' rates.
        assert 0 < p["per_second"] <= sum(p["per_thread"]) * (1 + 1e-12)
    for kwargs, name in (
        ({"threads": 0}, "threads"),
        ({"threads": -3}, "threads"),
        ({"seconds": 0.0}, "seconds"),
        ({"seconds": float("nan")}, "seconds"),
        ({"precision": "f16"}, "precision"),
    ):
        try:
            madd_peak(**kwargs)  # type: ignore[arg-type]
        except ParameterError as e:
            assert name in str(e), (kwargs, str(e))
        else:
            raise AssertionError(f"{kwargs} accepted")
