"""The Python face of the certified composer: :func:`verify` (mirrors ``skillweave verify``),
:class:`Certificate` / :class:`Diagnosis` (views of the versioned JSON document written by the
Rust core), :func:`check` (regenerate a certificate from its recorded inputs and compare it field
by field: a :class:`CheckResult`) and :func:`validate` (Monte-Carlo rollouts in the Rust batch
simulator, under i.i.d. or worst-case bounded noise).

What a bound means (:data:`BOUND_MEANING`): segment/trajectory modes report the paper's
convention p^F, not a theorem, estimated from i.i.d. noise samples, and worst-case noise can leave
the sets (``validate(noise="adversarial")`` shows by how much); step mode reports ε-RandUP's
Theorem 2 with a union bound, conditional on ∂Y ⊆ f(∂X), which is not checked; proven mode
(``mode="proven"``) reports ``proven``: every leg was proven on pieces of X0 by the proof engine,
probability 1 under the model (bounded additive noise |ν_t| ≤ V componentwise, exact dynamics,
labels read at the discrete time steps), a theorem about that model, not about the robot; a vacuous
bound is no guarantee.

Skills (:mod:`skillweave.skills`): those given (a skills folder, a list, or ``"goto"`` for the
hand-written go-to-point laws, only when asked for), else the scenario's ``[skills.*]`` table,
else its shipped skills (``agents/skills/<scenario>/``); none found is an error naming where it
looked. A certificate records the skills' hashes, its scenario (``scenario.toml``) and the folder
the skills came from (``skills_folder``): :func:`check` and :func:`validate` need nothing else
(:mod:`skillweave.world`).
"""

from __future__ import annotations

import json
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from dataclasses import field as _field
from pathlib import Path
from typing import Any, Literal, TypeAlias

import numpy as np
import numpy.typing as npt

from skillweave._core import (
    CertificateError,
    CertificateFormatError,
    ComposeSkill,
    Scenario,
    Simulator,
    VerificationError,
    Verifier,
    check_certificate,
    parse_certificate,
    project_inputs,
    read_input,
    rollout_certificate,
)
from skillweave.skills import SKILLS_ROOT, SkillsLike, goto_skills, skills_for  # noqa: F401
from skillweave.world import as_scenario, certificate_scenario, certificate_skills, hash_mismatch

Precision: TypeAlias = Literal["f64", "f32"]
"""The arithmetic of the skills' networks (``skillweave._core.Precision`` of the stubs, defined
here at run time too so that the API reference resolves it)."""

DEFAULT_SAMPLES: int = 100_000
"""M used when none is given (the paper uses 600,000; see docs/semantics.md for timings)."""

NOISE_KINDS: tuple[str, ...] = ("iid", "corners", "switching", "adversarial", "none")
"""The noise processes of :func:`validate` (``skillweave._core`` parses them into a typed enum)."""

MODES: tuple[str, ...] = ("segment", "trajectory", "step", "proven")
"""The propagation modes of :func:`verify` (``skillweave._core`` parses them into a typed enum)."""

TUBES: tuple[str, ...] = ("certified", "search")
"""The tubes :func:`validate` measures departures from: the certified sets (the certifying
re-run's, as recorded) or the search's own (its legs re-run from the recorded ``search_seed``)."""

BOUND_MEANING: dict[str, str] = {
    "paper_convention": "the paper's convention p^F, not a theorem, estimated from i.i.d. noise "
    "samples; worst-case noise within the bound can leave the sets (`skillweave validate --noise "
    "adversarial` shows by how much)",
    "finite_sample": "ε-RandUP Theorem 2 with a union bound, conditional on ∂Y ⊆ f(∂X), which is "
    "not checked",
    "proven": "probability 1 under the model: every start in X0 and every noise sequence with "
    "|ν_t| ≤ V componentwise satisfy the task (exact-discretised unicycle, the networks in real "
    "arithmetic with outward rounding, labels at the discrete steps); a theorem about that model, "
    "not about the robot (noise beyond V, unmodelled dynamics, motion between steps)",
    "vacuous": "no guarantee",
    "none": "no guarantee",
}
"""What each ``bound.kind`` means, in the words every report uses."""


