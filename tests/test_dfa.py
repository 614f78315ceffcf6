"""The DFA bindings: language, structure, decomposition, unrolling, drawing."""

from __future__ import annotations

import itertools
import random
import re
import shutil
import struct
from pathlib import Path

import numpy as np
import pytest

from skillweave import FormulaError, ShapeError, ltl

SEC5 = "F l1 & F l3 & (!(l4 | l5) U l1) & (!(l4 | l5) U l3)"
APPENDIX_B = "F l1 & F l2 & F l3 & (!l2 U l3) & (!l1 U l2) & (!l4 U l1) & (!l5 U l1)"
DISJOINT5 = [set()] + [{f"l{i}"} for i in range(1, 6)]


def moves(d: ltl.Dfa) -> list[tuple[int, int]]:
    return [(s, t) for s, t, _ in d.transitions() if s != t and d.sink not in (s, t)]


def test_until_language_by_brute_force() -> None:
    """!o U g accepts exactly the words whose first g comes before any o."""
    d = ltl.to_dfa("!o U g")
    letters = [set(), {"o"}, {"g"}, {"o", "g"}]
    for n in range(5):
        for word in itertools.product(letters, repeat=n):
            want = False
            for lab in word:
                if "g" in lab:
                    want = True
                    break
                if "o" in lab:
                    break
            assert d.accepts(list(word)) == want, word


def test_structure_invariants() -> None:
    d = ltl.to_dfa(SEC5)
    assert d.states == list(range(d.num_states))
    assert d.initial == 0
    assert len(d.accepting) == 1 and d.sink is not None
    qf = d.accepting[0]
    assert d.successors(qf) == [qf]
    assert d.transitions().count((qf, qf, "true")) == 1
    # Complete and deterministic: every label takes exactly one edge.
    props = d.propositions
    for q in d.states:
        for bits in itertools.product([0, 1], repeat=len(props)):
            lab = {p for p, b in zip(props, bits, strict=True) if b}
            hits = [t for s, t, _ in d.transitions() if s == q and d.guard(s, t).holds(lab)]
            assert len(hits) == 1 and d.step(q, lab) == hits[0]
    with pytest.raises(IndexError):
        d.step(99, set())
    with pytest.raises(TypeError):
        d.accepts(["l1"])  # a bare string is not a label


def test_paper_section5_counts_and_pruning() -> None:
    d = ltl.to_dfa(SEC5)
    assert d.num_states - (d.sink is not None) == 4
    assert len(moves(d)) == 5
    p = d.prune(DISJOINT5)
    assert (p.initial, p.accepting[0]) not in moves(p)
    assert len(moves(p)) == 4


def test_paper_appendix_b_pruning() -> None:
    d = ltl.to_dfa(APPENDIX_B)
    q0, qf = d.initial, d.accepting[0]
    q1 = d.step(q0, {"l3"})
    q2 = d.step(q1, {"l2"})
    assert {(q0, qf), (q1, qf), (q0, q2)} <= set(moves(d))
    p = ltl.to_dfa(APPENDIX_B, realisable=DISJOINT5)
    assert moves(p) == [(q0, q1), (q1, q2), (q2, qf)]
    edges = p.decompose()
    assert [(e.source, e.target, e.candidates) for e in edges] == [
        (q0, q1, ["l3"]),
        (q1, q2, ["l2"]),
        (q2, qf, ["l1"]),
    ]
    assert all(e.has_self_loop and e.stay is not None for e in edges)
    u = p.unroll()
    assert len(u) == 4 and u.path(3) == [q0, q1, q2, qf]


