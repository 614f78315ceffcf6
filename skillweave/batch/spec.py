"""The jobs file: a TOML grid of verifications, validated and expanded into :class:`Job`\\ s.

Keys (lists are grid dimensions; the product of all of them is the job list)::

    scenarios = ["paper"]                 # built-in names or scenario TOML paths
    tasks     = ["sec5", "F l2 & (!l4 U l2)", {formula = "F l1", init = "hardware"}]
    inits     = ["task", "sec5", {name = "corner", lower = [..], upper = [..]}]
    skills    = ["default"]               # "default", "goto" or a skills folder (skills.toml)
    modes     = ["segment"]               # segment | step | trajectory | proven
    searches  = ["paper"]                 # paper | complete | best
    samples   = [2000, 10000]             # M
    eps       = [0.03, 0.1]               # ε
    seeds     = [0]
    # scalars, the same for every job:
    horizon = 50; precision = "f64"; record_hulls = true; max_runs = 2000
    confidence = 0.9996; prefix_lengths = [2, 4, 8, 16]; name = "my sweep"

A task is a task name of the scenario or co-safe LTL text; ``"task"`` in ``inits`` means the
task's own initial set (a formula has none unless given as ``{formula, init}``). A box in
``inits`` is added to the scenario as an initial set of that name (it must lie in the
workspace). Relative paths are relative to the jobs file. Every problem (an unknown key, a
wrong type, an empty or duplicated grid entry, a scenario that does not load, a task that does
not parse) is a :class:`~skillweave.batch.errors.JobsFileError` naming the field, raised before
any job runs.

Each job's id is the SHA-256 of its canonical inputs (:meth:`Job.inputs`: the scenario's name
and content hash, the task's formula, the initial set's box, every parameter, the skills' names
and content hashes and the software version), so equal inputs give equal ids on any machine.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import sys
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from skillweave import ltl
from skillweave._core import Scenario, SkillweaveError
from skillweave._core import __version__ as VERSION
from skillweave.batch.errors import JobsFileError
from skillweave.batch.payload import Payload, sources
from skillweave.skills import SKILLS_ROOT, skills_for
from skillweave.world import as_scenario

if sys.version_info >= (3, 11):
    import tomllib
else:  # Python 3.10
    import tomli as tomllib

MODES = ("segment", "step", "trajectory", "proven")
SEARCHES = ("paper", "complete", "best")
PRECISIONS = ("f64", "f32")
GRID_KEYS = (
    "scenarios",
    "tasks",
    "inits",
    "skills",
    "modes",
    "searches",
    "samples",
    "eps",
    "seeds",
)
"""The grid dimensions, in the order of the job list (the last varies fastest)."""
SCALAR_DEFAULTS: dict[str, Any] = {
    "horizon": 50,
    "precision": "f64",
    "record_hulls": True,
    "max_runs": 2000,
    "confidence": 0.9996,
    "prefix_lengths": [2, 4, 8, 16],
    "name": "",
}
GRID_DEFAULTS: dict[str, list[Any]] = {
    "inits": ["task"],
    "skills": ["default"],
    "modes": ["segment"],
    "searches": ["paper"],
    "seeds": [0],
}
REQUIRED = ("scenarios", "tasks", "samples", "eps")


@dataclass(frozen=True)
class Job:
    """One verification: every input of :meth:`skillweave._core.Verifier.verify` and the payload
    (scenario and skills) it runs with."""

    scenario: str
    scenario_name: str
    scenario_hash: str
    payload: str
    task: str
    task_name: str | None
    formula: str
    init: str
    init_box: tuple[tuple[float, ...], tuple[float, ...]]
    skills: str
    skill_hashes: tuple[tuple[str, str], ...]
    mode: str
    search: str
    samples: int
    eps: float
    seed: int
    options: tuple[tuple[str, Any], ...]
    id: str = field(default="", compare=False)

    def inputs(self) -> dict[str, Any]:
        """The canonical inputs (JSON-serialisable); their hash is the id."""
        return {
            "software": VERSION,
            "scenario": {"name": self.scenario_name, "hash": self.scenario_hash},
            "task": {"name": self.task_name, "formula": self.formula},
            "init": {"name": self.init, "lower": self.init_box[0], "upper": self.init_box[1]},
            "skills": [{"name": n, "hash": h} for n, h in self.skill_hashes],
            "mode": self.mode,
            "search": self.search,
            "samples": self.samples,
            "eps": self.eps,
            "seed": self.seed,
            "options": dict(self.options),
        }

    def with_id(self) -> Job:
        """This job with its content-addressed id."""
        text = json.dumps(self.inputs(), sort_keys=True, separators=(",", ":"))
        return replace(self, id=hashlib.sha256(text.encode()).hexdigest()[:20])

    def verify_kwargs(self) -> dict[str, Any]:
        """Keyword arguments of ``Verifier.verify`` (besides the task)."""
        opts = dict(self.options)
        return {
            "init": self.init,
            "samples": self.samples,
            "eps": self.eps,
            "mode": self.mode,
            "search": self.search,
            "seed": self.seed,
            "horizon": opts["horizon"],
            "precision": opts["precision"],
            "record_hulls": opts["record_hulls"],
            "max_runs": opts["max_runs"],
            "confidence": opts["confidence"],
            "prefix_lengths": list(opts["prefix_lengths"]),
        }

    def row(self) -> dict[str, Any]:
        """The job's inputs as flat table columns."""
        return {
            "job_id": self.id,
            "scenario": self.scenario,
            "scenario_hash": self.scenario_hash[:12],
            "task": self.task_name if self.task_name is not None else self.formula,
            "formula": self.formula,
            "init": self.init,
            "skills": self.skills,
            "mode": self.mode,
            "search": self.search,
            "samples": self.samples,
            "eps": self.eps,
            "seed": self.seed,
            **{k: v for k, v in self.options if k in ("horizon", "precision")},
        }


