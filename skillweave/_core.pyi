"""Type stubs for the compiled extension module ``skillweave._core``.

Arrays are float64 numpy arrays unless stated; shapes are given as ``(N, 3)`` etc. A wrong shape or
a non-finite value raises :class:`ShapeError` naming the argument and the shape received.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from os import PathLike
from pathlib import Path
from typing import Any, ClassVar, Literal, final

import numpy as np
import numpy.typing as npt
from typing_extensions import Self

from skillweave._types import F64

__version__: str

Precision = Literal["f64", "f32"]
"""The arithmetic of a skill's network: "f64" (default) or "f32" (as torch evaluates it)."""

# ---------------------------------------------------------------------------------------------
# errors (src/python/errors.rs)
class SkillweaveError(ValueError): ...
class ScenarioError(SkillweaveError): ...
class FormulaError(SkillweaveError): ...
class AutomatonError(SkillweaveError): ...
class ShapeError(SkillweaveError): ...
class GeometryError(SkillweaveError): ...

class LimitError(SkillweaveError):
    """A size over its limit, refused before any work (see docs/limits.md)."""

    parameter: str
    value: int
    limit: int

class InputFileError(SkillweaveError):
    """An input file that is not a regular file, is over its size cap, or is not UTF-8."""

def set_limits(
    *, max_memory: int | str | None = None, max_dfa_work: int | str | None = None
) -> None:
    """Sets the memory budget (bytes or text like "32G") and the automaton work budget;
    "default" restores a default, None leaves it."""

def get_limits() -> dict[str, int]:
    """The current limits (max_memory, max_dfa_work and the fixed ones)."""

def read_input(path: str | PathLike[str], what: str) -> str:
    """Reads a regular text file of at most the cap of `what` (scenario, certificate, automaton,
    skill); InputFileError for a device, FIFO, directory, too large or non-UTF-8 file."""

# ---------------------------------------------------------------------------------------------
# dynamics (src/python/dynamics.rs)
@final
class RobotParams:
    """Unicycle parameters: input bounds, sampling time, noise bound V, robot radius."""

    u1_max: float
    u2_max: float
    tau: float
    noise_bound: float
    radius: float
    def __new__(
        cls,
        u1_max: float = 0.22,
        u2_max: float = 0.15,
        tau: float = 1.0,
        noise_bound: float = 0.002,
        radius: float = 0.0,
    ) -> Self: ...
    def __eq__(self, other: object, /) -> bool: ...
    __hash__: ClassVar[None]  # type: ignore[assignment]  # compared by value, unhashable

def sinc(z: float) -> float: ...
def project_inputs(actions: F64, params: RobotParams) -> F64:
    """Proj_U: clip (N, 2) inputs (u1, u2) to the bounds."""

def step(states: F64, inputs: F64, noise: F64 | None, params: RobotParams) -> F64:
    """One exact-discretised unicycle step for (N, 3) states and (N, 2) physical inputs
    (projected first); ``noise`` is (N, 3) or None for noise-free. Returns new (N, 3) states.

    The position increment is ``u1*tau*sinc(u2*tau/2)*(cos, sin)(theta + u2*tau/2)``: the paper's
    equation for tau = 1 (the default), exact for any tau."""

@final
class Simulator:
    """N robots with their own seeded noise stream (ChaCha), stepped in one call."""

    def __new__(cls, params: RobotParams, num_robots: int, seed: int = 0) -> Self: ...
    @property
    def num_robots(self) -> int: ...
    @property
    def states(self) -> F64: ...
    def set_states(self, states: F64) -> None: ...
    def reseed(self, seed: int) -> None: ...
    def step(self, inputs: F64, noise: bool = True) -> F64:
        """Steps every robot with (N, 2) physical inputs; returns the new (N, 3) states."""

# ---------------------------------------------------------------------------------------------
# geometry / scenario (src/python/geometry.rs, src/python/scenario.rs)
@final
class Region:
    name: str
    kind: str | None  # "target", "obstacle" or None
    @property
    def vertices(self) -> F64:
        """(K, 2) counter-clockwise polygon vertices (a rectangle has 4)."""
    @property
    def centroid(self) -> tuple[float, float]: ...
    def contains(self, x: float, y: float, margin: float = 0.0) -> bool:
        """Point in the region offset by ``margin`` (negative shrinks, positive inflates)."""
    def signed_distance(self, x: float, y: float) -> float:
        """Negative inside, positive outside (Euclidean)."""
    def signed_distances(self, positions: F64) -> F64:
        """(N, 2) positions -> (N,) signed distances; ShapeError for another shape or NaN."""

@final
class InitialSet:
    name: str
    @property
    def lower(self) -> F64: ...  # (3,)
    @property
    def upper(self) -> F64: ...  # (3,)
    def sample(self, n: int, seed: int) -> F64:
        """(n, 3) states uniform in the box."""

@final
class Task:
    name: str
    formula: str
    init: str
    description: str

