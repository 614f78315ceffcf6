"""The ``skillweave`` console script: verify (exit 0 iff verified, files written), check, validate,
dfa, and a diagnosis for an impossible task."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from skillweave.cli import main

ROOT = Path(__file__).resolve().parents[1]
CORRIDOR = str(ROOT / "rust_core" / "scenarios" / "corridor.toml")
FAST = ["--samples", "3000", "--eps", "0.01", "--horizon", "30", "--skills", "goto", "--quiet"]


def test_verify_check_validate(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "run"
    rc = main(
        [
            "verify",
            "--scenario",
            CORRIDOR,
            "--task",
            "a_then_b",
            "--search",
            "complete",
            "--out",
            str(out),
            "--rollouts",
            "5",
            *FAST,
        ]
    )
    assert rc == 0
    cert = out / "certificate.json"
    assert cert.is_file() and (out / "report.md").is_file() and (out / "leg0.png").is_file()
    assert (out / "dfa.svg").is_file() or (out / "dfa.dot").is_file()
    assert main(["check", str(cert), "--scenario", CORRIDOR, "--skills", "goto"]) == 0
    assert (
        main(["check", str(cert), "--scenario", CORRIDOR, "--skills", "goto", "--seed", "0"]) == 0
    )
    assert (
        main(
            ["validate", str(cert), "--scenario", CORRIDOR, "--skills", "goto", "--rollouts", "500"]
        )
        == 0
    )
    data = json.loads(cert.read_text())
    data["strategy"][-1]["horizon"] += 2
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(data))
    # Does not check: exit 1, the field named with both values.
    args = ["--scenario", CORRIDOR, "--skills", "goto"]
    assert main(["check", str(bad), *args]) == 1
    out_text = capsys.readouterr().out
    assert f"field: strategy[{len(data['strategy']) - 1}].horizon" in out_text, out_text
    assert "does not check" in out_text
    # Unreadable: truncated, not JSON, another version, a field of the wrong type: exit 2, the
    # field named.
    text = cert.read_text()
    good = json.loads(text)
    cases = {
        "truncated": (text[: len(text) // 2], "not JSON"),
        "binary": ("\x00\x01garbage", "not JSON"),
        "version": (json.dumps({**good, "version": 1}), "field version"),
        "schema": (
            json.dumps({**good, "parameters": {**good["parameters"], "samples": "many"}}),
            "field parameters.samples",
        ),
        "missing": (
            json.dumps({k: v for k, v in good.items() if k != "bound"}),
            "bound",
        ),
    }
    for name, (body, needle) in cases.items():
        f = tmp_path / f"{name}.json"
        f.write_text(body)
        assert main(["check", str(f), *args]) == 2, name
        err = capsys.readouterr().err
        assert "CertificateFormatError" in err and needle in err, (name, err)
    assert main(["check", str(tmp_path / "absent.json"), *args]) == 2
    capsys.readouterr()
    # Unknown noise values are refused naming the allowed ones.
    with pytest.raises(SystemExit) as e:
        main(["validate", str(cert), *args, "--noise", "bogus"])
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert "bogus" in err and "adversarial" in err and "switching" in err
    # The search's own tube: its legs re-run from the recorded search seeds; an unknown tube is
    # refused naming the allowed ones.
    assert main(["validate", str(cert), *args, "--rollouts", "200", "--tube", "search"]) == 0
    assert "search tube" in capsys.readouterr().out
    rc = main(
        ["validate", str(cert), *args, "--rollouts", "200", "--tube", "search", "--format", "json"]
    )
    captured = capsys.readouterr()
    assert rc == 0 and json.loads(captured.out)["tube"] == "search", captured.out
    assert "search tube" in captured.err
    with pytest.raises(SystemExit) as e:
        main(["validate", str(cert), *args, "--tube", "audit"])
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert "audit" in err and "certified" in err and "search" in err
    # A recorded search seed that is not the search's: the field is named, exit 2.
    forged = json.loads(text)
    k = next(i for i, leg in enumerate(forged["strategy"]) if leg["search_seed"] is not None)
    forged["strategy"][k]["search_seed"] ^= 1
    forged["strategy"][k]["search_horizon"] = 1
    f = tmp_path / "forged_seed.json"
    f.write_text(json.dumps(forged))
    assert main(["validate", str(f), *args, "--rollouts", "10", "--tube", "search"]) == 2
    err = capsys.readouterr().err
    assert f"strategy[{k}].search_" in err, err


def test_impossible_task_exits_nonzero_with_a_diagnosis(tmp_path: Path) -> None:
    out = tmp_path / "d"
    rc = main(["verify", "--scenario", CORRIDOR, "--task", "unreachable", "--out", str(out), *FAST])
    assert rc == 1
    d = json.loads((out / "diagnosis.json").read_text())
    # With the stand-ins every target has a skill; its leg fails (it leaves the workspace).
    assert not d["verified"] and d["attempts"]
    assert all(a["verdict"]["kind"] != "verified" for a in d["attempts"])


def test_dfa_and_console_script(tmp_path: Path) -> None:
    f = tmp_path / "f.dot"
    assert main(["dfa", "F a & (!b U a)", "--out", str(f)]) == 0
    assert "digraph" in f.read_text()
    exe = shutil.which("skillweave") or str(Path(sys.executable).parent / "skillweave")
    r = subprocess.run(
        [exe, "dfa", "F a", "--out", str(tmp_path / "g.dot")],
        capture_output=True,
        text=True,
        check=False,
    )
    assert r.returncode == 0, r.stderr


def test_bad_parameters_exit_2_naming_the_parameter(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    base = ["verify", "--scenario", CORRIDOR, "--task", "a_then_b", "--skills", "goto", "--quiet"]
    for flag, value, name in (
        ("--samples", "0", "num_samples"),
        ("--eps", "0", "epsilon"),
        ("--horizon", "0", "horizon"),
    ):
        out = tmp_path / flag.strip("-")
        assert main([*base, flag, value, "--out", str(out)]) == 2, flag
        err = capsys.readouterr().err
        assert name in err and value in err, err
        assert not out.exists(), "nothing written for rejected parameters"
    cert = tmp_path / "ok"
    assert main([*base, "--samples", "3000", "--eps", "0.01", "--out", str(cert)]) == 0
    capsys.readouterr()
    assert (
        main(
            [
                "validate",
                str(cert / "certificate.json"),
                "--scenario",
                CORRIDOR,
                "--skills",
                "goto",
                "--rollouts",
                "0",
            ]
        )
        == 2
    )
    assert "rollouts = 0" in capsys.readouterr().err
    negative = ["--scenario", CORRIDOR, "--skills", "goto", "--rollouts", "-3"]
    assert main(["validate", str(cert / "certificate.json"), *negative]) == 2
    assert "rollouts = -3" in capsys.readouterr().err
