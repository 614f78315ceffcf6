"""The skill manifest of a directory of shipped skills (``skills.toml``).

Owns reading and writing the small TOML file that registers the skills of one scenario: a header
(scenario name and hash, the training command) and a ``[skills.NAME]`` table per skill with the
same two fields as a scenario's ``[skills]`` table (``path`` relative to the manifest, ``goal``),
so that the tables can be pasted into a scenario file unchanged (the built-in scenarios have no
directory to resolve relative paths against, hence the separate manifest).

A training run *merges* its skills into an existing manifest (:func:`merge_manifest`: the union of
both, a retrained skill replacing its old entry; a manifest of another scenario is an error), and
every write goes to a temporary file renamed over the old one, so that a reader never sees half a
manifest.
"""

from __future__ import annotations

import json
import os
import sys
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from skillweave._core import Scenario

from skillweave.outputs import write_atomic

if sys.version_info >= (3, 11):
    import tomllib
else:  # Python 3.10
    import tomli as tomllib

MANIFEST_NAME = "skills.toml"
"""File name of the manifest inside a skills directory."""


class ManifestError(ValueError):
    """A skills folder without a readable manifest, or one that does not fit (names the file)."""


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
    scenario_source: str = ""
    """The scenario's TOML file (absolute) when it was loaded from one, else ``""``: information
    only, never opened (the document may come from another machine); the scenario is
    :attr:`scenario_toml` (:func:`manifest_scenario`)."""
    scenario_toml: str = ""
    """The scenario's canonical TOML (``Scenario.to_toml``), so that a folder refused for another
    scenario can say what differs (``Scenario.difference``) without opening any path."""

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
    scenario_source: str = "",
    scenario_toml: str = "",
) -> Path:
    """Writes ``directory/skills.toml``; ``skills`` maps a name to ``(goal, file name)``, the file
    given relative to ``directory``; ``scenario_source``: the scenario's TOML file, if any (for
    people; never opened); ``scenario_toml``: its canonical TOML."""
    lines = [
        "# Skills trained by skillweave's own training command (agents/train.py), one per target.",
        "# The [skills.*] tables use the scenario schema (path relative to this file, goal).",
        f"scenario = {_toml_str(scenario)}",
        f"scenario_hash = {_toml_str(scenario_hash)}",
        *([f"scenario_source = {_toml_str(scenario_source)}"] if scenario_source else []),
        *([f"scenario_toml = {_toml_str(scenario_toml)}"] if scenario_toml else []),
        f"command = {_toml_str(command)}",
        "",
    ]
    for name in sorted(skills):
        goal, file = skills[name]
        lines += [f"[skills.{name}]", f"path = {_toml_str(file)}", f"goal = {_toml_str(goal)}", ""]
    out = Path(directory) / MANIFEST_NAME
    out.parent.mkdir(parents=True, exist_ok=True)
    write_atomic(out, "\n".join(lines))
    return out


def merge_manifest(
    directory: str | os.PathLike[str],
    *,
    scenario: str,
    scenario_hash: str,
    command: str,
    skills: Mapping[str, tuple[str, str]],
    scenario_source: str = "",
    scenario_toml: str = "",
) -> Path:
    """:func:`write_manifest` of the union of ``skills`` and the skills already registered in
    ``directory`` (a name in both takes the new entry; ``command`` becomes the header's).
    :class:`ManifestError` when the existing manifest is unreadable or of another scenario."""
    old: dict[str, tuple[str, str]] = {}
    old_source = old_toml = ""
    path = Path(directory) / MANIFEST_NAME
    if path.exists():
        m = read_manifest(path)
        if m.scenario_hash != scenario_hash:
            raise ManifestError(
                f"{path}: its skills were trained for scenario {m.scenario!r} (hash "
                f"{m.scenario_hash[:12]}…), not for {scenario!r} (hash {scenario_hash[:12]}…); "
                "train into another folder"
            )
        old = {n: (e.goal, os.path.relpath(e.path, path.parent)) for n, e in m.skills.items()}
        old_source, old_toml = m.scenario_source, m.scenario_toml
    merged = {**old, **dict(skills)}
    return write_manifest(
        directory,
        scenario=scenario,
        scenario_hash=scenario_hash,
        command=command,
        skills=merged,
        scenario_source=scenario_source or old_source,
        scenario_toml=scenario_toml or old_toml,
    )


def manifest_scenario(manifest: Manifest, where: str | os.PathLike[str]) -> Scenario:
    """The scenario ``manifest``'s skills were trained for, from what it carries and never from
    a path it records: its ``scenario_toml`` (which must have the recorded ``scenario_hash``),
    else its built-in ``scenario`` name. Otherwise a :class:`ManifestError` naming ``where``
    (the manifest's file) and the field."""
    from skillweave._core import Scenario, SkillweaveError

    if manifest.scenario_toml:
        try:
            sc = Scenario.from_toml(manifest.scenario_toml, f"<{where} scenario_toml>")
        except SkillweaveError as e:
            raise ManifestError(f"{where}: field scenario_toml: {e}") from None
        if sc.hash != manifest.scenario_hash:
            raise ManifestError(
                f"{where}: field scenario_toml has hash {sc.hash[:12]}…, not the recorded "
                f"scenario_hash {manifest.scenario_hash[:12]}…"
            )
        return sc
    if manifest.scenario in Scenario.builtin_names():
        return Scenario.builtin(manifest.scenario)
    raise ManifestError(
        f"{where}: no field scenario_toml and scenario {manifest.scenario!r} is not built in: "
        "give the scenario (--scenario FILE)"
    )


def read_manifest(path: str | os.PathLike[str]) -> Manifest:
    """Reads a manifest (a ``skills.toml`` file or the directory holding it); skill paths are
    resolved against the manifest's directory. A missing file or field raises
    :class:`ManifestError`."""
    p = Path(path)
    if p.is_dir():
        p = p / MANIFEST_NAME
    if not p.is_file():
        raise ManifestError(f"{p}: no such file: not a skills folder (train one: skillweave train)")
    try:
        doc = tomllib.loads(p.read_text())
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as e:
        raise ManifestError(f"{p}: not valid TOML: {e}") from None
    try:
        skills = {
            name: SkillEntry(name, str(t["goal"]), (p.parent / str(t["path"])).resolve())
            for name, t in doc.get("skills", {}).items()
        }
        return Manifest(
            str(doc["scenario"]),
            str(doc["scenario_hash"]),
            str(doc.get("command", "")),
            skills,
            str(doc.get("scenario_source", "")),
            str(doc.get("scenario_toml", "")),
        )
    except (KeyError, TypeError, AttributeError) as e:
        raise ManifestError(f"{p}: missing or malformed field {e.args[0]!r}") from None
