"""`check` against forgery: real certificates of the three paper tasks (small M), every one of
at least 60 single-field mutations across the schema (numbers nudged, strings swapped, list
items dropped, duplicated and reordered, a jump inserted at every position, sets shrunk, grown
and moved, the bound's value and kind changed, unknown keys, the carried scenario text edited,
broken or dropped) rejected with the field named, the recorded skills folder moved or pointed at
another scenario's skills refused naming `skills_folder`, the two forgeries of issue 14, and
malformed documents refused as unreadable (exit 2, the field named)."""

from __future__ import annotations

import copy
import json
import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from skillweave import Certificate, CertificateFormatError, check, verify
from skillweave._core import Scenario
from skillweave.cli import main
from skillweave.skills import SKILLS_ROOT, SkillsNotFound
from skillweave.verification import Document

TASKS = ("sec5", "appendix_b", "hardware")
M = 1500
Edit = Callable[[dict[str, Any]], None]


@pytest.fixture(scope="module")
def paper() -> Scenario:
    return Scenario.builtin("paper")


@pytest.fixture(scope="module")
def certs(paper: Scenario) -> dict[str, Certificate]:
    out = {}
    for task in TASKS:
        doc = verify(paper, task, samples=M, progress=False)
        assert isinstance(doc, Certificate), doc.summary()
        out[task] = doc
    return out


def exact(path: str) -> str:
    return re.escape(path)


def moving(doc: Certificate) -> list[int]:
    return [k for k, leg in enumerate(doc.strategy) if leg.skill is not None]


def scaled_hull(k: int, j: int, factor: float, shift: float = 0.0) -> Edit:
    def edit(d: dict[str, Any]) -> None:
        step = d["strategy"][k]["steps"][j]
        vs = step["hull_vertices"]
        c = [sum(v[i] for v in vs) / len(vs) for i in range(3)]
        step["hull_vertices"] = [
            [c[i] + factor * (v[i] - c[i]) + (shift if i == 0 else 0.0) for i in range(3)]
            for v in vs
        ]

    return edit


def setter(path: list[Any], value: Callable[[Any], Any]) -> Edit:
    def edit(d: dict[str, Any]) -> None:
        node = d
        for p in path[:-1]:
            node = node[p]
        node[path[-1]] = value(node[path[-1]])

    return edit


def name_of(path: list[Any]) -> str:
    out = ""
    for p in path:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else p)
    return out


def moved_region(toml: str) -> str:
    """The scenario text with its first region's first coordinate moved 5 cm."""
    first = re.search(r"rect = \[([0-9.]+)", toml)
    assert first is not None
    edited = toml.replace(first[0], f"rect = [{float(first[1]) + 0.05!r}", 1)
    assert edited != toml
    return edited


