"""Benchmark of the ε-RandUP engine on the Section V task of the ``paper`` scenario.

Runs the task's two DFA transitions (start -> l3 with the shipped skill
``agents/skills/paper/l3.safetensors``, then l3 -> l1 with ``l1.safetensors``, the second from the
first's final set; the first from the scenario's ``sec5`` initial set), M = 600,000 and eps = 0.03,
in ``segment`` and ``step`` modes, and prints the CPU model, the load, the SIMD path the network
kernel took (``skillweave._core.simd_path``; ``SKILLWEAVE_SIMD`` forces one), this machine's
fused multiply-add peak on that path measured at the start and at the end of the run
(``skillweave._core.madd_peak``: the network stage is printed against the time its
multiply-adds take at that peak, since a shared machine's speed varies), the time per stage,
sample-steps per second, and the same computation by a fair NumPy/SciPy implementation measured
in the same run, with the ratio per step against it: the network in float32 through BLAS
matmuls (as torch runs it), box sampling where the engine samples a box, the padded hull sampled
exactly by bounding-box rejection with a vectorised test (only the facets a candidate violates
can hold its nearest point), ``scipy.spatial.ConvexHull`` per step. ``--numpy-exact`` adds the
older reference as a second line (float64 matmuls, a Python loop over the triangles in the
rejection test), for comparison only. Then times segment mode against M in {50k, 150k, 600k}
(2.4M with ``--big``). ``--precision f64 f32`` runs every Rust measurement once per network
precision, in the same run (step mode is f64 only: f32 is skipped there).

Usage: ``python scripts/bench_reach.py [--modes segment step] [--precision f64 f32] [--big]
[--skip-numpy] [--numpy-exact]``
"""

from __future__ import annotations

import argparse
import os
import time
from dataclasses import dataclass, field
from functools import cache
from itertools import pairwise
from pathlib import Path
from typing import Literal, cast

import numpy as np
from safetensors.numpy import load as load_tensors
from scipy.spatial import ConvexHull

from skillweave._core import Scenario, Skill, load_skill, madd_peak, simd_path, simd_paths
from skillweave.chain import Leg, initial_box, run_chain
from skillweave.paper.reproduce import paper_order_legs

F64 = np.ndarray

SKILLS = Path(__file__).resolve().parents[1] / "agents" / "skills" / "paper"


@dataclass
class NpSkill:
    """A skill for the NumPy baseline: the same weights, normalisation and action map."""

    layers: list[tuple[F64, F64]]
    layers32: list[tuple[np.ndarray, np.ndarray]]
    activation: str
    goal: F64
    mean: F64 | None
    std: F64 | None
    clip: float
    low: F64
    high: F64
    kind: str
    u_max: F64

    @staticmethod
    def of(skill: Skill, sc: Scenario) -> NpSkill:
        t = load_tensors(skill.to_bytes())
        m = skill.metadata
        obs, act = m["observation"], m["action"]  # type: ignore[index]
        norm = obs.get("normalize")
        n = len(m["layer_sizes"]) - 1  # type: ignore[arg-type]
        return NpSkill(
            layers=[
                (
                    t[f"layers.{i}.weight"].astype(np.float64),
                    t[f"layers.{i}.bias"].astype(np.float64),
                )
                for i in range(n)
            ],
            layers32=[
                (
                    np.ascontiguousarray(t[f"layers.{i}.weight"].astype(np.float32).T),
                    t[f"layers.{i}.bias"].astype(np.float32),
                )
                for i in range(n)
            ],
            activation=str(m["activation"]),
            goal=np.array([obs["params"]["goal_x"], obs["params"]["goal_y"]]),
            mean=None if norm is None else np.asarray(norm["mean"]),
            std=None if norm is None else np.sqrt(np.asarray(norm["var"]) + norm["epsilon"]),
            clip=0.0 if norm is None else float(norm["clip"]),
            low=np.asarray(act["low"]),
            high=np.asarray(act["high"]),
            kind=str(act["kind"]),
            u_max=np.array([sc.robot.u1_max, sc.robot.u2_max]),
        )

    def __call__(self, x: F64, f32: bool = False) -> F64:
        """Physical inputs (N, 2) for states (N, 3): goal_relative_v1, VecNormalize, MLP, clip.
        ``f32``: the network in float32 (the file's weights, BLAS sgemm), as torch runs it."""
        c, s = np.cos(x[:, 2]), np.sin(x[:, 2])
        d = self.goal - x[:, :2]
        obs = np.column_stack(
            [x[:, 0], x[:, 1], c, s, c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]]
        )
        if self.mean is not None and self.std is not None:
            obs = np.clip((obs - self.mean) / self.std, -self.clip, self.clip)
        if f32:
            h32 = obs.astype(np.float32)
            for i, (w32, b32) in enumerate(self.layers32):
                h32 = h32 @ w32 + b32
                if i + 1 < len(self.layers32):
                    h32 = np.maximum(h32, 0.0) if self.activation == "relu" else np.tanh(h32)
            h = h32.astype(np.float64)
        else:
            h = obs
            for i, (w, b) in enumerate(self.layers):
                h = h @ w.T + b
                if i + 1 < len(self.layers):
                    h = np.maximum(h, 0.0) if self.activation == "relu" else np.tanh(h)
        if self.kind == "clip":
            a = np.clip(h, self.low, self.high)
        else:
            a = self.low + 0.5 * (np.tanh(h) + 1.0) * (self.high - self.low)
        return a * self.u_max


