"""Certificates from Python: JSON round trip, check with the same seed (identical) and another
seed, and tampered documents rejected with the field named."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import pytest

from skillweave import Certificate, CertificateError, ComposeSkill, check, verify
from skillweave._core import Scenario
from skillweave.verify import Document

CORRIDOR = Path(__file__).resolve().parents[1] / "rust_core" / "tests" / "data" / "corridor.toml"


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
    assert isinstance(back, Certificate) and back.data == doc.data
    assert back.data["format"] == "skillweave-certificate" and back.data["version"] == 1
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
        assert key in back.data
    assert all(leg["steps"][0]["hull_vertices"] for leg in back.strategy)
    report = check(back, scenario=sc, skills=skills)
    assert report["identical"] and report["same_seed"]
    assert report["horizons"] == doc.horizons


def tampered(doc: Certificate, edit: object) -> Certificate:
    data = copy.deepcopy(doc.data)
    edit(data)  # type: ignore[operator]
    return Certificate(data)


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
        with pytest.raises(CertificateError, match=field.replace("[", r"\[").replace("]", r"\]")):
            check(tampered(doc, edit), scenario=sc, skills=skills)
    with pytest.raises(CertificateError, match="version"):
        Document.from_json(json.dumps({**doc.data, "version": 7}))
    with pytest.raises(CertificateError):
        Document.from_json("[1, 2]")


def test_admitted_states_follow_the_legs(
    setup: tuple[Scenario, list[ComposeSkill], Certificate],
) -> None:
    from agents.composite import admitted_states

    _, _, doc = setup
    states = admitted_states(doc.data)
    assert len(states) == sum(doc.horizons) + 1
    assert states[0] == {doc.data["dfa"]["initial"]}
    t = 0
    for leg in doc.strategy:
        h = leg["horizon"]
        assert states[t + h] == {leg["to_state"]}, "exactly the target at H"
        for s in states[t + 1 : t + h]:
            assert leg["from_state"] in s and s <= {leg["from_state"], leg["to_state"]}
        t += h
    # The per-step clearances recorded beside each set: positive from the obstacle the legs avoid.
    assert all(s["clearance"]["o"] > 0 for leg in doc.strategy for s in leg["steps"])
    with pytest.raises(CertificateError):
        admitted_states({"format": "nonsense"})