def load_skills(scenario: Scenario, skills: SkillsLike = None) -> list[ComposeSkill]:
    """Resolves ``skills`` for ``scenario`` (:func:`skillweave.skills.skills_for`): a list of
    :class:`ComposeSkill`, a skills folder, ``"goto"`` (stand-ins, only when asked for), or
    ``None`` (the scenario's ``[skills]``, else its shipped skills, else ``SkillsNotFound``)."""
    return skills_for(scenario, skills).skills


class Document:
    """A certificate or diagnosis document (the parsed JSON)."""

    def __init__(self, data: dict[str, Any]) -> None:
        self.data = data

    @classmethod
    def from_json(cls, text: str) -> Certificate | Diagnosis:
        """Parses (and validates the format and version of) a document."""
        data = json.loads(parse_certificate(text))
        return Certificate(data) if data["verified"] else Diagnosis(data)

    @classmethod
    def load(cls, path: str | Path) -> Certificate | Diagnosis:
        """Reads a document from a file."""
        return cls.from_json(read_input(Path(path), "certificate"))

    @property
    def verified(self) -> bool:
        """Whether a strategy was verified."""
        return bool(self.data["verified"])

    @property
    def task(self) -> dict[str, Any]:
        """Task name, formula and initial set."""
        return dict(self.data["task"])

    @property
    def parameters(self) -> dict[str, Any]:
        """Every parameter of the verification."""
        return dict(self.data["parameters"])

    @property
    def attempts(self) -> list[dict[str, Any]]:
        """Every leg tried."""
        return list(self.data["attempts"])

    def to_json(self) -> str:
        """The document as JSON text."""
        return json.dumps(self.data, indent=2)

    def save(self, path: str | Path) -> Path:
        """Writes the document (atomically: :func:`skillweave.outputs.write_atomic`); returns the
        path."""
        from skillweave.outputs import write_atomic

        return write_atomic(path, self.to_json())

    def dot(self) -> str:
        """The DOT text of the task's automaton."""
        return str(self.data["dfa"]["dot"])


class Certificate(Document):
    """A verified composition: strategy, horizons, bound, per-step sets."""

    @property
    def strategy(self) -> list[dict[str, Any]]:
        """The legs in order."""
        return list(self.data["strategy"])

    @property
    def skills(self) -> list[str]:
        """The skill of every moving leg, in order."""
        return [leg["skill"] for leg in self.strategy if leg["skill"] is not None]

    @property
    def horizons(self) -> list[int]:
        """H_k of every leg."""
        return [int(leg["horizon"]) for leg in self.strategy]

    @property
    def bound(self) -> dict[str, Any]:
        """The probability bound with its kind and ingredients."""
        return dict(self.data["bound"])

    def summary(self) -> str:
        """A table of the strategy, horizons, bound and timings."""
        rows = ["leg  edge        skill               H   sets  seconds"]
        for k, leg in enumerate(self.strategy):
            edge = f"q{leg['from_state']}->q{leg['to_state']}"
            t = leg.get("timings") or {}
            secs = t.get("total", 0.0) if isinstance(t, dict) else 0.0
            rows.append(
                f"{k:<4} {edge:<11} {leg['skill'] or '(jump)':<19} {leg['horizon']:<3} "
                f"{leg['sets']:<5} {secs:.2f}"
            )
        b = self.bound
        value = "none" if b["value"] is None else f"{b['value']:.6f}"
        rows.append(f"bound: {value} ({b['kind']}), F = {b['total_horizon']}")
        rows.append(f"  what it is: {BOUND_MEANING.get(b['kind'], b['kind'])}")
        tm = self.data["timings"]
        rows.append(
            f"search: {tm['total_seconds']:.2f} s, {tm['runs']} leg runs "
            f"({tm['cache_hits']} from cache)"
        )
        return "\n".join(rows)