def mutations(doc: Certificate, label: str) -> list[tuple[str, Edit, str]]:
    """(name, edit, regex the reported field must match) for one certificate."""
    legs = moving(doc)
    k, last = legs[0], legs[-1]
    n_steps = len(doc.strategy[k].steps)
    j = n_steps // 2
    region = sorted(doc.strategy[k].steps[j].clearance)[0]
    derived = (
        r"(strategy\[\d+\]|attempts\[\d+\]|attempts|bound|dfa|no_candidates|initial_failure"
        r"|verified|certify_failure|timings).*"
    )
    out: list[tuple[str, Edit, str]] = []

    def nudge(path: list[Any], f: Callable[[Any], Any], pattern: str | None = None) -> None:
        out.append((f"nudge {name_of(path)}", setter(path, f), pattern or exact(name_of(path))))

    # Numbers the re-run reproduces (named exactly).
    nudge(["strategy", k, "horizon"], lambda h: h + 1)
    nudge(["strategy", last, "search_seed"], lambda s: s + 1)
    nudge(["strategy", k, "certify_seed"], lambda s: s ^ 4)
    nudge(["strategy", k, "sets"], lambda s: s + 1)
    nudge(["strategy", k, "risk"], lambda r: r * 1.001)
    nudge(["strategy", k, "search_horizon"], lambda h: h + 2)
    nudge(["strategy", k, "steps", j, "padding"], lambda p: p + 1e-3)
    nudge(["strategy", k, "steps", j, "clearance", region], lambda c: c - 0.05)
    nudge(["strategy", k, "steps", j, "step"], lambda s: s + 1)
    nudge(["bound", "value"], lambda v: 0.999999)
    nudge(["bound", "total_horizon"], lambda h: h - 1)
    nudge(["bound", "sets"], lambda s: s + 3)
    nudge(["bound", "per_set"], lambda p: 0.99999)
    nudge(["dfa", "states"], lambda s: s + 1)
    nudge(["timings", "runs"], lambda r: r + 1)
    nudge(["strategy", k, "from_state"], lambda s: s + 1)
    nudge(["strategy", last, "to_state"], lambda s: s + 1)
    # Inputs: the regeneration differs in what they determine (named where it first differs).
    nudge(["parameters", "samples"], lambda m: m + 1, derived)
    nudge(["parameters", "epsilon"], lambda e: e * 1.01, derived)
    nudge(["parameters", "seed"], lambda s: s + 1, derived)
    nudge(["parameters", "confidence"], lambda c: c - 1e-4, derived)
    nudge(["parameters", "noise_bound"], lambda v: v * 2, exact("parameters.noise_bound"))
    nudge(["parameters", "robot_radius"], lambda r: r + 0.01, exact("parameters.robot_radius"))
    nudge(["task", "init_lower", 0], lambda x: x + 0.01, exact("task.init_lower"))
    # Strings swapped.
    swaps: list[tuple[list[Any], Any, str | None]] = [
        (["scenario", "hash"], "0" * 64, None),
        (["scenario", "name"], "elsewhere", None),
        (["skills", 0, "hash"], "f" * 64, None),
        (["skills", 1, "goal"], doc.skills[0].goal, None),
        (["strategy", k, "skill_hash"], "e" * 64, None),
        (["dfa", "edges", 0, "reach"], "l2", None),
        (["dfa", "edges", 0, "checked_reach"], "true", None),
        (["dfa", "transitions", 0, 2], "l6", None),
        (["dfa", "props", 0], "l9", None),
        (["dfa", "dot"], "digraph {}", None),
        (["semantics"], "anything goes", None),
        (["software", "version"], "99.0.0", None),
        (["bound", "note"], "a theorem", None),
        (["bound", "kind"], "finite_sample", None),
        (["task", "formula"], "F l1", exact("task.formula")),
        (["task", "init"], "sec5" if label != "sec5" else "hardware", exact("task.init_lower")),
        (["parameters", "mode"], "trajectory", derived),
        (["parameters", "search"], "best", derived),
        (["parameters", "precision"], "f32", derived),
        # The world the document carries (version 3).
        (
            ["scenario", "toml"],
            moved_region(doc.to_dict()["scenario"]["toml"]),
            exact("scenario.toml"),
        ),
        (["scenario", "toml"], "[workspace\n", exact("scenario.toml")),
        (["scenario", "toml"], None, exact("scenario.toml")),
        (["scenario", "toml"], "# " + (doc.scenario.toml or ""), exact("scenario.toml")),
    ]
    other = next(s.name for s in doc.skills if s.name != doc.strategy[k].skill)
    swaps.append((["strategy", k, "skill"], other, exact(f"strategy[{k}].skill")))
    rule = doc.dfa.edges[0].rule
    swaps.append(
        (["dfa", "edges", 0, "rule"], "strict" if rule == "settling" else "settling", None)
    )
    for path, value, pattern in swaps:
        out.append(
            (
                f"swap {name_of(path)}",
                setter(path, lambda _v, x=value: x),
                pattern or exact(name_of(path)),
            )
        )

    # List items dropped, duplicated, reordered.
    def drop(path: list[Any], i: int) -> Edit:
        return setter(path, lambda xs: xs[:i] + xs[i + 1 :])

    def dup(path: list[Any], i: int) -> Edit:
        return setter(path, lambda xs: xs[: i + 1] + xs[i:])

    def rev(path: list[Any]) -> Edit:
        return setter(path, lambda xs: xs[::-1])

    st = ["strategy", k, "steps"]
    hv = [*st, j, "hull_vertices"]
    out += [
        ("drop last leg", drop(["strategy"], len(doc.strategy) - 1), exact("strategy")),
        ("duplicate a leg", dup(["strategy"], k), exact(f"strategy[{k + 1}].from_state")),
        ("reverse the legs", rev(["strategy"]), r"strategy\[0\]\..*"),
        ("drop a set", drop(st, j), rf"strategy\[{k}\]\.steps\[{j}\]\..*"),
        ("duplicate a set", dup(st, j), rf"strategy\[{k}\]\.steps\[{j + 1}\]\..*"),
        ("drop a hull vertex", drop(hv, 0), exact(name_of(hv))),
        ("reverse the hull vertices", rev(hv), exact(name_of(hv))),
        ("drop an attempt", drop(["attempts"], 0), r"attempts.*"),
        ("duplicate an attempt", dup(["attempts"], 0), r"attempts.*"),
        ("drop an edge", drop(["dfa", "edges"], 0), r"dfa\.edges.*"),
        (
            "drop a candidate",
            setter(["dfa", "edges", 0, "candidates"], lambda c: c[1:] or ["x"]),
            r"dfa\.edges\[0\]\.candidates.*",
        ),
        (
            "drop an accepting state",
            setter(["dfa", "accepting"], lambda a: a[1:] or [0, 1]),
            exact("dfa.accepting"),
        ),
        ("reverse the skills", rev(["skills"]), r"(skills|dfa|strategy|attempts).*"),
        ("shrink a set to 20 %", scaled_hull(k, j, 0.2), exact(name_of(hv))),
        (
            "shrink every set of a leg",
            lambda d: [scaled_hull(k, i, 0.2)(d) for i in range(n_steps)],
            exact(f"strategy[{k}].steps[0].hull_vertices"),
        ),
        ("grow a set", scaled_hull(k, j, 1.5), exact(name_of(hv))),
        ("move a set", scaled_hull(k, j, 1.0, 0.05), exact(name_of(hv))),
        (
            "move a polygon",
            setter([*st, j, "polygon"], lambda p: [[x + 0.05, y] for x, y in p]),
            exact(name_of([*st, j, "polygon"])),
        ),
        (
            "unknown top-level key",
            lambda d: d.update(comment="trust me"),
            exact("comment"),
        ),
        (
            "unknown leg key",
            lambda d: d["strategy"][k].update(trusted=True),
            exact(f"strategy[{k}].trusted"),
        ),
        ("unknown bound key", lambda d: d["bound"].update(theorem=True), exact("bound.theorem")),
        ("bound kind vacuous", setter(["bound", "kind"], lambda _: "vacuous"), exact("bound.kind")),
        (
            "bound edited as in the issue",
            lambda d: d["bound"].update(kind="finite_sample", value=0.999999),
            exact("bound.kind"),
        ),
    ]
    # A jump inserted at every position.
    edge = doc.strategy[k].move.edge or 0
    for pos in range(len(doc.strategy) + 1):
        state = doc.dfa.initial if pos == 0 else doc.strategy[pos - 1].to_state
        jump = {
            **doc.to_dict()["strategy"][k],
            "kind": {"kind": "jump", "edge": edge},
            "from_state": state,
            "to_state": doc.strategy[k].to_state,
            "skill": None,
            "skill_hash": None,
            "horizon": 0,
            "search_seed": None,
            "search_horizon": None,
            "certify_seed": None,
            "sets": 0,
            "steps": [],
        }

        def insert(d: dict[str, Any], pos: int = pos, jump: dict = jump) -> None:
            d["strategy"].insert(pos, copy.deepcopy(jump))

        out.append((f"jump inserted at {pos}", insert, rf"strategy\[{pos}\]\.kind(\.edge)?"))
    return out


