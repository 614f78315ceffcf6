"""Hostile and careless input, the writing side (issue: atomic outputs, one run per ``--out``, the
CLI's errors): every bad value or OS error of the CLI is ``error: ...`` with exit 2 (never a
traceback, never 1), ``--out`` is refused before the verification starts, a run removes the
files of the earlier run in its folder, a second concurrent run is refused, and a reader never
sees a partial certificate."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import threading
from pathlib import Path

import pytest

from skillweave.outputs import MANIFEST, RunFolder, write_atomic

ROOT = Path(__file__).resolve().parents[1]
CORRIDOR = ROOT / "rust_core" / "scenarios" / "corridor.toml"
CERT = ROOT / "rust_core" / "tests" / "data" / "fuzz" / "certificate.json"
QUICK = ["--scenario", str(CORRIDOR), "--skills", "goto", "--samples", "200", "--quiet"]
ENV = {**os.environ, "PYTHONPATH": str(ROOT), "RAYON_NUM_THREADS": "2"}


def cli(*args: str, timeout: float = 120.0) -> subprocess.CompletedProcess[str]:
    """``skillweave ARGS`` in a subprocess."""
    return subprocess.run(
        [sys.executable, "-m", "skillweave.cli", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        env=ENV,
        cwd=ROOT,
    )


def expect_error(r: subprocess.CompletedProcess[str], *needles: str) -> str:
    """Exit 2, ``error:`` on stderr naming every needle, no traceback; returns stderr."""
    assert r.returncode == 2, (r.returncode, r.stdout[-1000:], r.stderr[-2000:])
    assert "Traceback" not in r.stderr, r.stderr[-2000:]
    assert "error:" in r.stderr, r.stderr
    for n in needles:
        assert n in r.stderr, (n, r.stderr)
    return r.stderr


@pytest.mark.parametrize(
    ("option", "value", "needle"),
    [
        ("--samples", "-1", "--samples: must be at least 0, got -1"),
        ("--horizon", "-1", "--horizon: must be at least 0, got -1"),
        ("--seed", str(2**64), f"--seed: must be at most 2^64 - 1 = {2**64 - 1}"),
        ("--seed", "-1", "--seed: must be at least 0"),
    ],
)
def test_bad_values_are_errors_with_exit_2(option: str, value: str, needle: str) -> None:
    expect_error(cli("verify", "--task", "a_then_b", *QUICK, option, value), needle)


def _unwritable(tmp_path: Path) -> Path:
    """A folder that cannot be created or written: under /sys for root (whom permissions do not
    stop), else inside a read-only folder."""
    if os.geteuid() == 0:
        return Path("/sys") / "skillweave-out"
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    return ro / "out"


@pytest.mark.parametrize("case", ["a file", "under a file", "not writable"])
def test_bad_out_is_refused_before_the_verification(tmp_path: Path, case: str) -> None:
    f = tmp_path / "file"
    f.write_text("mine")
    out = {"a file": f, "under a file": f / "sub", "not writable": _unwritable(tmp_path)}[case]
    need = {"a file": "exists and is not a folder", "under a file": "is a file, not a folder"}
    r = cli("verify", "--task", "a_then_b", *QUICK, "--out", str(out))
    expect_error(r, "OutputError", str(out), need.get(case, "not writable"))
    assert r.stdout == "", r.stdout  # nothing verified, no summary printed
    assert f.read_text() == "mine"


def test_check_given_a_folder_or_a_binary_file(tmp_path: Path) -> None:
    expect_error(cli("check", str(tmp_path)), "is not a regular file")
    binary = tmp_path / "cert.json"
    binary.write_bytes(b"\xff\xfe\x00\x01binary")
    expect_error(cli("check", str(binary)), "is not UTF-8 text")
    expect_error(cli("validate", str(binary)), "is not UTF-8 text")


@pytest.mark.parametrize(("formula", "needle"), [("((", "(("), ("G l1", "G l1"), ("F l9", "l9")])
def test_the_formulas_own_error_comes_before_the_initial_set(formula: str, needle: str) -> None:
    err = expect_error(cli("verify", "--task", formula, "--skills", "goto", "--quiet"), needle)
    assert "initial set" not in err, err
    # the same with an --init that does not exist: the formula's error first
    err = expect_error(
        cli("verify", "--task", formula, "--init", "nowhere", "--skills", "goto", "--quiet"),
        needle,
    )
    assert "initial set" not in err, err


def test_a_failed_run_leaves_no_file_of_the_earlier_one(tmp_path: Path) -> None:
    out = tmp_path / "out"
    r = cli("verify", "--task", "a_then_b", *QUICK, "--rollouts", "2", "--out", str(out))
    assert r.returncode == 0, r.stderr[-2000:]
    first = {p.name for p in out.iterdir()}
    assert {"certificate.json", "report.md", MANIFEST} <= first
    assert any(n.startswith("leg") and n.endswith(".png") for n in first), first
    (out / "notes.txt").write_text("the user's own file")  # not the run's: kept
    r = cli("verify", "--task", "unreachable", *QUICK, "--rollouts", "2", "--out", str(out))
    assert r.returncode == 1, r.stderr[-2000:]
    names = {p.name for p in out.iterdir()}
    assert "diagnosis.json" in names and "certificate.json" not in names, names
    assert not [n for n in names if n.startswith("leg")], names
    manifest = json.loads((out / MANIFEST).read_text())
    assert manifest["complete"] is True
    assert set(manifest["files"]) == names - {MANIFEST, ".lock", "notes.txt"}
    assert (out / "notes.txt").read_text() == "the user's own file"
    assert not list(out.glob(".*.tmp"))


def test_a_manifest_never_names_a_path_outside_its_folder(tmp_path: Path) -> None:
    out = tmp_path / "out"
    out.mkdir()
    victim = tmp_path / "victim.txt"
    victim.write_text("keep")
    (out / "old.png").write_bytes(b"old")
    names = ["../victim.txt", str(victim), "old.png", ".lock"]
    (out / MANIFEST).write_text(json.dumps({"files": names, "complete": True}))
    run = RunFolder(out)
    with run.hold():
        run.begin()
        write_atomic(out / "new.json", "{}")
    assert victim.read_text() == "keep" and (out / ".lock").exists()
    assert not (out / "old.png").exists()
    assert json.loads((out / MANIFEST).read_text()) == {"files": ["new.json"], "complete": True}


def test_a_second_concurrent_run_into_one_folder_is_refused(tmp_path: Path) -> None:
    out = tmp_path / "out"
    holder = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import sys, time\nfrom skillweave.outputs import RunFolder\n"
            f"with RunFolder({str(out)!r}).hold():\n"
            "    print('held', flush=True)\n    time.sleep(60)\n",
        ],
        stdout=subprocess.PIPE,
        text=True,
        env=ENV,
    )
    try:
        assert holder.stdout is not None and holder.stdout.readline().strip() == "held"
        r = cli("verify", "--task", "a_then_b", *QUICK, "--out", str(out))
        expect_error(r, "another run is writing into", str(out))
        assert r.stdout == "" and not (out / "certificate.json").exists()
    finally:
        holder.kill()
        holder.wait()
    r = cli("verify", "--task", "a_then_b", *QUICK, "--rollouts", "0", "--out", str(out))
    assert r.returncode == 0, r.stderr[-2000:]  # the kernel released the dead holder's lock
    assert (out / "certificate.json").is_file()


def test_readers_never_see_a_partial_certificate(tmp_path: Path) -> None:
    small = CERT.read_text()
    doc = json.loads(small)
    doc["padding"] = "x" * 200_000  # a rewrite of very different size
    big = json.dumps(doc, indent=2)
    target = tmp_path / "certificate.json"
    write_atomic(target, small)
    stop = threading.Event()

    def rewrite() -> None:
        k = 0
        while not stop.is_set():
            write_atomic(target, big if k % 2 else small)
            k += 1

    writer = threading.Thread(target=rewrite)
    writer.start()
    sizes, seen = {len(small.encode()), len(big.encode())}, []
    try:
        for _ in range(1000):
            text = target.read_text()
            json.loads(text)  # raises on a partial file
            seen.append(len(text.encode()))
    finally:
        stop.set()
        writer.join(timeout=30)
    assert set(seen) <= sizes and len(seen) == 1000
    assert len(set(seen)) == 2, "the writer did not interleave with the readers"
    assert not list(tmp_path.glob(".*.tmp"))


def test_figures_are_written_whole(tmp_path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from skillweave.outputs import save_figure

    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1])
    p = save_figure(fig, tmp_path / "f.png", dpi=50)
    plt.close(fig)
    data = p.read_bytes()
    assert data.startswith(b"\x89PNG\r\n\x1a\n") and data.endswith(b"IEND\xaeB`\x82")