class Diagnosis(Document):
    """Why nothing verified: every leg tried with skill, horizon reached and failing condition."""

    def attempt_name(self, attempt: dict[str, Any]) -> str:
        """The DFA move an attempted leg made (``q0->q2`` or a self-loop prefix) and its skill."""
        names = [s["name"] for s in self.data["skills"]]
        kind = attempt["kind"]
        what = (
            f"q{attempt['from_state']}->q{attempt['to_state']}"
            if kind["kind"] == "edge"
            else f"self-loop of q{attempt['from_state']} for {kind.get('steps')} steps"
        )
        return f"{what} with {names[attempt['skill']]}"

    @staticmethod
    def outcome(attempt: dict[str, Any]) -> str:
        """What happened to an attempted leg, in words."""
        v = attempt["verdict"]
        if v["kind"] == "failed":
            return f"failed at step {v['step']}: {v['reason']}"
        if v["kind"] == "not_reached":
            return f"not reached by H̄ = {v['horizon_bound']}"
        return f"verified with H = {v['horizon']}"

    def reasons(self) -> list[str]:
        """One line per edge tried (and per initial-set or budget problem)."""
        out = []
        if self.data.get("initial_failure"):
            out.append(f"initial set: {self.data['initial_failure']}")
        if self.data.get("certify_failure"):
            out.append(f"certifying re-run: {self.data['certify_failure']}")
        out.extend(self.data.get("no_candidates", []))
        out.extend(f"{self.attempt_name(a)}: {self.outcome(a)}" for a in self.attempts)
        if self.data.get("budget_exhausted"):
            out.append("the search stopped on its run budget (max_runs)")
        return out

    @property
    def hints(self) -> list[dict[str, Any]]:
        """What is worth a try, derived by the core from the failure data (``kind``: one of
        :class:`skillweave.hints.HintKind`, the suggested value, ``because``)."""
        return list(self.data.get("hints", []))

    @property
    def failed_leg(self) -> dict[str, Any] | None:
        """The last leg tried that did not verify: ``attempt`` (its index in
        :attr:`attempts`) and ``steps``, its sets (as a certificate's legs record them)."""
        return self.data.get("failed_leg")

    def rollouts(
        self, scenario: Scenario, skills: list[ComposeSkill], n: int = 20, seed: int = 0
    ) -> list[npt.NDArray[np.float64]]:
        """``n`` noisy rollouts of the failing leg's skill from x0 uniform in X0, one (T+1, 3)
        array each (T: the leg's last set), when that leg starts from X0; ``[]`` when it starts
        from a computed set (its start is not recorded) or nothing failed."""
        failed = self.failed_leg
        if failed is None or n < 1 or not failed["steps"]:
            return []
        attempt = self.attempts[failed["attempt"]]
        if attempt["node"] != 0:
            return []
        name = self.data["skills"][attempt["skill"]]["name"]
        skill = next(k for k in skills if k.name == name)
        x = scenario.initial_sets[self.task["init"]].sample(n, seed)
        sim = Simulator(scenario.robot, n, seed)
        sim.set_states(x)
        states = [x]
        precision = self.parameters.get("precision", "f64")
        for _ in range(int(failed["steps"][-1]["step"])):
            u = project_inputs(skill.inputs(sim.states, precision=precision), scenario.robot)
            states.append(sim.step(u))
        path = np.stack(states, axis=1)
        return list(path)

    def summary(self) -> str:
        """The reasons, then the hints, as text."""
        from skillweave.hints import render

        lines = ["NOT VERIFIED", *("  " + r for r in self.reasons())]
        if self.hints:
            lines += ["hints:", *("  " + render(h) for h in self.hints)]
        return "\n".join(lines)


def _printer() -> Callable[[str, int, int], bool]:
    last = {"what": "", "t": 0.0}

    def show(what: str, step: int, horizon: int) -> bool:
        now = time.monotonic()
        if what != last["what"] or now - last["t"] > 0.5:
            print(f"  {what}: step {step}/{horizon}", file=sys.stderr, flush=True)
            last["what"], last["t"] = what, now
        return True

    return show