@final
class Scenario:
    """A validated scenario: workspace, regions, robot, initial sets, tasks, skills."""

    @staticmethod
    def builtin(name: str) -> Scenario: ...
    @staticmethod
    def builtin_names() -> list[str]: ...
    @staticmethod
    def load(path: str | PathLike[str]) -> Scenario: ...
    @staticmethod
    def from_toml(text: str, source: str = "<string>") -> Scenario: ...
    def to_toml(self) -> str: ...
    def difference(self, other: Scenario) -> str | None:
        """The first physical difference from ``other`` (workspace, robot, regions) in words,
        e.g. ``region `table` (regions[3]): `rect` changed from [...] to [...]``; None when both
        have the same :attr:`hash`."""
    @property
    def source(self) -> str:
        """Where it was read from (a path, ``builtin:NAME`` or ``<string>``)."""
    name: str
    description: str
    @property
    def hash(self) -> str:
        """Hex digest of the canonical scenario content (what skills are bound to): SHA-256 (64
        hex chars) of the workspace, outside_is_collision, robot parameters and regions (name,
        kind, shape). Independent of TOML formatting; name, description, initial sets, tasks and
        skills are not part of it."""
    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """Workspace (xmin, xmax, ymin, ymax)."""
    @property
    def robot(self) -> RobotParams: ...
    @property
    def outside_is_collision(self) -> bool: ...
    @property
    def regions(self) -> list[Region]: ...
    @property
    def region_names(self) -> list[str]: ...
    def region(self, name: str) -> Region: ...
    @property
    def initial_sets(self) -> dict[str, InitialSet]: ...
    @property
    def tasks(self) -> dict[str, Task]: ...
    @property
    def skills(self) -> dict[str, str]:
        """Skill name -> path of its exported weights (relative paths resolved to the file)."""
    def label(self, x: float, y: float, rule: str = "exact") -> frozenset[str]:
        """L(x): regions containing the point. ``rule``: "exact" (no radius), "reach" (regions
        shrunk by the robot radius) or "avoid" (inflated by it)."""
    def label_matrix(self, positions: F64, rule: str = "exact") -> npt.NDArray[np.bool_]:
        """(N, 2) positions -> (N, R) membership, columns in ``region_names`` order."""
    def in_collision(
        self, positions: F64, avoid: Sequence[str] | None = None
    ) -> npt.NDArray[np.bool_]:
        """(N,) collision flags: inside an avoided region inflated by the radius (default: the
        regions of kind "obstacle"), or outside the workspace when that counts as a collision."""
    def sample_free(
        self, n: int, seed: int, avoid: Sequence[str] | None = None, exclude: Sequence[str] = ()
    ) -> F64:
        """(n, 3) states uniform over the free workspace (not in collision, not in ``exclude``
        regions shrunk by the radius), heading uniform in [-pi, pi)."""
    def realisable_labels(self) -> list[frozenset[str]]:
        """Every set of regions for which some point of the workspace lies in exactly those
        (exact rule, regions closed: regions that touch give their union). Sorted by bitmask."""

# ---------------------------------------------------------------------------------------------
# observation (src/python/observation.rs)
@final
class ObservationTransform:
    """The skill observation, computed identically for training, inference and verification.

    id "goal_relative_v1": [x1, x2, cos(theta), sin(theta), gx_body, gy_body] where (gx, gy)_body
    is the goal region's centroid minus the position, rotated into the robot frame (by -theta)."""

    id: str
    dim: int
    def __new__(cls, scenario: Scenario, goal: str, id: str = "goal_relative_v1") -> Self: ...
    @property
    def goal(self) -> str: ...
    @property
    def params(self) -> dict[str, float]: ...
    def __call__(self, states: F64) -> F64:
        """(N, 3) states -> (N, dim) observations."""

# ---------------------------------------------------------------------------------------------
# envcore (src/python/envcore.rs)
@final
class RewardConfig:
    """Shaped reward of the reach env, per step:
    progress * (d_prev - d) + reach_bonus on reaching, - collision_penalty on collision,
    - time_penalty always, + stay_bonus per step inside the goal when not terminating on goal.

    d is the distance to the goal centroid; "reaching" = position in the goal shrunk by the
    radius. With terminate_on_goal the bonus comes on the terminating step (also for an episode
    started inside); without it, on entering the goal."""

    progress: float
    reach_bonus: float
    collision_penalty: float
    time_penalty: float
    stay_bonus: float
    terminate_on_goal: bool
    def __new__(
        cls,
        progress: float = 10.0,
        reach_bonus: float = 10.0,
        collision_penalty: float = 10.0,
        time_penalty: float = 0.01,
        stay_bonus: float = 0.0,
        terminate_on_goal: bool = True,
    ) -> Self: ...

@final
class ReachCore:
    """N reach-a-goal episodes stepped together in Rust (same-step autoreset).

    Actions are in [-1, 1]^2 (clipped) and scaled to the input bounds: u = a * (u1_max, u2_max).
    Start states: uniform over the free workspace outside the goal, or from ``init_set``."""

    def __new__(
        cls,
        scenario: Scenario,
        goal: str,
        num_envs: int,
        seed: int = 0,
        max_steps: int = 200,
        avoid: Sequence[str] | None = None,
        reward: RewardConfig | None = None,
        noise: bool = True,
        init_set: str | None = None,
    ) -> Self: ...
    @property
    def num_envs(self) -> int: ...
    @property
    def obs_dim(self) -> int: ...
    @property
    def transform(self) -> ObservationTransform: ...
    @property
    def states(self) -> F64: ...
    @property
    def elapsed(self) -> npt.NDArray[np.int64]: ...
    def seed(self, seed: int) -> None:
        """Reseeds both the start-state and the noise streams."""
    def reset(self, states: F64 | None = None) -> F64:
        """Resets every episode (to the given (N, 3) states if any); returns (N, obs_dim)."""
    def reset_one(self, index: int, state: F64 | None = None) -> F64: ...
    def step(
        self, actions: F64
    ) -> tuple[
        F64,
        F64,
        npt.NDArray[np.bool_],
        npt.NDArray[np.bool_],
        F64,
        npt.NDArray[np.bool_],
        npt.NDArray[np.bool_],
    ]:
        """Steps all episodes. Returns (obs, reward, terminated, truncated, final_obs, reached,
        collided). Finished episodes are reset in the same call: ``obs`` holds their new first
        observation and ``final_obs`` (N, obs_dim) their last one (zeros elsewhere)."""