def legs(sc: Scenario) -> list[tuple[Leg, NpSkill]]:
    """The two transitions with the shipped skills (and their NumPy twins)."""
    s3, s1 = load_skill(SKILLS / "l3.safetensors"), load_skill(SKILLS / "l1.safetensors")
    return list(
        zip(paper_order_legs(s3, s1), (NpSkill.of(s3, sc), NpSkill.of(s1, sc)), strict=True)
    )


# ----------------------------------------------------------------------------------------------
# The straightforward NumPy/SciPy implementation (same semantics, no acceleration).


def np_step(x: F64, u: F64, noise: F64 | None) -> F64:
    u1 = np.clip(u[:, 0], -0.22, 0.22)
    u2 = np.clip(u[:, 1], -0.15, 0.15)
    z = 0.5 * u2
    sinc = np.where(np.abs(z) < 1e-4, 1 - z * z / 6, np.sin(z) / np.where(z == 0, 1, z))
    length = u1 * sinc
    out = np.column_stack(
        [
            x[:, 0] + length * np.cos(x[:, 2] + z),
            x[:, 1] + length * np.sin(x[:, 2] + z),
            x[:, 2] + u2,
        ]
    )
    return out if noise is None else out + noise


def dist_to_triangles(p: F64, a: F64, b: F64, c: F64) -> F64:
    """Exact distances (P,) from points (P, 3) to the nearest of triangles (T, 3) x 3."""
    best = np.full(len(p), np.inf)
    for i in range(len(a)):
        tri = (np.broadcast_to(v[i], p.shape) for v in (a, b, c))
        best = np.minimum(best, pair_distances(p, *tri))
    return best


def np_sample_padded(
    hull: ConvexHull, eps: float, n: int, rng: np.random.Generator
) -> tuple[F64, int]:
    pts = hull.points[hull.vertices]
    lo, hi = pts.min(0) - eps, pts.max(0) + eps
    eq = hull.equations
    tri = hull.points[hull.simplices]
    out: list[F64] = []
    got, tries = 0, 0
    while got < n:
        # Batches bounded so the (batch x faces) violation matrix stays small.
        batch = int(min(max(2 * (n - got), 10_000), 2e7 / max(len(eq), 1)))
        cand = rng.uniform(lo, hi, size=(batch, 3))
        tries += len(cand)
        viol = cand @ eq[:, :3].T + eq[:, 3]
        vmax = viol.max(1)
        keep = vmax <= 0
        shell = (vmax > 0) & (vmax <= eps)
        if shell.any():
            ps = cand[shell]
            # Only facets violated by some shell point can be nearest (see hull.rs).
            vis = np.nonzero((viol[shell] > 0).any(0))[0]
            d = dist_to_triangles(ps, tri[vis, 0], tri[vis, 1], tri[vis, 2])
            keep[np.nonzero(shell)[0][d <= eps]] = True
        acc = cand[keep]
        out.append(acc)
        got += len(acc)
    return np.vstack(out)[:n], tries


