"""Oracle test: our good-prefix DFAs against ltlf2dfa + MONA on random co-safe formulas.

ltlf2dfa translates LTLf (finite traces, strong ``X``) through MONA. For a formula in negation
normal form built from literals, ``& | X F U`` (``a M b`` written ``b U (a & b)``), LTLf
satisfaction of a *nonempty* trace is the strong, informative finite-trace semantics, and it is
closed under extension. Its good prefixes are the words after which every infinite continuation
reaches acceptance. We read MONA's automaton, apply exactly that closure (a state is accepting iff
all infinite paths from it hit an accepting state), make accepting states absorbing, and compare
with our DFA by product BFS over all letters.

The comparison is on nonempty words only: ltlf2dfa's initial state answers for the empty trace
with LTLf's conventions (e.g. ``!a`` holds on the empty trace there), which is not the question
our DFA answers. The MONA initial state is therefore split into a fresh non-accepting copy
before the closure, so that the empty trace cannot leak into the closure.

The random formulas are generated with a polarity-aware grammar (``!G``, ``!(a W b)``,
``safety -> guarantee``, ...), printed in Spot syntax for our parser; the negation normal form fed
to ltlf2dfa is computed here, independently of the Rust code.
"""

from __future__ import annotations

import os
import random
import re
import shutil
import subprocess
import tempfile
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from itertools import product
from typing import Any

import pytest

from skillweave import ltl

SEED = 20261213
NUM_FORMULAS = 1000
PROPS = ["a", "b", "c", "d"]

Ast = tuple


def need_mona() -> None:
    """Fails (on CI) or skips (locally) when MONA or ltlf2dfa is missing."""
    missing = []
    if shutil.which("mona") is None:
        missing.append("the 'mona' binary (Debian package mona; `make system-deps`)")
    try:
        import ltlf2dfa  # noqa: F401
    except ImportError:
        missing.append("the ltlf2dfa package (pip install ltlf2dfa)")
    if missing:
        msg = "LTL oracle test needs " + " and ".join(missing)
        if os.environ.get("CI", "").lower() == "true":
            pytest.fail(msg)
        pytest.skip(msg)


def gen(rng: random.Random, props: list[str], depth: int, guarantee: bool) -> Ast:
    """A random guarantee (or, for ``guarantee=False``, safety) formula."""
    if depth == 0 or rng.random() < 0.25:
        k = rng.randrange(10)
        if k == 0:
            return ("true",)
        if k == 1:
            return ("false",)
        p = ("ap", rng.choice(props))
        return ("not", p) if k < 4 else p
    d = depth - 1

    def g(pol: bool) -> Ast:
        return gen(rng, props, d, pol)

    k = rng.randrange(9)
    if guarantee:
        table: list[Callable[[], Ast]] = [
            lambda: ("and", g(True), g(True)),
            lambda: ("or", g(True), g(True)),
            lambda: ("X", g(True)),
            lambda: ("F", g(True)),
            lambda: ("U", g(True), g(True)),
            lambda: ("M", g(True), g(True)),
            lambda: ("not", g(False)),
            lambda: ("imp", g(False), g(True)),
            lambda: ("U", g(True), g(True)),
        ]
    else:
        table = [
            lambda: ("and", g(False), g(False)),
            lambda: ("or", g(False), g(False)),
            lambda: ("X", g(False)),
            lambda: ("G", g(False)),
            lambda: ("R", g(False), g(False)),
            lambda: ("W", g(False), g(False)),
            lambda: ("not", g(True)),
            lambda: ("imp", g(True), g(False)),
            lambda: ("W", g(False), g(False)),
        ]
    return table[k]()


def spot(t: Ast) -> str:
    """Fully parenthesised Spot syntax."""
    k = t[0]
    if k in ("true", "false"):
        return k
    if k == "ap":
        return t[1]
    if k == "not":
        return f"!({spot(t[1])})"
    if k in ("X", "F", "G"):
        return f"{k}({spot(t[1])})"
    op = {"and": "&", "or": "|", "imp": "->"}.get(k, k)
    return f"({spot(t[1])} {op} {spot(t[2])})"


