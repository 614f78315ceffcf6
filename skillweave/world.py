"""The world a certificate is checked, validated and run in (issue 16: certificates that carry
their world).

The scenario (:func:`certificate_scenario`): the one the document carries (``scenario.toml``,
whose hash must be the recorded one), or, for a version-2 document, the built-in scenario it
names; a scenario given (``--scenario``) is an override that must have the recorded hash, and a
mismatch names what physically differs (:meth:`Scenario.difference`). A name that is not built in
is never opened as a path.

The skills (:func:`certificate_skills`): those given (``--skills DIR``, ``goto`` or a list), else
those of the folder the certificate records (``skills_folder``, the only path ever taken from a
document, and only as this default), else the lookup of :func:`skillweave.skills.skills_for`
(an override scenario's ``[skills.*]`` table, shipped skills); nothing found is an error naming
every place looked in, never a stand-in.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from skillweave import _core
from skillweave._core import CertificateError, ComposeSkill, Scenario
from skillweave.skills import SkillsLike, SkillsNotFound, from_folder, skills_for

if TYPE_CHECKING:
    from skillweave.certificate import Document


def as_scenario(scenario: Scenario | str | Path) -> Scenario:
    """A built-in name, a TOML path or a :class:`Scenario`."""
    if isinstance(scenario, Scenario):
        return scenario
    text = str(scenario)
    if text in Scenario.builtin_names():
        return Scenario.builtin(text)
    return Scenario.load(text)


def hash_mismatch(doc: Document, given: Scenario) -> str | None:
    """``None`` when ``given`` has the document's recorded scenario hash; else the error text
    naming the field and what differs from the scenario the document carries."""
    recorded = doc.scenario.hash
    if recorded == given.hash:
        return None
    what = ""
    try:
        what = _core.certificate_scenario(doc.to_dict()).difference(given) or ""
    except CertificateError:
        pass
    return (
        f"certificate field scenario.hash: found {recorded}, expected {given.hash} "
        f"(scenario {given.name!r} given" + (f": {what})" if what else ")")
    )


def certificate_scenario(doc: Document, scenario: Scenario | str | Path | None = None) -> Scenario:
    """The scenario of a certificate: ``scenario`` (an override, which must have the recorded
    hash) or the one the document carries; ``CertificateError`` naming the field otherwise."""
    if scenario is None:
        return _core.certificate_scenario(doc.to_dict())
    given = as_scenario(scenario)
    problem = hash_mismatch(doc, given)
    if problem is not None:
        raise CertificateError(problem)
    return given


def certificate_skills(
    doc: Document, scenario: Scenario, skills: SkillsLike = None
) -> list[ComposeSkill]:
    """The skills to check, validate or run a certificate with: ``skills`` when given, else the
    recorded ``skills_folder``, else :func:`skills_for`'s lookup (an error naming where)."""
    if skills is not None:
        return skills_for(scenario, skills).skills
    folder = doc.skills_folder
    if folder is not None:
        try:
            wanted = {s.name for s in doc.skills}
            field = "certificate field skills_folder"
            return from_folder(folder, scenario, field=field, names=wanted).skills
        except SkillsNotFound as e:
            raise SkillsNotFound(f"{e}; give the skills' folder with --skills DIR") from None
    try:
        return skills_for(scenario).skills
    except SkillsNotFound as e:
        listed = ", ".join(s.name for s in doc.skills)
        raise SkillsNotFound(
            f"the certificate records no skills folder (its skills: {listed}); {e}"
        ) from None