# Mutations of the other two certificates (the full list runs on Sec. V's): one of each family.
SAMPLE = (
    "nudge strategy",
    "nudge bound.value",
    "swap bound.kind",
    "swap strategy",
    "shrink a set to 20 %",
    "unknown leg key",
    "jump inserted at 0",
    "jump inserted at 1",
    "drop last leg",
    "nudge parameters.samples",
)


def rejected(doc: Certificate, edit: Edit, paper: Scenario) -> tuple[Any, dict[str, Any]]:
    data = copy.deepcopy(doc.to_dict())
    edit(data)
    return check(data, scenario=paper), data


def test_every_mutation_is_rejected_naming_the_field(
    certs: dict[str, Certificate], paper: Scenario
) -> None:
    for doc in certs.values():
        assert check(doc, scenario=paper).checks, "the real certificates check"
    seen: set[tuple[str, str]] = set()
    failures = []
    for label, doc in certs.items():
        for name, edit, pattern in mutations(doc, label):
            if label != "sec5" and not name.startswith(SAMPLE):
                continue
            r, data = rejected(doc, edit, paper)
            assert data != doc.to_dict(), f"{label}: {name} changed nothing"
            seen.add((label, name))
            if r.checks or r.field is None or not re.fullmatch(pattern, r.field):
                failures.append(f"{label}: {name}: {r.checks} {r.field!r} ({r.message[:160]})")
    assert not failures, "\n".join(failures)
    assert len({name for label, name in seen if label == "sec5"}) >= 60, len(seen)
    assert {label for label, _ in seen} == set(TASKS)