@final
class TaskCore:
    """One robot in the scenario with no built-in goal: the Task env's stepping and labelling.

    Actions in [-1, 1]^2 scaled as in ReachCore. ``step`` returns (state (3,), label bitmask as a
    list of region names, collided). The label applies the radius by kind: regions of kind
    "target" shrunk, "obstacle" inflated, kind-less exact; ``collided`` = inside an obstacle
    inflated by the radius, or outside the shrunk workspace when that counts."""

    def __new__(cls, scenario: Scenario, seed: int = 0, noise: bool = True) -> Self: ...
    @property
    def state(self) -> F64: ...
    def seed(self, seed: int) -> None: ...
    def reset(self, state: F64) -> F64: ...
    def step(self, action: F64) -> tuple[F64, list[str], bool]: ...

# ---- policy (src/python/policy.rs)
class SkillError(SkillweaveError): ...

@final
class Skill:
    """A validated skill file (safetensors weights + metadata), evaluated in Rust in float64.

    Loading raises :class:`SkillError` naming the tensor or metadata field at fault (unknown
    activation, layer shapes that do not chain, a missing tensor, NaN/inf weights, an observation
    size that does not fit the transform, another scenario's hash, a truncated file, ...)."""

    @staticmethod
    def load(path: str | PathLike[str], scenario_hash: str | None = None) -> Skill: ...
    @staticmethod
    def from_bytes(data: bytes, scenario_hash: str | None = None) -> Skill: ...
    @staticmethod
    def from_arrays(
        weights: Sequence[npt.ArrayLike],
        biases: Sequence[npt.ArrayLike],
        metadata: Mapping[str, object],
        scenario_hash: str | None = None,
    ) -> Skill:
        """A validated skill from its layers ((out, in) weights, (out,) biases; stored as float32)
        and its metadata document: the skill format's only writer (``save``, ``to_bytes``)."""
    def save(self, path: str | PathLike[str]) -> Path:
        """Writes the skill file whole or not at all (creating parent folders); the path."""
    def to_bytes(self) -> bytes:
        """The skill re-encoded as a .safetensors file (float32 weights)."""
    def __reduce__(self) -> tuple[object, tuple[bytes]]:
        """Pickles as the file bytes."""
    @property
    def metadata(self) -> dict[str, object]:
        """The metadata document (format_version, activation, layer_sizes, observation, action,
        goal, scenario_hash, training)."""
    @property
    def obs_dim(self) -> int: ...
    @property
    def action_dim(self) -> int: ...
    @property
    def layer_sizes(self) -> list[int]: ...
    @property
    def activation(self) -> str: ...  # "relu" | "tanh"
    @property
    def action_kind(self) -> str: ...  # "clip" | "tanh_squash"
    @property
    def observation_id(self) -> str: ...
    @property
    def goal(self) -> str: ...
    @property
    def scenario_hash(self) -> str: ...
    def evaluate(self, observations: npt.ArrayLike, *, precision: Precision = "f64") -> F64:
        """(M, obs_dim) raw observations -> (M, 2) actions in the action box, equal to SB3's
        ``predict(normalize_obs(obs), deterministic=True)``; the network in ``precision``
        ("f64", or "f32" as torch runs it; another value raises SkillError). GIL released."""
    def skill_action(
        self, states: npt.ArrayLike, u_max: tuple[float, float], *, precision: Precision = "f64"
    ) -> F64:
        """(M, 3) states -> (M, 2) physical inputs ``a * u_max`` through the skill's observation
        transform (goal_relative_v1 with the goal point in the metadata); the network in
        ``precision``. GIL released."""
    def lipschitz_bound(
        self,
        workspace: tuple[float, float, float, float] | None = None,
        u_max: tuple[float, float] | None = None,
    ) -> float:
        """Sound Lipschitz upper bound (Euclidean norms) of observation -> action; with
        ``workspace`` (xmin, xmax, ymin, ymax) the domain is states with positions in that box, with
        ``u_max`` the codomain is physical inputs. Derivation: docs/lipschitz.md."""
    def lipschitz_report(
        self,
        workspace: tuple[float, float, float, float] | None = None,
        u_max: tuple[float, float] | None = None,
    ) -> dict[str, float | list[float]]:
        """The factors: observation, layers (per-layer norm bounds), network, total."""

SKILL_FORMAT_VERSION: int
"""The skill file format version the core reads and writes."""
SKILL_METADATA_KEY: str
"""The ``__metadata__`` key holding a skill's JSON document."""
OBSERVATION_DIMS: dict[str, int]
"""The observation transforms the core knows, with their dimensions."""

def load_skill(path: str | PathLike[str], scenario_hash: str | None = None) -> Skill:
    """``Skill.load``."""

SIMD_ENV: str

def simd_path() -> str:
    """The network kernel's SIMD path: ``"scalar"``, ``"avx2"`` or ``"avx512"`` (the one
    ``SKILLWEAVE_SIMD`` names, else the widest the CPU has); ``ParameterError`` where the setting
    is not a path name or names one the CPU lacks."""

def simd_paths() -> list[str]:
    """The SIMD paths this CPU has, narrowest first."""

def madd_peak(
    precision: Literal["f64", "f32"] = "f64", threads: int = 1, seconds: float = 0.2
) -> dict[str, Any]:
    """The machine's fused multiply-add rate on the network kernel's path, measured now:
    independent register-resident chains in ``precision`` on ``threads`` threads for about
    ``seconds`` (GIL released). Keys: ``path``, ``precision``, ``threads``, ``seconds``,
    ``per_second`` (all threads) and ``per_thread``. ``ParameterError`` naming ``threads``,
    ``seconds``, ``precision`` or the SIMD setting when one is invalid."""

