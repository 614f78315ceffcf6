"""Proven tubes (``rust_core/src/proof/``, ``docs/proven.md``): the Rust enclosure of one
closed-loop step compared with a small independent NumPy implementation of the same method on
fixed cases, the Sec. V first leg proven through the Python API, and bad input as typed errors."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from safetensors.numpy import load_file

import skillweave
from skillweave import _core
from skillweave._core import Scenario

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "agents" / "skills" / "paper"


class Forms:
    """Affine forms over ``(δ0, δ1, δ2, η...)`` for a box piece ``δ_i = h_i·ε_i``: a matrix of
    coefficients (column 0 the centre) and an interval radius per form. Exact-arithmetic method,
    no outward rounding (the Rust engine adds a few ulp per operation)."""

    def __init__(self, half: np.ndarray, capacity: int = 600) -> None:
        self.half = half
        self.cap = capacity
        self.fresh = 0

    def new(self, c: float = 0.0) -> tuple[np.ndarray, float]:
        v = np.zeros(4 + self.cap)
        v[0] = c
        return v, 0.0

    def state(self, i: int, c: float) -> tuple[np.ndarray, float]:
        v, r = self.new(c)
        v[1 + i] = 1.0
        return v, r

    def radius(self, f: tuple[np.ndarray, float]) -> float:
        v, r = f
        return float(np.abs(v[1:4] * self.half).sum() + np.abs(v[4:]).sum() + r)

    def symbol(self, v: np.ndarray, coefficient: float) -> np.ndarray:
        v = v.copy()
        v[4 + self.fresh] = coefficient
        self.fresh += 1
        return v

    def lin(self, ws, fs, b=0.0):
        v = sum(w * f[0] for w, f in zip(ws, fs, strict=True))
        v = v.copy()
        v[0] += b
        return v, float(sum(abs(w) * f[1] for w, f in zip(ws, fs, strict=True)))

    def mul(self, a, b):
        ra, rb = self.radius(a), self.radius(b)
        da, db = a[0].copy(), b[0].copy()
        da[0] = db[0] = 0.0
        v, r = self.lin([b[0][0], a[0][0]], [(da, a[1]), (db, b[1])])
        v[0] = a[0][0] * b[0][0]
        return self.symbol(v, ra * rb), r

    def relu(self, a):
        c, rad = a[0][0], self.radius(a)
        lo, hi = c - rad, c + rad
        if hi <= 0:
            return self.new(0.0)
        if lo >= 0:
            return a
        lam = hi / (hi - lo)
        mu = 0.5 * max(-lam * lo, (1 - lam) * hi)
        v, r = self.lin([lam], [a], mu)
        return self.symbol(v, mu), r

    def clip(self, a, lo, hi):
        c, rad = a[0][0], self.radius(a)
        if c - rad >= lo and c + rad <= hi:
            return a
        if c + rad <= lo:
            return self.new(lo)
        if c - rad >= hi:
            return self.new(hi)
        out = a
        if c + rad > hi:
            out = self.lin([1.0, -1.0], [out, self.relu(self.lin([1.0], [a], -hi))])
        if c - rad < lo:
            out = self.lin([1.0, 1.0], [out, self.relu(self.lin([-1.0], [a], lo))])
        return out

    def cos_sin(self, a):
        t = (a[0].copy(), a[1])
        t[0][0] = 0.0
        rho = self.radius(t)
        c0, s0 = np.cos(a[0][0]), np.sin(a[0][0])
        rem = lambda f2: min(1.0, f2) * rho * rho / 2  # noqa: E731
        cv, cr = self.lin([-s0], [t], c0)
        sv, sr = self.lin([c0], [t], s0)
        return (self.symbol(cv, rem(abs(c0) + rho)), cr), (self.symbol(sv, rem(abs(s0) + rho)), sr)

    def sinc(self, a):
        t = (a[0].copy(), a[1])
        t[0][0] = 0.0
        rho = self.radius(t)
        z = a[0][0]
        v0 = 1.0 if z == 0 else np.sin(z) / z
        s0 = -z / 3 + z**3 / 30 if abs(z) < 1e-3 else (z * np.cos(z) - np.sin(z)) / z**2
        v, r = self.lin([s0], [t], v0)
        return self.symbol(v, rho * rho / 6), r


def numpy_step(skill: skillweave.Skill, path: Path, robot, lower, upper, noise: float):
    """The interval hull of one closed-loop step of the box ``[lower, upper]`` (weights read from
    the file at ``path``)."""
    meta = skill.metadata
    goal = meta["observation"]["params"]["goal_x"], meta["observation"]["params"]["goal_y"]
    lower, upper = np.asarray(lower, float), np.asarray(upper, float)
    mid, half = (lower + upper) / 2, (upper - lower) / 2
    F = Forms(half)
    x = [F.state(i, mid[i]) for i in range(3)]
    c, s = F.cos_sin(x[2])
    dx, dy = F.lin([-1.0], [x[0]], goal[0]), F.lin([-1.0], [x[1]], goal[1])
    cdx, sdy, sdx, cdy = F.mul(c, dx), F.mul(s, dy), F.mul(s, dx), F.mul(c, dy)
    h = [x[0], x[1], c, s, F.lin([1.0, 1.0], [cdx, sdy]), F.lin([-1.0, 1.0], [sdx, cdy])]
    norm = meta["observation"].get("normalize")
    if norm:
        k = 1.0 / np.sqrt(np.asarray(norm["var"]) + norm["epsilon"])
        h = [
            F.clip(
                F.lin([k[i]], [F.lin([1.0], [o], -norm["mean"][i])]), -norm["clip"], norm["clip"]
            )
            for i, o in enumerate(h)
        ]
    tensors = load_file(str(path))
    n_layers = len(meta["layer_sizes"]) - 1
    ws = [tensors[f"layers.{i}.weight"].astype(np.float64) for i in range(n_layers)]
    bs = [tensors[f"layers.{i}.bias"].astype(np.float64) for i in range(n_layers)]
    for li, (w, b) in enumerate(zip(ws, bs, strict=True)):
        h = [F.lin(list(w[r]), h, float(b[r])) for r in range(w.shape[0])]
        if li + 1 < len(ws):
            h = [F.relu(a) for a in h]
    u_max = (robot.u1_max, robot.u2_max)
    u = []
    for i in range(2):
        a = F.clip(h[i], meta["action"]["low"][i], meta["action"]["high"][i])
        u.append(F.clip(F.lin([u_max[i]], [a]), -u_max[i], u_max[i]))
    tau = robot.tau
    z = F.lin([0.5 * tau], [u[1]])
    length = F.mul(F.lin([tau], [u[0]]), F.sinc(z))
    cp, sp = F.cos_sin(F.lin([1.0, 1.0], [x[2], z]))
    nxt = [
        F.lin([1.0, 1.0], [x[0], F.mul(length, cp)]),
        F.lin([1.0, 1.0], [x[1], F.mul(length, sp)]),
        F.lin([1.0, tau], [x[2], u[1]]),
    ]
    lo, hi = [], []
    for f in nxt:
        rad = F.radius(f) + noise
        lo.append(f[0][0] - rad)
        hi.append(f[0][0] + rad)
    return np.array(lo), np.array(hi)


@pytest.fixture(scope="module")
def paper():
    return Scenario.builtin("paper")


@pytest.mark.parametrize("goal", ["l1", "l3"])
def test_rust_bounds_agree_with_an_independent_numpy_implementation(paper, goal):
    path = PAPER / f"{goal}.safetensors"
    skill = skillweave.load_skill(path)
    cases = [
        ([3.2, 3.2, 4.24], [3.3, 3.3, 4.26]),
        ([1.0, 4.0, -0.5], [1.04, 4.03, -0.45]),
        ([2.5, 1.2, 2.0], [2.52, 1.25, 2.1]),
    ]
    for lower, upper in cases:
        for noise in (0.0, 0.002):
            rust = _core.proof_step(paper, skill, lower, upper, noise)
            lo, hi = numpy_step(skill, path, paper.robot, lower, upper, noise)
            rlo, rhi = np.asarray(rust["lower"]), np.asarray(rust["upper"])
            # The same method: equal up to the Rust engine's outward margins (a few ulp per
            # operation), and never inside the exact-arithmetic bounds.
            assert np.all(rlo <= lo + 1e-12) and np.all(rhi >= hi - 1e-12), (rlo, lo, rhi, hi)
            assert np.allclose(rlo, lo, atol=1e-9) and np.allclose(rhi, hi, atol=1e-9)
            # The implementation's own steps from points of the box lie inside.
            rng = np.random.default_rng(0)
            pts = rng.uniform(lower, upper, size=(500, 3))
            u = skill.skill_action(pts, (paper.robot.u1_max, paper.robot.u2_max))
            z = 0.5 * u[:, 1]
            nxt = pts + np.column_stack(
                [
                    u[:, 0] * np.sinc(z / np.pi) * np.cos(pts[:, 2] + z),
                    u[:, 0] * np.sinc(z / np.pi) * np.sin(pts[:, 2] + z),
                    u[:, 1],
                ]
            )
            assert np.all(nxt >= rlo) and np.all(nxt <= rhi)


def test_the_first_sec5_leg_is_proven_through_the_python_api(paper):
    xi3, xi1 = (skillweave.load_skill(PAPER / f"{g}.safetensors") for g in ("l3", "l1"))
    init = paper.initial_sets["sec5"]
    legs = [(0, [(["l3"], ["l1", "l4", "l5"])], [([], ["l1", "l4", "l5"])], 20)]
    rep = _core.prove_strategy(
        paper, [xi3, xi1], (tuple(init.lower), tuple(init.upper)), legs, record=True
    )
    assert rep["verdict"] == "proven" and rep["failure"] is None
    leg = rep["legs"][0]
    assert leg["horizon"] == len(leg["steps"]) and 3 <= leg["horizon"] <= 12
    assert all(s["pieces"] >= 25 for s in leg["steps"])
    assert len(rep["tubes"][0]) == leg["horizon"] + 1
    tags = {t[0] for p in rep["tubes"][0][-1] for t in p["tags"]}
    assert tags == {"start", "noise", "error"}


def test_bad_input_is_a_typed_error(paper):
    xi3 = skillweave.load_skill(PAPER / "l3.safetensors")
    init = paper.initial_sets["sec5"]
    with pytest.raises(skillweave.VerificationError, match="nowhere"):
        _core.prove_strategy(
            paper, [xi3], (tuple(init.lower), tuple(init.upper)), [(0, [(["nowhere"], [])], [], 5)]
        )
    with pytest.raises(skillweave.VerificationError, match="names skill 3"):
        _core.prove_strategy(
            paper, [xi3], (tuple(init.lower), tuple(init.upper)), [(3, [(["l3"], [])], [], 5)]
        )
    with pytest.raises(skillweave.VerificationError, match="grid"):
        _core.prove_strategy(
            paper,
            [xi3],
            (tuple(init.lower), tuple(init.upper)),
            [(0, [(["l3"], [])], [], 5)],
            grid=(0, 1, 1),
        )
