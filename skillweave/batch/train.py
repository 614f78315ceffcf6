"""The skills of a scenario trained in parallel: one task per goal, on a process pool or Ray.

:func:`train_parallel` runs :func:`agents.train.train_all` for each goal on its own (in a
temporary folder of the worker), ships the files back (``<goal>.safetensors``, ``<goal>.zip``,
``<goal>.vecnormalize.pkl``) and writes them with the combined manifest into ``out_dir``, as the
sequential :func:`agents.train.train_all` does. Every goal's training depends only on its config
and seed (SB3 seeds Python, NumPy and torch at model creation; the env takes the seed), so the
weights are identical to the sequential run's; the skill metadata differ only in the measured
wall time. ``skillweave batch-train`` is ``python -m agents.train`` with ``--backend``
(:mod:`skillweave.batch.command`).
"""

from __future__ import annotations

import multiprocessing
import tempfile
from collections.abc import Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from pathlib import Path
from typing import Any

from agents.manifest import MANIFEST_NAME, merge_manifest
from agents.train import SkillResult, TrainConfig, skill_name, skill_targets, train_all
from envs.scenarios import ScenarioLike, resolve_scenario
from skillweave._core import Scenario
from skillweave.batch.errors import BackendError
from skillweave.batch.execute import limit_threads
from skillweave.outputs import write_atomic

TRAIN_BACKENDS = ("serial", "local", "ray")


def _train_goal(
    scenario: Scenario, goal: str, config: TrainConfig, margin: float | None, progress: bool
) -> dict[str, Any]:
    """Trains one goal in a temporary folder; returns its result and files as bytes."""
    limit_threads(config.threads)
    with tempfile.TemporaryDirectory(prefix=f"skillweave-train-{goal}-") as tmp:
        margins = {goal: margin} if margin is not None else None
        (res,) = train_all(
            scenario, tmp, config, [goal], progress_bar=progress, clearance_margins=margins
        )
        files = {p.name: p.read_bytes() for p in Path(tmp).iterdir() if p.name != MANIFEST_NAME}
    return {"result": res, "files": files}


def train_parallel(
    scenario: ScenarioLike,
    out_dir: str | Path,
    config: TrainConfig | None = None,
    goals: Sequence[str] | None = None,
    *,
    backend: str = "local",
    workers: int | None = None,
    address: str | None = None,
    max_retries: int = 2,
    progress_bar: bool = False,
    tensorboard: str | None = None,
    command: str = "",
    clearance_margins: Mapping[str, float] | None = None,
) -> list[SkillResult]:
    """:func:`agents.train.train_all` with one task per goal on ``backend`` (``serial``: the
    sequential run itself; ``local``: ``workers`` processes; ``ray``: Ray tasks with
    ``max_retries``, on ``address`` or a local cluster). Same arguments (``config`` None: the
    default :class:`~agents.train.TrainConfig`) and files."""
    if backend not in TRAIN_BACKENDS:
        raise BackendError(f"unknown backend {backend!r}: one of {list(TRAIN_BACKENDS)}")
    config = TrainConfig() if config is None else config
    scen = resolve_scenario(scenario)
    if backend == "serial":
        return train_all(
            scen,
            out_dir,
            config,
            goals,
            progress_bar=progress_bar,
            tensorboard=tensorboard,
            command=command,
            clearance_margins=clearance_margins,
        )
    if tensorboard is not None:
        raise BackendError("--tensorboard needs the serial backend (one log folder per process)")
    targets = list(goals) if goals else skill_targets(scen)
    margins = dict(clearance_margins or {})
    if unknown := sorted(set(margins) - set(targets)):
        raise ValueError(f"clearance margins for goals that are not trained: {unknown}")
    args = [(scen, g, config, margins.get(g), progress_bar) for g in targets]
    if backend == "local":
        ctx = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(workers or len(targets), mp_context=ctx) as pool:
            outputs = list(pool.map(_train_goal, *zip(*args, strict=True)))
    else:
        outputs = _on_ray(args, config, address, workers, max_retries)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    results = []
    for o in outputs:
        for name, data in o["files"].items():
            write_atomic(out / name, data)
        r: SkillResult = o["result"]
        results.append(
            replace(r, skill_path=out / r.skill_path.name, model_path=out / r.model_path.name)
        )
    merge_manifest(
        out,
        scenario=scen.name,
        scenario_hash=scen.hash,
        command=command,
        skills={skill_name(r.goal): (r.goal, r.skill_path.name) for r in results},
    )
    return results


def _on_ray(
    args: list[tuple[Any, ...]],
    config: TrainConfig,
    address: str | None,
    workers: int | None,
    max_retries: int,
) -> list[dict[str, Any]]:
    from skillweave.batch.ray_backend import RayBackend

    backend = RayBackend(address, workers or len(args), config.threads, max_retries)
    backend.connect()
    try:
        import ray

        remote = ray.remote(_train_goal).options(num_cpus=config.threads, max_retries=max_retries)
        return list(ray.get([remote.remote(*a) for a in args]))
    finally:
        backend.close()