# ---------------------------------------------------------------------------------------------
# ---- ltl / dfa (src/python/ltl.rs, src/python/dfa.rs)
# Formula errors raise FormulaError with a ``span`` attribute: the (start, end) byte range.
@final
class Formula:
    """A parsed LTL formula (Spot syntax; the paper's Unicode ¬ ∧ ∨ → ↔ ◇ □ ○ also accepted)."""

    def __copy__(self) -> Self: ...
    def __deepcopy__(self, memo: object, /) -> Self: ...
    @property
    def is_cosafe(self) -> bool: ...
    @property
    def cosafety_error(self) -> str | None: ...
    @property
    def propositions(self) -> list[str]:
        """Sorted; letter bit i of the DFA is propositions[i]."""
    def nnf(self) -> str: ...
    def to_dfa(self, realisable: Sequence[Iterable[str]] | None = None) -> Dfa: ...
    def __eq__(self, other: object, /) -> bool: ...
    def __hash__(self) -> int: ...

def parse(text: str, propositions: Sequence[str] | None = None) -> Formula: ...
def to_dfa(
    formula: str | Formula,
    realisable: Sequence[Iterable[str]] | None = None,
    propositions: Sequence[str] | None = None,
) -> Dfa: ...
def dfa_from_hoa(text: str, propositions: Sequence[str] | None = None) -> Dfa:
    """A deterministic HOA v1 automaton (explicit labels, terminal state-based acceptance;
    completed with a sink) as its minimal DFA; ``AutomatonError`` names the offending line."""

@final
class Guard:
    """A propositional guard printed as a small DNF ("l1 & !l4 | l2")."""

    def holds(self, label: Iterable[str]) -> bool: ...
    def holds_matrix(
        self, membership: npt.NDArray[np.bool_], region_names: Sequence[str]
    ) -> npt.NDArray[np.bool_]:
        """(N, R) membership (columns named by region_names) -> (N,) guard values."""
    @property
    def cubes(self) -> list[tuple[frozenset[str], frozenset[str]]]:
        """(positive regions, negated regions) per conjunction."""
    @property
    def positive(self) -> frozenset[str]: ...
    @property
    def is_true(self) -> bool: ...
    @property
    def is_false(self) -> bool: ...

@final
class ReachAvoidEdge:
    """Sub-task q -> q': stay in X_{q->q} (None: no self-loop, H = 1) until X_{q->q'}."""

    @property
    def source(self) -> int: ...
    @property
    def target(self) -> int: ...
    @property
    def stay(self) -> Guard | None: ...
    @property
    def reach(self) -> Guard: ...
    @property
    def candidates(self) -> list[str]: ...
    @property
    def has_self_loop(self) -> bool: ...

@final
class Unrolled:
    """D' unrolled along simple paths: a tree, node 0 replicates q0."""

    def __len__(self) -> int: ...
    @property
    def states(self) -> list[int]: ...
    @property
    def parents(self) -> list[int | None]: ...
    @property
    def edges(self) -> list[int | None]:
        """Index into Dfa.decompose() of each node's incoming edge."""
    def children(self, node: int) -> list[int]: ...
    def path(self, node: int) -> list[int]: ...

@final
class Dfa:
    """Minimal DFA of the good prefixes; complete unless pruned, accepting state absorbing."""

    def __copy__(self) -> Self: ...
    def __deepcopy__(self, memo: object, /) -> Self: ...
    @property
    def states(self) -> list[int]: ...
    @property
    def num_states(self) -> int: ...
    @property
    def initial(self) -> int: ...
    @property
    def accepting(self) -> list[int]: ...
    @property
    def sink(self) -> int | None: ...
    @property
    def propositions(self) -> list[str]: ...
    @property
    def is_pruned(self) -> bool: ...
    def transitions(self) -> list[tuple[int, int, str]]: ...
    def guard(self, source: int, target: int) -> Guard | None: ...
    def successors(self, q: int) -> list[int]: ...
    def is_live(self, q: int) -> bool:
        """Whether acceptance is reachable from q (pruning can leave dead states)."""
    def accepts(self, word: Sequence[Iterable[str]]) -> bool:
        """Whether the word is a good prefix (a pruned DFA rejects words it has no edge for)."""
    def step(self, q: int, label: Iterable[str]) -> int | None: ...
    def prune(self, realisable: Sequence[Iterable[str]]) -> Dfa: ...
    def decompose(self) -> list[ReachAvoidEdge]: ...
    def unroll(self, limit: int = 100000) -> Unrolled: ...
    def to_dot(self) -> str: ...
    def to_hoa(self, propositions: Sequence[str] | None = None, name: str | None = None) -> str:
        """HOA v1 text: state-based Büchi acceptance, explicit labels over ``propositions``
        (default: the DFA's; a superset such as a scenario's regions is allowed)."""
    def render(self, path: str | PathLike[str]) -> None:
        """.png/.svg/.pdf via Graphviz dot, or .dot text."""

# ---- reach (src/python/reach.rs)
# The ε-RandUP reachability engine. Guards are DNF lists of (positive names, negative names).
GuardSpec = Sequence[tuple[Sequence[str], Sequence[str]]]

class ReachError(SkillweaveError): ...

@final
class GoToPoint:
    """Go to a point with saturation: e = goal offset (radially clipped to max_distance) in the
    robot frame, u1 = k_lin * clip(e_x - cone*|e_y|, 0 or -c_lin, c_lin),
    u2 = k_ang * clip(e_y, -c_ang, c_ang). Has an analytic Lipschitz bound."""

    def __new__(
        cls,
        goal: tuple[float, float] | F64,
        max_distance: float = 7.5,
        k_lin: float = 1.0,
        k_ang: float = 1.0,
        c_lin: float = 0.22,
        c_ang: float = 0.15,
        forward_only: bool = True,
        cone: float = 0.0,
    ) -> Self: ...
    @property
    def lipschitz_bound(self) -> float: ...
    def __call__(self, states: F64) -> F64:
        """(N, 3) states -> (N, 2) physical inputs (before Proj_U)."""