def test_input_edits_that_change_nothing_regenerate_a_genuine_document(
    certs: dict[str, Certificate], paper: Scenario
) -> None:
    # The run budget and the prefix lengths do not enter the paper search: the edited document
    # is exactly what `verify` writes with those parameters, so it checks (it is no forgery).
    doc = certs["sec5"]
    assert doc.parameters.search == "paper"
    for edit in (
        setter(["parameters", "max_runs"], lambda r: r + 1),
        setter(["parameters", "prefix_lengths"], lambda p: p[1:]),
    ):
        r, _ = rejected(doc, edit, paper)
        assert r.checks, r.message


def forged(
    base: Certificate, paper: Scenario, formula: str, box: tuple[list[float], list[float]]
) -> dict[str, Any]:
    """A document for `formula` from `box`, built on `base` with the formula's real automaton (from
    the diagnosis `verify` writes for it)."""
    diag = verify(paper, formula, init="sec5", samples=M, progress=False)
    d = copy.deepcopy(base.to_dict())
    d["task"] = {
        "name": None,
        "formula": formula,
        "init": "forged",
        "init_lower": box[0],
        "init_upper": box[1],
    }
    d["dfa"] = diag.to_dict()["dfa"]
    d["attempts"], d["initial_failure"] = [], None
    return d


def test_the_two_forgeries_of_the_issue_are_rejected(
    certs: dict[str, Certificate], paper: Scenario, tmp_path: Path
) -> None:
    base = certs["sec5"]
    l1_leg = next(leg for leg in base.to_dict()["strategy"] if leg["skill"] == "l1")
    # (a) `l3 & F l1` from a box 0.1 m east of the eroded l3 (which verify refuses): a jump as
    # leg 0, then the l1 leg with the horizon and seeds a failed check would print.
    east = ([2.95, 1.75, 0.0], [3.0, 1.85, 0.1])
    d = forged(base, paper, "l3 & F l1", east)
    edges = d["dfa"]["edges"]
    q0 = d["dfa"]["initial"]
    jump = next(
        i
        for i, e in enumerate(edges)
        if e["source"] == q0 and "l3" in e["reach"] and not d["dfa"]["accepting"].count(e["target"])
    )
    mid = edges[jump]["target"]
    go = next(
        i
        for i, e in enumerate(edges)
        if e["source"] == mid and e["target"] in d["dfa"]["accepting"]
    )
    d["strategy"] = [
        {
            **l1_leg,
            "kind": {"kind": "jump", "edge": jump},
            "from_state": q0,
            "to_state": mid,
            "skill": None,
            "skill_hash": None,
            "horizon": 0,
            "search_seed": None,
            "search_horizon": None,
            "certify_seed": None,
            "sets": 0,
            "steps": [],
            "risk": None,
            "verdict": None,
        },
        {
            **l1_leg,
            "kind": {"kind": "edge", "edge": go},
            "from_state": mid,
            "to_state": edges[go]["target"],
        },
    ]
    assert verify(paper, "l3 & F l1", init="sec5", samples=M, progress=False).verified is False
    r = check(d, scenario=paper)
    assert not r.checks and r.field == "strategy[0].kind", r.message
    assert "not inside the edge's guard" in (r.expected or ""), r.expected
    # (b) `X l3` from a box inside l3, with a strategy of two jumps and bound 1.0.
    inside = ([2.55, 1.75, 0.0], [2.65, 1.85, 0.1])
    d = forged(base, paper, "X l3", inside)
    edges = d["dfa"]["edges"]
    q0 = d["dfa"]["initial"]
    first = next(i for i, e in enumerate(edges) if e["source"] == q0)
    mid = edges[first]["target"]
    second = next(i for i, e in enumerate(edges) if e["source"] == mid)
    jumps = [
        {
            **l1_leg,
            "kind": {"kind": "jump", "edge": e},
            "from_state": edges[e]["source"],
            "to_state": edges[e]["target"],
            "skill": None,
            "skill_hash": None,
            "horizon": 0,
            "search_seed": None,
            "search_horizon": None,
            "certify_seed": None,
            "sets": 0,
            "steps": [],
            "risk": None,
            "verdict": None,
        }
        for e in (first, second)
    ]
    d["strategy"] = jumps
    d["bound"] = {**d["bound"], "value": 1.0, "sets": 0, "total_horizon": 0}
    r = check(d, scenario=paper)
    assert not r.checks and r.field == "strategy[1].kind", r.message
    assert "only possible as leg 0" in (r.expected or "")
    # The CLI: exit 1, the field named; the rollouts of the forgery are refused too.
    f = tmp_path / "forged.json"
    f.write_text(json.dumps(d))
    assert main(["check", str(f)]) == 1


