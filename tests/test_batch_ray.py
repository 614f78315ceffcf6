"""The Ray backend on a local cluster (``ray.init(num_cpus=2)``): a 12-job sweep of the paper
scenario gives certificates byte-identical to the local backend's; a worker process killed in
the middle of a job is retried by Ray with an identical result; the skills trained on Ray (one
task per goal) have the weights of the sequential run."""

from __future__ import annotations

import os
import signal
import tempfile
import threading
import time
from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import ray
from safetensors.numpy import load_file

from agents.train import TrainConfig
from skillweave.batch import JobsSpec, run_batch
from skillweave.batch.execute import HOOK_ENV
from skillweave.batch.train import train_parallel

SWEEP = """
name = "ci sweep"
scenarios = ["paper"]
tasks = ["sec5", "hardware", "appendix_b"]
samples = [2000, 4000]
eps = [0.03, 0.1]
"""

HOOK = Path(tempfile.mkdtemp(prefix="skillweave-ray-hook-"))


@pytest.fixture(scope="module")
def cluster() -> Iterator[None]:
    ray.init(
        address="local",  # a cluster of its own, whatever runs on the machine
        num_cpus=2,
        include_dashboard=False,
        object_store_memory=128 * 2**20,
        runtime_env={"env_vars": {HOOK_ENV: str(HOOK)}},
    )
    yield
    ray.shutdown()


@pytest.fixture(scope="module")
def local_sweep(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("local")
    r = run_batch(JobsSpec.from_toml(SWEEP), out, workers=2, progress=False)
    assert len(r.ran) == 12 and not r.failed
    return out


def certificates(out: Path) -> dict[str, bytes]:
    return {p.parent.name: p.read_bytes() for p in (out / "jobs").glob("*/certificate.json")}


def test_ray_sweep_is_byte_identical_to_local(
    cluster: None, local_sweep: Path, tmp_path: Path
) -> None:
    r = run_batch(JobsSpec.from_toml(SWEEP), tmp_path, backend="ray", progress=False)
    assert len(r.ran) == 12 and not r.failed
    local = certificates(local_sweep)
    assert len(local) == 12
    assert certificates(tmp_path) == local
    assert (tmp_path / "results.csv").read_text().count("\n") == 13
    # the jobs ran in Ray worker processes, not in this one
    pids = {int(p.read_text()) for p in HOOK.glob("*.pid")}
    assert pids and os.getpid() not in pids


def test_a_killed_ray_worker_is_retried_with_an_identical_result(
    cluster: None, local_sweep: Path, tmp_path: Path
) -> None:
    jobs, _ = JobsSpec.from_toml(SWEEP).jobs()
    victim = jobs[5].id
    for p in HOOK.glob(f"{victim}.*"):
        p.unlink()
    (HOOK / f"{victim}.block").touch()
    result: dict[str, object] = {}

    def go() -> None:
        result["r"] = run_batch(JobsSpec.from_toml(SWEEP), tmp_path, backend="ray", progress=False)

    t = threading.Thread(target=go)
    t.start()
    first = HOOK / f"{victim}.0.pid"
    deadline = time.monotonic() + 120
    while not first.exists():
        assert time.monotonic() < deadline, "the blocked job never started"
        time.sleep(0.05)
    os.kill(int(first.read_text()), signal.SIGKILL)  # the worker process, in the middle of the job
    t.join(timeout=300)
    r = result["r"]
    assert len(r.ran) == 12 and not r.failed  # type: ignore[attr-defined]
    second = int((HOOK / f"{victim}.1.pid").read_text())
    assert second != int(first.read_text())  # run again, in another process
    assert certificates(tmp_path) == certificates(local_sweep)


def test_training_on_ray_gives_the_sequential_weights(cluster: None, tmp_path: Path) -> None:
    base = TrainConfig()
    config = replace(
        base,
        steps=512,
        n_envs=16,
        eval_states=20,
        seed=5,
        ppo={**base.ppo, "n_steps": 16, "batch_size": 128, "n_epochs": 2},
    )
    goals = ["l2", "l3"]
    seq = train_parallel("paper", tmp_path / "seq", config, goals, backend="serial")
    par = train_parallel("paper", tmp_path / "ray", config, goals, backend="ray")
    assert [r.goal for r in par] == goals and [r.steps for r in par] == [r.steps for r in seq]
    for a, b in zip(seq, par, strict=True):
        assert b.skill_path.parent == tmp_path / "ray" and b.model_path.is_file()
        ta, tb = load_file(a.skill_path), load_file(b.skill_path)
        assert ta.keys() == tb.keys() and len(ta) >= 6
        for k in ta:
            np.testing.assert_array_equal(ta[k], tb[k])
        assert a.success_rate == b.success_rate
    other = train_parallel(
        "paper", tmp_path / "other", replace(config, seed=6), ["l2"], backend="ray"
    )
    ta, tb = load_file(seq[0].skill_path), load_file(other[0].skill_path)
    assert any(not np.array_equal(ta[k], tb[k]) for k in ta)  # the seed matters
    assert (tmp_path / "ray" / "skills.toml").read_text().count("\n[skills.reach_") == 2
