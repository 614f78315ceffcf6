"""The certificate document as typed, frozen Python classes: :class:`Certificate` (a verified
composition) and :class:`Diagnosis` (why nothing verified), both :class:`Document`, with their
parts (:class:`Task`, :class:`Parameters`, :class:`Automaton`, :class:`Leg`, :class:`Attempt`,
:class:`Bound`, :class:`StepSet`, ...), enums for every kind (:class:`BoundKind`,
:class:`VerdictKind`, :class:`MoveKind`, :class:`SetStatus`, :class:`HintKind`) and numpy arrays
for the sets. Also :class:`CheckReport` (what ``check`` found) and :class:`RolloutStats` (what
``validate`` counted).

Each class is built once from the document the Rust core produced (``Verifier.verify`` returns
it as a Python object tree; the core's schema checked it), so a field the core renames fails at
construction, not in a plot. Frozen dataclasses rather than pyo3 classes: the document has some
forty nested types, their fields are plain data, and a dataclass gives equality, ``repr`` and
``dataclasses.replace`` for free while the Rust side stays one serialisable struct. JSON text
appears only at :meth:`Document.load` / :meth:`Document.save` (``from_json`` / ``to_json``,
written and read by the core); :meth:`Document.to_dict` is the document as plain data (what the
core reads back for ``check`` and ``validate``, and what tests edit to forge documents).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from enum import Enum
from pathlib import Path
from typing import Any

import numpy as np

from skillweave._core import (
    ComposeSkill,
    Scenario,
    certificate_from_json,
    certificate_to_json,
    read_input,
)
from skillweave._types import F64, Precision
from skillweave.hints import Hint

_Doc = Mapping[str, Any]


def _points(rows: Any, dim: int) -> F64:
    a = np.asarray(rows if rows else np.zeros((0, dim)), dtype=np.float64).reshape(-1, dim)
    a.setflags(write=False)
    return a


def _opt_int(v: Any) -> int | None:
    return None if v is None else int(v)


def _opt_float(v: Any) -> float | None:
    return None if v is None else float(v)


class BoundKind(Enum):
    """What kind of statement a bound is (the core's ``BoundKind``)."""

    PAPER_CONVENTION = "paper_convention"
    FINITE_SAMPLE = "finite_sample"
    VACUOUS = "vacuous"
    NONE = "none"
    PROVEN = "proven"

    @property
    def meaning(self) -> str:
        """What a bound of this kind is, in the words every report uses."""
        from skillweave.verification import BOUND_MEANING

        return BOUND_MEANING[self.value]


class VerdictKind(Enum):
    """How a leg ended."""

    VERIFIED = "verified"
    FAILED = "failed"
    NOT_REACHED = "not_reached"


class MoveKind(Enum):
    """What a leg does in the automaton: follow an edge, stay in a self-loop for a number of
    steps (a prefix), or jump (X0 inside an edge guard: H = 0)."""

    EDGE = "edge"
    PREFIX = "prefix"
    JUMP = "jump"


class SetStatus(Enum):
    """Where a recorded set lies with respect to the guard it was checked against."""

    INSIDE = "inside"
    OUTSIDE = "outside"
    VIOLATES = "violates"


@dataclass(frozen=True)
class Move:
    """A leg's move: its kind, the edge (edge and jump legs) or the state and the number of
    steps (prefix legs)."""

    kind: MoveKind
    edge: int | None = None
    state: int | None = None
    steps: int | None = None

    @classmethod
    def from_dict(cls, d: _Doc) -> Move:
        return cls(MoveKind(d["kind"]), _opt_int(d.get("edge")), _opt_int(d.get("state")),
                   _opt_int(d.get("steps")))  # fmt: skip


@dataclass(frozen=True)
class Verdict:
    """A leg's verdict: ``horizon`` when verified; ``step``, ``condition``, ``regions``,
    ``leaves_workspace``, ``reason`` when it failed; ``horizon_bound`` when not reached."""

    kind: VerdictKind
    horizon: int | None = None
    step: int | None = None
    condition: str | None = None
    regions: tuple[str, ...] = ()
    leaves_workspace: bool = False
    reason: str | None = None
    horizon_bound: int | None = None

    @classmethod
    def from_dict(cls, d: _Doc) -> Verdict:
        return cls(
            kind=VerdictKind(d["kind"]),
            horizon=_opt_int(d.get("horizon")),
            step=_opt_int(d.get("step")),
            condition=d.get("condition"),
            regions=tuple(d.get("regions", ())),
            leaves_workspace=bool(d.get("leaves_workspace", False)),
            reason=d.get("reason"),
            horizon_bound=_opt_int(d.get("horizon_bound")),
        )

    def describe(self) -> str:
        """What happened, in words."""
        if self.kind is VerdictKind.FAILED:
            return f"failed at step {self.step}: {self.reason}"
        if self.kind is VerdictKind.NOT_REACHED:
            return f"not reached by H̄ = {self.horizon_bound}"
        return f"verified with H = {self.horizon}"


@dataclass(frozen=True, eq=False)
class StepSet:
    """One recorded set R̄_t: its status, the ``(K, 2)`` projected polygon (physical, before the
    disc padding), the padding radius, clearances by region, the ``(K, 3)`` hull vertices (when
    recorded) and, in proven mode, the number of pieces."""

    step: int
    status: SetStatus
    polygon: F64
    padding: float
    clearance: Mapping[str, float] = field(default_factory=dict)
    hull_vertices: F64 = field(default_factory=lambda: _points([], 3))
    pieces: int | None = None

    @classmethod
    def from_dict(cls, d: _Doc) -> StepSet:
        return cls(
            step=int(d["step"]),
            status=SetStatus(d["status"]),
            polygon=_points(d["polygon"], 2),
            padding=float(d["padding"]),
            clearance={k: float(v) for k, v in d.get("clearance", {}).items()},
            hull_vertices=_points(d.get("hull_vertices", []), 3),
            pieces=_opt_int(d.get("pieces")),
        )


@dataclass(frozen=True, eq=False)
class Leg:
    """One leg of a certified strategy."""

    move: Move
    from_state: int
    to_state: int
    skill: str | None
    skill_hash: str | None
    horizon: int
    search_seed: int | None
    search_horizon: int | None
    certify_seed: int | None
    sets: int
    risk: float | None
    verdict: Verdict | None
    probability: Mapping[str, Any]
    timings: Mapping[str, Any]
    steps: tuple[StepSet, ...]

    @classmethod
    def from_dict(cls, d: _Doc) -> Leg:
        return cls(
            move=Move.from_dict(d["kind"]),
            from_state=int(d["from_state"]),
            to_state=int(d["to_state"]),
            skill=d["skill"],
            skill_hash=d["skill_hash"],
            horizon=int(d["horizon"]),
            search_seed=_opt_int(d["search_seed"]),
            search_horizon=_opt_int(d["search_horizon"]),
            certify_seed=_opt_int(d["certify_seed"]),
            sets=int(d["sets"]),
            risk=_opt_float(d["risk"]),
            verdict=None if d["verdict"] is None else Verdict.from_dict(d["verdict"]),
            probability=d["probability"] if isinstance(d["probability"], Mapping) else {},
            timings=d["timings"] if isinstance(d["timings"], Mapping) else {},
            steps=tuple(StepSet.from_dict(s) for s in d["steps"]),
        )

    @property
    def is_prefix(self) -> bool:
        """Whether the leg stays in a self-loop (a prefix) rather than following an edge."""
        return self.move.kind is MoveKind.PREFIX

    @property
    def title(self) -> str:
        """What the leg is, in words: ``edge q0 -> q1 with reach_a``, ``prefix: stay in q0 for 4
        steps with reach_a``, ``jump q0 -> q1 (X0 inside the guard)``."""
        with_skill = f" with {self.skill}" if self.skill else ""
        if self.move.kind is MoveKind.PREFIX:
            return f"prefix: stay in q{self.from_state} for {self.horizon} steps{with_skill}"
        if self.move.kind is MoveKind.JUMP:
            return f"jump q{self.from_state} -> q{self.to_state} (X0 inside the guard)"
        return f"edge q{self.from_state} -> q{self.to_state}{with_skill}"


@dataclass(frozen=True)
class Attempt:
    """One leg the search tried: its search-tree node, the move, the skill (an index into
    :attr:`Document.skills`), the DFA states, the verdict and whether the cache answered."""

    node: int
    path: tuple[int, ...]
    move: Move
    skill: int
    from_state: int
    to_state: int
    verdict: Verdict
    cached: bool

    @classmethod
    def from_dict(cls, d: _Doc) -> Attempt:
        return cls(
            node=int(d["node"]),
            path=tuple(int(p) for p in d["path"]),
            move=Move.from_dict(d["kind"]),
            skill=int(d["skill"]),
            from_state=int(d["from_state"]),
            to_state=int(d["to_state"]),
            verdict=Verdict.from_dict(d["verdict"]),
            cached=bool(d["cached"]),
        )


@dataclass(frozen=True)
class Bound:
    """The probability statement for the whole strategy: its :class:`BoundKind`, the value (when
    not vacuous), F = Σ H_k, the number of sets, and the ingredients of its kind."""

    kind: BoundKind
    value: float | None
    total_horizon: int
    sets: int
    per_set: float | None
    sum_delta: float | None
    product: float | None
    note: str

    @classmethod
    def from_dict(cls, d: _Doc) -> Bound:
        return cls(
            kind=BoundKind(d["kind"]),
            value=_opt_float(d["value"]),
            total_horizon=int(d["total_horizon"]),
            sets=int(d["sets"]),
            per_set=_opt_float(d.get("per_set")),
            sum_delta=_opt_float(d.get("sum_delta")),
            product=_opt_float(d.get("product")),
            note=str(d["note"]),
        )

    def describe(self) -> str:
        """``0.984123 (paper_convention)``."""
        value = "none" if self.value is None else f"{self.value:.6f}"
        return f"{value} ({self.kind.value})"


@dataclass(frozen=True, eq=False)
class Task:
    """The task: its scenario name (if given by name), formula and initial set X0 (a box)."""

    name: str | None
    formula: str
    init: str
    init_lower: F64
    init_upper: F64

    @classmethod
    def from_dict(cls, d: _Doc) -> Task:
        return cls(d.get("name"), str(d["formula"]), str(d["init"]),
                   _points([d["init_lower"]], 3)[0], _points([d["init_upper"]], 3)[0])  # fmt: skip


@dataclass(frozen=True)
class Parameters:
    """Every parameter of the verification (the names of :class:`skillweave.VerifyOptions`;
    ``horizon_bound`` is its ``horizon``)."""

    num_samples: int
    epsilon: float
    horizon_bound: int
    mode: str
    search: str
    seed: int
    scaling: tuple[float, float]
    confidence: float
    noise_bound: float
    robot_radius: float
    prefix_lengths: tuple[int, ...]
    max_runs: int
    record_hulls: bool
    precision: Precision
    proof: Mapping[str, Any] | None
    lipschitz: Mapping[str, Any] | None
    """Step mode: the Lipschitz constant of Theorem 2, ``{"source": "global" | "local",
    "grid": {"cells": [nx, ny, nθ], "refine": n}}``; ``None`` in the other modes."""

    @classmethod
    def from_dict(cls, d: _Doc) -> Parameters:
        s = d["scaling"]
        return cls(
            num_samples=int(d["samples"]),
            epsilon=float(d["epsilon"]),
            horizon_bound=int(d["horizon_bound"]),
            mode=str(d["mode"]),
            search=str(d["search"]),
            seed=int(d["seed"]),
            scaling=(float(s["position"]), float(s["heading"])),
            confidence=float(d["confidence"]),
            noise_bound=float(d["noise_bound"]),
            robot_radius=float(d["robot_radius"]),
            prefix_lengths=tuple(int(p) for p in d["prefix_lengths"]),
            max_runs=int(d["max_runs"]),
            record_hulls=bool(d["record_hulls"]),
            precision="f32" if d.get("precision") == "f32" else "f64",
            proof=d.get("proof"),
            lipschitz=d.get("lipschitz"),
        )


@dataclass(frozen=True)
class Edge:
    """A reach-avoid edge q -> q' of the automaton, its guards as text and candidate skills."""

    index: int
    source: int
    target: int
    stay: str | None
    reach: str
    candidates: tuple[str, ...]
    rule: str
    checked_stay: str | None
    checked_reach: str

    @classmethod
    def from_dict(cls, d: _Doc) -> Edge:
        return cls(int(d["index"]), int(d["source"]), int(d["target"]), d["stay"], d["reach"],
                   tuple(d["candidates"]), str(d["rule"]), d["checked_stay"],
                   str(d["checked_reach"]))  # fmt: skip


@dataclass(frozen=True)
class Automaton:
    """The task's DFA: propositions, states, q0, accepting states, every transition
    ``(q, q', guard)``, the reach-avoid edges and the DOT text."""

    props: tuple[str, ...]
    states: int
    initial: int
    accepting: tuple[int, ...]
    transitions: tuple[tuple[int, int, str], ...]
    edges: tuple[Edge, ...]
    dot: str

    @classmethod
    def from_dict(cls, d: _Doc) -> Automaton:
        return cls(
            props=tuple(d["props"]),
            states=int(d["states"]),
            initial=int(d["initial"]),
            accepting=tuple(int(a) for a in d["accepting"]),
            transitions=tuple((int(a), int(b), str(g)) for a, b, g in d["transitions"]),
            edges=tuple(Edge.from_dict(e) for e in d["edges"]),
            dot=str(d["dot"]),
        )


@dataclass(frozen=True)
class SkillRecord:
    """A skill of the verification: name, goal region and hash."""

    name: str
    goal: str
    hash: str


@dataclass(frozen=True)
class ScenarioRecord:
    """The scenario: name, content hash and (version 3 on) its canonical TOML."""

    name: str
    hash: str
    toml: str | None


@dataclass(frozen=True, eq=False)
class FailedLeg:
    """A diagnosis' last leg that did not verify: its attempt index and its sets."""

    attempt: int
    steps: tuple[StepSet, ...]


@dataclass(frozen=True)
class Timings:
    """Seconds of the search and its leg runs (requested, from the cache, computed)."""

    total_seconds: float
    runs: int
    cache_hits: int
    cache_misses: int


@dataclass(frozen=True, eq=False)
class Document:
    """A certificate or diagnosis document, built once from the core's document."""

    verified: bool
    version: int
    software: Mapping[str, str]
    scenario: ScenarioRecord
    task: Task
    semantics: str
    dfa: Automaton
    skills: tuple[SkillRecord, ...]
    parameters: Parameters
    strategy: tuple[Leg, ...]
    bound: Bound
    attempts: tuple[Attempt, ...]
    no_candidates: tuple[str, ...]
    initial_failure: str | None
    certify_failure: str | None
    budget_exhausted: bool
    skills_folder: str | None
    failed_leg: FailedLeg | None
    hints: tuple[Hint, ...]
    timings: Timings
    _doc: Mapping[str, Any] = field(repr=False, compare=False)

    def __eq__(self, other: object) -> bool:
        """Documents are equal when their data are (their arrays compare by value)."""
        return (
            type(other) is type(self)
            and isinstance(other, Document)
            and (dict(other._doc) == dict(self._doc))
        )

    __hash__ = None  # type: ignore[assignment]

    @staticmethod
    def from_dict(d: _Doc) -> Certificate | Diagnosis:
        """The document of the core's object tree (as ``Verifier.verify`` returns it)."""
        fl = d.get("failed_leg")
        cls = Certificate if d["verified"] else Diagnosis
        return cls(
            verified=bool(d["verified"]),
            version=int(d["version"]),
            software=dict(d["software"]),
            scenario=ScenarioRecord(**d["scenario"]),
            task=Task.from_dict(d["task"]),
            semantics=str(d["semantics"]),
            dfa=Automaton.from_dict(d["dfa"]),
            skills=tuple(SkillRecord(**s) for s in d["skills"]),
            parameters=Parameters.from_dict(d["parameters"]),
            strategy=tuple(Leg.from_dict(leg) for leg in d["strategy"]),
            bound=Bound.from_dict(d["bound"]),
            attempts=tuple(Attempt.from_dict(a) for a in d["attempts"]),
            no_candidates=tuple(d["no_candidates"]),
            initial_failure=d["initial_failure"],
            certify_failure=d["certify_failure"],
            budget_exhausted=bool(d["budget_exhausted"]),
            skills_folder=d.get("skills_folder"),
            failed_leg=None
            if fl is None
            else FailedLeg(int(fl["attempt"]), tuple(StepSet.from_dict(s) for s in fl["steps"])),
            hints=tuple(Hint.from_dict(h) for h in d.get("hints", [])),
            timings=Timings(**d["timings"]),
            _doc=d,
        )

    @staticmethod
    def from_json(text: str) -> Certificate | Diagnosis:
        """Parses (and validates the format, version and schema of) a document's JSON text;
        ``CertificateFormatError`` naming the field otherwise."""
        return Document.from_dict(certificate_from_json(text))

    @staticmethod
    def load(path: str | Path) -> Certificate | Diagnosis:
        """Reads a document from a file."""
        return Document.from_json(read_input(Path(path), "certificate"))

    def to_json(self) -> str:
        """The document as JSON text (written by the core)."""
        return certificate_to_json(dict(self._doc))

    def to_dict(self) -> dict[str, Any]:
        """The document as plain data (a fresh deep copy: editing it changes nothing here)."""
        import copy

        return copy.deepcopy(dict(self._doc))

    def save(self, path: str | Path) -> Path:
        """Writes the document (atomically: :func:`skillweave.outputs.write_atomic`); returns the
        path."""
        from skillweave.outputs import write_atomic

        return write_atomic(path, self.to_json())

    def dot(self) -> str:
        """The DOT text of the task's automaton."""
        return self.dfa.dot

    def attempt_name(self, attempt: Attempt) -> str:
        """The DFA move an attempted leg made (``q0->q2`` or a self-loop prefix) and its skill."""
        what = (
            f"q{attempt.from_state}->q{attempt.to_state}"
            if attempt.move.kind is MoveKind.EDGE
            else f"self-loop of q{attempt.from_state} for {attempt.move.steps} steps"
        )
        return f"{what} with {self.skills[attempt.skill].name}"

    @staticmethod
    def outcome(attempt: Attempt) -> str:
        """What happened to an attempted leg, in words."""
        return attempt.verdict.describe()

    def reasons(self) -> list[str]:
        """One line per edge tried (and per initial-set or budget problem); a certificate's
        attempts too (the search's whole record)."""
        out = []
        if self.initial_failure:
            out.append(f"initial set: {self.initial_failure}")
        if self.certify_failure:
            out.append(f"certifying re-run: {self.certify_failure}")
        out.extend(self.no_candidates)
        out.extend(f"{self.attempt_name(a)}: {self.outcome(a)}" for a in self.attempts)
        if self.budget_exhausted:
            out.append("the search stopped on its run budget (max_runs)")
        return out

    def skill_goal(self, name: str | None) -> str | None:
        """The goal region of the skill ``name``."""
        return next((s.goal for s in self.skills if s.name == name), None)


@dataclass(frozen=True, eq=False)
class Certificate(Document):
    """A verified composition: strategy, horizons, bound, per-step sets."""

    @property
    def skill_names(self) -> list[str]:
        """The skill of every moving leg, in order."""
        return [leg.skill for leg in self.strategy if leg.skill is not None]

    @property
    def horizons(self) -> list[int]:
        """H_k of every leg."""
        return [leg.horizon for leg in self.strategy]

    def summary(self) -> str:
        """A table of the strategy, horizons, bound and timings."""
        rows = ["leg  edge        skill               H   sets  seconds"]
        for k, leg in enumerate(self.strategy):
            edge = f"q{leg.from_state}->q{leg.to_state}"
            secs = float(leg.timings.get("total", 0.0))
            rows.append(
                f"{k:<4} {edge:<11} {leg.skill or '(jump)':<19} {leg.horizon:<3} "
                f"{leg.sets:<5} {secs:.2f}"
            )
        b = self.bound
        rows.append(f"bound: {b.describe()}, F = {b.total_horizon}")
        rows.append(f"  what it is: {b.kind.meaning}")
        lip = self.parameters.lipschitz
        if lip is not None and lip.get("source") == "local":
            rows.append("  δ_t from the local Lipschitz constant of each sampled set")
        tm = self.timings
        rows.append(
            f"search: {tm.total_seconds:.2f} s, {tm.runs} leg runs ({tm.cache_hits} from cache)"
        )
        return "\n".join(rows)


@dataclass(frozen=True, eq=False)
class Diagnosis(Document):
    """Why nothing verified: every leg tried with skill, horizon reached and failing condition."""

    def rollouts(self, scenario: Scenario, skills: list[ComposeSkill], n: int = 20,
                 seed: int = 0) -> list[F64]:  # fmt: skip
        """``n`` noisy rollouts of the failing leg's skill from X0
        (:func:`skillweave.verification.rollouts`)."""
        from skillweave.verification import rollouts

        return rollouts(self, scenario, skills, n=n, seed=seed)

    def summary(self) -> str:
        """The reasons, then the hints, as text."""
        lines = ["NOT VERIFIED", *("  " + r for r in self.reasons())]
        if self.hints:
            lines += ["hints:", *("  " + h.render() for h in self.hints)]
        return "\n".join(lines)


@dataclass(frozen=True)
class Mismatch:
    """The first field where a document and its regeneration differ."""

    field: str
    found: str
    expected: str


@dataclass(frozen=True)
class Reseeded:
    """The strategy re-run with another session seed's certifying seeds."""

    seed: int
    verified: bool
    horizons: tuple[int, ...]
    failure: str | None


@dataclass(frozen=True)
class CheckReport:
    """What ``check`` found. ``checks`` is true only when every field of the document was
    regenerated from its recorded inputs (floats in the recorded sets within ``set_tolerance``,
    everything else exactly, no unknown keys) and the document is a verified certificate.
    Otherwise ``field`` names the first differing path (``strategy[1].steps[4].hull_vertices``,
    ``bound.value``) with the document's value (``found``) and the regenerated one
    (``expected``); a genuine diagnosis regenerates but has ``checks = False`` and no ``field``."""

    checks: bool
    message: str
    mismatch: Mismatch | None = None
    verified: bool = False
    horizons: list[int] = field(default_factory=list)
    bound: Bound | None = None
    set_tolerance: float = 0.0
    ignored: tuple[str, ...] = ()
    reseeded: Reseeded | None = None

    def __bool__(self) -> bool:
        return self.checks

    @property
    def field(self) -> str | None:
        """The first differing field's path, if any."""
        return None if self.mismatch is None else self.mismatch.field

    @property
    def found(self) -> str | None:
        """The document's value there."""
        return None if self.mismatch is None else self.mismatch.found

    @property
    def expected(self) -> str | None:
        """The regenerated value there."""
        return None if self.mismatch is None else self.mismatch.expected

    @classmethod
    def from_dict(cls, r: _Doc) -> CheckReport:
        """From the core's report."""
        m, b, s = r.get("mismatch"), r.get("bound"), r.get("reseeded")
        return cls(
            checks=bool(r["checks"]),
            message=str(r["message"]),
            mismatch=None if m is None else Mismatch(str(m["field"]), m["found"], m["expected"]),
            verified=bool(r["verified"]),
            horizons=[int(h) for h in r["horizons"]],
            bound=None if b is None else Bound.from_dict(b),
            set_tolerance=float(r["set_tolerance"]),
            ignored=tuple(r["ignored"]),
            reseeded=None
            if s is None
            else Reseeded(int(s["seed"]), bool(s["verified"]), tuple(s["horizons"]), s["failure"]),
        )


CheckResult = CheckReport
"""The former name of :class:`CheckReport`."""


@dataclass(frozen=True)
class Departures:
    """Robots that left a tube (in one of its measures), the first step, the largest distance."""

    robots: int
    first_step: int | None
    max_distance: float


@dataclass(frozen=True, eq=False)
class RolloutStats:
    """What ``validate`` counted over its rollouts: acceptance, task violations (collision, DFA
    departure, no acceptance), robots outside the certified sets (per step: ``per_step``, per leg:
    ``per_leg_outside``) and the departures from the 3-D sets, their position projections and
    heading ranges; ``trajectories`` the kept rollouts, ``(T+1, 3)`` each. ``ok`` is true iff
    there is neither a violation nor a robot outside a set."""

    noise: str
    tube: str
    robots: int
    steps: int
    accepted: int
    collisions: int
    departures: int
    outside_sets: int
    violations: int
    set_departures: Departures
    position_departures: Departures
    heading_departures: Departures
    per_step: tuple[Mapping[str, int], ...]
    per_leg_outside: tuple[int, ...]
    first_departure: Mapping[str, Any] | None
    trajectories: tuple[F64, ...]
    _doc: Mapping[str, Any] = field(repr=False, compare=False)

    @property
    def ok(self) -> bool:
        """Neither a violation nor a robot outside a set."""
        return self.violations == 0 and self.outside_sets == 0

    @classmethod
    def from_dict(cls, s: _Doc) -> RolloutStats:
        """From the core's statistics."""

        def dep(d: _Doc) -> Departures:
            return Departures(int(d["robots"]), _opt_int(d["first_step"]),
                              float(d["max_distance"]))  # fmt: skip

        return cls(
            noise=str(s["noise"]),
            tube=str(s["tube"]),
            robots=int(s["robots"]),
            steps=int(s["steps"]),
            accepted=int(s["accepted"]),
            collisions=int(s["collisions"]),
            departures=int(s["departures"]),
            outside_sets=int(s["outside_sets"]),
            violations=int(s["violations"]),
            set_departures=dep(s["set_departures"]),
            position_departures=dep(s["position_departures"]),
            heading_departures=dep(s["heading_departures"]),
            per_step=tuple(s["per_step"]),
            per_leg_outside=tuple(int(n) for n in s["per_leg_outside"]),
            first_departure=s.get("first_departure"),
            trajectories=tuple(_points(t, 3) for t in s["trajectories"]),
            _doc=s,
        )

    def to_dict(self) -> dict[str, Any]:
        """The statistics as plain data (with ``ok``)."""
        import copy

        return {**copy.deepcopy(dict(self._doc)), "ok": self.ok}

    def __getitem__(self, key: str) -> Any:
        """Deprecated: ``stats["ok"]`` reads :meth:`to_dict` (use the attributes)."""
        return self.to_dict()[key]
