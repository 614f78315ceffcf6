"""``skillweave train`` and ``skillweave evaluate-skills`` on a scenario of one's own (tiny step
budgets), run from a folder outside the repository: the recipe is the shipped skills' config,
every target is trained by default, a second run with other goals merges into ``skills.toml``,
the table is the folder's, and every bad input is exit 2 with nothing written."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

import skillweave
from agents.manifest import read_manifest
from agents.recipe import RECIPE_STEPS, goal_margins, recipe_config
from agents.train import with_clearance_margin
from skillweave._core import Scenario
from skillweave.cli import _parser, main
from skillweave.train_cli import train_config

REPO = Path(__file__).resolve().parents[1]
LAB = (REPO / "examples" / "lab.toml").read_text()
TINY = ["--timesteps", "300", "--n-envs", "8", "--episodes", "20", "--horizon", "60"]


@pytest.fixture()
def lab(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """``lab.toml`` in a fresh folder outside the repository, the working directory."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "lab.toml").write_text(LAB)
    return tmp_path


def test_the_defaults_are_the_shipped_skills_recipe() -> None:
    paper = Scenario.builtin("paper")
    a = _parser().parse_args(["train", "--out", "x"])
    assert a.scenario == "paper" and a.goals is None and a.timesteps == RECIPE_STEPS
    config = train_config(a)
    assert config == recipe_config()
    margins = goal_margins(paper)
    assert margins == {"l1": 0.05}
    for entry in read_manifest(REPO / "agents" / "skills" / "paper").skills.values():
        meta = skillweave.load_skill(entry.path, paper.hash).metadata["training"]
        goal_config = config
        if entry.goal in margins:
            goal_config = with_clearance_margin(config, margins[entry.goal])
        summary = goal_config.summary()
        # Every recorded option is the recipe's; the options added since (provable skills) are off.
        assert {k: summary[k] for k in meta["config"]} == meta["config"], entry.goal
        assert {k for k in summary if k not in meta["config"]} <= {
            "provable",
            "provable_weight",
            "provable_batches",
            "provable_box",
            "provable_teacher",
            "provable_law_weight",
            "provable_fallback",
            "provable_tubes",
            "provable_init_from_fallback",
            "provable_learning_rate",
            "provable_route_deepz",
            "provable_dagger",
            "provable_tube_radii",
            "provable_clip_aware",
            "provable_goal_band",
            "provable_tube_obstacles",
        }
        assert summary["provable"] is False
    # A scenario with the same name but other content gets no per-goal band.
    moved = Scenario.from_toml(
        paper.to_toml().replace("[2.2, 3.0, 1.4, 2.2]", "[2.25, 3.0, 1.4, 2.2]")
    )
    assert moved.hash != paper.hash and goal_margins(moved) == {}


def _rows(table: str) -> dict[str, list[str]]:
    rows = [line.split("|")[1:-1] for line in table.splitlines() if line.startswith("| reach_")]
    return {cells[0].strip(): [c.strip() for c in cells] for cells in rows}


