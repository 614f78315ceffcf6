"""HOA v1 automata: skillweave's writer and reader cross-checked three ways.

* Round trip: ``Dfa.to_hoa`` read back by ``dfa_from_hoa`` is the very same DFA (canonical
  numbering) on random co-safe formulas, and a test-local HOA reader (written here from the
  format's text, independent of the Rust parser) agrees with ``Dfa.step`` on every letter.
* MONA (always, as in CI): the written HOA text, read by the test-local reader, has the language
  of ltlf2dfa/MONA's automaton of the formula (tests/test_ltl_oracle.py's product comparison).
* Spot (``spottl``, the ``spot`` extra, in ``dev``): Spot parses every written file and finds it
  equivalent to its own translation of the formula, and Spot's deterministic automata read by
  ``dfa_from_hoa`` are skillweave's DFAs.

Plus: malformed files name the line, and ``verify --automaton`` certifies with a HOA task.
"""

from __future__ import annotations

import json
import os
import random
import re
from concurrent.futures import ThreadPoolExecutor
from itertools import product
from pathlib import Path

import pytest

from skillweave import AutomatonError, ltl
from skillweave._core import dfa_from_hoa
from skillweave.cli import main
from tests.test_ltl_oracle import PROPS, compare, gen, need_mona, nnf, props_of, run_mona
from tests.test_ltl_oracle import spot as spot_text

ROOT = Path(__file__).resolve().parents[1]
CORRIDOR = str(ROOT / "rust_core" / "scenarios" / "corridor.toml")
SEED = 18
N = 150


def random_formulas(n: int, seed: int) -> list[str]:
    rng = random.Random(seed)
    out = []
    while len(out) < n:
        props = PROPS[: rng.randint(1, 4)]
        f = gen(rng, props, rng.randint(1, 5), True)
        if props_of(f):
            out.append(f)
    return out


class HoaReader:
    """A minimal reader of the HOA that skillweave writes (explicit labels, state-based
    acceptance), evaluating labels by Python boolean expressions."""

    def __init__(self, text: str) -> None:
        head, body = text.split("--BODY--")
        self.initial = int(re.search(r"^Start: (\d+)$", head, re.M).group(1))
        ap = re.search(r"^AP: (\d+)(.*)$", head, re.M)
        self.aps = re.findall(r'"([^"]*)"', ap.group(2))
        assert len(self.aps) == int(ap.group(1))
        assert re.search(r"^Acceptance: 1 Inf\(0\)$", head, re.M)
        self.propositions = sorted(self.aps)
        self.accepting: set[int] = set()
        self.edges: dict[int, list[tuple[str, int]]] = {}
        q = -1
        for line in body.replace("--END--", "").strip().splitlines():
            if m := re.match(r"State: (\d+)( \{0\})?$", line):
                q = int(m.group(1))
                self.edges[q] = []
                if m.group(2):
                    self.accepting.add(q)
            else:
                m = re.match(r"\[(.*)\] (\d+)$", line)
                assert m, line
                expr = re.sub(r"\d+", lambda d: f"v[{d.group(0)}]", m.group(1))
                expr = expr.replace("!", " not ").replace("&", " and ").replace("|", " or ")
                expr = re.sub(r"\bt\b", "True", expr)
                self.edges[q].append((expr, int(m.group(2))))

    def step(self, q: int, label: set[str]) -> int:
        v = [a in label for a in self.aps]
        hits = [d for expr, d in self.edges[q] if eval(expr, {}, {"v": v})]  # noqa: S307
        assert len(hits) == 1, (q, label, hits)  # deterministic and complete
        return hits[0]


def letters(props: list[str]) -> list[set[str]]:
    return [
        {p for p, b in zip(props, bits, strict=True) if b}
        for bits in product([0, 1], repeat=len(props))
    ]


def test_round_trip_and_independent_reading() -> None:
    for f in random_formulas(N, SEED):
        text = spot_text(f)
        d = ltl.to_dfa(text)
        hoa = d.to_hoa(None, text)
        back = dfa_from_hoa(hoa)
        assert back.to_dot() == d.to_dot(), text
        r = HoaReader(hoa)
        assert r.initial == d.initial and r.accepting == set(d.accepting)
        for q in d.states:
            for lab in letters(d.propositions):
                assert r.step(q, lab) == d.step(q, lab), (text, q, lab)


def test_written_hoa_has_monas_language() -> None:
    need_mona()
    from ltlf2dfa.base import MonaProgram
    from ltlf2dfa.parser.ltlf import LTLfParser

    formulas = random_formulas(N, SEED + 1)
    parser = LTLfParser()
    programs = [MonaProgram(parser(nnf(f))).mona_program() for f in formulas]
    with ThreadPoolExecutor(max_workers=2) as pool:
        outputs = list(pool.map(run_mona, programs))
    failures = []
    for f, out in zip(formulas, outputs, strict=True):
        reader = HoaReader(ltl.to_dfa(spot_text(f)).to_hoa())
        if msg := compare(f, out, ours=reader):
            failures.append(msg)
    assert not failures, "\n".join(failures[:5])