@dataclass(frozen=True)
class JobsSpec:
    """A validated jobs file: its grid, scalars and where it came from."""

    grid: dict[str, list[Any]]
    scalars: dict[str, Any]
    source: str = "<jobs>"
    base: Path = Path(".")

    @staticmethod
    def load(path: str | Path) -> JobsSpec:
        """Reads and validates a jobs file."""
        p = Path(path)
        try:
            text = p.read_text()
        except OSError as e:
            raise JobsFileError("(file)", f"cannot read: {e.strerror or e}", str(p)) from e
        return JobsSpec.from_toml(text, source=str(p), base=p.resolve().parent)

    @staticmethod
    def from_toml(text: str, source: str = "<jobs>", base: Path | None = None) -> JobsSpec:
        """Parses and validates jobs-file text."""
        try:
            doc = tomllib.loads(text)
        except tomllib.TOMLDecodeError as e:
            raise JobsFileError("(syntax)", str(e), source) from e
        return JobsSpec.from_dict(doc, source, base)

    @staticmethod
    def from_dict(
        doc: dict[str, Any], source: str = "<jobs>", base: Path | None = None
    ) -> JobsSpec:
        """Validates a parsed jobs file (see the module docs for the keys)."""
        known = set(GRID_KEYS) | set(SCALAR_DEFAULTS)
        for key in doc:
            if key not in known:
                raise JobsFileError(key, f"unknown key (known: {', '.join(sorted(known))})", source)
        for key in REQUIRED:
            if key not in doc:
                raise JobsFileError(key, "missing (required: " + ", ".join(REQUIRED) + ")", source)
        grid: dict[str, list[Any]] = {}
        for key in GRID_KEYS:
            values = doc.get(key, GRID_DEFAULTS.get(key))
            if not isinstance(values, list):
                raise JobsFileError(key, f"must be a list, got {_kind(values)}", source)
            if not values:
                raise JobsFileError(key, "is empty: the product of the grid has no job", source)
            check = _CHECKS[key]
            for i, v in enumerate(values):
                if (why := check(v)) is not None:
                    raise JobsFileError(f"{key}[{i}]", why, source)
                if v in values[:i]:
                    raise JobsFileError(
                        f"{key}[{i}]", f"duplicates {key}[{values.index(v)}]", source
                    )
            grid[key] = list(values)
        scalars = dict(SCALAR_DEFAULTS)
        for key in SCALAR_DEFAULTS:
            if key in doc:
                if (why := _SCALAR_CHECKS[key](doc[key])) is not None:
                    raise JobsFileError(key, why, source)
                scalars[key] = doc[key]
        return JobsSpec(grid, scalars, source, base if base is not None else Path("."))

    def size(self) -> int:
        """The number of jobs (the product of the grid's lengths)."""
        return math.prod(len(v) for v in self.grid.values())

    def jobs(self) -> tuple[list[Job], dict[str, Payload]]:
        """Loads the scenarios and skills and expands the grid: the jobs (with ids, in grid
        order) and the payloads they refer to. Raises :class:`JobsFileError` naming the entry
        when a scenario does not load, a task does not parse or a skill set is missing."""
        jobs: list[Job] = []
        payloads: dict[str, Payload] = {}
        options = tuple(
            (k, tuple(v) if isinstance(v, list) else v)
            for k, v in sorted(self.scalars.items())
            if k != "name"
        )
        for i, label in enumerate(self.grid["scenarios"]):
            sc = self._scenario(i, label)
            tasks = [self._task(k, t, sc, label) for k, t in enumerate(self.grid["tasks"])]
            sc = self._with_boxes(sc, label)
            for s, skills_label in enumerate(self.grid["skills"]):
                payload = self._payload(s, skills_label, sc, label)
                payloads[payload.key] = payload
                hashes = tuple((x.name, x.hash) for x in payload.skills)
                rest = itertools.product(
                    tasks,
                    self.grid["inits"],
                    self.grid["modes"],
                    self.grid["searches"],
                    self.grid["samples"],
                    self.grid["eps"],
                    self.grid["seeds"],
                )
                for (task, name, formula, own), init, mode, search, m, eps, seed in rest:
                    init_name = self._init_name(init, own, task)
                    box = sc.initial_sets[init_name]
                    job = Job(
                        scenario=label,
                        scenario_name=sc.name,
                        scenario_hash=sc.hash,
                        payload=payload.key,
                        task=task,
                        task_name=name,
                        formula=formula,
                        init=init_name,
                        init_box=(tuple(box.lower.tolist()), tuple(box.upper.tolist())),
                        skills=skills_label,
                        skill_hashes=hashes,
                        mode=mode,
                        search=search,
                        samples=int(m),
                        eps=float(eps),
                        seed=int(seed),
                        options=options,
                    )
                    jobs.append(job.with_id())
        return jobs, payloads

    # -- the pieces of the expansion ---------------------------------------------------------

    def _path(self, text: str) -> Path:
        p = Path(text)
        return p if p.is_absolute() else self.base / p

    def _scenario(self, i: int, label: str) -> Scenario:
        try:
            if label in Scenario.builtin_names():
                return as_scenario(label)
            return Scenario.load(self._path(label))
        except (SkillweaveError, OSError) as e:
            raise JobsFileError(
                f"scenarios[{i}]", f"scenario {label!r} does not load: {e}", self.source
            ) from e

    def _task(
        self, k: int, entry: str | dict[str, Any], sc: Scenario, label: str
    ) -> tuple[str, str | None, str, str | None]:
        """(what verify takes, task name or None, formula, own initial set or None)."""
        if isinstance(entry, str) and entry in sc.tasks:
            t = sc.tasks[entry]
            return entry, entry, t.formula, t.init
        formula = entry if isinstance(entry, str) else str(entry["formula"])
        own = None if isinstance(entry, str) else entry.get("init")
        try:
            ltl.parse(formula, scenario=sc)
        except SkillweaveError as e:
            raise JobsFileError(
                f"tasks[{k}]",
                f"not a task of scenario {label!r} and not a formula over its regions: {e}",
                self.source,
            ) from e
        if own is not None and own not in sc.initial_sets:
            raise JobsFileError(
                f"tasks[{k}].init",
                f"{own!r} is not an initial set of scenario {label!r}: {sorted(sc.initial_sets)}",
                self.source,
            )
        if own is None and "task" in self.grid["inits"]:
            raise JobsFileError(
                f"tasks[{k}]",
                "a formula has no initial set of its own: give {formula = ..., init = ...} or "
                'list named sets in `inits` instead of "task"',
                self.source,
            )
        return formula, None, formula, own

    def _with_boxes(self, sc: Scenario, label: str) -> Scenario:
        boxes = [(i, b) for i, b in enumerate(self.grid["inits"]) if isinstance(b, dict)]
        for i, init in enumerate(self.grid["inits"]):
            if isinstance(init, str) and init != "task" and init not in sc.initial_sets:
                raise JobsFileError(
                    f"inits[{i}]",
                    f"{init!r} is not an initial set of scenario {label!r}: "
                    f"{sorted(sc.initial_sets)}",
                    self.source,
                )
        if not boxes:
            return sc
        text = sc.to_toml()
        for i, b in boxes:
            if b["name"] in sc.initial_sets:
                raise JobsFileError(
                    f"inits[{i}].name",
                    f"{b['name']!r} is already an initial set of {label!r}",
                    self.source,
                )
            lower = ", ".join(repr(float(v)) for v in b["lower"])
            upper = ", ".join(repr(float(v)) for v in b["upper"])
            text += f'\n[initial_sets."{b["name"]}"]\nlower = [{lower}]\nupper = [{upper}]\n'
        try:
            out = Scenario.from_toml(text, source=f"{label} with the boxes of `inits`")
        except SkillweaveError as e:
            raise JobsFileError(
                "inits", f"a box does not fit scenario {label!r}: {e}", self.source
            ) from e
        if out.hash != sc.hash:  # initial sets are not part of the hash: a safety net
            raise JobsFileError(
                "inits", f"adding the boxes changed scenario {label!r}", self.source
            )
        return out

    def _init_name(self, init: str | dict[str, Any], own: str | None, task: str) -> str:
        if isinstance(init, dict):
            return str(init["name"])
        if init == "task":
            assert own is not None, task  # _task refused formulas without their own set
            return own
        return init

    def _payload(self, s: int, entry: str, sc: Scenario, label: str) -> Payload:
        spec: str | Path | None
        spec = None if entry == "default" else "goto" if entry == "goto" else self._path(entry)
        try:
            found = skills_for(sc, spec)
            folder = spec if isinstance(spec, Path) else SKILLS_ROOT / sc.name
            candidates = sorted(folder.glob("*.safetensors")) if folder.is_dir() else []
            candidates += [Path(p) for p in sc.skills.values()]
            return Payload.of(sc, sources(found.skills, candidates), found.folder)
        except (SkillweaveError, OSError) as e:
            raise JobsFileError(
                f"skills[{s}]", f"skill set {entry!r} of scenario {label!r}: {e}", self.source
            ) from e


