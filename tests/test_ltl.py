"""The LTL front end from Python: parsing, errors with spans, co-safety, printing."""

from __future__ import annotations

import random

import pytest

import skillweave
from skillweave import FormulaError, ltl

PAPER_UNICODE = "(◇ l1) ∧ (◇ l2) ∧ (¬ l1 U l2) ∧ (¬ (l3 ∨ l4 ∨ l5) U l1)"
PAPER_ASCII = "F l1 & F l2 & (!l1 U l2) & (!(l3 | l4 | l5) U l1)"


def test_unicode_and_ascii_agree() -> None:
    assert ltl.parse(PAPER_UNICODE) == ltl.parse(PAPER_ASCII)
    f = ltl.parse(PAPER_UNICODE)
    assert f.propositions == ["l1", "l2", "l3", "l4", "l5"]
    assert f.is_cosafe and f.cosafety_error is None


def test_spot_spellings() -> None:
    base = ltl.parse("(F a) & (G b -> X c) | (a U b)")
    for alt in [
        "(<> a) && ([] b => X c) || (a U b)",
        "(<>a) /\\ ([]b -> Xc) \\/ (a U b)",
        "Fa & (Gb -> Xc) | a U b",
    ]:
        assert ltl.parse(alt) == base, alt


def test_print_parse_round_trip() -> None:
    rng = random.Random(5)
    atoms = ["a", "b", '"x y"', "true", "false"]
    for _ in range(500):
        text = atoms[rng.randrange(len(atoms))]
        for _ in range(rng.randrange(1, 6)):
            op = rng.choice(["!", "X ", "F ", "G ", "&", "|", "->", "<->", "U", "R", "W", "M"])
            other = atoms[rng.randrange(len(atoms))]
            text = f"{op}({text})" if op.strip() in "!XFG" else f"({text}) {op} {other}"
        f = ltl.parse(text)
        assert ltl.parse(str(f)) == f, text


@pytest.mark.parametrize(
    ("text", "span", "needle"),
    [
        ("F a & G b &", (11, 11), "expected a formula after '&' at 11"),
        ("a & | b", (4, 5), "after '&'"),
        ("(a U b", (6, 6), "expected ')'"),
        ("a $ b", (2, 3), "'$'"),
        ('F "open', (2, 7), "unterminated"),
        ("a b", (2, 3), "after a complete formula"),
    ],
)
def test_syntax_errors_carry_spans(text: str, span: tuple[int, int], needle: str) -> None:
    with pytest.raises(FormulaError) as info:
        ltl.parse(text)
    assert info.value.span == span
    assert needle in str(info.value)
    assert isinstance(info.value, ValueError)
    assert isinstance(info.value, skillweave.SkillweaveError)


def test_unknown_proposition_is_named() -> None:
    regions = ["l1", "l2", "l3"]
    ltl.parse("F l1 & F l3", propositions=regions)
    with pytest.raises(FormulaError) as info:
        ltl.parse("F l1 & (!l9 U l3)", propositions=regions)
    assert "'l9'" in str(info.value)
    assert info.value.span == (9, 11)


def test_not_cosafe_names_subformula() -> None:
    f = ltl.parse("F l1 & G !l2")
    assert not f.is_cosafe
    err = f.cosafety_error
    assert err is not None and "'G !l2'" in err and "finite prefix" in err
    with pytest.raises(FormulaError) as info:
        f.to_dfa()
    assert info.value.span == (7, 12)
    # A safety formula under negation is a guarantee.
    g = ltl.parse("!(l1 W l2) | !G l3")
    assert g.is_cosafe
    assert g.nnf() == "!l1 M !l2 | F !l3"
    with pytest.raises(FormulaError):
        ltl.to_dfa("l1 R l2")


class FakeScenario:
    """Duck-typed stand-in for skillweave.Scenario: disjoint regions."""

    region_names = ["l1", "l2", "l3", "l4", "l5"]

    def realisable_labels(self) -> list[frozenset[str]]:
        return [frozenset()] + [frozenset([r]) for r in self.region_names]


def test_scenario_checks_names_and_prunes() -> None:
    s = FakeScenario()
    with pytest.raises(FormulaError, match="'kitchen'"):
        ltl.to_dfa("F kitchen", scenario=s)
    with pytest.raises(FormulaError, match="'kitchen'"):
        ltl.parse("F kitchen", scenario=s)
    full = ltl.to_dfa(PAPER_ASCII)
    pruned = ltl.to_dfa(PAPER_ASCII, scenario=s)
    assert pruned.is_pruned and not full.is_pruned
    q0, qf = full.initial, full.accepting[0]
    assert full.guard(q0, qf) is not None
    assert pruned.guard(pruned.initial, pruned.accepting[0]) is None
    edges = ltl.reach_avoid(PAPER_ASCII, scenario=s)
    assert [e.candidates for e in edges] == [["l2"], ["l1"]]