def test_malformed_documents_are_unreadable_naming_the_field(
    certs: dict[str, Certificate], paper: Scenario, tmp_path: Path
) -> None:
    doc = certs["sec5"]
    good = doc.to_dict()
    text = json.dumps(good)
    bad_type = copy.deepcopy(good)
    bad_type["strategy"][1]["horizon"] = "seven"
    bad_kind = copy.deepcopy(good)
    bad_kind["bound"]["kind"] = "proven_by_assertion"
    missing = copy.deepcopy(good)
    del missing["strategy"][0]["horizon"]
    cases = [
        (text[: len(text) // 3], "not JSON"),
        ("certificate, trust me", "not JSON"),
        (json.dumps({**good, "version": 1}), "field version"),
        (json.dumps({**good, "format": "other"}), "field format"),
        (json.dumps(bad_type), "field strategy[1].horizon"),
        (json.dumps(bad_kind), "field bound.kind"),
        (json.dumps(missing), "strategy[0]"),
        ("[1, 2, 3]", "(document)"),
    ]
    for i, (body, needle) in enumerate(cases):
        f = tmp_path / f"bad{i}.json"
        f.write_text(body)
        with pytest.raises(CertificateFormatError) as e:
            check(f, scenario=paper)
        assert needle in str(e.value), (needle, str(e.value))
        assert main(["check", str(f)]) == 2
    with pytest.raises(CertificateFormatError, match="field version"):
        Document.from_json(json.dumps({**good, "version": 5}))
    # An optional field left out reads as null: well-formed, but not the regenerated document.
    absent = copy.deepcopy(good)
    del absent["strategy"][0]["certify_seed"]
    r = check(absent, scenario=paper)
    assert not r.checks and r.field == "strategy[0].certify_seed" and r.found == "(absent)"


def test_the_recorded_skills_folder_is_named_when_it_does_not_fit(
    certs: dict[str, Certificate], paper: Scenario, tmp_path: Path, capsys
) -> None:
    doc = certs["sec5"]
    assert doc.skills_folder == str(SKILLS_ROOT / "paper")
    assert check(doc).checks, "no --scenario, no --skills: the document's own world"
    for folder, needle in (
        (str(tmp_path / "gone"), "no such folder"),
        (str(tmp_path), "not a skills folder: no skills.toml"),
    ):
        data = copy.deepcopy(doc.to_dict())
        data["skills_folder"] = folder
        with pytest.raises(SkillsNotFound, match=f"certificate field skills_folder: .*{needle}"):
            check(data)
        f = tmp_path / "moved.json"
        f.write_text(json.dumps(data))
        assert main(["check", str(f)]) == 2
        assert "skills_folder" in capsys.readouterr().err
        # A locator, not a certified fact: the skills given instead are matched by hash.
        assert check(data, skills=SKILLS_ROOT / "paper").checks
    # Pointed at the skills of another set (the provable l1 only): the skill is named.
    data = copy.deepcopy(doc.to_dict())
    data["skills_folder"] = str(SKILLS_ROOT / "provable")
    r = check(data)
    assert not r.checks and r.field is not None and r.field.startswith("skills["), r.message