@final
class ConstantInput:
    """A constant input (u1, u2); Lipschitz constant 0."""

    def __new__(cls, u1: float, u2: float) -> Self: ...
    @property
    def lipschitz_bound(self) -> float: ...

@final
class ReachSet:
    """A box of states or an epsilon-padded convex hull (in scaled coordinates)."""

    @staticmethod
    def box(lower: F64 | Sequence[float], upper: F64 | Sequence[float]) -> ReachSet: ...
    @staticmethod
    def padded_hull(
        points: F64, epsilon: float, scaling: tuple[float, float] = (1.0, 1.0)
    ) -> ReachSet: ...
    @property
    def kind(self) -> str:
        """Either "box" or "padded"."""
    @property
    def vertices(self) -> F64:
        """(K, 3) physical vertices (box corners or hull vertices)."""
    @property
    def polygon(self) -> F64:
        """(K, 2) counter-clockwise projected polygon (before the disc padding)."""
    @property
    def padding(self) -> float:
        """Radius of the disc padding of the projected polygon (0 for a box)."""
    @property
    def epsilon(self) -> float | None: ...
    @property
    def scaling(self) -> tuple[float, float] | None: ...
    @property
    def hull_kind(self) -> str | None:
        """One of "solid", "flat", "linear", "fallback" (None for a box)."""
    @property
    def volume(self) -> float: ...
    def contains(self, states: F64) -> npt.NDArray[np.bool_]: ...
    def sample(self, n: int, seed: int = 0) -> F64: ...

@final
class ReachStep:
    @property
    def step(self) -> int: ...
    @property
    def vertices(self) -> F64: ...
    @property
    def polygon(self) -> F64: ...
    @property
    def padding(self) -> float: ...
    @property
    def set(self) -> ReachSet: ...
    @property
    def answers(self) -> dict[str, str]:
        """Region name -> "inside" | "disjoint" | "undetermined"."""
    @property
    def clearances(self) -> dict[str, float]:
        """Region name -> distance by which the padded set misses the region inflated by the
        robot radius (<= 0: they meet; > 0 for the "disjoint" answer)."""
    @property
    def in_workspace(self) -> bool | None: ...
    @property
    def stay(self) -> bool | None: ...
    @property
    def reach(self) -> bool | None: ...
    @property
    def acceptance(self) -> float | None: ...

@final
class ReachResult:
    @property
    def mode(self) -> str: ...
    @property
    def verified(self) -> bool: ...
    @property
    def horizon(self) -> int | None: ...
    @property
    def verdict(self) -> dict[str, object]:
        """kind: "verified" (horizon) | "failed" (step, check, regions, leaves_workspace, reason)
        | "not_reached" (horizon_bound)."""
    @property
    def steps(self) -> list[ReachStep]: ...
    @property
    def final_set(self) -> ReachSet | None: ...
    @property
    def particles(self) -> F64 | None: ...
    @property
    def probability(self) -> dict[str, object]:
        """kind: "theorem" (per_step, combined, lipschitz, delta_lipschitz, boundary_condition)
        | "no_lipschitz_bound" | "paper_convention" (per_set, sets, value). Vacuous -> None."""
    @property
    def timings(self) -> dict[str, float]:
        """Seconds: sampling, network, dynamics, hull, checks, total."""
    @property
    def region_names(self) -> list[str]: ...
    @property
    def params(self) -> ReachParams:
        """The parameters the run used (the defaults filled in)."""

def reach(
    scenario: Scenario,
    law: GoToPoint | ConstantInput | Skill | ComposeSkill | str | PathLike[str],
    start: ReachSet | F64,
    reach: GuardSpec,
    stay: GuardSpec | None = None,
    *,
    params: ReachParams | None = None,
    progress: Callable[[int, int, float], bool | None] | None = None,
    precision: Precision = "f64",
    lipschitz: Literal["global", "local"] = "global",
    **overrides: Any,
) -> ReachResult:
    """Decides one DFA transition (GIL released). ``law``: a hand-written law, a loaded Skill
    (driven with the scenario's input bounds; its scenario hash is checked by
    ``load_skill(path, scenario_hash)`` at load, not here, so a skill may be tried on a variant of
    its scenario), a ComposeSkill, or a skill file path (checked against the scenario's hash:
    SkillFileError); a skill that does not fit the robot or workspace raises SkillError before
    anything is computed. ``start``: a ReachSet, or (M, 3) particles in trajectory mode. The
    parameters are ``params`` (default: the core's) with the keyword ``overrides`` (the
    ReachParams fields: ``num_samples``, ``epsilon``, ...), checked as ``ReachParams(...)``
    checks them (ParameterError). ``progress(step, horizon, elapsed)``: False cancels
    (ReachError), an exception cancels and is re-raised. ``precision``: the arithmetic of a
    skill's network ("f64", or "f32" as torch runs it; a hand-written law ignores it); "f32" in
    step mode, or another value, raises ParameterError."""

def reach_sample_size(
    set: ReachSet,
    epsilon: float,
    lipschitz: float,
    delta: float,
    scaling: tuple[float, float] = (1.0, 1.0),
) -> int | None:
    """Smallest M with delta_M <= delta for uniform sampling of ``set`` (None: no finite M)."""

def convex_hull_3d(points: F64) -> F64:
    """(N, 3) points -> (K, 3) hull vertices (robust to degenerate input)."""