def _kind(v: Any) -> str:
    return type(v).__name__


def _is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _number(v: Any) -> bool:
    return (_is_int(v) or isinstance(v, float)) and math.isfinite(v)


def _str_check(what: str) -> Callable[[Any], str | None]:
    return lambda v: None if isinstance(v, str) and v else f"must be {what}, got {v!r}"


def _choice(options: tuple[str, ...]) -> Callable[[Any], str | None]:
    return lambda v: None if v in options else f"must be one of {list(options)}, got {v!r}"


def _task_check(v: Any) -> str | None:
    if isinstance(v, str) and v.strip():
        return None
    if isinstance(v, dict):
        if unknown := sorted(set(v) - {"formula", "init"}):
            return f"unknown key {unknown[0]!r} (a task table has: formula, init)"
        if isinstance(v.get("formula"), str) and isinstance(v.get("init", ""), str):
            return None
    return f"must be a task name, LTL text or {{formula = ..., init = ...}}, got {v!r}"


def _init_check(v: Any) -> str | None:
    if isinstance(v, str) and v:
        return None
    if isinstance(v, dict):
        if unknown := sorted(set(v) - {"name", "lower", "upper"}):
            return f"unknown key {unknown[0]!r} (a box has: name, lower, upper)"
        if not isinstance(v.get("name"), str) or not v.get("name"):
            return "a box needs a name"
        for side in ("lower", "upper"):
            x = v.get(side)
            if not isinstance(x, list) or len(x) != 3 or not all(_number(c) for c in x):
                return f"{side} must be 3 finite numbers (x, y, θ), got {x!r}"
        return None
    return f'must be "task", an initial set name or a box {{name, lower, upper}}, got {v!r}'