def pair_distances(p: F64, a: F64, b: F64, c: F64) -> F64:
    """Exact distances (K,) from points p[k] to triangles (a[k], b[k], c[k]), all (K, 3)."""

    def dot(u: F64, v: F64) -> F64:
        return np.einsum("ij,ij->i", u, v)

    ab, ac = b - a, c - a
    n = np.cross(ab, ac)
    ap = p - a
    inside = (
        (dot(np.cross(ab, ap), n) >= 0)
        & (dot(np.cross(c - b, p - b), n) >= 0)
        & (dot(np.cross(a - c, p - c), n) >= 0)
    )
    d = np.where(inside, np.abs(dot(ap, n)) / np.sqrt(dot(n, n)), np.inf)
    for s, t in ((a, b), (b, c), (c, a)):
        st = t - s
        w = np.clip(dot(p - s, st) / dot(st, st), 0, 1)
        d = np.minimum(d, np.linalg.norm(p - (s + w[:, None] * st), axis=1))
    return d


def np_sample_padded_fast(
    hull: ConvexHull, eps: float, n: int, rng: np.random.Generator
) -> tuple[F64, int]:
    """``n`` points uniform in the hull padded by ``eps``: bounding-box rejection with an exact,
    vectorised test. A candidate outside the hull but within ``eps`` of every facet plane is kept
    iff its distance to the hull is at most ``eps``; its nearest point lies on a facet whose plane
    it violates, so only those (candidate, facet) pairs are measured (after the most violated
    facet alone, which settles most candidates)."""
    pts = hull.points[hull.vertices]
    lo, hi = pts.min(0) - eps, pts.max(0) + eps
    eq = hull.equations
    tri = hull.points[hull.simplices]
    out: list[F64] = []
    got, tries = 0, 0
    while got < n:
        batch = int(min(max(1.2 * (n - got), 10_000), 5e6 / max(len(eq), 1)))
        cand = rng.uniform(lo, hi, size=(batch, 3))
        tries += batch
        viol = cand @ eq[:, :3].T + eq[:, 3]
        vmax = viol.max(1)
        keep = vmax <= 0
        shell = np.flatnonzero((vmax > 0) & (vmax <= eps))
        if len(shell):
            # First the most violated facet alone (a distance to one facet bounds the distance
            # to the hull from above), then every violated facet for the points it leaves.
            f0 = viol[shell].argmax(1)
            near = pair_distances(cand[shell], tri[f0, 0], tri[f0, 1], tri[f0, 2]) <= eps
            keep[shell[near]] = True
            shell = shell[~near]
        if len(shell):
            pi, fi = np.nonzero(viol[shell] > 0)
            d = pair_distances(cand[shell[pi]], tri[fi, 0], tri[fi, 1], tri[fi, 2])
            starts = np.flatnonzero(np.r_[True, pi[1:] != pi[:-1]])
            keep[shell[np.minimum.reduceat(d, starts) <= eps]] = True
        acc = cand[keep]
        out.append(acc)
        got += len(acc)
    return np.vstack(out)[:n], tries


def np_regions(sc: Scenario) -> list[F64]:
    return [r.vertices for r in sc.regions]


def np_signed_distance(p: F64, poly: F64) -> F64:
    e = np.roll(poly, -1, axis=0) - poly
    nrm = np.column_stack([e[:, 1], -e[:, 0]]) / np.linalg.norm(e, axis=1, keepdims=True)
    off = np.einsum("ij,ij->i", nrm, poly)
    plane = p @ nrm.T - off
    inside = plane.max(1)
    w = np.clip(
        np.einsum("pkj,kj->pk", p[:, None, :] - poly[None], e) / np.einsum("kj,kj->k", e, e), 0, 1
    )
    proj = poly[None] + w[..., None] * e[None]
    dist = np.linalg.norm(p[:, None, :] - proj, axis=2).min(1)
    return np.where(inside <= 0, inside, dist)


def np_poly_distance(a: F64, b: F64) -> float:
    # Separating-axis test for overlap, then vertex-to-polygon distances both ways.
    if (np_signed_distance(a, b) <= 0).any() or (np_signed_distance(b, a) <= 0).any():
        return 0.0
    return float(min(np_signed_distance(a, b).min(), np_signed_distance(b, a).min()))


def np_answers(sc: Scenario, poly: F64, pad: float, r: float) -> dict[str, str]:
    out = {}
    for name, reg in zip(sc.region_names, np_regions(sc), strict=True):
        if (np_signed_distance(poly, reg) <= -(r + pad)).all():
            out[name] = "inside"
        elif np_poly_distance(poly, reg) > r + pad:
            out[name] = "disjoint"
        else:
            out[name] = "undetermined"
    return out