# ---------------------------------------------------------------------------------------------
# slip: the sim-to-real gap, one slipping wheel (src/python/slip.rs)
TURTLEBOT3_WHEEL_RADIUS: float
"""TurtleBot3 Waffle Pi wheel radius r = 0.033 m."""
TURTLEBOT3_TRACK: float
"""TurtleBot3 Waffle Pi track (wheel separation) b = 0.287 m."""

@final
class SlipModel:
    """A differential drive (v = r(ω_R + ω_L)/2, ω = r(ω_R − ω_L)/b) whose ``wheel`` ("left" or
    "right") delivers ``(1 - slip)`` of its commanded speed, ``slip`` in [0, 1]. Bad values raise
    :class:`SkillweaveError` naming the field. ``slip == 0`` is the nominal dynamics bit for bit."""

    def __new__(
        cls,
        slip: float = 0.0,
        wheel: str = "right",
        wheel_radius: float = 0.033,
        track: float = 0.287,
    ) -> Self: ...
    @property
    def slip(self) -> float: ...
    @property
    def wheel(self) -> str: ...
    @property
    def wheel_radius(self) -> float: ...
    @property
    def track(self) -> float: ...
    def wheel_speeds(self, inputs: npt.ArrayLike) -> F64:
        """(N, 2) wheel speeds [ω_L, ω_R] realising (N, 2) unicycle inputs (v, ω)."""
    def body_velocities(self, wheels: npt.ArrayLike) -> F64:
        """(N, 2) unicycle inputs (v, ω) of (N, 2) wheel speeds [ω_L, ω_R]."""
    def effective_inputs(self, inputs: npt.ArrayLike) -> F64:
        """(N, 2) delivered inputs (v', ω') for (N, 2) commands (used as given, not projected)."""
    def step(
        self,
        states: npt.ArrayLike,
        inputs: npt.ArrayLike,
        noise: npt.ArrayLike | None,
        params: RobotParams,
    ) -> F64:
        """Like :func:`step`: commands projected by Proj_U, passed through the slipping wheel, then
        the nominal exact discretisation plus the (N, 3) noise (or none)."""

@final
class SlipSimulator:
    """N slipping robots (one slip factor each, shape (N,)) with the nominal
    :class:`Simulator`'s seeded noise streams: all slips 0 reproduce it bit for bit."""

    def __new__(
        cls,
        params: RobotParams,
        slips: npt.ArrayLike,
        wheel: str = "right",
        seed: int = 0,
        wheel_radius: float = 0.033,
        track: float = 0.287,
    ) -> Self: ...
    @property
    def num_robots(self) -> int: ...
    @property
    def wheel(self) -> str: ...
    @property
    def slips(self) -> F64: ...
    def set_slips(self, slips: npt.ArrayLike) -> None: ...
    @property
    def states(self) -> F64: ...
    def set_states(self, states: npt.ArrayLike) -> None: ...
    def reseed(self, seed: int) -> None: ...
    def step(self, inputs: npt.ArrayLike, noise: bool = True) -> F64:
        """Steps every robot with (N, 2) physical commands; returns the new (N, 3) states."""

# ---------------------------------------------------------------------------------------------
# monitor: runtime assurance over certified sets (src/python/monitor.rs)
@final
class CertifiedTube:
    """The certified sets of a strategy in step order: ``sets[k]`` certifies the state after
    ``first_step + k`` steps. Each set is ``("box", lower(3), upper(3))`` (physical) or
    ``("hull", points(K, 3), epsilon)``: the convex hull of the physical ``points`` in the scaled
    coordinates ``S = diag(p, p, h)`` padded by ``epsilon`` there. Distances are measured in those
    scaled coordinates. Malformed sets raise :class:`GeometryError` (or :class:`ShapeError`)
    naming the set's index."""

    def __new__(
        cls,
        sets: Iterable[tuple[str, npt.ArrayLike, npt.ArrayLike | float]],
        first_step: int = 0,
        scaling_position: float = 1.0,
        scaling_heading: float = 1.0,
    ) -> Self: ...
    @staticmethod
    def from_certificate(certificate: Document | str) -> CertifiedTube:
        """The tube of a verified certificate (a document dict or JSON text, recorded with
        ``record_hulls``): the initial box X0 at step 0, then every leg's padded hulls in order
        (global step = Σ of the previous horizons + the step in the leg). A diagnosis, missing
        hulls or missing steps raise :class:`GeometryError` naming the field."""
    def __len__(self) -> int: ...
    @property
    def first_step(self) -> int: ...
    @property
    def last_step(self) -> int: ...
    @property
    def scaling(self) -> tuple[float, float]:
        """(position, heading) factors of S."""
    def kind(self, t: int) -> str | None:
        """ "box" or "hull" for R̄_t, None when step t is not certified."""
    def outline_points(self, t: int) -> F64 | None:
        """(K, 3) physical points whose hull, padded by ``position_padding(t)`` in the plane, is
        the position-plane projection of R̄_t."""
    def position_padding(self, t: int) -> float | None: ...
    def contains(self, t: int, states: npt.ArrayLike) -> npt.NDArray[np.bool_]:
        """(N,) exact membership of (N, 3) states in R̄_t (False when t is not certified)."""
    def distances(self, t: int, states: npt.ArrayLike) -> F64:
        """(N,) distance outside R̄_t: 0 inside, > 0 outside, NaN when t is not certified."""
    def distances_outside(self, trajectories: npt.ArrayLike) -> F64:
        """(N, S) distances for (N, S, 3) trajectories (x_0 first)."""
    def first_departures(self, trajectories: npt.ArrayLike) -> tuple[npt.NDArray[np.int64], F64]:
        """(steps, distances) of each robot's first departure; -1 and NaN when it never leaves."""

