"""Certificates from Python: JSON round trip, check (regeneration, a typed result), both seeds of
every leg recorded, and tampered documents rejected with the field named (the full mutation
suite over the paper's tasks is tests/test_certificate_mutations.py)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from skillweave import (
    BoundKind,
    Certificate,
    CertificateError,
    CertificateFormatError,
    ComposeSkill,
    check,
    verify,
)
from skillweave._core import Scenario, certificate_admitted_states
from skillweave.verification import Document

CORRIDOR = Path(__file__).resolve().parents[1] / "rust_core" / "scenarios" / "corridor.toml"


@pytest.fixture(scope="module")
def setup() -> tuple[Scenario, list[ComposeSkill], Certificate]:
    sc = Scenario.load(CORRIDOR)
    skills = [ComposeSkill.go_to(sc, r) for r in ("a", "b")]
    doc = verify(
        sc,
        "a_then_b",
        search="complete",
        samples=3000,
        eps=0.01,
        horizon=30,
        progress=False,
        skills=skills,
    )
    assert isinstance(doc, Certificate)
    return sc, skills, doc


def test_round_trip_and_check(
    setup: tuple[Scenario, list[ComposeSkill], Certificate], tmp_path: Path
) -> None:
    sc, skills, doc = setup
    path = doc.save(tmp_path / "c.json")
    back = Document.load(path)
    assert isinstance(back, Certificate) and back.to_dict() == doc.to_dict()
    assert back.to_dict()["format"] == "skillweave-certificate" and back.to_dict()["version"] == 4
    for key in (
        "scenario",
        "task",
        "dfa",
        "skills",
        "parameters",
        "strategy",
        "bound",
        "timings",
        "software",
        "semantics",
    ):
        assert key in back.to_dict()
    assert all(len(leg.steps[0].hull_vertices) for leg in back.strategy)
    report = check(back, scenario=sc, skills=skills, seed=9)
    assert report.checks and report.field is None, report.message
    assert report.horizons == doc.horizons
    assert report.reseeded is not None and report.reseeded.seed == 9
    assert report.bound is not None and report.bound.kind is BoundKind.PAPER_CONVENTION
    moving = [leg for leg in back.strategy if leg.skill is not None]
    assert all(leg.search_seed != leg.certify_seed for leg in moving)
    # The check is a file's: the same verdict from the saved path.
    assert check(path, scenario=sc, skills=skills).checks


def tampered(doc: Certificate, edit: object) -> dict:
    data = doc.to_dict()
    edit(data)  # type: ignore[operator]
    return data


def test_tampering_is_rejected_naming_the_field(
    setup: tuple[Scenario, list[ComposeSkill], Certificate],
) -> None:
    sc, skills, doc = setup
    last = len(doc.strategy) - 1

    def horizon(d: dict) -> None:
        d["strategy"][last]["horizon"] += 1

    def skill(d: dict) -> None:
        d["strategy"][last]["skill"] = "go_to_a"

    def hash_(d: dict) -> None:
        d["strategy"][0]["skill_hash"] = "0" * 64

    for edit, field in [
        (horizon, f"strategy[{last}].horizon"),
        (skill, f"strategy[{last}].skill"),
        (hash_, "strategy[0].skill_hash"),
    ]:
        r = check(tampered(doc, edit), scenario=sc, skills=skills)
        assert not r.checks and r.field == field, r.message
        assert field in r.message
    with pytest.raises(CertificateFormatError, match="version"):
        Document.from_json(json.dumps({**doc.to_dict(), "version": 7}))
    with pytest.raises(CertificateError):
        Document.from_json("[1, 2]")


def test_admitted_states_follow_the_legs(
    setup: tuple[Scenario, list[ComposeSkill], Certificate],
) -> None:
    from agents.composite import admitted_states

    _, _, doc = setup
    states = admitted_states(doc)
    assert len(states) == sum(doc.horizons) + 1
    assert states[0] == {doc.dfa.initial}
    t = 0
    for leg in doc.strategy:
        h = leg.horizon
        assert states[t + h] == {leg.to_state}, "exactly the target at H"
        for s in states[t + 1 : t + h]:
            assert leg.from_state in s and s <= {leg.from_state, leg.to_state}
        t += h
    # The per-step clearances recorded beside each set: positive from the obstacle the legs avoid.
    assert all(s.clearance["o"] > 0 for leg in doc.strategy for s in leg.steps)
    with pytest.raises(CertificateError):
        certificate_admitted_states({"format": "nonsense"})