def need_spot():  # noqa: ANN201
    """The Spot bindings (``pip install spottl``, in the dev extra): fail on CI, skip locally."""
    try:
        import spot
    except ImportError:
        if os.environ.get("CI", "").lower() == "true":
            pytest.fail("the HOA cross-check needs Spot's Python bindings (pip install spottl)")
        pytest.skip("Spot's Python bindings (spottl) are not installed")
    return spot


def test_spot_reads_our_hoa_and_we_read_spots() -> None:
    spot = need_spot()
    checked = 0
    for f in random_formulas(N, SEED + 2):
        text = spot_text(f)
        ours = ltl.to_dfa(text)
        theirs = spot.translate(text, "deterministic", "complete", "sbacc")
        parsed = spot.automaton(ours.to_hoa(None, text))
        assert spot.are_equivalent(parsed, theirs), text
        assert parsed.prop_deterministic().is_true() or spot.is_deterministic(parsed), text
        # Spot's deterministic automaton of a co-safe formula, read back: our DFA exactly.
        back = dfa_from_hoa(theirs.to_str("hoa"))
        assert back.to_dot() == ours.to_dot(), (text, theirs.to_str("hoa"))
        checked += 1
    assert checked == N


@pytest.mark.parametrize(
    ("edit", "line", "message"),
    [
        (("HOA: v1", "HOA: v2"), 1, "HOA: v1"),
        (("Acceptance: 1 Inf(0)", "Acceptance: 2 Inf(0)&Fin(1)"), 6, "not supported"),
        (("[1] 2", "[1|0] 2"), 13, "not deterministic"),
        (("[1] 2", "[1] 5"), 13, "out of range"),
        (("[1] 2", "[7] 2"), 13, "index 7"),
        (("[1] 2", "[1 & ] 2"), 13, "expected a label"),
        (('AP: 2 "a" "b"', 'AP: 3 "a" "b"'), 4, "lists 2"),
    ],
)
def test_malformed_hoa_names_the_line(edit: tuple[str, str], line: int, message: str) -> None:
    good = ltl.to_dfa("a U b").to_hoa()
    assert good.splitlines()[12] == "[1] 2"
    bad = good.replace(*edit, 1)
    with pytest.raises(AutomatonError, match=f"HOA line {line}: .*{re.escape(message)}"):
        dfa_from_hoa(bad)
    assert issubclass(AutomatonError, ValueError)


def test_unknown_proposition_and_incomplete_automaton(tmp_path: Path) -> None:
    with pytest.raises(AutomatonError, match=r"line 4: proposition \"b\" is not a region"):
        dfa_from_hoa(ltl.to_dfa("a U b").to_hoa(), ["a", "c"])
    # Drop an edge: the automaton is completed with a rejecting sink.
    hoa = ltl.to_dfa("a U b").to_hoa().replace("[!0&!1] 1\n", "")
    assert dfa_from_hoa(hoa).to_dot() == ltl.to_dfa("a U b").to_dot()


def test_verify_takes_a_hoa_automaton(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from skillweave._core import Scenario

    sc = Scenario.load(CORRIDOR)
    formula = sc.tasks["a_then_b"].formula
    hoa = tmp_path / "task.hoa"
    assert main(["dfa", formula, "--format", "hoa", "--scenario", CORRIDOR, "--out", str(hoa)]) == 0
    text = hoa.read_text()
    assert text.startswith("HOA: v1") and f'AP: {len(sc.region_names)} "' in text
    init = sc.tasks["a_then_b"].init
    fast = ["--samples", "3000", "--eps", "0.01", "--horizon", "30", "--skills", "goto"]
    common = ["verify", "--scenario", CORRIDOR, "--init", init, *fast, "--quiet"]
    out = tmp_path / "run"
    assert main([*common, "--automaton", str(hoa), "--out", str(out), "--rollouts", "0"]) == 0
    cert = json.loads((out / "certificate.json").read_text())
    assert cert["task"]["formula"] == text
    # Same strategy as the formula gives.
    out2 = tmp_path / "run2"
    assert main([*common, "--task", formula, "--out", str(out2), "--rollouts", "0"]) == 0
    cert2 = json.loads((out2 / "certificate.json").read_text())
    assert [leg["skill"] for leg in cert["strategy"]] == [leg["skill"] for leg in cert2["strategy"]]
    check = ["check", str(out / "certificate.json"), "--scenario", CORRIDOR, "--skills", "goto"]
    assert main(check) == 0
    # A proposition the scenario lacks: exit 2, the line named.
    bad = tmp_path / "bad.hoa"
    bad.write_text(ltl.to_dfa("F zz").to_hoa())
    capsys.readouterr()
    assert main([*common, "--automaton", str(bad)]) == 2
    err = capsys.readouterr().err
    assert 'task "HOA automaton": HOA line 4: proposition "zz"' in err and "--BODY--" not in err
