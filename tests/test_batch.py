"""``skillweave batch`` with the local backend: the jobs file and its typed errors,
content-addressed ids, canonical certificates, failing jobs, resuming a killed run, a worker
killed mid-job, the results table (CSV, Parquet), summary, verdict plots (pixel colours), the
progress bar, and that the local backend never imports Ray."""

from __future__ import annotations

import csv
import io
import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from skillweave.batch import BackendError, JobsFileError, JobsSpec, run_batch
from skillweave.batch.execute import HOOK_ENV, canonical
from skillweave.batch.plots import GREEN, GREY, RED, WHITE, verdict_figure
from skillweave.batch.progress import JobProgress
from skillweave.cli import main
from skillweave.verification import check, verify

ROOT = Path(__file__).resolve().parents[1]
CORRIDOR = ROOT / "rust_core" / "scenarios" / "corridor.toml"

# Two modes x two paddings at M = 2,000 in f32: segment mode verifies at ε = 0.03 and not at
# ε = 0.3 (the padded set no longer fits its goal); step mode refuses f32 (a failing job).
MIXED = """
name = "mixed"
scenarios = ["paper"]
tasks = ["sec5"]
modes = ["segment", "step"]
precision = "f32"
samples = [2000]
eps = [0.03, 0.3]
"""

# Six verified jobs for the resume and kill tests.
SIX = """
scenarios = ["paper"]
tasks = ["sec5", "hardware", "appendix_b"]
samples = [2000]
eps = [0.03, 0.1]
"""


def spec(text: str) -> JobsSpec:
    return JobsSpec.from_toml(text, source="t.toml")


def env() -> dict[str, str]:
    return {**os.environ, "PYTHONPATH": str(ROOT)}


@pytest.fixture(scope="module")
def mixed(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, object]:
    out = tmp_path_factory.mktemp("mixed")
    return out, run_batch(spec(MIXED), out, workers=2, progress=False)


# -- the jobs file ------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "text, field, words",
    [
        (SIX + "colour = 1\n", "colour", "unknown key"),
        (SIX.replace("eps = [0.03, 0.1]", "eps = []"), "eps", "empty"),
        (SIX.replace('["paper"]', '["nowhere.toml"]'), "scenarios[0]", "does not load"),
        (SIX.replace('"hardware"', '"F l9"'), "tasks[1]", "not a task"),
        (SIX.replace("[2000]", "[2000, 0]"), "samples[1]", ">= 1"),
        (SIX.replace("[2000]", "[2000, 2000]"), "samples[1]", "duplicates samples[0]"),
        (SIX + 'modes = ["fast"]\n', "modes[0]", "one of"),
        (SIX + 'inits = ["nowhere"]\n', "inits[0]", "not an initial set"),
        (SIX + 'inits = [{name = "b", lower = [1, 1], upper = [2, 2, 0]}]\n', "inits[0]", "lower"),
        (SIX.replace('"sec5", ', '"F l2", '), "tasks[0]", "no initial set of its own"),
        (SIX + 'skills = ["no_such_folder"]\n', "skills[0]", "no_such_folder: no such folder"),
        ("samples = [1]\n", "scenarios", "missing"),
    ],
)
def test_bad_jobs_files_are_typed_errors_naming_the_field(
    text: str, field: str, words: str, tmp_path: Path
) -> None:
    with pytest.raises(JobsFileError) as e:
        run_batch(spec(text), tmp_path / "out", progress=False)
    assert e.value.field == field and words in str(e.value), str(e.value)
    assert isinstance(e.value, ValueError)
    assert not (tmp_path / "out").exists()  # before any job ran


def test_a_box_outside_the_workspace_is_refused() -> None:
    text = SIX + 'inits = [{name = "far", lower = [9, 9, 0], upper = [9.1, 9.1, 0.1]}]\n'
    with pytest.raises(JobsFileError, match="inits") as e:
        spec(text).jobs()
    assert "far" in str(e.value.__cause__)


