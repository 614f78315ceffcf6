"""Where the composer's skills come from, with no silent stand-ins (issue 16).

A *skills folder* is what ``skillweave train --out DIR`` writes: ``skills.toml`` (the manifest of
:mod:`agents.manifest`: the scenario's name and hash, one ``[skills.NAME]`` table per skill) and
the ``.safetensors`` files it lists; each skill is named by its file's stem (``l1`` for
``l1.safetensors``), as the certificates record them. :func:`skills_for` resolves what a caller
asked for, in this order:

1. skills given: a list of :class:`ComposeSkill`, a skills folder, or ``"goto"`` (hand-written
   go-to-point laws toward each target region, only when asked for by that name);
2. the scenario's own ``[skills.*]`` table;
3. the shipped skills of a scenario of that name, ``agents/skills/<name>/`` (:data:`SKILLS_ROOT`).

Nothing found is a :class:`SkillsNotFound` naming every place looked in. A folder without
``skills.toml``, or whose skills were trained for another scenario, is one too, naming the folder
(and, where the training scenario is known, what differs from the one given:
:meth:`Scenario.difference`). The :class:`SkillSet` keeps the folder the skills came from, which
the certificate records (``skills_folder``) as the default place to find them again (for a
``[skills.*]`` table: the folder holding its files, when that folder's ``skills.toml`` lists
them).
"""

from __future__ import annotations

import sys
from collections.abc import Collection, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from skillweave._core import ComposeSkill, Scenario, SkillError, VerificationError

if sys.version_info >= (3, 11):
    import tomllib
else:  # Python 3.10
    import tomli as tomllib  # type: ignore[import-not-found, unused-ignore]

SKILLS_ROOT: Path = Path(__file__).resolve().parent.parent / "agents" / "skills"
"""Where shipped skills live: one folder per scenario name."""

MANIFEST = "skills.toml"
"""The manifest's file name inside a skills folder."""

GOTO = "goto"
"""The ``--skills`` value that asks for the go-to-point stand-ins."""

SkillsLike = str | Path | Sequence[ComposeSkill] | None


class SkillsNotFound(SkillError):
    """No skills where they were looked for, a skills folder without a usable ``skills.toml``, or
    skills trained for another scenario; the message names the place (and the field)."""


@dataclass(frozen=True)
class SkillSet:
    """Resolved skills and the folder they were read from (absolute; ``None`` otherwise)."""

    skills: list[ComposeSkill]
    folder: Path | None = None


def goto_skills(scenario: Scenario) -> list[ComposeSkill]:
    """Hand-written go-to-point stand-ins, one per target region."""
    return [ComposeSkill.go_to(scenario, r.name) for r in scenario.regions if r.kind == "target"]


def _training_scenario(doc: dict[str, Any], name: str, digest: str) -> Scenario | None:
    """The scenario a manifest's skills were trained for, when the manifest carries its TOML
    (``scenario_toml``) or names a built-in scenario with that hash; never a path."""
    text = doc.get("scenario_toml")
    try:
        if isinstance(text, str):
            sc = Scenario.from_toml(text, f"<{MANIFEST} scenario_toml>")
        elif name in Scenario.builtin_names():
            sc = Scenario.builtin(name)
        else:
            return None
    except ValueError:
        return None
    return sc if sc.hash == digest else None