def np_guard(spec: list[tuple[list[str], list[str]]], answers: dict[str, str]) -> bool:
    free = [k for k, v in answers.items() if v == "undetermined"]
    for bits in range(1 << len(free)):
        lab = {k: v == "inside" for k, v in answers.items()}
        for i, k in enumerate(free):
            lab[k] = bool(bits >> i & 1)
        if not any(all(lab[p] for p in pos) and not any(lab[q] for q in neg) for pos, neg in spec):
            return False
    return True


@dataclass
class NpTimes:
    sampling: float = 0.0
    network: float = 0.0
    dynamics: float = 0.0
    hull: float = 0.0
    checks: float = 0.0
    steps: list[int] = field(default_factory=list)


def np_run(
    sc: Scenario,
    mode: str,
    m: int,
    eps: float,
    horizon: int,
    seed: int,
    max_steps: int,
    fast: bool = True,
) -> NpTimes:
    """The NumPy/SciPy version; stops after ``max_steps`` steps in all (per-step comparison).
    ``fast``: the fair baseline (float32 network, vectorised exact sampler); otherwise the older
    reference (float64 network, per-triangle loop in the sampler)."""
    sample = np_sample_padded_fast if fast else np_sample_padded
    rng = np.random.default_rng(seed)
    tm = NpTimes()
    init = sc.initial_sets["sec5"]
    lo, hi = np.asarray(init.lower), np.asarray(init.upper)
    v, r = sc.robot.noise_bound, sc.robot.radius
    ws = sc.bounds
    ws_poly = np.array([[ws[0], ws[2]], [ws[1], ws[2]], [ws[1], ws[3]], [ws[0], ws[3]]])
    t = time.perf_counter()
    x = rng.uniform(lo, hi, size=(m, 3))
    tm.sampling += time.perf_counter() - t
    current: ConvexHull | None = None
    for leg, net in legs(sc):
        spec_reach = [(list(a), list(b)) for a, b in leg.reach]
        spec_stay = [(list(a), list(b)) for a, b in leg.stay or []]
        if current is not None:
            t = time.perf_counter()
            x, _ = sample(current, eps, m, rng)
            tm.sampling += time.perf_counter() - t
        done = 0
        for step in range(1, horizon + 1):
            if mode == "step" and step > 1:
                assert current is not None
                t = time.perf_counter()
                x, _ = sample(current, eps, m, rng)
                tm.sampling += time.perf_counter() - t
            t = time.perf_counter()
            u = net(x, f32=fast)
            tm.network += time.perf_counter() - t
            t = time.perf_counter()
            noise = rng.uniform(-v, v, size=(m, 3)) if mode == "segment" else None
            x = np_step(x, u, noise)
            tm.dynamics += time.perf_counter() - t
            t = time.perf_counter()
            hull = ConvexHull(x)
            if mode == "step":
                corners = np.array([[a, b, c] for a in (-v, v) for b in (-v, v) for c in (-v, v)])
                hv = hull.points[hull.vertices]
                hull = ConvexHull((hv[:, None, :] + corners[None]).reshape(-1, 3))
            tm.hull += time.perf_counter() - t
            t = time.perf_counter()
            pv = hull.points[hull.vertices][:, :2]
            poly = pv[ConvexHull(pv).vertices]
            inside_ws = (np_signed_distance(poly, ws_poly) <= -(r + eps)).all()
            ans = np_answers(sc, poly, eps, r)
            ok_reach = inside_ws and np_guard(spec_reach, ans)
            ok_stay = inside_ws and np_guard(spec_stay, ans)
            tm.checks += time.perf_counter() - t
            current = hull
            done = step
            if ok_reach or not ok_stay or sum(tm.steps) + done >= max_steps:
                break
        tm.steps.append(done)
        if sum(tm.steps) >= max_steps:
            break
    return tm


# ----------------------------------------------------------------------------------------------


def rust_run(
    sc: Scenario,
    mode: str,
    m: int,
    eps: float,
    horizon: int,
    seed: int,
    relaxed: bool = False,
    precision: str = "f64",
) -> tuple[dict[str, float], list[int], list[str]]:
    """The Rust engine on both legs, the networks in ``precision``. ``relaxed``: every stay guard
    replaced by ``true`` (each leg then runs until its reach guard holds or the horizon), to time
    the full horizon the skills need when a strict leg fails early."""
    tot = {
        "sampling": 0.0,
        "network": 0.0,
        "dynamics": 0.0,
        "hull": 0.0,
        "checks": 0.0,
        "total": 0.0,
    }
    chain = [leg for leg, _ in legs(sc)]
    if relaxed:
        chain = [Leg(leg.law, leg.reach, [([], [])]) for leg in chain]
    results = run_chain(
        sc,
        initial_box(sc, "sec5"),
        chain,
        mode=mode,
        seed=seed,
        num_samples=m,
        epsilon=eps,
        horizon=horizon,
        precision=precision,
    )
    for res in results:
        for k, v in res.timings.items():
            tot[k] += v
    steps = [len([s for s in res.steps if s.step > 0]) for res in results]
    verdicts = [str(res.verdict) for res in results]
    return tot, steps, verdicts