_CHECKS: dict[str, Callable[[Any], str | None]] = {
    "scenarios": _str_check("a built-in scenario name or a TOML path"),
    "tasks": _task_check,
    "inits": _init_check,
    "skills": _str_check('"default", "goto" or a folder of .safetensors files'),
    "modes": _choice(MODES),
    "searches": _choice(SEARCHES),
    "samples": lambda v: None if _is_int(v) and v >= 1 else f"must be an integer >= 1, got {v!r}",
    "eps": lambda v: None if _number(v) and v >= 0 else f"must be a number >= 0, got {v!r}",
    "seeds": lambda v: None if _is_int(v) and v >= 0 else f"must be an integer >= 0, got {v!r}",
}

_SCALAR_CHECKS: dict[str, Callable[[Any], str | None]] = {
    "horizon": lambda v: None if _is_int(v) and v >= 1 else f"must be an integer >= 1, got {v!r}",
    "precision": _choice(PRECISIONS),
    "record_hulls": lambda v: None if isinstance(v, bool) else f"must be true or false, got {v!r}",
    "max_runs": lambda v: None if _is_int(v) and v >= 1 else f"must be an integer >= 1, got {v!r}",
    "confidence": lambda v: (
        None if _number(v) and 0 < v < 1 else f"must be a number in (0, 1), got {v!r}"
    ),
    "prefix_lengths": lambda v: (
        None
        if isinstance(v, list) and all(_is_int(x) and x >= 1 for x in v)
        else f"must be a list of integers >= 1, got {v!r}"
    ),
    "name": lambda v: None if isinstance(v, str) else f"must be a string, got {v!r}",
}