def test_train_twice_merges_and_the_table_is_the_folders(
    lab: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert (
        main(["train", "--scenario", "lab.toml", "--out", "skills", "--goals", "desk", *TINY]) == 0
    )
    first = capsys.readouterr()
    assert "reach_desk warm-up 1/2" in first.err and "reach_desk main 2/2" in first.err
    assert "add to it" not in first.out  # lab.toml's [skills.*] tables already list skills/
    assert (
        main(["train", "--scenario", "lab.toml", "--out", "skills", "--goals", "dock", *TINY]) == 0
    )
    m = read_manifest(lab / "skills")
    assert sorted(m.skills) == ["reach_desk", "reach_dock"]
    assert m.scenario_source == str(lab / "lab.toml") and "--goals dock" in m.command
    for e in m.skills.values():
        assert e.path.is_file() and skillweave.load_skill(e.path).goal == e.goal
    table = (lab / "skills" / "table1.md").read_text()
    rows = _rows(table)
    assert sorted(rows) == ["reach_desk", "reach_dock"] and "scenario `lab`" in table
    for cells in rows.values():
        assert cells[3] == "20" and 0.0 <= float(cells[4].rstrip("%")) <= 100.0
    # evaluate-skills gives the same table (same seeds), from the manifest's scenario file.
    capsys.readouterr()
    assert (
        main(["evaluate-skills", "--skills", "skills", "--episodes", "20", "--horizon", "60"]) == 0
    )
    assert capsys.readouterr().out == table
    # Another seed: other test starts, same skills.
    args = ["evaluate-skills", "--skills", "skills", "--scenario", "lab.toml", "--seed", "5"]
    assert main([*args, "--episodes", "20", "--horizon", "60", "--out", "t.md"]) == 0
    assert sorted(_rows((lab / "t.md").read_text())) == ["reach_desk", "reach_dock"]
    # The table moved by 5 cm in lab.toml itself. skills.toml's recorded scenario_source is
    # never opened: without --scenario the table is still the trained layout's ...
    (lab / "lab.toml").write_text(
        LAB.replace("rect = [1.6, 2.4, 1.6, 2.4]", "rect = [1.65, 2.45, 1.6, 2.4]")
    )
    capsys.readouterr()
    again = ["evaluate-skills", "--skills", "skills", "--episodes", "20", "--horizon", "60"]
    assert main(again) == 0
    assert capsys.readouterr().out == table
    # ... and given the edited file, the skills no longer fit and the error says what changed
    # (from the scenario recorded in skills.toml).
    assert main(["evaluate-skills", "--skills", "skills", "--scenario", "lab.toml"]) == 2
    err = capsys.readouterr().err
    assert "region `table` (regions[3]): `rect` changed from [1.6, 2.4, 1.6, 2.4] to [1.65" in err


def test_a_recorded_scenario_path_is_never_opened(
    lab: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A skills.toml without scenario_toml whose scenario_source names a file of the right
    scenario (and hash) is still refused, naming the missing field: the path is not opened."""
    from skillweave.paper.table1 import main as table1

    manifest = lab / "skills" / "skills.toml"
    manifest.parent.mkdir()
    sc = Scenario.from_toml(LAB)
    header = f'scenario = "lab"\nscenario_hash = "{sc.hash}"\ncommand = ""\n'
    manifest.write_text(header + f'scenario_source = "{lab / "lab.toml"}"\n')
    assert Scenario.load(lab / "lab.toml").hash == sc.hash
    assert main(["evaluate-skills", "--skills", "skills"]) == 2
    err = capsys.readouterr().err
    assert "skills/skills.toml: no field scenario_toml and scenario 'lab' is not built in" in err
    assert table1(["--skills", "skills", "--no-legs"]) == 2
    assert "no field scenario_toml" in capsys.readouterr().err
    # A scenario_toml of another hash than the recorded one is named too.
    moved = LAB.replace("rect = [1.6, 2.4, 1.6, 2.4]", "rect = [1.65, 2.45, 1.6, 2.4]")
    manifest.write_text(f"scenario_toml = {json.dumps(moved)}\n{manifest.read_text()}")
    assert table1(["--skills", "skills", "--no-legs"]) == 2
    assert "field scenario_toml has hash" in capsys.readouterr().err


def test_the_default_trains_every_target(lab: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["train", "--scenario", "lab.toml", "--out", "all", "--no-progress", *TINY]) == 0
    # lab.toml's tables point at skills/, not all/: the tables to add are printed
    out = capsys.readouterr().out
    assert '[skills.reach_sink]\npath = "all/sink.safetensors"\ngoal = "sink"' in out
    m = read_manifest(lab / "all")
    assert sorted(e.goal for e in m.skills.values()) == ["desk", "dock", "sink"]
    assert sorted(_rows((lab / "all" / "table1.md").read_text())) == [
        "reach_desk",
        "reach_dock",
        "reach_sink",
    ]


def _listing(root: Path) -> list[str]:
    return sorted(str(p.relative_to(root)) for p in root.rglob("*"))


@pytest.mark.parametrize(
    ("case", "message"),
    [
        ("scenario not TOML", "bad.toml:2:"),
        ("goal not a target", "'table' is not a target region of scenario 'lab'; its targets: "),
        ("out is a file", "--out taken: is a file"),
        ("skills folder without skills.toml", "empty/skills.toml: no such file"),
        ("skills of another scenario", "trained for scenario 'lab'"),
    ],
)
def test_bad_input_is_exit_2_and_writes_nothing(
    lab: Path, capsys: pytest.CaptureFixture[str], case: str, message: str
) -> None:
    (lab / "bad.toml").write_text('name = "bad"\n[workspace\nxmin = 0\n')
    (lab / "taken").write_text("a file\n")
    (lab / "empty").mkdir()
    (lab / "old").mkdir()
    (lab / "old" / "skills.toml").write_text(
        'scenario = "lab"\nscenario_hash = "0000"\ncommand = ""\n'
    )
    argv = {
        "scenario not TOML": ["train", "--scenario", "bad.toml", "--out", "new"],
        "goal not a target": [
            "train",
            "--scenario",
            "lab.toml",
            "--out",
            "new",
            "--goals",
            "table",
        ],
        "out is a file": ["train", "--scenario", "lab.toml", "--out", "taken"],
        "skills folder without skills.toml": [
            "evaluate-skills",
            "--skills",
            "empty",
            "--out",
            "t.md",
        ],
        "skills of another scenario": ["train", "--scenario", "lab.toml", "--out", "old"],
    }[case]
    before = {p: p.stat().st_mtime_ns for p in lab.rglob("*")}
    listing = _listing(lab)
    assert main([*argv, *(TINY if argv[0] == "train" else TINY[4:])]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: skillweave {argv[0]}: ") and message in err, err
    assert _listing(lab) == listing
    assert {p: p.stat().st_mtime_ns for p in lab.rglob("*")} == before
    if case == "goal not a target":
        assert "desk, dock, sink" in err