def nnf(t: Ast, pos: bool = True) -> str:
    """Negation normal form in ltlf2dfa syntax, using only ! & | X F U (infinite-word duals)."""
    k = t[0]
    if k == "true":
        return "true" if pos else "false"
    if k == "false":
        return "false" if pos else "true"
    if k == "ap":
        return t[1] if pos else f"!{t[1]}"
    if k == "not":
        return nnf(t[1], not pos)
    if k in ("and", "or"):
        op = "&" if (k == "and") == pos else "|"
        return f"({nnf(t[1], pos)} {op} {nnf(t[2], pos)})"
    if k == "imp":
        if pos:
            return f"({nnf(t[1], False)} | {nnf(t[2], True)})"
        return f"({nnf(t[1], True)} & {nnf(t[2], False)})"
    if k == "X":
        return f"X({nnf(t[1], pos)})"
    if (k, pos) in (("F", True), ("G", False)):
        return f"F({nnf(t[1], pos)})"
    if (k, pos) in (("U", True), ("R", False)):
        return f"({nnf(t[1], pos)} U {nnf(t[2], pos)})"
    if (k, pos) in (("M", True), ("W", False)):
        a, b = nnf(t[1], pos), nnf(t[2], pos)
        return f"({b} U ({a} & {b}))"
    raise AssertionError(f"generator produced a non-guarantee {k} (positive={pos})")


def props_of(t: Ast) -> set[str]:
    if t[0] == "ap":
        return {t[1]}
    out: set[str] = set()
    for c in t[1:]:
        if isinstance(c, tuple):
            out |= props_of(c)
    return out


@dataclass
class MonaDfa:
    """MONA's DFA: variables (lowercased), initial state, accepting set, ternary transitions."""

    variables: list[str]
    initial: int
    accepting: set[int]
    trans: dict[int, list[tuple[str, int]]]

    def step(self, q: int, label: set[str]) -> int:
        bits = ["1" if v in label else "0" for v in self.variables]
        for tern, dst in self.trans[q]:
            if all(t in ("X", b) for t, b in zip(tern, bits, strict=True)):
                return dst
        raise AssertionError(f"MONA DFA incomplete at state {q} for {label}")


def run_mona(program: str) -> str:
    with tempfile.NamedTemporaryFile("w", suffix=".mona", delete=False) as fh:
        fh.write(program)
        path = fh.name
    try:
        out = subprocess.run(
            ["mona", "-q", "-u", "-w", path], capture_output=True, text=True, timeout=60
        )
    finally:
        os.unlink(path)
    assert out.returncode == 0, out.stderr
    return out.stdout


def parse_mona(text: str) -> MonaDfa:
    """Reads ``mona -w`` output; state 0 is MONA's pre-initial state (as in ltlf2dfa)."""
    free = re.search(r"DFA for formula with free variables:[ \t]*(.*)", text)
    assert free is not None, text
    variables = [v.lower() for v in free.group(1).split()]
    acc = re.search(r"Accepting states:[ \t]*(.*)", text)
    assert acc is not None, text
    accepting = {int(s) for s in acc.group(1).split()}
    trans: dict[int, list[tuple[str, int]]] = {}
    for m in re.finditer(r"^State (\d+):\s*([01X]*)\s*-> state (\d+)", text, re.MULTILINE):
        trans.setdefault(int(m.group(1)), []).append((m.group(2), int(m.group(3))))
    # State 0 reads MONA's dummy first symbol; ltlf2dfa's automaton starts where it leads.
    initial = trans[0][0][1]
    return MonaDfa(variables, initial, accepting, trans)


def closed_mona(m: MonaDfa, letters: list[set[str]]) -> tuple[dict[int, dict[int, int]], set[int]]:
    """Explicit transitions from a fresh initial copy (-1), good-prefix closure, absorption."""
    delta: dict[int, dict[int, int]] = {}
    todo = [m.initial]
    while todo:
        q = todo.pop()
        if q in delta:
            continue
        delta[q] = {i: m.step(q, lab) for i, lab in enumerate(letters)}
        todo.extend(delta[q].values())
    states = list(delta)
    delta[-1] = dict(delta[m.initial])
    acc = {q for q in states if q in m.accepting}
    changed = True
    while changed:
        changed = False
        for q in delta:
            if q not in acc and all(d in acc for d in delta[q].values()):
                acc.add(q)
                changed = True
    return delta, acc


