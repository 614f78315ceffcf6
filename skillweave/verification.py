"""The Python face of the certified composer: :func:`verify` (mirrors ``skillweave verify``; a
:class:`~skillweave.certificate.Certificate` or :class:`~skillweave.certificate.Diagnosis`, typed
classes over the Rust core's document, :mod:`skillweave.certificate`), :func:`check` (regenerate
a certificate from its recorded inputs and compare it field by field: a
:class:`~skillweave.certificate.CheckReport`) and :func:`validate` (Monte-Carlo rollouts in the
Rust batch simulator, under i.i.d. or worst-case bounded noise: a
:class:`~skillweave.certificate.RolloutStats`). The options of a run are one
:class:`skillweave.VerifyOptions` (:mod:`skillweave.options`), with the core's defaults.

(This module was ``skillweave.verify``; the name is now the function alone.)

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

import sys
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any, Literal, TypeAlias

import numpy as np

from skillweave._core import (
    CertificateError,
    ComposeSkill,
    ParameterError,
    Scenario,
    Simulator,
    Verifier,
    VerifyOptions,
    check_certificate,
    parse_certificate,
    project_inputs,
    read_input,
    rollout_certificate,
)
from skillweave._types import F64
from skillweave.certificate import (
    Certificate,
    CheckReport,
    CheckResult,
    Diagnosis,
    Document,
    RolloutStats,
)
from skillweave.skills import SKILLS_ROOT, SkillsLike, goto_skills, skills_for  # noqa: F401
from skillweave.world import as_scenario, certificate_scenario, certificate_skills, hash_mismatch

Precision: TypeAlias = Literal["f64", "f32"]
"""The arithmetic of the skills' networks (``skillweave._core.Precision`` of the stubs, defined
here at run time too so that the API reference resolves it)."""

DEFAULT_SAMPLES: int = VerifyOptions().num_samples
"""M used when none is given: the core's default (``VerifyOptions().num_samples``, the paper's
600,000; see docs/semantics.md for timings)."""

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


def rollouts(
    diag: Diagnosis, scenario: Scenario, skills: list[ComposeSkill], n: int = 20, seed: int = 0
) -> list[F64]:
    """``n`` noisy rollouts of a diagnosis' failing leg's skill from x0 uniform in X0, one
    ``(T+1, 3)`` array each (T: the leg's last set), when that leg starts from X0; ``[]`` when it
    starts from a computed set (its start is not recorded) or nothing failed."""
    failed = diag.failed_leg
    if failed is None or n < 1 or not failed.steps:
        return []
    attempt = diag.attempts[failed.attempt]
    if attempt.node != 0:
        return []
    name = diag.skills[attempt.skill].name
    skill = next(k for k in skills if k.name == name)
    x = scenario.initial_sets[diag.task.init].sample(n, seed)
    sim = Simulator(scenario.robot, n, seed)
    sim.set_states(x)
    states = [x]
    precision = diag.parameters.precision
    for _ in range(failed.steps[-1].step):
        u = project_inputs(skill.inputs(sim.states, precision=precision), scenario.robot)
        states.append(sim.step(u))
    return list(np.stack(states, axis=1))


def _printer() -> Callable[[str, int, int], bool]:
    last_what, last_t = [""], [0.0]

    def show(what: str, step: int, horizon: int) -> bool:
        now = time.monotonic()
        if what != last_what[0] or now - last_t[0] > 0.5:
            print(f"  {what}: step {step}/{horizon}", file=sys.stderr, flush=True)
            last_what[0], last_t[0] = what, now
        return True

    return show


def verify(
    scenario: Scenario | str | Path,
    task: str,
    init: str | None = None,
    *,
    options: VerifyOptions | None = None,
    progress: bool | Callable[[str, int, int], bool | None] = True,
    skills: SkillsLike = None,
    verifier: Verifier | None = None,
    **overrides: Any,
) -> Certificate | Diagnosis:
    """Verifies ``task`` (a scenario task name, co-safe LTL text, or the text of a deterministic
    HOA v1 automaton: docs/interop.md) with the scenario's skills.

    Returns a :class:`Certificate` when a composition verified, else a :class:`Diagnosis`.
    The options are ``options`` (a :class:`skillweave.VerifyOptions`; default: the core's
    defaults) with the keyword ``overrides``, the :class:`VerifyOptions` fields
    (``num_samples``, ``epsilon``, ``horizon``, ``mode``, ``search``, ``seed``, ``precision``,
    ``prefix_lengths``, ``max_runs``, ``record_hulls``, ``confidence``, ``scaling``,
    ``proof_grid``, ``proof_max_pieces``, ``proof_max_errors``, ``lipschitz``,
    ``lipschitz_grid``, ``lipschitz_refine``; ``samples`` and ``eps`` are read as aliases),
    built and checked exactly as :meth:`Verifier.verify` and ``skillweave verify`` build them
    (a bad value: ``ParameterError``, before any skill loads). ``verifier`` reuses a session
    (and its cache of leg results) across calls. ``precision`` is
    the arithmetic of the skills' networks: ``"f64"``, or ``"f32"`` as torch evaluates them
    (segment and trajectory modes only; recorded in the certificate, which ``check`` re-runs in
    the same precision). ``progress``: ``True`` prints on stderr, a callable ``(what, step,
    horizon)`` receives it (``False`` from it cancels; an exception cancels and is re-raised).

    ``mode`` (:data:`MODES`): ``"segment"``, ``"trajectory"`` (sampled, the paper's convention,
    not a theorem), ``"step"`` (sampled, ε-RandUP's theorem under an unchecked condition) or
    ``"proven"``: every leg any search tries is proven by the proof engine on pieces of X0 (for
    every start and every noise sequence within V; horizons come from the proof: a leg ends at the
    first step where its reach guard holds on every piece); a leg that cannot be proven is a
    failed attempt naming its step (piece budget exhausted after a stay guard failed, or the
    reach guard not held by H̄), and the search tries the next candidate. ``num_samples`` and
    ``epsilon`` are not used in proven mode (recorded as given); a skill without a relaxation
    raises ``ProofUnsupportedError``. ``lipschitz`` (step mode only): ``"global"`` (default,
    each skill's closed-loop bound over the workspace) or ``"local"`` (a sound bound over each
    sampled set, ``docs/lipschitz.md``; the same sets, smaller δ_t; recorded in the certificate's
    ``parameters.lipschitz`` and re-run by ``check``).
    """
    opts = (options or VerifyOptions()).replace(**overrides)
    sc = as_scenario(scenario)
    if verifier is None:
        found = skills_for(sc, skills)
        verifier, folder = Verifier(sc, found.skills), found.folder
    elif isinstance(skills, str | Path) and str(skills) != "goto":
        folder = Path(skills).resolve()
    else:
        folder = None
    cb = _printer() if progress is True else (progress or None)
    doc = verifier.verify(
        task,
        init=init,
        options=opts,
        progress=cb,
        skills_folder=None if folder is None else str(folder),
    )
    return Document.from_dict(doc)


def _document(cert: Document | Mapping[str, Any] | str | Path) -> tuple[Document, Any]:
    """The document (typed, validated by the core's schema: ``CertificateFormatError`` naming
    the field when it is unreadable) and what the check reads: the text or data exactly as
    given (so that unknown keys and absent fields reach the check), or the document's data."""
    if isinstance(cert, Document):
        return cert, cert.to_dict()
    if isinstance(cert, Mapping):
        return Document.from_dict(parse_certificate(dict(cert))), cert
    text = read_input(Path(cert), "certificate")
    return Document.from_dict(parse_certificate(text)), text


def check(
    cert: Document | Mapping[str, Any] | str | Path,
    scenario: Scenario | str | Path | None = None,
    skills: SkillsLike = None,
    seed: int | None = None,
) -> CheckReport:
    """Checks a certificate by regenerating it from its recorded inputs (scenario by hash, skills
    by hash, task, X0, parameters, seeds: the search and the certifying re-run) and comparing the
    whole document field by field; returns a :class:`CheckReport` (``checks``, the first
    differing ``field``). Raises ``CertificateFormatError`` (a ``CertificateError``) naming the
    field when the document is unreadable: not JSON, another format or version, a field missing
    or of the wrong type. ``seed``: also re-run the strategy with that session seed's certifying
    seeds (``reseeded``; it does not change the verdict). ``cert``: a document, a file, or a
    document's plain data (:meth:`Document.to_dict`, e.g. edited), checked as given."""
    doc, given_doc = _document(cert)
    given = as_scenario(scenario) if scenario is not None else None
    if given is not None and hash_mismatch(doc, given) is not None:
        # Another scenario: the report names the field and what differs, before any skill loads.
        return _report(check_certificate(given_doc, given, [], seed=seed))
    try:
        sc = given if given is not None else certificate_scenario(doc)
    except CertificateError:
        if doc.version < 3:
            raise  # a version-2 document naming a scenario that is not built in: give it
        return _report(check_certificate(given_doc, None, [], seed=seed))  # names scenario.toml
    found = certificate_skills(doc, sc, skills)
    return _report(check_certificate(given_doc, given, found, seed=seed))


def _report(report: Any) -> CheckReport:
    return CheckReport.from_dict(report)


def validate(
    cert: Document | Mapping[str, Any] | str | Path,
    rollouts: int = 10_000,
    seed: int = 0,
    scenario: Scenario | str | Path | None = None,
    skills: SkillsLike = None,
    noise: bool | str = "iid",
    keep: int = 0,
    tube: str = "certified",
    progress: bool | Callable[[str, int, int], bool] = False,
) -> RolloutStats:
    """``rollouts`` Monte-Carlo runs of the certified strategy from x0 uniform in X0 with noise
    in the bound, of the process ``noise`` (:data:`NOISE_KINDS`: ``"iid"`` uniform, ``"corners"``
    held per rollout, ``"switching"`` corners with a random switch, ``"adversarial"`` a sequence of
    box corners searched per robot through the whole strategy to take it farthest outside one
    of the sets (a lower bound on the worst case); ``True``/``False`` mean
    ``"iid"``/``"none"``). Counts acceptance, task violations (collision, DFA departure from the
    certified run, no acceptance) and robots outside the certified sets, per step and leg
    (``per_step``, ``per_leg_outside``), with the departures measured in the 3-D set, the
    position projection and the heading range (``set_departures``, ``position_departures``,
    ``heading_departures``: robots, first step, largest distance): a :class:`RolloutStats`,
    whose ``ok`` is true iff there is neither a violation nor a robot outside a set.
    ``tube`` (:data:`TUBES`): the sets measured,
    ``"certified"`` (the recorded ones) or ``"search"`` (the search's own legs, re-run from their
    recorded ``search_seed`` with their ``search_horizon``; never certified, for audits of the
    tube the search chose on). ``progress``: ``True`` prints on stderr the progress of that re-run
    and, under ``"adversarial"`` noise, of the adversary's planning (robots planned of all, per
    phase: ``what`` names it); a callable ``(what, step, horizon) -> bool`` receives it."""
    if rollouts < 1:
        raise ParameterError(f"rollouts = {rollouts} is invalid: must be >= 1")
    if isinstance(noise, str) and noise not in NOISE_KINDS:
        raise ParameterError(
            f"noise = {noise!r} is invalid: must be one of {', '.join(NOISE_KINDS)}"
        )
    if tube not in TUBES:
        raise ParameterError(f"tube = {tube!r} is invalid: must be one of {', '.join(TUBES)}")
    c = _document(cert)[0] if not isinstance(cert, str | Path) else Document.load(cert)
    sc = certificate_scenario(c, scenario)
    stats = rollout_certificate(
        c.to_dict(),
        sc,
        certificate_skills(c, sc, skills),
        robots=rollouts,
        seed=seed,
        noise=noise,
        keep=keep,
        tube=tube,
        progress=_printer() if progress is True else (progress or None),
    )
    return RolloutStats.from_dict(stats)


__all__ = [
    "BOUND_MEANING",
    "DEFAULT_SAMPLES",
    "MODES",
    "NOISE_KINDS",
    "TUBES",
    "Certificate",
    "CheckReport",
    "CheckResult",
    "Diagnosis",
    "Document",
    "Precision",
    "RolloutStats",
    "as_scenario",
    "check",
    "load_skills",
    "rollouts",
    "validate",
    "verify",
]