@final
class Monitor:
    """Online runtime-assurance monitor of N robots: ``observe(t, states)`` records each robot's
    first departure from R̄_t; ``fallback(inputs)`` stops (zero inputs) every fired robot.
    Uncertified steps (beyond the horizon) are not checked."""

    def __new__(cls, tube: CertifiedTube, num_robots: int) -> Self: ...
    @property
    def num_robots(self) -> int: ...
    def observe(self, t: int, states: npt.ArrayLike) -> int:
        """Checks (N, 3) states at step t; returns how many robots fired at this step."""
    def fallback(self, inputs: npt.ArrayLike) -> F64:
        """A copy of the (N, 2) inputs with the rows of fired robots set to zero."""
    @property
    def fired(self) -> npt.NDArray[np.bool_]: ...
    @property
    def alarm_steps(self) -> npt.NDArray[np.int64]:
        """(N,) step of the first departure, -1 when not fired."""
    @property
    def alarm_distances(self) -> F64:
        """(N,) distance outside at the first departure, NaN when not fired."""
    def reset(self) -> None: ...

# ---------------------------------------------------------------------------------------------
# BEGIN compose / certificate (src/python/compose.rs, src/python/certificate.rs)
class VerificationError(SkillweaveError): ...

class ParameterError(ReachError, VerificationError, SkillError):
    """A parameter value out of its range or unknown (epsilon, num_samples, horizon, mode,
    search, precision, ...), the same from every entry point; the message names it."""

class SkillFileError(SkillError, VerificationError):
    """A skill file that does not load or fit the scenario, the same from every entry point."""

Document = dict[str, Any]
"""A certificate/diagnosis document, check report or rollout statistics as plain data (the
typed classes are in :mod:`skillweave.certificate`)."""

@final
class ReachParams:
    """The parameters of one transition; unset fields are the core's defaults. ``samples`` and
    ``eps`` are read as aliases of ``num_samples`` and ``epsilon``. A bad value raises
    ParameterError."""

    def __new__(
        cls,
        *,
        num_samples: int | None = ...,
        epsilon: float | None = ...,
        horizon: int | None = ...,
        mode: str | None = ...,
        seed: int | None = ...,
        scaling: tuple[float, float] | None = ...,
        check_initial: bool | None = ...,
        confidence: float | None = ...,
        **aliases: Any,
    ) -> Self: ...
    def replace(self, **changes: Any) -> ReachParams: ...
    @property
    def num_samples(self) -> int: ...
    @property
    def epsilon(self) -> float: ...
    @property
    def horizon(self) -> int: ...
    @property
    def mode(self) -> str: ...
    @property
    def seed(self) -> int: ...
    @property
    def scaling(self) -> tuple[float, float]: ...
    @property
    def check_initial(self) -> bool: ...
    @property
    def confidence(self) -> float: ...
    def __eq__(self, other: object, /) -> bool: ...

@final
class VerifyOptions:
    """Every option of a verification; unset fields are the core's defaults (``samples`` and
    ``eps`` are read as aliases). A bad value raises ParameterError."""

    def __new__(
        cls,
        *,
        num_samples: int | None = ...,
        epsilon: float | None = ...,
        horizon: int | None = ...,
        mode: str | None = ...,
        seed: int | None = ...,
        scaling: tuple[float, float] | None = ...,
        confidence: float | None = ...,
        search: str | None = ...,
        prefix_lengths: Sequence[int] | None = ...,
        max_runs: int | None = ...,
        record_hulls: bool | None = ...,
        precision: Precision | None = ...,
        proof_grid: tuple[int, int, int] | None = ...,
        proof_max_pieces: int | None = ...,
        proof_max_errors: int | None = ...,
        lipschitz: Literal["global", "local"] | None = ...,
        lipschitz_grid: tuple[int, int, int] | None = ...,
        lipschitz_refine: int | None = ...,
        **aliases: Any,
    ) -> Self: ...
    def replace(self, **changes: Any) -> VerifyOptions: ...
    @property
    def reach(self) -> ReachParams: ...
    @property
    def num_samples(self) -> int: ...
    @property
    def epsilon(self) -> float: ...
    @property
    def horizon(self) -> int: ...
    @property
    def mode(self) -> str: ...
    @property
    def seed(self) -> int: ...
    @property
    def scaling(self) -> tuple[float, float]: ...
    @property
    def confidence(self) -> float: ...
    @property
    def search(self) -> str: ...
    @property
    def prefix_lengths(self) -> list[int]: ...
    @property
    def max_runs(self) -> int: ...
    @property
    def record_hulls(self) -> bool: ...
    @property
    def precision(self) -> Precision: ...
    @property
    def proof_grid(self) -> tuple[int, int, int]: ...
    @property
    def proof_max_pieces(self) -> int: ...
    @property
    def proof_max_errors(self) -> int: ...
    @property
    def lipschitz(self) -> Literal["global", "local"]: ...
    @property
    def lipschitz_grid(self) -> tuple[int, int, int]: ...
    @property
    def lipschitz_refine(self) -> int: ...
    def __eq__(self, other: object, /) -> bool: ...

class ProofUnsupportedError(VerificationError):
    """Proven mode: a skill uses a map the proof engine has no sound relaxation for; the
    message names the skill and the map."""

class CertificateError(SkillweaveError): ...
class CertificateFormatError(CertificateError): ...

