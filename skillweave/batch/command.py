"""The console commands of the batch runner (hooked into ``skillweave``'s parser).

* ``skillweave batch JOBS.toml --out DIR [--backend local|ray] [--address ADDR] [--workers N]
  [--threads-per-job T] [--max-retries R] [--quiet] [--dry-run]``: runs the jobs file
  (``docs/batch.md``; ``--dry-run`` lists its jobs and which are finished);
  exit 0 when no job failed, 1 when some did (their errors are in the summary), 2 for a bad jobs
  file or backend (before any job runs).
* ``skillweave batch-train [--backend serial|local|ray] [--workers N] [--address ADDR]
  [--max-retries R] <the options of python -m agents.train>``: the training recipe of
  :mod:`agents.train`, one task per goal (:func:`skillweave.batch.train.train_parallel`).
"""

from __future__ import annotations

import argparse
import shlex
from collections.abc import Sequence
from typing import Any


def add_parsers(sub: Any) -> None:
    """Adds ``batch`` (run by :func:`batch`) and ``batch-train`` (listed for the help only: it
    parses its own arguments, :func:`batch_train`) to ``sub``."""
    b = sub.add_parser("batch", help="run a jobs file of verifications (local pool or Ray)")
    b.add_argument("jobs", help="the jobs file (TOML, see docs/batch.md)")
    b.add_argument("--out", required=True, help="output folder (jobs/, results, summary, plots)")
    b.add_argument("--backend", default="local", choices=["local", "ray"])
    b.add_argument("--address", default=None, help="Ray cluster address (HOST:PORT, ray://, auto)")
    b.add_argument("--workers", type=int, default=None, help="parallel jobs (default: CPUs)")
    b.add_argument("--threads-per-job", type=int, default=1, help="core threads of each job")
    b.add_argument(
        "--max-retries", type=int, default=None, help="reruns of a job whose worker dies"
    )
    b.add_argument("--quiet", action="store_true", help="no progress bar")
    b.add_argument(
        "--dry-run", action="store_true", help="list the jobs (and which are finished); run none"
    )
    sub.add_parser(
        "batch-train",
        help="python -m agents.train with --backend serial|local|ray (one task per goal)",
        add_help=False,
    )


def batch(a: argparse.Namespace) -> int:
    """``skillweave batch``: runs the jobs file; the exit status of the module docs."""
    from skillweave.batch.run import run_batch

    if a.dry_run:
        return _list(a.jobs, a.out)
    r = run_batch(
        a.jobs,
        a.out,
        backend=a.backend,
        workers=a.workers,
        address=a.address,
        threads=a.threads_per_job,
        max_retries=a.max_retries,
        progress=not a.quiet,
    )
    print(
        f"{len(r.jobs)} jobs: {len(r.ran)} ran, {len(r.skipped)} skipped as finished, "
        f"{len(r.failed)} failed; wrote {r.report['summary']}"
    )
    if r.report["parquet"] is None:
        print("Parquet skipped: pyarrow is not installed (pip install 'skillweave[batch]')")
    return 1 if r.failed else 0


def _list(jobs_file: str, out: str) -> int:
    from skillweave.batch.spec import JobsSpec
    from skillweave.batch.store import Store

    jobs, _ = JobsSpec.load(jobs_file).jobs()
    store = Store(out)
    done = 0
    for j in jobs:
        state = store.load(j.id)["status"] if store.job_dir(j.id).is_dir() else "missing"
        done += state in ("verified", "not_verified")
        task = j.task_name or j.formula
        print(
            f"{j.id}  {state:<12} {j.scenario}  {task}  init={j.init} skills={j.skills} "
            f"mode={j.mode} search={j.search} M={j.samples} eps={j.eps:g} seed={j.seed}"
        )
    print(f"{len(jobs)} jobs, {done} finished in {out}, {len(jobs) - done} to run")
    return 0


def _own_parser() -> argparse.ArgumentParser:
    from skillweave.cli_support import add_format_option

    p = argparse.ArgumentParser(
        prog="skillweave batch-train",
        description="The training recipe of python -m agents.train, one task per goal; every "
        "other option is agents.train's.",
        add_help=False,
    )
    p.add_argument("--backend", default="local", choices=["serial", "local", "ray"])
    p.add_argument("--workers", type=int, default=None, help="parallel goals (default: all)")
    p.add_argument("--address", default=None, help="Ray cluster address (ray backend)")
    p.add_argument("--max-retries", type=int, default=2, help="reruns of a goal whose worker dies")
    add_format_option(p)
    return p


def batch_train(argv: Sequence[str]) -> int:
    """``skillweave batch-train``: ``agents.train.main`` training with
    :func:`~skillweave.batch.train.train_parallel` on the chosen backend instead of its
    sequential ``train_all``."""
    import agents.train as recipe
    from skillweave.batch.train import train_parallel
    from skillweave.cli_support import output_format, run_command

    own = _own_parser()
    if "-h" in argv or "--help" in argv:
        own.print_help()
        print("\noptions of python -m agents.train:\n")
        recipe.parser().print_help()
        return 0
    mine, rest = own.parse_known_args(list(argv))
    command = "skillweave batch-train " + " ".join(shlex.quote(x) for x in argv)

    def parallel(*args: Any, **kwargs: Any) -> Any:
        return train_parallel(
            *args,
            backend=mine.backend,
            workers=mine.workers,
            address=mine.address,
            max_retries=mine.max_retries,
            **kwargs,
        )

    return run_command(
        "batch-train",
        lambda: recipe.main(rest, trainer=parallel, command=command),
        output_format(mine),
    )
