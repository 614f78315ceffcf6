//! Local Lipschitz bounds of one skill's noise-free closed-loop step `g(x) = f(x, Proj_U(ξ(x)))`
//! over a box of states, and over a convex set by covering its bounding box with pieces — for
//! step mode's Theorem 2 (ε-RandUP, Lew et al., L4DC 2022), whose `L` is the constant of the
//! sampled map on the sampled set. Derivation and soundness: `docs/lipschitz.md`, "Local
//! constants".
//!
//! Over a box `B`, for any two states `x, y ∈ B` the difference `g(x) − g(y)` equals `A (x − y)`
//! for a matrix `A` in an interval matrix `[J]` built from the chain of secant slopes: every
//! component-wise monotone map (ReLU, `tanh`, clips) acts between the two points as a diagonal
//! of secant slopes, each in the slope range over the pre-activation's enclosure (exactly 0 or
//! 1 for a ReLU or clip whose range lies on one side; in `[0, 1]` where it straddles); every
//! smooth map (the observation's trigonometry and products, the unicycle step) acts row by row
//! as its gradient at some point of the segment, inside the enclosure over the box (the joint
//! box of states and inputs for the step). The enclosures are those of the proof engine
//! ([`ProvableSkill::ranges`]: affine forms, DeepZ, trigonometric enclosures), the products
//! are interval arithmetic with outward rounding ([`super::interval`]), and `‖A‖₂ ≤` the norm
//! bound of `[J]` ([`IvMat::norm_bound`]). All in scaled coordinates `z = S x`.

use serde::{Deserialize, Serialize};

use super::closed_loop::{LoopRanges, ProvableSkill};
use super::interval::{cos_sin, Iv, IvMat};
use super::piece::Piece;
use super::round::{down, libm_margin, up};
use crate::dynamics::State;
use crate::policy::{ActionKind, Activation};
use crate::reach::{ReachSet, Scaling};

/// A local bound over one box or a set.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LocalBound {
    /// An upper bound of `Lip(g)` (scaled coordinates, Euclidean norm).
    pub lipschitz: f64,
    /// An upper bound of `Lip(g − id)` (the boundary condition of the theorem wants `< 1`).
    pub delta_lipschitz: f64,
    /// Pieces evaluated (those of the covering that meet the set).
    pub pieces: usize,
    /// The largest number of straddling hidden neurons on a piece.
    pub straddling: usize,
}

/// How the bounding box of a set is covered by pieces: first `cells[i]` equal parts along state
/// coordinate `i` (each ≥ 1), then up to `refine` further evaluations, each halving the piece
/// with the largest bound along its widest side (in scaled coordinates). The bound is the
/// largest over the leaves at any time, so the refinement only tightens it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct LocalGrid {
    /// The initial grid.
    pub cells: [usize; 3],
    /// Evaluations spent refining the worst pieces (two per split).
    pub refine: usize,
}

impl Default for LocalGrid {
    /// 4 × 4 × 4 pieces, then 2,000 refining evaluations.
    fn default() -> Self {
        LocalGrid {
            cells: [4, 4, 4],
            refine: 2_000,
        }
    }
}

/// A piece of the covering with its bound.
struct Leaf {
    lower: State,
    upper: State,
    bound: LocalBound,
}

/// The slope range of a component-wise clip to `[lo, hi]` over an input range `r`: 1 inside,
/// 0 beyond one end, `[0, 1]` when the range crosses an end.
fn clip_slope(r: (f64, f64), lo: f64, hi: f64) -> Iv {
    if r.0 >= lo && r.1 <= hi {
        Iv::point(1.0)
    } else if r.1 <= lo || r.0 >= hi {
        Iv::zero()
    } else {
        Iv::new(0.0, 1.0)
    }
}