@final
class ComposeSkill:
    """A skill as the composer uses it: name, goal region, content hash, closed-loop law."""

    @staticmethod
    def from_file(
        path: str | PathLike[str], scenario: Scenario, name: str | None = None
    ) -> ComposeSkill: ...
    @staticmethod
    def go_to(scenario: Scenario, region: str) -> ComposeSkill:
        """Hand-written go-to-point law toward the region's centroid (a stand-in skill)."""
    @property
    def name(self) -> str: ...
    @property
    def goal(self) -> str: ...
    @property
    def hash(self) -> str: ...
    @property
    def lipschitz(self) -> float | None: ...
    def inputs(self, states: npt.ArrayLike, *, precision: Precision = "f64") -> F64:
        """(N, 3) states -> (N, 2) physical inputs (before Proj_U), the network in
        ``precision`` (a hand-written law is the same in both)."""

@final
class Verifier:
    """A verification session (scenario, skills, cache of leg results)."""

    def __new__(cls, scenario: Scenario, skills: Sequence[ComposeSkill]) -> Self: ...
    def verify(
        self,
        task: str,
        init: str | None = None,
        *,
        options: VerifyOptions | None = None,
        progress: Callable[[str, int, int], object] | None = None,
        skills_folder: str | None = None,
        **overrides: Any,
    ) -> Document:
        """The certificate (or diagnosis) document. The options are ``options`` (default: the
        core's) with the keyword ``overrides`` (the VerifyOptions fields), checked as
        ``VerifyOptions(...)`` checks them (ParameterError). ``progress(what, step, horizon)``:
        False cancels, an exception cancels and is re-raised. ``mode="proven"``: every leg is
        proven by the proof engine on pieces of X0; a skill without a relaxation raises
        ProofUnsupportedError."""
    def dot(self, task: str) -> str: ...
    def cache_len(self) -> int: ...
    def clear_cache(self) -> None: ...
    def skills(self) -> list[ComposeSkill]: ...

def rollout_certificate(
    certificate: Document | str,
    scenario: Scenario,
    skills: Sequence[ComposeSkill],
    robots: int = 10000,
    seed: int = 0,
    noise: bool | str | None = None,
    keep: int = 0,
    tube: str | None = None,
    progress: Callable[[str, int, int], object] | None = None,
) -> Document:
    """Rollout statistics (with ``tube``); ``noise`` is one of ``none``, ``iid`` (the
    default), ``corners``, ``switching``, ``adversarial`` (or a bool: ``iid``/``none``); ``tube``
    one of ``certified`` (the default: the recorded sets) or ``search`` (the search's own legs
    re-run from their recorded seeds; ``progress(what, step, horizon)`` is called meanwhile);
    ParameterError naming the allowed values otherwise, CertificateError when the
    certificate's scenario hash, noise bound, radius or skill hashes differ from those given or
    the search's legs do not re-run (naming ``strategy[k].search_seed`` / ``search_horizon``)."""

def check_certificate(
    certificate: Document | str,
    scenario: Scenario | None,
    skills: Sequence[ComposeSkill],
    seed: int | None = None,
    progress: Callable[[str, int, int], object] | None = None,
) -> Document:
    """The check report (``checks``, the first ``mismatch`` with ``field``,
    ``found``, ``expected``): the document regenerated from its recorded inputs and compared
    field by field; ``seed`` also re-runs the strategy with that session seed's certifying
    seeds. Raises CertificateFormatError naming the field for a malformed document."""

def certificate_scenario(certificate: Document | str) -> Scenario:
    """The scenario a certificate carries (``scenario.toml``, checked against the recorded hash),
    or for a version-2 document the built-in scenario it names; CertificateError naming the
    field otherwise (a name is never opened as a path)."""

def parse_certificate(certificate: Document | str) -> Document:
    """The document as the core reads it; CertificateFormatError naming the field when
    malformed."""

def certificate_from_json(text: str) -> Document:
    """A document from JSON text (what ``load`` uses); CertificateFormatError naming the field."""

def certificate_to_json(certificate: Document | str) -> str:
    """A document as the core writes it (pretty JSON text: what ``save`` uses)."""

def certificate_admitted_states(certificate: Document | str) -> list[tuple[int, int | None]]:
    """Per step t = 0..F the admitted DFA state and the settling leg's target it may enter early
    (``docs/semantics.md``); CertificateError for a malformed document."""

# END compose / certificate

# ---------------------------------------------------------------------------------------------
# proof (rust_core/src/proof/, docs/proven.md)

ProofGuard = Sequence[tuple[Sequence[str], Sequence[str]]]

def prove_strategy(
    scenario: Scenario,
    skills: Sequence[Skill],
    initial: tuple[Sequence[float], Sequence[float]],
    legs: Sequence[tuple[int, ProofGuard, ProofGuard, int]],
    *,
    noise: float | None = None,
    grid: tuple[int, int, int] | None = None,
    max_pieces: int | None = None,
    max_errors: int | None = None,
    record: bool = False,
) -> dict[str, Any]:
    """Proves a chain of legs ``(skill index, reach guard, stay guard, max_steps)`` from the box
    ``initial`` for every start and every noise sequence with ``|ν| ≤ noise`` (default: the
    scenario's bound), on pieces of X0 with bisection within ``max_pieces``; ``grid``,
    ``max_pieces`` and ``max_errors`` default to the engine's (``VerifyOptions().proof_*``). A
    dict: ``verdict`` ("proven" / "failed"), ``failure`` (leg, step, reason) or None, ``legs``
    (per step pieces, union hull, straddling neurons, reached pieces; stage times),
    ``seconds``; ``tubes`` with ``record``. Bad input raises VerificationError. GIL released."""

def proof_step(
    scenario: Scenario,
    skill: Skill,
    lower: Sequence[float],
    upper: Sequence[float],
    noise: float = 0.0,
) -> dict[str, Any]:
    """One closed-loop step of the box piece ``[lower, upper]``: the next piece (``centre``,
    ``gens``, ``tags``, ``rb``) and its interval hull ``lower``, ``upper``."""

# END proof
