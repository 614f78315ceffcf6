//! A piece of a proven tube: a zonotope `x = c + Σ_k G_k·ε_k ⊕ [−rb, rb]` whose symbols are
//! tagged — the three start symbols of its sub-box of X0, one symbol per noise component and
//! step (exact: `ν_{t,i} = V·ε`), and error symbols (relaxations and remainders; the box `rb`
//! holds rounding and reduced errors). A piece is never merged with another: the start and
//! noise symbols stay, so a trajectory's own start and noise can be substituted into its piece
//! ([`Piece::substitute`]).

use super::affine::{Aff, Domain};
use super::closed_loop::{ProvableSkill, StageTimes};
use super::round::{down, err_bound, grow, up, U};
use crate::dynamics::State;
use crate::geometry::relation::convex_hull;
use crate::geometry::Point;
use crate::reach::Projection;

use std::time::Instant;

/// What a generator column stands for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Symbol {
    /// Start coordinate `i` of the piece's sub-box: `x0_i = mid_i + half_i·ε`.
    Start(u8),
    /// Noise component `dim` at global step `step` (1-based): `ν = V·ε`.
    Noise {
        /// The step whose transition the noise enters.
        step: u32,
        /// The state component.
        dim: u8,
    },
    /// A relaxation or remainder error (free in the substitution check).
    Error,
}

/// One piece (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct Piece {
    /// Centre.
    pub centre: [f64; 3],
    /// Generator columns.
    pub gens: Vec<[f64; 3]>,
    /// Their symbols.
    pub tags: Vec<Symbol>,
    /// Box radius (rounding and reduced errors).
    pub rb: [f64; 3],
    /// Centre of the piece's sub-box of X0.
    pub start_mid: State,
    /// Half-widths of the sub-box (the start symbols' scales).
    pub start_half: State,
    /// Straddling hidden neurons at the last step.
    pub straddling: usize,
}

impl Piece {
    /// The piece of the box `[lower, upper]` at its start: centre `mid`, one start generator per
    /// coordinate (`half ≥` both half-widths, rounded up).
    pub fn from_box(lower: State, upper: State) -> Piece {
        let mid: State = [0, 1, 2].map(|i| 0.5 * (lower[i] + upper[i]));
        let half: State = [0, 1, 2].map(|i| up(upper[i] - mid[i]).max(up(mid[i] - lower[i])));
        let gens = (0..3)
            .map(|i| {
                let mut g = [0.0; 3];
                g[i] = half[i];
                g
            })
            .collect();
        Piece {
            centre: mid,
            gens,
            tags: vec![Symbol::Start(0), Symbol::Start(1), Symbol::Start(2)],
            rb: [0.0; 3],
            start_mid: mid,
            start_half: half,
            straddling: 0,
        }
    }

    /// The domain of `δ = x − centre`.
    pub fn domain(&self) -> Domain {
        Domain::new(self.gens.clone(), self.rb)
    }

    /// Half-widths of the piece's interval hull (rounded up).
    pub fn radius(&self) -> [f64; 3] {
        let mut r = self.rb;
        for g in &self.gens {
            for i in 0..3 {
                r[i] += g[i].abs();
            }
        }
        r.map(|v| up(v * grow(self.gens.len() + 1)))
    }

    /// The interval hull `(lower, upper)`.
    pub fn hull(&self) -> (State, State) {
        let r = self.radius();
        (
            [0, 1, 2].map(|i| down(self.centre[i] - r[i])),
            [0, 1, 2].map(|i| up(self.centre[i] + r[i])),
        )
    }

    /// The piece one step later under `skill` with noise bound `noise` per component at global
    /// step `step`, keeping at most `max_errors` error generators (the smallest are boxed into
    /// `rb`).
    pub fn step(
        &self,
        skill: &ProvableSkill,
        noise: f64,
        step: u32,
        max_errors: usize,
        times: &mut StageTimes,
    ) -> Piece {
        let dom = self.domain();
        let (forms, fresh, straddling) = skill.image(self.centre, &dom, times);
        let t0 = Instant::now();
        let out = self.substitute_forms(&forms, fresh, noise, step, max_errors);
        times.piece += t0.elapsed().as_secs_f64();
        Piece { straddling, ..out }
    }