def verify(
    scenario: Scenario | str | Path,
    task: str,
    init: str | None = None,
    samples: int = DEFAULT_SAMPLES,
    eps: float = 0.03,
    mode: str = "segment",
    search: str = "paper",
    seed: int = 0,
    horizon: int = 50,
    progress: bool | Callable[[str, int, int], bool] = True,
    skills: SkillsLike = None,
    verifier: Verifier | None = None,
    precision: Precision = "f64",
    **options: Any,
) -> Certificate | Diagnosis:
    """Verifies ``task`` (a scenario task name, co-safe LTL text, or the text of a deterministic
    HOA v1 automaton: docs/interop.md) with the scenario's skills.

    Returns a :class:`Certificate` when a composition verified, else a :class:`Diagnosis`.
    ``verifier`` reuses a session (and its cache of leg results) across calls; further keyword
    ``options`` go to :meth:`Verifier.verify` (``prefix_lengths``, ``max_runs``,
    ``record_hulls``, ``confidence``, ``scaling``, and in proven mode ``proof_grid``,
    ``proof_max_pieces``, ``proof_max_errors``). ``precision`` is the arithmetic of the
    skills' networks: ``"f64"``, or ``"f32"`` as torch evaluates them (segment and trajectory
    modes only; recorded in the certificate, which ``check`` re-runs in the same precision).

    ``mode`` (:data:`MODES`): ``"segment"``, ``"trajectory"`` (sampled, the paper's convention,
    not a theorem), ``"step"`` (sampled, ε-RandUP's theorem under an unchecked condition) or
    ``"proven"``: every leg any search tries is proven by the proof engine on pieces of X0 (for
    every start and every noise sequence within V; horizons come from the proof: a leg ends at the
    first step where its reach guard holds on every piece); a leg that cannot be proven is a
    failed attempt naming its step (piece budget exhausted after a stay guard failed, or the
    reach guard not held by H̄), and the search tries the next candidate. ``samples`` and
    ``eps`` are not used in proven mode (recorded as given); a skill without a relaxation raises
    ``ProofUnsupportedError``.
    """
    sc = as_scenario(scenario)
    if verifier is None:
        found = skills_for(sc, skills)
        verifier, folder = Verifier(sc, found.skills), found.folder
    elif isinstance(skills, str | Path) and str(skills) != "goto":
        folder = Path(skills).resolve()
    else:
        folder = None
    cb = _printer() if progress is True else (progress or None)
    text = verifier.verify(
        task,
        init=init,
        samples=samples,
        eps=eps,
        mode=mode,
        search=search,
        seed=seed,
        horizon=horizon,
        progress=cb,
        precision=precision,
        **options,
    )
    doc = Document.from_json(text)
    doc.data["skills_folder"] = None if folder is None else str(folder)
    return doc


@dataclass(frozen=True)
class CheckResult:
    """What :func:`check` found. ``checks`` is true only when every field of the document was
    regenerated from its recorded inputs (floats in the recorded sets within ``set_tolerance``,
    everything else exactly, no unknown keys) and the document is a verified certificate.
    Otherwise ``field`` names the first differing path (``strategy[1].steps[4].hull_vertices``,
    ``bound.value``) with the document's value (``found``) and the regenerated one
    (``expected``); a genuine diagnosis regenerates but has ``checks = False`` and no ``field``."""

    checks: bool
    message: str
    field: str | None = None
    found: str | None = None
    expected: str | None = None
    verified: bool = False
    horizons: list[int] = _field(default_factory=list)
    bound: dict[str, Any] | None = None
    set_tolerance: float = 0.0
    ignored: list[str] = _field(default_factory=list)
    reseeded: dict[str, Any] | None = None

    def __bool__(self) -> bool:
        return self.checks

    @classmethod
    def from_report(cls, r: dict[str, Any]) -> CheckResult:
        """From the core's JSON report."""
        m = r.get("mismatch") or {}
        return cls(
            checks=bool(r["checks"]),
            message=str(r["message"]),
            field=m.get("field"),
            found=m.get("found"),
            expected=m.get("expected"),
            verified=bool(r["verified"]),
            horizons=list(r["horizons"]),
            bound=r.get("bound"),
            set_tolerance=float(r["set_tolerance"]),
            ignored=list(r["ignored"]),
            reseeded=r.get("reseeded"),
        )


def _document_text(cert: Document | str | Path) -> tuple[str, dict[str, Any]]:
    """The document's text exactly as given (so that unknown keys reach the check) and its
    parsed data; ``CertificateFormatError`` when it is not JSON."""
    if isinstance(cert, Document):
        return json.dumps(cert.data), cert.data
    text = read_input(Path(cert), "certificate")
    try:
        data = json.loads(text)
    except json.JSONDecodeError as e:
        raise CertificateFormatError(f"not a skillweave certificate: not JSON: {e}") from None
    if not isinstance(data, dict):
        raise CertificateFormatError("malformed certificate: field (document): not a JSON object")
    return text, data


