"""Throughput of ``skillweave batch``: jobs per minute with 1 and 2 workers, per backend, and the
per-job overhead of each backend against the same jobs run one after the other in this process.

Usage: ``python scripts/bench_batch.py [--samples 50000] [--seeds 2] [--rounds 3]
[--backends local ray]``

The jobs: the paper scenario's three tasks × ε ∈ {0.03, 0.1} × ``--seeds`` seeds at M =
``--samples`` (segment mode, f64), every job on one core thread (``RAYON_NUM_THREADS=1``, as the
batch workers run them). The baseline runs them in this process, in a loop; each backend then
runs them into a fresh folder with 1 and with 2 workers; the configurations alternate over
``--rounds`` rounds (the machine may be shared) and the table shows the best round (and the
median jobs/min). ``run s`` is the backend's time for the jobs (the local pool's start
included); ``start s`` is Ray's ``ray.init`` (0 for local) plus the time until the first job
started in a worker (process spawn, imports, payload); ``jobs/min after start`` counts from
then; overhead per job = (run time with 1 worker − that first-job latency − baseline) / jobs.
``CPU busy`` = the jobs' CPU seconds / (workers × the run time after the start): the share of
the workers' time they got a core (100 % on an idle machine; less when other work shares the
cores). Prints the CPU model, the SIMD path the core dispatches to, and the load average before
and after.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import tempfile
import time
from pathlib import Path
from typing import Any

os.environ["RAYON_NUM_THREADS"] = "1"  # before the core's first parallel call


from skillweave.batch import JobsSpec, run_batch
from skillweave.batch.execute import execute


def cpu() -> tuple[str, str]:
    """The CPU model and the network kernels' SIMD path (the best the CPU offers: the core
    dispatches at run time to AVX-512F, AVX2 + FMA or scalar code)."""
    model, flags = platform.processor() or "unknown", set()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
            elif line.startswith("flags"):
                flags = set(line.split(":", 1)[1].split())
    except OSError:
        pass
    simd = "avx512f" if "avx512f" in flags else "avx2+fma" if {"avx2", "fma"} <= flags else "scalar"
    return model, simd


def load() -> str:
    try:
        return " ".join(Path("/proc/loadavg").read_text().split()[:3])
    except OSError:
        return "n/a"


def measure(
    spec: JobsSpec, jobs: list[Any], payloads: dict[str, Any], backend: str, workers: int
) -> tuple[float, ...]:
    """(seconds for the jobs, Ray's start seconds, seconds until the first job started, CPU
    seconds of the jobs)."""
    if backend == "baseline":
        t0, c0 = time.perf_counter(), time.process_time()
        for job in jobs:
            r = execute(job, payloads[job.payload])
            assert r["status"] == "verified", r["error"]
        return time.perf_counter() - t0, 0.0, 0.0, time.process_time() - c0
    with tempfile.TemporaryDirectory() as out:
        start = 0.0
        if backend == "ray":
            import ray

            t = time.perf_counter()
            ray.init(
                address="local", num_cpus=workers, include_dashboard=False, logging_level="ERROR"
            )
            start = time.perf_counter() - t
        t_start = time.time()
        r = run_batch(spec, out, backend=backend, workers=workers, progress=False)
        if backend == "ray":
            ray.shutdown()
        runs = [json.loads(p.read_text()) for p in Path(out).glob("jobs/*/run.json")]
    assert len(r.ran) == len(jobs) and not r.failed
    # until the first job started in a worker: pool spawn or task scheduling, imports
    first = min(x["started"] for x in runs) - t_start
    return r.seconds, start, first, sum(x["cpu_seconds"] for x in runs)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=50_000)
    ap.add_argument("--seeds", type=int, default=2)
    ap.add_argument("--backends", nargs="+", default=["local", "ray"], choices=["local", "ray"])
    ap.add_argument("--rounds", type=int, default=3, help="alternating rounds (best and median)")
    a = ap.parse_args()
    spec = JobsSpec.from_toml(
        f"""
scenarios = ["paper"]
tasks = ["sec5", "hardware", "appendix_b"]
samples = [{a.samples}]
eps = [0.03, 0.1]
seeds = {list(range(a.seeds))}
""",
        source="bench",
    )
    jobs, payloads = spec.jobs()
    n = len(jobs)
    model, simd = cpu()
    print(f"cpu: {model}, {os.cpu_count()} logical CPUs, SIMD path {simd}")
    print(f"jobs: {n} (3 tasks x 2 eps x {a.seeds} seeds, M = {a.samples:,}); load {load()}")
    print(f"rounds: {a.rounds}, alternating; best (median) of the rounds", flush=True)
    configs = [("baseline", 1)] + [(b, w) for b in a.backends for w in (1, 2)]
    seen: dict[tuple[str, int], list[tuple[float, ...]]] = {c: [] for c in configs}
    for _ in range(a.rounds):
        for backend, workers in configs:
            seen[backend, workers].append(measure(spec, jobs, payloads, backend, workers))
    base, _, _, base_cpu = min(seen["baseline", 1])
    print(
        f"baseline, in this process: {base:.2f} s, {60 * n / base:.1f} jobs/min, "
        f"CPU busy {100 * base_cpu / base:.0f} %"
    )
    print(
        "| backend | workers | start s | run s | jobs/min | vs 1 worker | jobs/min after start "
        "| vs 1 worker | overhead/job | CPU busy |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    for backend in a.backends:
        one = one_steady = 0.0
        for workers in (1, 2):
            runs = seen[backend, workers]
            best = min(runs)
            run_s, start, first, cpu_s = best
            busy = cpu_s / (workers * (run_s - first))
            jpm = 60 * n / run_s
            med = 60 * n / statistics.median(r[0] for r in runs)
            steady = 60 * n / (run_s - first)
            if workers == 1:
                one, one_steady = jpm, steady
            over = f"{1000 * (run_s - first - base) / n:.0f} ms" if workers == 1 else "-"
            print(
                f"| {backend} | {workers} | {start:.1f} + {first:.1f} | {run_s:.2f} | "
                f"{jpm:.1f} ({med:.1f}) | {jpm / one:.2f}x | {steady:.1f} | "
                f"{steady / one_steady:.2f}x | {over} | {100 * busy:.0f} % |",
                flush=True,
            )
    print(f"load after: {load()}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