/// The range of `tanh'(x) = 1 − tanh²(x)` over `x ∈ r`: between its values at the largest and
/// the smallest `|x|`, with the library margin on `tanh`.
fn tanh_slope(r: (f64, f64)) -> Iv {
    let iv = Iv::new(r.0, r.1);
    let (far, near) = (iv.mag(), iv.mig());
    let t_far = far.tanh();
    let t_far = up(t_far + libm_margin(t_far)).min(1.0);
    let t_near = near.tanh();
    let t_near = down(t_near - libm_margin(t_near)).max(0.0);
    Iv::new(
        down(1.0 - up(t_far * t_far)).max(0.0),
        up(1.0 - down(t_near * t_near)).min(1.0),
    )
}

impl ProvableSkill {
    /// The interval matrix `[J]` of secant matrices of `g` over the box `[lower, upper]` in the
    /// coordinates scaled by `scaling`, with the box's ranges (see the module docs).
    pub fn secant_matrix(&self, lower: State, upper: State, scaling: &Scaling) -> (IvMat, usize) {
        let piece = Piece::from_box(lower, upper);
        let centre: State = [0, 1, 2].map(|i| 0.5 * (lower[i] + upper[i]));
        let rg: LoopRanges = self.ranges(centre, &piece.domain());
        let s = scaling.diag();
        let inv: Vec<Iv> = s
            .iter()
            .map(|v| Iv::new(down(1.0 / v), up(1.0 / v)))
            .collect();
        let theta = Iv::new(lower[2], upper[2]);
        let (c, sn) = cos_sin(theta);
        let (bx, by) = (Iv::new(rg.offset[0].0, rg.offset[0].1), {
            let b = rg.offset[1];
            Iv::new(b.0, b.1)
        });
        // Observation (x, y, cos θ, sin θ, b_x, b_y), b = R(−θ)(g − p): its Jacobian rows.
        let one = Iv::point(1.0);
        let zero = Iv::zero();
        let neg = |a: Iv| Iv::new(-a.hi, -a.lo);
        let obs = [
            [one, zero, zero],
            [zero, one, zero],
            [zero, zero, neg(sn)],
            [zero, zero, c],
            [neg(c), neg(sn), by],
            [sn, neg(c), neg(bx)],
        ];
        let mut m = IvMat::zeros(6, 3);
        for (i, row) in obs.iter().enumerate() {
            for j in 0..3 {
                m.set(i, j, row[j].times(inv[j]));
            }
        }
        if let Some(n) = &self.norm {
            let d: Vec<Iv> = n
                .scale
                .iter()
                .zip(&rg.normalised)
                .map(|(&(k_lo, k_hi), &r)| {
                    Iv::new(k_lo, k_hi).times(clip_slope(r, -n.clip, n.clip))
                })
                .collect();
            m = m.scale_rows(&d);
        }
        let last = self.layers.len() - 1;
        for (li, layer) in self.layers.iter().enumerate() {
            m = m.left_point(&layer.weight, layer.rows);
            let pre = &rg.pre[li];
            let slopes: Vec<Iv> = if li < last {
                pre.iter()
                    .map(|&r| match self.activation {
                        Activation::Relu => clip_slope(r, 0.0, f64::INFINITY),
                        Activation::Tanh => tanh_slope(r),
                    })
                    .collect()
            } else {
                pre.iter()
                    .enumerate()
                    .map(|(i, &r)| {
                        let (lo, hi) = (self.low[i], self.high[i]);
                        let a = match self.action {
                            ActionKind::Clip => clip_slope(r, lo, hi),
                            ActionKind::TanhSquash => {
                                tanh_slope(r).times(Iv::new(0.5 * down(hi - lo), 0.5 * up(hi - lo)))
                            }
                        };
                        let u = self.u_max[i];
                        a.times(Iv::point(u)).times(clip_slope(rg.scaled[i], -u, u))
                    })
                    .collect()
            };
            m = m.scale_rows(&slopes);
        }
        // `m` is now ∂u/∂z (2 × 3). The step over the joint box of states and inputs:
        // z = τu₂/2, s = sinc z ∈ [1 − z²/6, 1], |sinc' z| ≤ |z|/3, L = τ u₁ s, φ = θ + z.
        let tau = Iv::point(self.tau);
        let half_tau = Iv::point(0.5 * self.tau);
        let u1 = Iv::new(rg.inputs[0].0, rg.inputs[0].1);
        let u2 = Iv::new(rg.inputs[1].0, rg.inputs[1].1);
        let zz = half_tau.times(u2);
        let zm = zz.mag();
        let sinc = Iv::new(down(1.0 - up(up(zm * zm) / 6.0)), 1.0);
        let dsinc = Iv::new(-up(zm / 3.0), up(zm / 3.0));
        let len = tau.times(u1).times(sinc);
        let (cp, sp) = cos_sin(theta.plus(zz));
        // ∂L/∂u₂ = τ u₁ sinc'(z) τ/2.
        let dl2 = tau.times(u1).times(dsinc).times(half_tau);
        let mut jx = IvMat::diag(&[one, one, one]);
        jx.set(0, 2, neg(len.times(sp)));
        jx.set(1, 2, len.times(cp));
        let mut jxs = IvMat::zeros(3, 3);
        for i in 0..3 {
            for j in 0..3 {
                jxs.set(i, j, jx.at(i, j).times(inv[j]));
            }
        }
        let mut ju = IvMat::zeros(3, 2);
        ju.set(0, 0, tau.times(sinc).times(cp));
        ju.set(1, 0, tau.times(sinc).times(sp));
        ju.set(0, 1, dl2.times(cp).minus(len.times(sp).times(half_tau)));
        ju.set(1, 1, dl2.times(sp).plus(len.times(cp).times(half_tau)));
        ju.set(2, 1, tau);
        let phys = jxs.add(&ju.mul(&m));
        let out: Vec<Iv> = s.iter().map(|v| Iv::point(*v)).collect();
        (phys.scale_rows(&out), rg.straddling)
    }