def test_decompose_guards_and_holds_matrix() -> None:
    d = ltl.to_dfa("F l1 & F l2 & (!l1 U l2) & (!(l3 | l4 | l5) U l1)")
    q0, qf = d.initial, d.accepting[0]
    q1 = d.step(q0, {"l2"})
    e = next(e for e in d.decompose() if (e.source, e.target) == (q0, q1))
    assert str(e.reach) == "!l1 & l2 & !l3 & !l4 & !l5"
    assert e.reach.cubes == [(frozenset({"l2"}), frozenset({"l1", "l3", "l4", "l5"}))]
    assert e.candidates == ["l2"] and e.reach.positive == frozenset({"l2"})
    assert str(d.guard(q0, qf)) == "l1 & l2"
    # Batch evaluation against a membership matrix, with an extra region column.
    names = ["l1", "l2", "l3", "l4", "l5", "other"]
    rng = np.random.default_rng(0)
    m = rng.random((200, len(names))) < 0.3
    got = e.reach.holds_matrix(m, names)
    want = np.array([e.reach.holds({n for n, v in zip(names, row, strict=True) if v}) for row in m])
    assert got.dtype == np.bool_ and np.array_equal(got, want) and 0 < got.sum() < 200
    with pytest.raises(ShapeError):
        e.reach.holds_matrix(m, names[:3])


def test_unroll_cycles_and_diamonds() -> None:
    d = ltl.to_dfa("F (a & X b)")
    u = d.unroll()
    assert len(u) == 3 and u.parents == [None, 0, 1]
    d = ltl.to_dfa("F a & F b & F c")
    u = d.unroll()

    # Simple paths in the subset lattice of {a, b, c} with jumps: count them by brute force.
    def paths(q: int, seen: frozenset[int]) -> int:
        return 1 + sum(
            paths(e.target, seen | {e.target})
            for e in d.decompose()
            if e.source == q and e.target not in seen
        )

    assert len(u) == paths(d.initial, frozenset({d.initial}))
    leaves = [i for i in range(len(u)) if not u.children(i)]
    assert all(u.states[i] == d.accepting[0] for i in leaves)
    assert len({tuple(u.path(i)) for i in leaves}) == len(leaves)
    with pytest.raises(Exception, match="more than 2 nodes"):
        d.unroll(limit=2)


@pytest.mark.skipif(shutil.which("dot") is None, reason="Graphviz 'dot' not installed")
def test_render_svg_and_png(tmp_path: Path) -> None:
    d = ltl.to_dfa(SEC5)
    dot = d.to_dot()
    assert dot.count(" -> q") == len(d.transitions()) + 1
    svg = tmp_path / "dfa.svg"
    d.render(svg)
    text = svg.read_text()
    assert text.lstrip().startswith("<?xml") and "<svg" in text
    # One node group per state plus the start point.
    assert len(re.findall(r'<g id="node\d+" class="node">', text)) == d.num_states + 1
    assert len(re.findall(r'<g id="edge\d+" class="edge">', text)) == len(d.transitions()) + 1
    png = tmp_path / "dfa.png"
    d.render(str(png))
    data = png.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and data[12:16] == b"IHDR"
    width, height = struct.unpack(">II", data[16:24])
    assert width > 100 and height > 50
    with pytest.raises(ValueError, match="unsupported extension"):
        d.render(tmp_path / "dfa.bmp")


def test_formula_errors_from_to_dfa() -> None:
    with pytest.raises(FormulaError):
        ltl.to_dfa("G a")
    with pytest.raises(FormulaError) as info:
        ltl.to_dfa("F a & (b U")
    assert info.value.span == (10, 10)


def test_random_words_against_python_semantics() -> None:
    """A second, Python-side check of `accepts` for F/U conjunctions over disjoint letters."""
    rng = random.Random(3)
    d = ltl.to_dfa("F g1 & F g2 & (!o U g1)")
    letters = [set(), {"g1"}, {"g2"}, {"o"}]
    for _ in range(2000):
        word = [rng.choice(letters) for _ in range(rng.randrange(0, 7))]
        seen1 = seen2 = False
        dead = False
        for lab in word:
            if not seen1 and "o" in lab:
                dead = True
                break
            seen1 |= "g1" in lab
            seen2 |= "g2" in lab
            if seen1 and seen2:
                break
        assert d.accepts(word) == (not dead and seen1 and seen2), word
