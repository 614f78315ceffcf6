"""What a worker needs to run jobs: a scenario and its skills, shipped as bytes.

A :class:`Payload` holds the scenario (picklable) and every skill as its file bytes (or, for a
hand-written go-to-point stand-in, its goal region), so that a worker on another machine needs
no file of the driver's. Backends send each payload to each worker once (the local pool through
its initializer, Ray through ``ray.put``); :func:`materialise` rebuilds the scenario and the
:class:`~skillweave._core.ComposeSkill` list in the worker, checks every skill's content hash
against the driver's and caches the result per process.
"""

from __future__ import annotations

import hashlib
import tempfile
from dataclasses import dataclass
from pathlib import Path

from skillweave._core import ComposeSkill, Scenario, VerificationError


@dataclass(frozen=True)
class SkillSource:
    """One skill: its name and hash, and either its file bytes or (a stand-in) its goal."""

    name: str
    hash: str
    data: bytes | None = None
    goal: str | None = None


@dataclass(frozen=True)
class Payload:
    """A scenario with one skill set; ``key`` is the hash of both (jobs refer to it)."""

    key: str
    scenario: Scenario
    skills: tuple[SkillSource, ...]
    folder: str | None = None
    """The driver's skills folder, recorded in the certificates (``skills_folder``)."""

    @staticmethod
    def of(
        scenario: Scenario, skills: tuple[SkillSource, ...], folder: Path | None = None
    ) -> Payload:
        """The payload with its key (SHA-256 of the scenario's TOML and the skills' hashes)."""
        h = hashlib.sha256(scenario.to_toml().encode())
        for s in skills:
            h.update(f"\n{s.name}={s.hash}".encode())
        return Payload(h.hexdigest(), scenario, skills, None if folder is None else str(folder))


def sources(skills: list[ComposeSkill], candidates: list[Path]) -> tuple[SkillSource, ...]:
    """The sources of ``skills`` (as :func:`skillweave.verification.load_skills` resolved them): a
    skill whose hash is the SHA-256 of a candidate file ships that file's bytes, a go-to stand-in
    its goal; any other skill raises ``VerificationError`` naming it."""
    by_hash: dict[str, bytes] = {}
    for path in candidates:
        data = path.read_bytes()
        by_hash[hashlib.sha256(data).hexdigest()] = data
    out = []
    for s in skills:
        if s.hash in by_hash:
            out.append(SkillSource(s.name, s.hash, data=by_hash[s.hash]))
        elif s.name == f"go_to_{s.goal}":
            out.append(SkillSource(s.name, s.hash, goal=s.goal))
        else:
            raise VerificationError(f"skill {s.name!r}: no file with its hash {s.hash[:12]}")
    return tuple(out)


_BUILT: dict[str, tuple[Scenario, list[ComposeSkill]]] = {}


def materialise(payload: Payload) -> tuple[Scenario, list[ComposeSkill]]:
    """The scenario and skills of ``payload`` (cached per process by its key)."""
    if payload.key in _BUILT:
        return _BUILT[payload.key]
    sc = payload.scenario
    skills = []
    with tempfile.TemporaryDirectory(prefix="skillweave-batch-") as tmp:
        for k, s in enumerate(payload.skills):
            if s.data is not None:
                path = Path(tmp) / f"{k}.safetensors"
                path.write_bytes(s.data)
                skill = ComposeSkill.from_file(path, sc, s.name)
            else:
                skill = ComposeSkill.go_to(sc, str(s.goal))
            if skill.hash != s.hash:
                raise VerificationError(
                    f"skill {s.name!r} rebuilt with hash {skill.hash[:12]}, shipped {s.hash[:12]}"
                )
            skills.append(skill)
    _BUILT[payload.key] = (sc, skills)
    return sc, skills