    /// `x' = c' + D·δ + E·η ± r` with `δ = Σ G_k ε_k ⊕ [−rb, rb]`: the columns `D·G_k` keep
    /// their symbols, `E`'s columns become error generators, `|D|·rb + r` and the rounding of
    /// `D·G` go to the new box.
    fn substitute_forms(
        &self,
        forms: &[Aff; 3],
        fresh: usize,
        noise: f64,
        step: u32,
        max_errors: usize,
    ) -> Piece {
        let k = self.gens.len();
        let mut gens = Vec::with_capacity(k + fresh + 3);
        let mut tags = Vec::with_capacity(k + fresh + 3);
        let mut rb = [0.0; 3];
        let mut mag = [0.0f64; 3];
        for (g, t) in self.gens.iter().zip(&self.tags) {
            let mut col = [0.0; 3];
            for (i, f) in forms.iter().enumerate() {
                col[i] = f.d[0] * g[0] + f.d[1] * g[1] + f.d[2] * g[2];
                mag[i] += (f.d[0] * g[0]).abs() + (f.d[1] * g[1]).abs() + (f.d[2] * g[2]).abs();
            }
            gens.push(col);
            tags.push(*t);
        }
        for (i, f) in forms.iter().enumerate() {
            let d_rb =
                f.d[0].abs() * self.rb[0] + f.d[1].abs() * self.rb[1] + f.d[2].abs() * self.rb[2];
            // Each column entry is a 3-term dot product; its error times |ε| ≤ 1 summed.
            rb[i] = up(up(d_rb * grow(3)) + f.r + err_bound(3, mag[i]));
        }
        for j in 0..fresh {
            let col = [0, 1, 2].map(|i| forms[i].e.get(j).copied().unwrap_or(0.0));
            if col != [0.0; 3] {
                gens.push(col);
                tags.push(Symbol::Error);
            }
        }
        if noise > 0.0 {
            for dim in 0..3u8 {
                let mut col = [0.0; 3];
                col[dim as usize] = noise;
                gens.push(col);
                tags.push(Symbol::Noise { step, dim });
            }
        }
        let mut p = Piece {
            centre: [forms[0].c, forms[1].c, forms[2].c],
            gens,
            tags,
            rb,
            start_mid: self.start_mid,
            start_half: self.start_half,
            straddling: 0,
        };
        p.reduce(max_errors);
        p
    }

    /// Boxes all but the `max_errors` largest error generators (by 1-norm) into `rb`.
    pub fn reduce(&mut self, max_errors: usize) {
        let mut errs: Vec<(f64, usize)> = self
            .tags
            .iter()
            .enumerate()
            .filter(|(_, t)| **t == Symbol::Error)
            .map(|(k, _)| (self.gens[k].iter().map(|v| v.abs()).sum(), k))
            .collect();
        if errs.len() <= max_errors {
            return;
        }
        errs.sort_by(|a, b| b.0.total_cmp(&a.0));
        let mut drop = vec![false; self.gens.len()];
        for &(_, k) in &errs[max_errors..] {
            drop[k] = true;
            for i in 0..3 {
                self.rb[i] += self.gens[k][i].abs();
            }
        }
        let n = errs.len();
        self.rb = self.rb.map(|v| up(v * grow(n)));
        let mut k = 0;
        self.gens.retain(|_| {
            k += 1;
            !drop[k - 1]
        });
        let mut k = 0;
        self.tags.retain(|_| {
            k += 1;
            !drop[k - 1]
        });
    }

    /// The two halves of the piece along start coordinate `dim` (exact subsets of the piece's
    /// set: `ε = ∓½ + ½ε'`), with their sub-boxes.
    pub fn split(&self, dim: usize) -> (Piece, Piece) {
        let k = self
            .tags
            .iter()
            .position(|t| *t == Symbol::Start(dim as u8))
            .expect("every piece keeps its start symbols");
        let g = self.gens[k].map(|v| 0.5 * v);
        let half = |sign: f64| {
            let mut p = self.clone();
            for i in 0..3 {
                p.centre[i] = self.centre[i] + sign * g[i];
                p.rb[i] = up(p.rb[i] + up(U * p.centre[i].abs()));
            }
            p.gens[k] = g;
            p.start_half[dim] = 0.5 * self.start_half[dim];
            p.start_mid[dim] = self.start_mid[dim] + sign * p.start_half[dim];
            p
        };
        (half(-1.0), half(1.0))
    }

    /// The start coordinate whose generator is largest (Euclidean norm in `(x, y)` plus `|θ|`)
    /// now: the direction to split along.
    pub fn widest_start(&self) -> usize {
        let mut best = (0, -1.0);
        for (g, t) in self.gens.iter().zip(&self.tags) {
            if let Symbol::Start(i) = t {
                let n = g[0].hypot(g[1]) + g[2].abs();
                if n > best.1 {
                    best = (*i as usize, n);
                }
            }
        }
        best.0
    }

    /// Whether `x0` lies in the piece's sub-box of X0.
    pub fn owns(&self, x0: State) -> bool {
        (0..3).all(|i| (x0[i] - self.start_mid[i]).abs() <= self.start_half[i])
    }

