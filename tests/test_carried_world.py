"""Certificates that carry their world (issue 16, items 3 and 4): a certificate made for a
scenario of one's own (a 4 m x 4 m lab, a constant-drive skill in a skills folder outside the
repository) checks, validates and runs from another folder after the scenario file is moved,
with no `--scenario` or `--skills`; an edited region is named (a `--scenario` override, the
embedded text, skills trained for another layout); old version-2 documents still read; and bad
input (a scenario that is not TOML, a folder without `skills.toml`, no skills anywhere) is a
typed error, exit 2, with nothing written. The go-to-point stand-ins only come when asked for."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import numpy as np
import pytest

from agents.composite import CompositePolicy
from agents.export import write_skill
from skillweave import Certificate, CertificateError, check, validate, verify
from skillweave._core import Scenario
from skillweave.cli import main
from skillweave.skills import SkillsNotFound
from skillweave.verification import Document

LAB = """
name = "lab"
[workspace]
xmin = 0.0
xmax = 4.0
ymin = 0.0
ymax = 4.0
[robot]
u1_max = 0.22
u2_max = 0.15
tau = 1.0
noise_bound = 0.002
radius = 0.1
[[regions]]
name = "dock"
kind = "target"
rect = [2.6, 3.2, 0.7, 1.3]
[[regions]]
name = "table"
kind = "obstacle"
rect = [1.5, 2.2, 2.5, 3.2]
[initial_sets.door]
lower = [0.9, 0.98, -0.005]
upper = [0.94, 1.02, 0.005]
[tasks.dock]
formula = "F dock & (!table U dock)"
init = "door"
"""
TABLE = "rect = [1.5, 2.2, 2.5, 3.2]"
MOVED = "rect = [1.55, 2.25, 2.5, 3.2]"
CHANGED = (
    "region `table` (regions[1]): `rect` changed from [1.5, 2.2, 2.5, 3.2] "
    "to [1.55, 2.25, 2.5, 3.2]"
)
FAST = {"samples": 1500, "eps": 0.03, "horizon": 30, "progress": False}


def skills_folder(sc: Scenario, where: Path, toml: bool = True) -> Path:
    """A skills folder for `sc`: one skill that always drives straight ahead at half speed
    (zero weights, the action as bias) and, with `toml`, its `skills.toml`."""
    meta = {
        "format_version": 1,
        "activation": "relu",
        "layer_sizes": [6, 1, 2],
        "observation": {
            "id": "goal_relative_v1",
            "dim": 6,
            "params": dict(zip(("goal_x", "goal_y"), sc.region("dock").centroid, strict=True)),
        },
        "action": {"kind": "clip", "low": [-1.0, -1.0], "high": [1.0, 1.0]},
        "goal": "dock",
        "scenario_hash": sc.hash,
        "training": {"algorithm": "none", "steps": 0, "seed": 0},
    }
    w = [np.zeros((1, 6)), np.zeros((2, 1))]
    write_skill(where / "dock.safetensors", w, [np.zeros(1), np.array([0.5, 0.0])], meta)
    if toml:
        (where / "skills.toml").write_text(
            f'scenario = "{sc.name}"\nscenario_hash = "{sc.hash}"\ncommand = "by hand"\n'
            '[skills.reach_dock]\npath = "dock.safetensors"\ngoal = "dock"\n'
        )
    return where


@pytest.fixture()
def made(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> tuple[Path, Path, Path]:
    """(certificate, scenario file, skills folder), made in `tmp_path/make`."""
    make = tmp_path / "make"
    make.mkdir()
    monkeypatch.chdir(make)
    (make / "lab.toml").write_text(LAB)
    sc = Scenario.load("lab.toml")
    skills = skills_folder(sc, tmp_path / "skills")
    doc = verify("lab.toml", "dock", skills="../skills", **FAST)
    assert isinstance(doc, Certificate), doc.summary()
    assert doc.to_dict()["skills_folder"] == str(skills.resolve())
    return doc.save(make / "cert" / "certificate.json"), make / "lab.toml", skills


def test_a_certificate_checks_validates_and_runs_from_another_folder(
    made: tuple[Path, Path, Path], tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys
) -> None:
    cert, lab, _ = made
    moved = tmp_path / "elsewhere" / "lab-v1.toml"
    moved.parent.mkdir()
    lab.rename(moved)
    other = tmp_path / "other"
    other.mkdir()
    monkeypatch.chdir(other)
    assert main(["check", str(cert)]) == 0, capsys.readouterr()
    assert main(["validate", str(cert), "--rollouts", "300"]) == 0, capsys.readouterr()
    assert main(["check", str(cert), "--scenario", str(moved)]) == 0  # the same world
    policy = CompositePolicy.from_certificate(cert)
    assert policy.total_horizon == sum(Document.load(cert).horizons)
    # The region edited: an override names what changed, and nothing is run with it.
    moved.write_text(moved.read_text().replace(TABLE, MOVED))
    capsys.readouterr()
    assert main(["check", str(cert), "--scenario", str(moved)]) == 1
    out = capsys.readouterr().out
    assert "field: scenario.hash" in out and CHANGED in out, out
    assert main(["validate", str(cert), "--scenario", str(moved), "--rollouts", "10"]) == 2
    err = capsys.readouterr().err
    assert "scenario.hash" in err and CHANGED in err, err
    with pytest.raises(CertificateError, match="scenario.hash"):
        CompositePolicy.from_certificate(cert, scenario=moved)
    # The region edited inside the document: refused, the field named with what changed.
    data = json.loads(cert.read_text())
    data["scenario"]["toml"] = data["scenario"]["toml"].replace(TABLE, MOVED)
    assert data["scenario"]["toml"] != json.loads(cert.read_text())["scenario"]["toml"]
    forged = tmp_path / "forged.json"
    forged.write_text(json.dumps(data))
    assert main(["check", str(forged)]) == 1
    assert "field: scenario.toml" in capsys.readouterr().out
    r = check(forged, scenario=Scenario.from_toml(LAB))
    assert not r.checks and r.field == "scenario.toml" and CHANGED.split(": ")[0] in r.found
    with pytest.raises(CertificateError, match="scenario.toml"):
        validate(forged, rollouts=10)


def test_skills_for_another_layout_and_a_moved_skills_folder_are_named(
    made: tuple[Path, Path, Path], tmp_path: Path, capsys
) -> None:
    cert, lab, skills = made
    edited = tmp_path / "edited.toml"
    edited.write_text(LAB.replace(TABLE, MOVED))
    # Skills trained for another layout: the folder and the scenarios named; what changed too
    # when the manifest carries its scenario.
    with pytest.raises(SkillsNotFound, match="trained for scenario 'lab'"):
        verify(edited, "dock", skills=skills, **FAST)
    manifest = skills / "skills.toml"
    text = manifest.read_text()
    manifest.write_text(f"scenario_toml = '''{LAB}'''\n{text}")
    with pytest.raises(SkillsNotFound, match=r"rect` changed from \[1.5, 2.2"):
        verify(edited, "dock", skills=skills, **FAST)
    manifest.write_text(text)
    # The recorded folder is a default: moved, it is named; --skills overrides it.
    away = skills.rename(tmp_path / "skills-moved")
    with pytest.raises(SkillsNotFound, match="certificate field skills_folder"):
        check(cert)
    assert main(["check", str(cert)]) == 2
    assert "skills_folder" in capsys.readouterr().err
    assert main(["check", str(cert), "--skills", str(away)]) == 0
    assert main(["validate", str(cert), "--skills", str(away), "--rollouts", "50"]) == 0


def test_bad_input_is_a_typed_error_and_writes_nothing(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys
) -> None:
    monkeypatch.chdir(tmp_path)
    (tmp_path / "lab.toml").write_text(LAB)
    sc = Scenario.load("lab.toml")
    (tmp_path / "broken.toml").write_text(LAB.replace("[workspace]", "[workspace"))
    bare = tmp_path / "bare"
    bare.mkdir()
    skills_folder(sc, bare, toml=False)
    base = ["verify", "--task", "dock", "--samples", "500", "--quiet", "--rollouts", "0"]
    cases = [
        (["--scenario", "broken.toml", "--skills", "goto"], "broken.toml"),
        (["--scenario", "lab.toml", "--skills", str(bare)], f"{bare}: not a skills folder"),
        (["--scenario", "lab.toml"], "no skills for scenario 'lab': looked in"),
        (["--scenario", "lab.toml", "--skills", "nowhere"], "nowhere: no such folder"),
    ]
    for i, (args, needle) in enumerate(cases):
        out = tmp_path / f"out{i}"
        assert main([*base, *args, "--out", str(out)]) == 2, args
        err = capsys.readouterr().err
        assert needle in err, (needle, err)
        assert not out.exists(), f"{args}: wrote {out}"
    # No silent stand-in: the go-to-point laws only when asked for, by name.
    out = tmp_path / "goto"
    assert main([*base, "--scenario", "lab.toml", "--skills", "goto", "--out", str(out)]) in (0, 1)
    doc = Document.load(next(out.glob("*.json")))
    assert [s["name"] for s in doc.to_dict()["skills"]] == ["go_to_dock"]
    assert doc.to_dict()["skills_folder"] is None


def test_version_2_documents_still_read(made: tuple[Path, Path, Path], tmp_path: Path, capsys):
    cert, lab, skills = made
    old = json.loads(cert.read_text())
    old["version"] = 2
    del old["scenario"]["toml"], old["skills_folder"]
    path = tmp_path / "v2.json"
    path.write_text(json.dumps(old))
    # A name that is not built in is never opened as a path (not even with `lab` beside it).
    (tmp_path / "lab").write_text(LAB)
    assert main(["check", str(path)]) == 2
    assert "scenario.name" in capsys.readouterr().err
    with pytest.raises(CertificateError, match="scenario.name: found lab"):
        validate(path, rollouts=10, skills=skills)
    # With its scenario given it checks and validates as before.
    assert check(path, scenario=lab, skills=skills).checks
    assert validate(path, rollouts=50, scenario=lab, skills=skills)["ok"]
    # A paper certificate of version 2 reads with its built-in scenario and shipped skills.
    paper = verify("paper", "sec5", samples=1500, progress=False)
    assert isinstance(paper, Certificate)
    v2 = copy.deepcopy(paper.to_dict())
    v2["version"] = 2
    del v2["scenario"]["toml"], v2["skills_folder"]
    assert check(v2).checks


def test_skills_of_a_scenario_table_are_found_again_from_the_certificate(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # `--scenario lab.toml` alone: its [skills.*] table names the files `skillweave train` wrote;
    # the certificate records their folder, and the table's names, so it needs no file.
    (tmp_path / "lab.toml").write_text(LAB)
    skills = skills_folder(Scenario.load(tmp_path / "lab.toml"), tmp_path / "skills")
    table = '\n[skills.reach_dock]\npath = "skills/dock.safetensors"\ngoal = "dock"\n'
    (tmp_path / "lab.toml").write_text(LAB + table)
    doc = verify(tmp_path / "lab.toml", "dock", **FAST)
    assert isinstance(doc, Certificate), doc.summary()
    assert [s.name for s in doc.skills] == ["reach_dock"]
    assert doc.skills_folder == str(skills.resolve())
    assert "safetensors" not in (doc.scenario.toml or ""), "no path is carried"
    cert = doc.save(tmp_path / "cert.json")
    (tmp_path / "lab.toml").unlink()
    monkeypatch.chdir(skills)
    assert check(cert).checks
    assert validate(cert, rollouts=100)["ok"]
    # Skills of a table trained for another layout: what changed is named (the skills.toml
    # beside them carries the scenario they were trained for).
    manifest = skills / "skills.toml"
    manifest.write_text(f"scenario_toml = '''{LAB}'''\n{manifest.read_text()}")
    (tmp_path / "edited.toml").write_text(LAB.replace(TABLE, MOVED) + table)
    with pytest.raises(SkillsNotFound, match=r"\[skills.reach_dock\].*rect` changed from"):
        verify(tmp_path / "edited.toml", "dock", **FAST)
