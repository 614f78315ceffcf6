"""The skill manifest of a directory of shipped skills (``skills.toml``).

Owns reading and writing the small TOML file that registers the skills of one scenario: a header
(scenario name and hash, the training command) and a ``[skills.NAME]`` table per skill with the
same two fields as a scenario's ``[skills]`` table (``path`` relative to the manifest, ``goal``),
so that the tables can be pasted into a scenario file unchanged (the built-in scenarios have no
directory to resolve relative paths against, hence the separate manifest).
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib  # type: ignore[no-redef]

MANIFEST_NAME = "skills.toml"
"""File name of the manifest inside a skills directory."""


@dataclass(frozen=True)
class SkillEntry:
    """One registered skill: its name, goal region and file (absolute once loaded)."""

    name: str
    goal: str
    path: Path


@dataclass(frozen=True)
class Manifest:
    """The registered skills of one scenario."""

    scenario: str
    scenario_hash: str
    command: str
    skills: dict[str, SkillEntry]

    def by_goal(self, goal: str) -> SkillEntry:
        """The skill that reaches ``goal`` (``KeyError`` naming the known goals otherwise)."""
        for entry in self.skills.values():
            if entry.goal == goal:
                return entry
        known = sorted(e.goal for e in self.skills.values())
        raise KeyError(f"no skill reaches {goal!r}; goals with a skill: {known}")


def _toml_str(value: str) -> str:
    """A TOML basic string (JSON string escapes are valid TOML escapes for these characters)."""
    return json.dumps(value, ensure_ascii=True)


def write_manifest(
    directory: str | os.PathLike[str],
    *,
    scenario: str,
    scenario_hash: str,
    command: str,
    skills: Mapping[str, tuple[str, str]],
) -> Path:
    """Writes ``directory/skills.toml``; ``skills`` maps a name to ``(goal, file name)``, the file
    given relative to ``directory``."""
    lines = [
        "# Skills trained by skillweave's own training command (agents/train.py), one per target.",
        "# The [skills.*] tables use the scenario schema (path relative to this file, goal).",
        f"scenario = {_toml_str(scenario)}",
        f"scenario_hash = {_toml_str(scenario_hash)}",
        f"command = {_toml_str(command)}",
        "",
    ]
    for name in sorted(skills):
        goal, file = skills[name]
        lines += [f"[skills.{name}]", f"path = {_toml_str(file)}", f"goal = {_toml_str(goal)}", ""]
    out = Path(directory) / MANIFEST_NAME
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text("\n".join(lines))
    return out


def read_manifest(path: str | os.PathLike[str]) -> Manifest:
    """Reads a manifest (a ``skills.toml`` file or the directory holding it); skill paths are
    resolved against the manifest's directory. Missing fields raise ``ValueError``."""
    p = Path(path)
    if p.is_dir():
        p = p / MANIFEST_NAME
    doc = tomllib.loads(p.read_text())
    try:
        skills = {
            name: SkillEntry(name, str(t["goal"]), (p.parent / str(t["path"])).resolve())
            for name, t in doc.get("skills", {}).items()
        }
        return Manifest(
            str(doc["scenario"]), str(doc["scenario_hash"]), str(doc.get("command", "")), skills
        )
    except KeyError as e:
        raise ValueError(f"{p}: missing field {e.args[0]!r}") from None