def from_folder(
    folder: str | Path, scenario: Scenario, field: str = "--skills", names: Collection[str] = ()
) -> SkillSet:
    """The skills a folder's ``skills.toml`` lists (in file order), checked against
    ``scenario``'s hash, each named by its file's stem, or by its manifest name when that is one
    of ``names`` (the names a certificate recorded from a scenario's ``[skills.*]`` table);
    :class:`SkillsNotFound` naming ``field`` and the folder when it is not a skills folder."""
    where = Path(folder)
    manifest = where / MANIFEST
    if not where.is_dir():
        raise SkillsNotFound(f"{field}: {where}: no such folder (a skills folder holds {MANIFEST})")
    if not manifest.is_file():
        raise SkillsNotFound(
            f"{field}: {where}: not a skills folder: no {MANIFEST} (`skillweave train --out DIR` "
            "writes one)"
        )
    try:
        doc = tomllib.loads(manifest.read_text())
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as e:
        raise SkillsNotFound(f"{field}: {manifest}: not valid TOML: {e}") from None
    name, digest, table = doc.get("scenario"), doc.get("scenario_hash"), doc.get("skills")
    if not isinstance(name, str) or not isinstance(digest, str) or not isinstance(table, dict):
        raise SkillsNotFound(
            f"{field}: {manifest}: needs `scenario`, `scenario_hash` and [skills.*] tables"
        )
    if digest != scenario.hash:
        trained = _training_scenario(doc, name, digest)
        what = trained.difference(scenario) if trained is not None else None
        raise SkillsNotFound(
            f"{field}: {where}: its skills were trained for scenario {name!r} (hash "
            f"{digest[:12]}…), not for scenario {scenario.name!r} (hash {scenario.hash[:12]}…)"
            + (f": {what}" if what else "")
        )
    files = []
    for key, entry in table.items():
        path = entry.get("path") if isinstance(entry, dict) else None
        if not isinstance(path, str):
            raise SkillsNotFound(f"{field}: {manifest}: skills.{key}.path: missing")
        files.append((where / path, key))
    if not files:
        raise SkillsNotFound(f"{field}: {manifest}: lists no skills")
    return SkillSet(
        [
            ComposeSkill.from_file(f, scenario, key if key in names else None)
            # File order: a search tries a goal's skills in the order the manifest lists them.
            for f, key in files
        ],
        where.resolve(),
    )


def _table_skill(path: Path, scenario: Scenario, name: str) -> ComposeSkill:
    """A skill of a scenario's ``[skills.*]`` table; refused for another scenario, the error
    says what differs when the ``skills.toml`` beside the file carries its scenario."""
    try:
        return ComposeSkill.from_file(path, scenario, name)
    except VerificationError as e:
        if "trained for another scenario" not in str(e):
            raise
        try:
            doc = tomllib.loads((path.parent / MANIFEST).read_text())
        except (OSError, tomllib.TOMLDecodeError, UnicodeDecodeError):
            raise e from None
        trained = _training_scenario(doc, str(doc.get("scenario")), str(doc.get("scenario_hash")))
        what = trained.difference(scenario) if trained is not None else None
        if not what:
            raise
        where = f"[skills.{name}] of scenario {scenario.name!r}"
        raise SkillsNotFound(f"{where}: {e}: {what}") from None


def _listing_folder(table: dict[str, str]) -> Path | None:
    """The one folder holding every file of a scenario's ``[skills.*]`` table, when its
    ``skills.toml`` lists them under the table's names (or their stems): the folder a
    certificate records, so that its skills are found again without the scenario file."""
    folders = {Path(p).resolve().parent for p in table.values()}
    if len(folders) != 1:
        return None
    folder = folders.pop()
    try:
        listed = tomllib.loads((folder / MANIFEST).read_text()).get("skills", {})
    except (OSError, tomllib.TOMLDecodeError, UnicodeDecodeError):
        return None
    known = {
        (n, (folder / str(e.get("path", ""))).resolve())
        for key, e in listed.items()
        if isinstance(e, dict)
        for n in (key, Path(str(e.get("path", ""))).stem)
    }
    fits = all((name, Path(p).resolve()) in known for name, p in table.items())
    return folder if fits else None


def skills_for(scenario: Scenario, skills: SkillsLike = None) -> SkillSet:
    """Resolves ``skills`` for ``scenario`` (see the module docs)."""
    if skills is not None and not isinstance(skills, str | Path):
        return SkillSet(list(skills))
    if skills is not None and str(skills) == GOTO:
        return SkillSet(goto_skills(scenario))
    if skills is not None:
        return from_folder(skills, scenario)
    if scenario.skills:
        table = dict(scenario.skills)
        return SkillSet(
            [_table_skill(Path(path), scenario, name) for name, path in table.items()],
            _listing_folder(table),
        )
    shipped = SKILLS_ROOT / scenario.name
    if (shipped / MANIFEST).is_file():
        return from_folder(shipped, scenario, field="shipped skills")
    raise SkillsNotFound(
        f"no skills for scenario {scenario.name!r}: looked in its [skills.*] table "
        f"({scenario.source}) and for shipped skills in {shipped}; give --skills DIR (a folder "
        f"`skillweave train --out DIR` wrote) or --skills {GOTO} for go-to-point stand-ins"
    )