THREADS = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
"""The threads the engine's pool runs (the CPUs this process may use)."""


@cache
def madds_per_eval() -> list[int]:
    """Multiply-adds of one network evaluation of each leg's skill (l3, then l1)."""
    out = []
    for name in ("l3", "l1"):
        meta = cast(dict[str, list[int]], load_skill(SKILLS / f"{name}.safetensors").metadata)
        out.append(sum(a * b for a, b in pairwise(meta["layer_sizes"])))
    return out


def measure_peak(precisions: list[str]) -> dict[str, float]:
    """This machine's fused multiply-add rate now, per precision, on the engine's threads and on
    one (``skillweave._core.madd_peak``, the network kernel's path), printed; the former
    returned."""
    peak: dict[str, float] = {}
    parts = []
    for p in precisions:
        prec = cast(Literal["f64", "f32"], p)
        all_ = madd_peak(prec, threads=THREADS or 1, seconds=0.3)
        one = madd_peak(prec, threads=1, seconds=0.3)
        peak[p] = float(all_["per_second"])
        parts.append(
            f"{p} {all_['per_second'] / 1e9:.1f} G/s on {all_['threads']} threads "
            f"(1 thread: {one['per_second'] / 1e9:.1f})"
        )
    print(f"multiply-add peak now ({simd_path()} path): " + "; ".join(parts) + f"; {load()}")
    return peak


def report(
    mode: str,
    label: str,
    m: int,
    tot: dict[str, float],
    steps: list[int],
    peak: float | None = None,
) -> None:
    """One Rust run's totals and stages; with ``peak`` (multiply-adds per second measured in this
    run), the network stage against the time its multiply-adds take at that peak."""
    n_steps = sum(steps)
    print(
        f"[{mode}] Rust engine{label}: {n_steps} steps {steps}, total {tot['total']:.3f} s, "
        f"{m * n_steps / tot['total']:.3g} sample-steps/s"
    )
    print("    " + ", ".join(f"{k} {v:.3f}" for k, v in tot.items() if k != "total"))
    if peak:
        # A chain that stops early has fewer legs than skills.
        madds = m * sum(n * k for n, k in zip(steps, madds_per_eval(), strict=False))
        floor = madds / peak
        print(
            f"    network: {madds / 1e9:.1f} G multiply-adds (dense count; the kernel skips the "
            f"ReLU units that are zero on a whole tile), {floor:.3f} s at the peak measured in "
            f"this run; the stage (observation and post-processing included) took "
            f"{tot['network']:.3f} s = {100 * floor / max(tot['network'], 1e-12):.0f} % of the peak"
        )