def test_the_product_and_content_addressed_ids() -> None:
    s = spec(SIX + "seeds = [0, 1]\n")
    jobs, payloads = s.jobs()
    assert s.size() == len(jobs) == 12 and len(payloads) == 1
    assert len({j.id for j in jobs}) == 12
    again, _ = spec(SIX + "seeds = [0, 1]\n").jobs()
    assert [j.id for j in jobs] == [j.id for j in again]  # a function of the inputs
    # The same job reached through another grid has the same id; another M another one.
    one, _ = spec(SIX.replace("eps = [0.03, 0.1]", "eps = [0.1]")).jobs()
    by_key = {(j.task, j.eps, j.seed): j.id for j in jobs}
    assert one[0].id == by_key["sec5", 0.1, 0]
    other, _ = spec(SIX.replace("[2000]", "[2001]")).jobs()
    assert not {j.id for j in other} & set(by_key.values())
    inputs = jobs[0].inputs()
    assert inputs["scenario"]["hash"] == jobs[0].scenario_hash
    assert [s["name"] for s in inputs["skills"]] == ["l1", "l2", "l3"]
    assert all(len(s["hash"]) == 64 for s in inputs["skills"])


def test_ltl_tasks_boxes_and_a_scenario_file(tmp_path: Path) -> None:
    text = f"""
scenarios = ["{CORRIDOR}"]
tasks = ["a_then_b", {{formula = "F a", init = "low"}}]
inits = ["task", {{name = "mid", lower = [1.08, 1.48, -0.005], upper = [1.12, 1.52, 0.005]}}]
skills = ["goto"]
samples = [500]
eps = [0.01]
horizon = 30
"""
    jobs, payloads = spec(text).jobs()
    assert [(j.task_name, j.init) for j in jobs] == [
        ("a_then_b", "start"),
        ("a_then_b", "mid"),
        (None, "low"),
        (None, "mid"),
    ]
    assert jobs[1].init_box == ((1.08, 1.48, -0.005), (1.12, 1.52, 0.005))
    (payload,) = payloads.values()
    assert "mid" in payload.scenario.initial_sets
    assert all(s.goal is not None and s.data is None for s in payload.skills)
    r = run_batch(spec(text), tmp_path, workers=1, progress=False)
    assert not r.failed and len(r.ran) == 4
    doc = json.loads((tmp_path / "jobs" / jobs[1].id / "job.json").read_text())
    assert doc["init"]["name"] == "mid" and doc["init"]["lower"] == [1.08, 1.48, -0.005]


# -- running -------------------------------------------------------------------------------------


def test_failing_jobs_record_their_error_and_the_others_go_on(mixed: tuple[Path, object]) -> None:
    out, r = mixed
    table = list(csv.DictReader((out / "results.csv").open()))
    assert [(t["mode"], t["eps"], t["status"]) for t in table] == [
        ("segment", "0.03", "verified"),
        ("segment", "0.3", "not_verified"),
        ("step", "0.03", "failed"),
        ("step", "0.3", "failed"),
    ]
    assert sorted(r.failed) == sorted(t["job_id"] for t in table if t["status"] == "failed")
    err = json.loads((out / "jobs" / r.failed[0] / "error.json").read_text())
    assert err["type"] == "ParameterError" and "f32" in err["message"]
    ok = table[0]
    assert ok["bound_kind"] == "paper_convention" and 0.9 < float(ok["bound"]) < 1.0
    assert ok["strategy"] == "l3 l1" and int(ok["F"]) == sum(map(int, ok["horizons"].split()))
    assert float(ok["job_seconds"]) > 0 and float(ok["search_seconds"]) > 0
    assert (out / "jobs" / table[1]["job_id"] / "diagnosis.json").is_file()


def test_certificates_are_canonical_and_check(mixed: tuple[Path, object]) -> None:
    out, r = mixed
    cert_path = next((out / "jobs").glob("*/certificate.json"))
    text = cert_path.read_text()
    doc = json.loads(text)
    assert doc["timings"]["total_seconds"] == 0.0
    assert all(leg["timings"] is None for leg in doc["strategy"])
    run = json.loads((cert_path.parent / "run.json").read_text())
    assert run["search_seconds"] > 0 and len(run["legs"]) == len(doc["strategy"])
    # The same verification in this process (its own thread count) gives the same bytes.
    here = verify("paper", "sec5", samples=2000, eps=0.03, precision="f32", progress=False)
    assert canonical(here.to_json())[0] == text
    report = check(doc)
    assert report.checks, report.message


