"""The conventions every ``skillweave`` subcommand shares (:mod:`skillweave.cli_support`):
``--version``; ``--format json`` puts one JSON object alone on stdout (the prose on stderr);
``error: skillweave COMMAND: ...`` with its cause on stderr and exit 2 for an error, never a
traceback; exit 1 for a negative answer (not verified, does not check, violations)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from skillweave import __version__
from skillweave.cli import _parser, main
from skillweave.cli_support import ExitStatus, error_text

FAST = ["--samples", "2000", "--horizon", "30", "--skills", "goto", "--quiet"]
CORRIDOR = ["--scenario", "corridor"]


def bad_arguments(name: str, tmp: Path) -> list[str]:
    """Arguments of subcommand ``name`` that are parsed but refused when it runs."""
    absent = str(tmp / "absent")
    not_a_folder = tmp / "file"
    not_a_folder.write_text("x")
    return {
        "verify": ["verify", "--scenario", f"{absent}.toml", "--task", "F a"],
        "check": ["check", f"{absent}.json"],
        "validate": ["validate", f"{absent}.json", "--rollouts", "10"],
        "dfa": ["dfa", "F (a", "--out", str(tmp / "d.svg")],
        "import-skill": ["import-skill", f"{absent}.onnx", "--goal", "l1", "--out", absent],
        "export-skill": ["export-skill", f"{absent}.safetensors", "--onnx", f"{absent}.onnx"],
        "batch": ["batch", f"{absent}.toml", "--out", absent],
        "train": ["train", "--scenario", f"{absent}.toml", "--out", absent],
        "evaluate-skills": ["evaluate-skills", "--skills", absent],
        "demo": ["demo", "--scenario", f"{absent}.toml", "--out", absent],
        "reproduce": ["reproduce", "--quick", "--only", "sec5", "--out", str(not_a_folder)],
    }[name]


# batch-train parses its own arguments (agents.train's): tested on its own below.
SUBCOMMANDS = sorted(set(_parser()._subparsers._group_actions[0].choices) - {"batch-train"})  # type: ignore[union-attr]


def test_every_subcommand_is_covered() -> None:
    expected = {"verify", "check", "validate", "dfa", "import-skill", "export-skill", "batch"}
    expected |= {"train", "evaluate-skills", "demo", "reproduce"}
    assert set(SUBCOMMANDS) == expected


def test_version(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as e:
        main(["--version"])
    assert e.value.code == 0
    assert capsys.readouterr().out.strip() == f"skillweave {__version__}"


@pytest.mark.parametrize("name", SUBCOMMANDS)
@pytest.mark.parametrize("fmt", ["text", "json"])
def test_an_error_is_one_line_on_stderr_with_exit_2(
    name: str, fmt: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main([*bad_arguments(name, tmp_path), "--format", fmt]) == ExitStatus.ERROR
    out, err = capsys.readouterr()
    assert err.startswith(f"error: skillweave {name}: "), err
    assert "Traceback" not in err
    if fmt == "json":
        doc = json.loads(out)  # the whole of stdout is one JSON object
        assert doc["command"] == name and doc["status"] == "error" and doc["exit"] == 2
        assert doc["error"]["type"] and doc["error"]["message"]
    else:
        assert out == "" or not out.lstrip().startswith("{"), out


def test_batch_train_follows_the_same_conventions(tmp_path: Path) -> None:
    args = ["batch-train", "--scenario", str(tmp_path / "absent.toml"), "--out", str(tmp_path)]
    r = run_cli([*args, "--backend", "serial", "--format", "json"])
    assert r.returncode == 2, r.stderr[-2000:]
    assert r.stderr.startswith("error: skillweave batch-train: ") and "Traceback" not in r.stderr
    assert json.loads(r.stdout)["status"] == "error"


def run_cli(args: list[str]) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "skillweave", *args], capture_output=True, text=True, timeout=300
    )


def json_run(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, dict[str, Any]]:
    rc = main([*args, "--format", "json"])
    out, err = capsys.readouterr()
    doc = json.loads(out)
    assert doc["exit"] == rc and doc["status"] == ExitStatus(rc).word, doc
    return rc, doc


def test_json_and_exit_statuses_of_the_answers(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "run"
    rc, doc = json_run(
        ["verify", *CORRIDOR, "--task", "a_then_b", "--search", "best", "--out", str(out), *FAST],
        capsys,
    )
    assert rc == 0 and doc["verified"] is True and str(out / "certificate.json") in doc["files"]
    cert = out / "certificate.json"
    rc, doc = json_run(["check", str(cert), "--skills", "goto"], capsys)
    assert rc == 0 and doc["checks"] is True and doc["field"] is None
    # A certificate that does not check: exit 1 (a negative answer), the field named.
    data = json.loads(cert.read_text())
    data["strategy"][-1]["horizon"] += 1
    forged = tmp_path / "forged.json"
    forged.write_text(json.dumps(data))
    rc, doc = json_run(["check", str(forged), "--skills", "goto"], capsys)
    assert rc == 1 and doc["checks"] is False
    assert doc["field"] == f"strategy[{len(data['strategy']) - 1}].horizon"
    assert main(["check", str(forged), "--skills", "goto"]) == 1
    assert "does not check" in capsys.readouterr().out
    rc, doc = json_run(["validate", str(cert), "--skills", "goto", "--rollouts", "50"], capsys)
    assert rc == 0 and doc["ok"] is True and doc["robots"] == 50
    # Not verified: exit 1.
    rc, doc = json_run(["verify", *CORRIDOR, "--task", "unreachable", *FAST], capsys)
    assert rc == 1 and doc["verified"] is False
    rc, doc = json_run(["dfa", "F a & F b", "--out", str(tmp_path / "d.dot")], capsys)
    assert rc == 0 and doc["states"] >= 3 and doc["out"].endswith("d.dot")


def test_an_os_error_is_reported_with_its_cause(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    args = ["verify", *CORRIDOR, "--task", "a_then_b", "--out", str(blocker / "sub"), *FAST]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: skillweave verify: ") and "Traceback" not in err
    assert str(blocker) in err


def test_error_text_names_the_causes_and_the_missing_extra() -> None:
    try:
        try:
            raise KeyError("inner")
        except KeyError as inner:
            raise ValueError("outer") from inner
    except ValueError as e:
        text = error_text("check", e)
    assert text.splitlines() == [
        "error: skillweave check: ValueError: outer",
        "  caused by: KeyError: 'inner'",
    ]
    missing = ModuleNotFoundError("No module named 'matplotlib'", name="matplotlib.pyplot")
    assert "pip install 'skillweave[plots]'" in error_text("demo", missing)