def compare(formula: Ast, program_out: str, ours: Any = None) -> str | None:
    """None when both automata agree on every nonempty word, else a description. ``ours``: the
    automaton to compare (anything with ``propositions``, ``initial``, ``accepting`` and
    ``step(q, label)``; default our DFA of the formula)."""
    text = spot(formula)
    if ours is None:
        ours = ltl.to_dfa(text)
    props = ours.propositions
    letters = [
        set(c for c, bit in zip(props, bits, strict=True) if bit)
        for bits in product([0, 1], repeat=len(props))
    ]
    m = parse_mona(program_out)
    assert set(m.variables) <= set(props), (m.variables, props)
    delta, acc = closed_mona(m, letters)
    ours_acc = set(ours.accepting)
    seen = {(ours.initial, -1)}
    stack = [(ours.initial, -1, [])]
    while stack:
        q, r, word = stack.pop()
        for i, lab in enumerate(letters):
            q2 = ours.step(q, lab)
            r2 = delta[r][i]
            w2 = [*word, sorted(lab)]
            if (q2 in ours_acc) != (r2 in acc):
                return f"{text}: word {w2} ours={q2 in ours_acc} mona={r2 in acc}"
            if (q2, r2) not in seen:
                seen.add((q2, r2))
                stack.append((q2, r2, w2))
    return None


def test_against_ltlf2dfa_and_mona() -> None:
    need_mona()
    from ltlf2dfa.base import MonaProgram
    from ltlf2dfa.parser.ltlf import LTLfParser

    rng = random.Random(SEED)
    parser = LTLfParser()
    formulas: list[Ast] = []
    programs: list[str] = []
    while len(formulas) < NUM_FORMULAS:
        props = PROPS[: rng.randint(1, 4)]
        f = gen(rng, props, rng.randint(1, 6), True)
        if not props_of(f):
            continue  # MONA needs a variable to print a transition table we can read
        parsed = ltl.parse(spot(f))
        assert parsed.is_cosafe, (spot(f), parsed.cosafety_error)
        formulas.append(f)
        programs.append(MonaProgram(parser(nnf(f))).mona_program())
    with ThreadPoolExecutor(max_workers=4) as pool:
        outputs = list(pool.map(run_mona, programs))
    failures = [msg for f, out in zip(formulas, outputs, strict=True) if (msg := compare(f, out))]
    assert not failures, f"{len(failures)} disagreements, e.g.\n" + "\n".join(failures[:5])
    # The sample must contain nontrivial automata, not only constants.
    sizes = [ltl.to_dfa(spot(f)).num_states for f in formulas]
    assert sum(s >= 3 for s in sizes) > NUM_FORMULAS // 4, sizes


def test_hand_checked_mona_reading() -> None:
    """The MONA reader and closure on formulas whose good prefixes are known by hand."""
    need_mona()
    from ltlf2dfa.base import MonaProgram
    from ltlf2dfa.parser.ltlf import LTLfParser

    parser = LTLfParser()
    out = run_mona(MonaProgram(parser("(a U b)")).mona_program())
    m = parse_mona(out)
    letters = [set(), {"a"}, {"b"}, {"a", "b"}]
    delta, acc = closed_mona(m, letters)
    assert -1 not in acc
    assert delta[-1][2] in acc and delta[-1][3] in acc  # b at once
    assert delta[-1][0] not in acc  # neither a nor b: lost
    a_state = delta[-1][1]
    assert a_state not in acc and delta[a_state][2] in acc
    # X a | X !a: after one letter every continuation is settled; closure accepts it.
    out = run_mona(MonaProgram(parser("(X(a) | X(!a))")).mona_program())
    delta, acc = closed_mona(parse_mona(out), [set(), {"a"}])
    assert delta[-1][0] in acc and -1 in acc