def test_results_table_parquet_and_summary(mixed: tuple[Path, object]) -> None:
    import pyarrow.parquet as pq

    out, _ = mixed
    table = pq.read_table(out / "results.parquet").to_pylist()
    assert [t["status"] for t in table] == ["verified", "not_verified", "failed", "failed"]
    assert table[0]["verified"] is True and table[2]["verified"] is None
    assert isinstance(table[0]["bound"], float) and table[2]["bound"] is None
    text = (out / "summary.md").read_text()
    assert "# Batch: mixed" in text
    assert "4 (1 verified, 1 not verified, 2 failed, 0 missing)" in text
    assert "| 2,000 | 1/1 (0.9" in text and "1 failed | 0/1, 1 failed |" in text
    assert "## Failed jobs" in text and "ParameterError" in text
    assert "results.parquet" in text and "![verdict_00_paper_sec5](plots/" in text


def test_parquet_is_skipped_without_pyarrow(tmp_path: Path) -> None:
    code = (
        "import sys; sys.modules['pyarrow'] = None\n"
        "from skillweave.cli import main\n"
        f"raise SystemExit(main(['batch', {str(tmp_path / 'j.toml')!r}, '--out', "
        f"{str(tmp_path / 'o')!r}, '--quiet', '--workers', '1']))\n"
    )
    (tmp_path / "j.toml").write_text(
        SIX.replace('"hardware", "appendix_b"', "").replace(", 0.1", "")
    )
    p = subprocess.run([sys.executable, "-c", code], env=env(), capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert "Parquet skipped: pyarrow is not installed" in p.stdout
    assert not (tmp_path / "o" / "results.parquet").exists()
    assert (tmp_path / "o" / "results.csv").is_file()
    assert (
        "Parquet skipped: pyarrow is not installed" in (tmp_path / "o" / "summary.md").read_text()
    )


def cell_pixel(fig: object, ax: object, png: np.ndarray, i: int, j: int) -> np.ndarray:
    """The PNG pixel a third of a cell off the centre of cell (row i, column j)."""
    x, y = ax.transData.transform((j + 0.3, i + 0.3))  # type: ignore[attr-defined]
    h = png.shape[0]
    return png[int(round(h - y)), int(round(x)), :3]


def test_verdict_plot_colours(mixed: tuple[Path, object], tmp_path: Path) -> None:
    import matplotlib.image as mpimg
    import matplotlib.pyplot as plt

    out, _ = mixed
    rows = list(csv.DictReader((out / "results.csv").open()))
    for r in rows:
        r["samples"], r["eps"] = int(r["samples"]), float(r["eps"])
    fig = verdict_figure(rows)
    axes = fig.axes
    assert len(axes) == 2  # one panel per mode
    path = tmp_path / "v.png"
    fig.savefig(path, dpi=fig.dpi)
    png = mpimg.imread(path)
    seg, step = sorted(axes, key=lambda a: "step" in a.get_title())
    np.testing.assert_allclose(seg.images[0].get_array()[0, 0], GREEN)
    np.testing.assert_allclose(seg.images[0].get_array()[0, 1], RED)
    np.testing.assert_allclose(step.images[0].get_array()[0, 0], GREY)
    assert np.abs(cell_pixel(fig, seg, png, 0, 0) - GREEN).max() < 0.03
    assert np.abs(cell_pixel(fig, seg, png, 0, 1) - RED).max() < 0.03
    assert np.abs(cell_pixel(fig, step, png, 0, 1) - GREY).max() < 0.03
    assert [t.get_text() for t in seg.texts] == ["1/1", "0/1"]
    assert [t.get_text() for t in step.texts] == ["-!", "-!"]
    plt.close(fig)
    written = mpimg.imread(next((out / "plots").glob("*.png")))
    assert written.shape[0] > 100 and np.abs(written[..., :3] - GREEN).max(axis=-1).min() < 0.03


def test_a_missing_cell_is_white_and_shares_mix() -> None:
    rows = [
        {
            "scenario": "s",
            "task": "t",
            "init": "i",
            "skills": "d",
            "mode": "m",
            "search": "p",
            "samples": m,
            "eps": e,
            "status": st,
        }
        for m, e, st in [(1, 0.1, "verified"), (1, 0.1, "not_verified"), (2, 0.2, "verified")]
    ]
    fig = verdict_figure(rows)
    rgb = fig.axes[0].images[0].get_array()
    np.testing.assert_allclose(rgb[0, 0], 0.5 * RED + 0.5 * GREEN)
    np.testing.assert_allclose(rgb[0, 1], WHITE)
    np.testing.assert_allclose(rgb[1, 1], GREEN)


def test_progress_bar_counts_done_running_failed() -> None:
    buf = io.StringIO()
    bar = JobProgress(5, skipped=2, file=buf)
    bar.set_running(2)
    bar.finished("verified")
    bar.finished("failed")
    bar.set_running(1)
    bar.finished("not_verified")
    bar.set_running(0)
    bar.close()
    text = buf.getvalue()
    assert "done=2 running=0 failed=0" in text and "2/5" in text
    assert "done=3 running=2 failed=0" in text and "done=3 running=2 failed=1" in text
    assert "5/5" in text and "done=4 running=0 failed=1" in text


def test_local_backend_never_imports_ray(tmp_path: Path) -> None:
    (tmp_path / "j.toml").write_text(
        SIX.replace('"hardware", "appendix_b"', "").replace(", 0.1", "")
    )
    code = (
        "import sys\n"
        "from skillweave.cli import main\n"
        f"rc = main(['batch', {str(tmp_path / 'j.toml')!r}, '--out', {str(tmp_path / 'o')!r}, "
        "'--quiet', '--workers', '1'])\n"
        "print('RAY' if any(m == 'ray' or m.startswith('ray.') for m in sys.modules) else 'NO')\n"
        "raise SystemExit(rc)\n"
    )
    p = subprocess.run([sys.executable, "-c", code], env=env(), capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert p.stdout.strip().splitlines()[-1] == "NO"
    assert len(list((tmp_path / "o" / "jobs").glob("*/certificate.json"))) == 1


def test_an_unreachable_ray_address_fails_before_any_job(tmp_path: Path) -> None:
    with pytest.raises(BackendError, match="127.0.0.1:9") as e:
        run_batch(spec(SIX), tmp_path / "o", backend="ray", address="127.0.0.1:9", progress=False)
    assert e.value.address == "127.0.0.1:9"
    assert not (tmp_path / "o").exists()
    with pytest.raises(BackendError, match="local"):
        run_batch(spec(SIX), tmp_path / "o", address="127.0.0.1:9", progress=False)
    (tmp_path / "j.toml").write_text(SIX)
    args = ["batch", str(tmp_path / "j.toml"), "--out", str(tmp_path / "o"), "--quiet"]
    assert main([*args, "--backend", "ray", "--address", "nohost"]) == 2
    assert main(["batch", str(tmp_path / "missing.toml"), "--out", str(tmp_path / "o")]) == 2
    assert not (tmp_path / "o").exists()


# -- crashes -------------------------------------------------------------------------------------


def wait_for(path: Path, timeout: float = 60.0) -> None:
    deadline = time.monotonic() + timeout
    while not path.exists():
        assert time.monotonic() < deadline, f"{path} did not appear"
        time.sleep(0.05)


def test_a_killed_run_resumes_with_only_the_missing_jobs(tmp_path: Path) -> None:
    jobs_file = tmp_path / "six.toml"
    jobs_file.write_text(SIX)
    jobs, _ = JobsSpec.load(jobs_file).jobs()
    hook = tmp_path / "hook"
    hook.mkdir()
    (hook / f"{jobs[2].id}.block").touch()  # the third job waits, mid-job, until killed
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "skillweave.cli", "batch", str(jobs_file), "--out", str(out)]
    cmd += ["--workers", "1", "--quiet"]
    p = subprocess.Popen(cmd, env={**env(), HOOK_ENV: str(hook)}, start_new_session=True)
    wait_for(hook / f"{jobs[2].id}.0.pid")
    os.killpg(p.pid, signal.SIGKILL)  # the driver and its worker process
    p.wait(timeout=30)
    done = [j.id for j in jobs if (out / "jobs" / j.id / "certificate.json").exists()]
    assert done == [jobs[0].id, jobs[1].id]
    before = {i: (out / "jobs" / i / "certificate.json").stat().st_mtime_ns for i in done}
    again = subprocess.run(
        cmd, env={**env(), HOOK_ENV: str(hook)}, capture_output=True, text=True, timeout=300
    )
    assert again.returncode == 0, again.stderr
    assert "6 jobs: 4 ran, 2 skipped as finished, 0 failed" in again.stdout
    after = {i: (out / "jobs" / i / "certificate.json").stat().st_mtime_ns for i in done}
    assert after == before  # the finished jobs were not run again
    assert all((out / "jobs" / j.id / "certificate.json").exists() for j in jobs)
    assert not list(out.rglob("*.tmp"))
    started = {p.name.split(".")[0] for p in hook.glob("*.pid")}
    assert started == {j.id for j in jobs}
    assert len(list(hook.glob(f"{jobs[0].id}.*.pid"))) == 1  # job 1 ran once in all


def test_a_killed_worker_is_retried_with_an_identical_result(tmp_path: Path) -> None:
    one = SIX.replace(', "hardware", "appendix_b"', "").replace(", 0.1", "")
    jobs, _ = spec(one).jobs()
    (job,) = jobs
    hook = tmp_path / "hook"
    hook.mkdir()
    (hook / f"{job.id}.block").touch()
    os.environ[HOOK_ENV] = str(hook)
    try:
        result: dict[str, object] = {}
        t = threading.Thread(
            target=lambda: result.update(r=run_batch(spec(one), tmp_path / "o", progress=False))
        )
        t.start()
        wait_for(hook / f"{job.id}.0.pid")
        os.kill(int((hook / f"{job.id}.0.pid").read_text()), signal.SIGKILL)
        t.join(timeout=120)
    finally:
        del os.environ[HOOK_ENV]
    r = result["r"]
    assert r.ran == [job.id] and not r.failed  # type: ignore[attr-defined]
    first, second = (int((hook / f"{job.id}.{k}.pid").read_text()) for k in (0, 1))
    assert first != second
    ref = run_batch(spec(one), tmp_path / "ref", progress=False)
    assert ref.ran == [job.id]
    name = f"jobs/{job.id}/certificate.json"
    assert (tmp_path / "o" / name).read_bytes() == (tmp_path / "ref" / name).read_bytes()


# -- training ------------------------------------------------------------------------------------


def test_batch_train_local_gives_the_sequential_weights(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from safetensors.numpy import load_file

    from agents.manifest import read_manifest
    from agents.train import TrainConfig, train_skill

    out = tmp_path / "par"
    args = ["--scenario", "paper", "--out", str(out), "--skills", "l2", "--steps", "2048"]
    args += ["--n-envs", "16", "--eval-states", "20", "--seed", "3", "--no-progress"]
    assert main(["batch-train", "--backend", "local", *args]) == 0
    assert '"l2"' in capsys.readouterr().out  # agents.train's closing JSON line
    config = TrainConfig(steps=2048, n_envs=16, eval_states=20, seed=3)
    seq = train_skill("paper", "l2", tmp_path / "seq", config, progress_bar=False)
    a, b = load_file(seq.skill_path), load_file(out / "l2.safetensors")
    assert a.keys() == b.keys()
    for k in a:
        np.testing.assert_array_equal(a[k], b[k])
    assert (out / "l2.zip").is_file() and (out / "l2.vecnormalize.pkl").is_file()
    manifest = read_manifest(out)
    assert manifest.command.startswith("skillweave batch-train --backend local")
    assert main(["batch-train", "--help"]) == 0
    assert "--backend" in capsys.readouterr().out
    with pytest.raises(SystemExit) as e:
        main(["batch-train", "--backend", "nope", *args])
    assert e.value.code == 2


def test_the_example_jobs_file_expands() -> None:
    s = JobsSpec.load(ROOT / "docs" / "batch" / "paper_tradeoff.toml")
    jobs, payloads = s.jobs()
    assert len(jobs) == 36 == s.size() and len(payloads) == 1
    assert {j.samples for j in jobs} == {10_000, 50_000, 150_000, 600_000}
    assert {j.task for j in jobs} == {"sec5", "hardware", "appendix_b"}
    assert all(dict(j.options)["record_hulls"] is False for j in jobs)


def test_skill_sets_are_a_dimension_with_their_own_payloads() -> None:
    jobs, payloads = spec(SIX + 'skills = ["default", "goto"]\n').jobs()
    assert len(jobs) == 12 and len(payloads) == 2
    default = [j for j in jobs if j.skills == "default"]
    goto = [j for j in jobs if j.skills == "goto"]
    assert {j.payload for j in default} != {j.payload for j in goto}
    assert [n for n, _ in goto[0].skill_hashes] == ["go_to_l1", "go_to_l2", "go_to_l3"]
    assert not {j.id for j in default} & {j.id for j in goto}
    shipped = payloads[default[0].payload].skills
    assert all(s.data is not None and len(s.data) > 1000 for s in shipped)


def test_a_second_run_into_the_same_folder_is_refused(tmp_path: Path) -> None:
    from skillweave.batch import BatchError
    from skillweave.batch.store import Store

    with Store(tmp_path).lock():
        with pytest.raises(BatchError, match="another batch run"):
            run_batch(spec(SIX), tmp_path, progress=False)
    assert not (tmp_path / "jobs").exists()


def test_dry_run_lists_the_jobs_and_runs_none(
    mixed: tuple[Path, object], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out, _ = mixed
    (tmp_path / "m.toml").write_text(MIXED)
    before = sorted(p.name for p in (out / "jobs").iterdir())
    assert main(["batch", str(tmp_path / "m.toml"), "--out", str(out), "--dry-run"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert [line.split()[1] for line in lines[:4]] == [
        "verified",
        "not_verified",
        "failed",
        "failed",
    ]
    assert lines[-1].startswith("4 jobs, 2 finished") and lines[-1].endswith("2 to run")
    assert sorted(p.name for p in (out / "jobs").iterdir()) == before
    assert (
        main(["batch", str(tmp_path / "m.toml"), "--out", str(tmp_path / "new"), "--dry-run"]) == 0
    )
    assert "4 jobs, 0 finished" in capsys.readouterr().out and not (tmp_path / "new").exists()


def test_a_proven_mode_job_runs_and_its_certificate_checks(tmp_path: Path) -> None:
    """`modes = ["proven"]` parses and runs: the Sec. V first leg proven (bound kind proven,
    probability 1 under the model), its certificate checks."""
    text = (
        'scenarios = ["paper"]\n'
        'tasks = [{formula = "F l3 & (!(l4 | l5) U l3)", init = "sec5"}]\n'
        'modes = ["proven"]\nsamples = [200]\neps = [0.03]\n'
    )
    s = spec(text)
    assert [j.mode for j in s.jobs()[0]] == ["proven"]
    run_batch(s, tmp_path, workers=1, progress=False)
    (row,) = list(csv.DictReader((tmp_path / "results.csv").open()))
    assert (row["mode"], row["status"], row["bound_kind"]) == ("proven", "verified", "proven")
    assert float(row["bound"]) == 1.0 and row["strategy"] == "l3" and row["horizons"] == "7"
    cert = next((tmp_path / "jobs").glob("*/certificate.json"))
    report = check(json.loads(cert.read_text()))
    assert report.checks, report.message