    /// Substitutes a trajectory's own start `x0` and noise `noise[t − 1]` (for global steps
    /// `t = 1, 2, …`; `noise_bound` is V) into the start and noise symbols: returns the point
    /// so obtained and the half-widths of what stays free (error generators and `rb`). The
    /// trajectory's state must lie within that box of the point.
    pub fn substitute(&self, x0: State, noise: &[State], noise_bound: f64) -> ([f64; 3], [f64; 3]) {
        let mut p = self.centre;
        let mut free = self.rb;
        for (g, t) in self.gens.iter().zip(&self.tags) {
            let eps = match t {
                Symbol::Start(i) => {
                    let i = *i as usize;
                    (x0[i] - self.start_mid[i]) / self.start_half[i]
                }
                Symbol::Noise { step, dim } => {
                    noise[*step as usize - 1][*dim as usize] / noise_bound
                }
                Symbol::Error => {
                    for i in 0..3 {
                        free[i] += g[i].abs();
                    }
                    continue;
                }
            };
            for i in 0..3 {
                p[i] += g[i] * eps;
            }
        }
        (p, free)
    }

    /// The projection to the position plane: the zonogon of the largest [`ZONOGON_GENERATORS`]
    /// `(x, y)` columns and `rb`, padded by a disc that covers the remaining columns (a sum of
    /// segments lies in the disc of the sum of their lengths) and the rounding of the vertices.
    pub fn project(&self) -> Projection {
        let mut cols: Vec<Point> = self
            .gens
            .iter()
            .filter(|g| g[0] != 0.0 || g[1] != 0.0)
            .map(|g| {
                if g[1] < 0.0 || (g[1] == 0.0 && g[0] < 0.0) {
                    [-g[0], -g[1]]
                } else {
                    [g[0], g[1]]
                }
            })
            .collect();
        if self.rb[0] > 0.0 {
            cols.push([self.rb[0], 0.0]);
        }
        if self.rb[1] > 0.0 {
            cols.push([0.0, self.rb[1]]);
        }
        let mut rest = 0.0;
        if cols.len() > ZONOGON_GENERATORS {
            cols.sort_by(|a, b| b[0].hypot(b[1]).total_cmp(&a[0].hypot(a[1])));
            for g in &cols[ZONOGON_GENERATORS..] {
                // hypot is within 1 ulp; raise it by a relative 4 ulp.
                rest += g[0].hypot(g[1]) * (1.0 + 4.0 * f64::EPSILON);
            }
            rest = up(rest * grow(cols.len()));
            cols.truncate(ZONOGON_GENERATORS);
        }
        // Angle order in the upper half plane (from +x to −x).
        cols.sort_by(|a, b| a[1].atan2(a[0]).total_cmp(&b[1].atan2(b[0])));
        let mut sum = [0.0, 0.0];
        let mut mag = self.centre[0].abs() + self.centre[1].abs();
        for g in &cols {
            sum[0] += g[0];
            sum[1] += g[1];
            mag += 2.0 * (g[0].abs() + g[1].abs());
        }
        // The lowest vertex is c − Σg; walk +2g in angle order, then −2g.
        let mut v = [self.centre[0] - sum[0], self.centre[1] - sum[1]];
        let mut pts = Vec::with_capacity(2 * cols.len() + 1);
        pts.push(v);
        let n = cols.len();
        for k in 0..2 * n {
            let (s, g) = if k < n {
                (2.0, cols[k])
            } else {
                (-2.0, cols[k - n])
            };
            v = [v[0] + s * g[0], v[1] + s * g[1]];
            pts.push(v);
        }
        Projection {
            polygon: convex_hull(&pts),
            padding: up(rest + err_bound(4 * n + 4, 2.0 * mag)),
        }
    }
}

/// The most generators [`Piece::project`] keeps in the zonogon (the rest pad it).
pub const ZONOGON_GENERATORS: usize = 16;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zonogon_projection_contains_the_zonotope() {
        let p = Piece {
            centre: [1.0, 2.0, 0.3],
            gens: vec![[0.1, 0.05, 0.0], [-0.02, 0.07, 0.1], [0.0, -0.03, 0.0]],
            tags: vec![Symbol::Start(0), Symbol::Start(1), Symbol::Error],
            rb: [0.001, 0.002, 0.0],
            start_mid: [0.0; 3],
            start_half: [1.0; 3],
            straddling: 0,
        };
        let proj = p.project();
        assert!(proj.polygon.len() >= 6);
        let poly = crate::geometry::ConvexPolygon::new(&proj.polygon).unwrap();
        for k in 0..64 {
            let e: Vec<f64> = (0..5)
                .map(|j| if k >> j & 1 == 1 { 1.0 } else { -1.0 })
                .collect();
            let mut x = [1.0 + e[3] * 0.001, 2.0 + e[4] * 0.002];
            for (g, s) in p.gens.iter().zip(&e) {
                x[0] += g[0] * s;
                x[1] += g[1] * s;
            }
            assert!(poly.signed_distance(x) <= proj.padding + 1e-15, "{x:?}");
        }
        // The halves cover the piece: a start coordinate maps into exactly one of them.
        let (a, b) = p.split(0);
        assert_eq!(a.start_half[0], 0.5);
        assert!(a.owns([-0.7, 0.0, 0.0]) && !b.owns([-0.7, 0.0, 0.0]));
    }
}