    /// The local bound over one box (see the module docs).
    pub fn local_lipschitz_box(&self, lower: State, upper: State, scaling: &Scaling) -> LocalBound {
        let (j, straddling) = self.secant_matrix(lower, upper, scaling);
        LocalBound {
            lipschitz: j.norm_bound(),
            delta_lipschitz: j.minus_identity().norm_bound(),
            pieces: 1,
            straddling,
        }
    }

    /// The local bound over a convex set: its bounding box covered by pieces (`grid`), the
    /// pieces that cannot meet the set skipped, the largest bound of the rest. Sound for every
    /// pair in a *convex* set (the segment between them crosses the pieces; see
    /// `docs/lipschitz.md`).
    pub fn local_lipschitz_set(
        &self,
        set: &ReachSet,
        grid: LocalGrid,
        scaling: &Scaling,
    ) -> LocalBound {
        let (lo, hi, padded) = match set {
            ReachSet::Box(b) => (b.lower(), b.upper(), None),
            ReachSet::Padded(p) => {
                let (l, h) = p.hull().bounds();
                let r = p.radius();
                let sc = p.scaling().diag();
                (
                    [0, 1, 2].map(|i| down(down(l[i] - r) / sc[i])),
                    [0, 1, 2].map(|i| up(up(h[i] + r) / sc[i])),
                    Some(p),
                )
            }
        };
        // Whether a piece may meet the set: the hull's largest face violation at the piece's
        // centre is at most the padding plus the piece's half-diagonal (faces have unit
        // normals, so the violation is 1-Lipschitz in scaled coordinates).
        let may_meet = |pl: State, pu: State| match padded {
            None => true,
            Some(p) => {
                let sc = p.scaling().diag();
                let cz = [0, 1, 2].map(|d| 0.5 * (pl[d] + pu[d]) * sc[d]);
                let hd = [0, 1, 2]
                    .map(|d| 0.5 * (pu[d] - pl[d]) * sc[d])
                    .iter()
                    .map(|v| v * v)
                    .sum::<f64>()
                    .sqrt();
                p.hull().max_violation(cz) <= (p.radius() + hd) * (1.0 + 1e-9) + 1e-12
            }
        };
        let eval = |pl: State, pu: State| {
            let mut b = self.local_lipschitz_box(pl, pu, scaling);
            // A NaN (non-finite input) must not be swallowed by `max`.
            if b.lipschitz.is_nan() || b.delta_lipschitz.is_nan() {
                b.lipschitz = f64::INFINITY;
                b.delta_lipschitz = f64::INFINITY;
            }
            Leaf {
                lower: pl,
                upper: pu,
                bound: b,
            }
        };
        let g = grid.cells.map(|n| n.max(1));
        let mut leaves: Vec<Leaf> = Vec::new();
        let mut evaluated = 0usize;
        for i in 0..g[0] {
            for j in 0..g[1] {
                for k in 0..g[2] {
                    let idx = [i, j, k];
                    let pl: State = [0, 1, 2].map(|d| cut(lo[d], hi[d], g[d], idx[d]));
                    let pu: State = [0, 1, 2].map(|d| cut(lo[d], hi[d], g[d], idx[d] + 1));
                    if may_meet(pl, pu) {
                        leaves.push(eval(pl, pu));
                        evaluated += 1;
                    }
                }
            }
        }
        let sc = scaling.diag();
        let mut budget = grid.refine;
        while budget >= 2 && !leaves.is_empty() {
            let worst = (0..leaves.len())
                .max_by(|&a, &b| {
                    leaves[a]
                        .bound
                        .lipschitz
                        .total_cmp(&leaves[b].bound.lipschitz)
                })
                .expect("non-empty");
            let leaf = leaves.swap_remove(worst);
            let d = (0..3)
                .max_by(|&a, &b| {
                    ((leaf.upper[a] - leaf.lower[a]) * sc[a])
                        .total_cmp(&((leaf.upper[b] - leaf.lower[b]) * sc[b]))
                })
                .expect("three sides");
            let mid = 0.5 * (leaf.lower[d] + leaf.upper[d]);
            if !(leaf.lower[d] < mid && mid < leaf.upper[d]) {
                // Too thin to split in floating point: keep it, stop refining.
                leaves.push(leaf);
                break;
            }
            let mut left_upper = leaf.upper;
            left_upper[d] = mid;
            let mut right_lower = leaf.lower;
            right_lower[d] = mid;
            for (pl, pu) in [(leaf.lower, left_upper), (right_lower, leaf.upper)] {
                if may_meet(pl, pu) {
                    leaves.push(eval(pl, pu));
                    evaluated += 1;
                }
            }
            budget -= 2;
        }
        if leaves.is_empty() {
            // Nothing evaluated (a degenerate set): no bound.
            return LocalBound {
                lipschitz: f64::INFINITY,
                delta_lipschitz: f64::INFINITY,
                pieces: evaluated,
                straddling: 0,
            };
        }
        LocalBound {
            lipschitz: leaves.iter().map(|l| l.bound.lipschitz).fold(0.0, f64::max),
            delta_lipschitz: leaves
                .iter()
                .map(|l| l.bound.delta_lipschitz)
                .fold(0.0, f64::max),
            pieces: leaves.len(),
            straddling: leaves.iter().map(|l| l.bound.straddling).max().unwrap_or(0),
        }
    }
}

/// The `k`-th of `n` cuts of `[lo, hi]` (the ends exact).
fn cut(lo: f64, hi: f64, n: usize, k: usize) -> f64 {
    if k == 0 {
        lo
    } else if k == n {
        hi
    } else {
        lo + (hi - lo) * k as f64 / n as f64
    }
}