def check(
    cert: Certificate | Diagnosis | str | Path,
    scenario: Scenario | str | Path | None = None,
    skills: SkillsLike = None,
    seed: int | None = None,
) -> CheckResult:
    """Checks a certificate by regenerating it from its recorded inputs (scenario by hash, skills
    by hash, task, X0, parameters, seeds: the search and the certifying re-run) and comparing the
    whole document field by field; returns a :class:`CheckResult` (``checks``, the first differing
    ``field``). Raises ``CertificateFormatError`` (a ``CertificateError``) naming the field when
    the document is unreadable: not JSON, another format or version, a field missing or of the
    wrong type. ``seed``: also re-run the strategy with that session seed's certifying seeds
    (``reseeded``; it does not change the verdict)."""
    text, data = _document_text(cert)
    parse_certificate(text)  # malformed input raises CertificateFormatError naming the field
    given = as_scenario(scenario) if scenario is not None else None
    if given is not None and hash_mismatch(data, text, given) is not None:
        # Another scenario: the report names the field and what differs, before any skill loads.
        return _report(check_certificate(text, given, [], seed=seed))
    try:
        sc = given if given is not None else certificate_scenario(data, text)
    except CertificateError:
        if int(data.get("version", 0)) < 3:
            raise  # a version-2 document naming a scenario that is not built in: give it
        return _report(check_certificate(text, None, [], seed=seed))  # names scenario.toml
    return _report(check_certificate(text, given, certificate_skills(data, sc, skills), seed=seed))


def _report(text: str) -> CheckResult:
    return CheckResult.from_report(json.loads(text))


def validate(
    cert: Certificate | str | Path,
    rollouts: int = 10_000,
    seed: int = 0,
    scenario: Scenario | str | Path | None = None,
    skills: SkillsLike = None,
    noise: bool | str = "iid",
    keep: int = 0,
    tube: str = "certified",
    progress: bool | Callable[[str, int, int], bool] = False,
) -> dict[str, Any]:
    """``rollouts`` Monte-Carlo runs of the certified strategy from x0 uniform in X0 with noise
    in the bound, of the process ``noise`` (:data:`NOISE_KINDS`: ``"iid"`` uniform, ``"corners"``
    held per rollout, ``"switching"`` corners with a random switch, ``"adversarial"`` a sequence of
    box corners searched per robot through the whole strategy to take it farthest outside one
    of the sets (a lower bound on the worst case); ``True``/``False`` mean
    ``"iid"``/``"none"``). Counts acceptance, task violations (collision, DFA departure from the
    certified run, no acceptance) and robots outside the certified sets, per step and leg
    (``per_step``, ``per_leg_outside``), with the departures measured in the 3-D set, the
    position projection and the heading range (``set_departures``, ``position_departures``,
    ``heading_departures``: robots, first step, largest distance). ``ok`` is true iff there is
    neither a violation nor a robot outside a set. ``tube`` (:data:`TUBES`): the sets measured,
    ``"certified"`` (the recorded ones) or ``"search"`` (the search's own legs, re-run from their
    recorded ``search_seed`` with their ``search_horizon``; never certified, for audits of the
    tube the search chose on). ``progress``: ``True`` prints on stderr the progress of that re-run
    and, under ``"adversarial"`` noise, of the adversary's planning (robots planned of all, per
    phase: ``what`` names it); a callable ``(what, step, horizon) -> bool`` receives it."""
    if rollouts < 1:
        raise VerificationError(f"rollouts = {rollouts} is invalid: must be >= 1")
    if isinstance(noise, str) and noise not in NOISE_KINDS:
        raise VerificationError(
            f"noise = {noise!r} is invalid: must be one of {', '.join(NOISE_KINDS)}"
        )
    if tube not in TUBES:
        raise VerificationError(f"tube = {tube!r} is invalid: must be one of {', '.join(TUBES)}")
    c = cert if isinstance(cert, Certificate) else Document.load(cert)
    text = c.to_json()
    sc = certificate_scenario(c.data, text, scenario)
    stats: dict[str, Any] = json.loads(
        rollout_certificate(
            text,
            sc,
            certificate_skills(c.data, sc, skills),
            robots=rollouts,
            seed=seed,
            noise=noise,
            keep=keep,
            tube=tube,
            progress=_printer() if progress is True else (progress or None),
        )
    )
    stats["ok"] = stats["violations"] == 0 and stats["outside_sets"] == 0
    return stats