def cpu_model() -> str:
    """The CPU model from ``/proc/cpuinfo`` (``unknown`` where it is not readable)."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return "unknown"


def load() -> str:
    """The 1/5/15-minute load averages."""
    return "load {:.2f} {:.2f} {:.2f}".format(*os.getloadavg())


def main() -> None:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--modes", nargs="+", default=["segment", "step"])
    ap.add_argument(
        "--precision",
        nargs="+",
        default=["f64"],
        choices=["f64", "f32"],
        help="network precision(s) of the Rust runs, each measured in this run (f32: segment "
        "and trajectory modes only)",
    )
    ap.add_argument("--samples", type=int, default=600_000)
    ap.add_argument("--epsilon", type=float, default=0.03)
    ap.add_argument("--horizon", type=int, default=40)
    ap.add_argument("--big", action="store_true", help="also time M = 2.4M in the scaling run")
    ap.add_argument("--skip-numpy", action="store_true")
    ap.add_argument(
        "--numpy-exact",
        action="store_true",
        help="also run the older NumPy reference (float64 network, per-triangle loop in the "
        "padded-hull sampler) as a second line",
    )
    ap.add_argument(
        "--numpy-step-samples",
        type=int,
        default=50_000,
        help="M of the step-mode comparison (NumPy and Rust rerun at this M), to keep the "
        "NumPy run short",
    )
    ap.add_argument(
        "--numpy-step-steps",
        type=int,
        default=3,
        help="steps of the NumPy step-mode run; the ratio is per step",
    )
    args = ap.parse_args()
    sc = Scenario.builtin("paper")
    m, eps = args.samples, args.epsilon
    print(
        f"paper scenario, Section V task, M = {m:,}, eps = {eps}, shipped skills l3 then l1 "
        f"({SKILLS})"
    )
    print(
        f"CPU: {cpu_model()}, {os.cpu_count()} logical cores; {load()}; network kernel SIMD "
        f"path (f64 and f32): {simd_path()} (this CPU has: {', '.join(simd_paths())})"
    )
    peak = measure_peak(list(dict.fromkeys(args.precision)))
    for mode in args.modes:
        precisions = [p for p in args.precision if mode != "step" or p == "f64"]
        if not precisions:
            print(f"\n[{mode}] skipped: step mode runs the networks in f64 only")
            continue
        runs: dict[str, tuple[dict[str, float], list[int]]] = {}
        for prec in precisions:
            tot, steps, verdicts = rust_run(sc, mode, m, eps, args.horizon, seed=0, precision=prec)
            print()
            report(mode, f" [{prec}]", m, tot, steps, peak[prec])
            runs[prec] = (tot, steps)
            for v in verdicts:
                print(f"    verdict: {v}")
            if len(verdicts) < 2 or any("verified" not in v for v in verdicts):
                tot, steps, verdicts = rust_run(
                    sc, mode, m, eps, args.horizon, seed=0, relaxed=True, precision=prec
                )
                report(
                    mode,
                    f" [{prec}] (stay guards relaxed to true: the full horizon)",
                    m,
                    tot,
                    steps,
                    peak[prec],
                )
                for v in verdicts:
                    print(f"    verdict: {v}")
        if args.skip_numpy:
            continue
        if mode == "step" and args.numpy_step_samples != m:
            ms = args.numpy_step_samples
            runs = {}
            for prec in precisions:
                tot, steps, _ = rust_run(sc, mode, ms, eps, args.horizon, seed=0, precision=prec)
                runs[prec] = (tot, steps)
                print(
                    f"[{mode}] Rust engine [{prec}] at M = {ms:,} (for the comparison): "
                    f"{sum(steps)} steps, total {tot['total']:.3f} s"
                )
        else:
            ms = m
        cap = args.numpy_step_steps if mode == "step" else 10**9
        variants = [(True, "NumPy/SciPy fast baseline (float32 BLAS network)")]
        if args.numpy_exact:
            variants.append((False, "NumPy/SciPy exact-rejection reference (float64 network)"))
        for fast, name in variants:
            t = time.perf_counter()
            npt = np_run(sc, mode, ms, eps, args.horizon, seed=0, max_steps=cap, fast=fast)
            total = time.perf_counter() - t
            print(
                f"[{mode}] {name}: {sum(npt.steps)} steps {npt.steps}, total {total:.3f} s "
                f"(sampling {npt.sampling:.3f}, network {npt.network:.3f}, "
                f"dynamics {npt.dynamics:.3f}, hull {npt.hull:.3f}, checks {npt.checks:.3f}); "
                f"{load()}"
            )
            per_np = total / max(sum(npt.steps), 1)
            for prec, (tot, steps) in runs.items():
                per_rust = tot["total"] / max(sum(steps), 1)
                print(
                    f"[{mode}] speed-up of Rust [{prec}] against the "
                    f"{'fast baseline' if fast else 'exact-rejection reference'}: "
                    f"(per step) {per_np / per_rust:.1f}x; (whole run) {total / tot['total']:.1f}x"
                )
    sizes = [50_000, 150_000, 600_000] + ([2_400_000] if args.big else [])
    print("\n[segment] scaling in M (Rust, both transitions):")
    for mm in sizes:
        for prec in args.precision:
            tot, steps, _ = rust_run(sc, "segment", mm, eps, args.horizon, seed=0, precision=prec)
            n = sum(steps)
            print(
                f"    M = {mm:>9,} [{prec}]: {tot['total']:.3f} s for {n} steps "
                f"({tot['total'] / max(n, 1) * 1e3:.1f} ms/step, "
                f"{mm * n / tot['total']:.3g} sample-steps/s)"
            )
    print()
    measure_peak(list(dict.fromkeys(args.precision)))


if __name__ == "__main__":
    main()
