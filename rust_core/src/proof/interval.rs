//! Interval scalars and interval matrices with outward rounding, for the local Lipschitz bounds
//! of [`super::lipschitz`]: every operation returns an interval that contains the exact real
//! result for all real arguments in its operands (each `+`, `−`, `×` is correctly rounded, so
//! the neighbours [`down`]/[`up`] of the rounded result bound the exact one; see
//! [`super::round`]).

use super::round::{down, libm_margin, up};
use crate::policy::lipschitz::spectral_norm_bound;

/// A closed interval `[lo, hi]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Iv {
    /// Lower end.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
}

impl Iv {
    /// `[lo, hi]` (the caller keeps `lo ≤ hi`).
    pub fn new(lo: f64, hi: f64) -> Iv {
        Iv { lo, hi }
    }

    /// The point `x` (exact).
    pub fn point(x: f64) -> Iv {
        Iv { lo: x, hi: x }
    }

    /// `[0, 0]`.
    pub fn zero() -> Iv {
        Iv::point(0.0)
    }

    /// `self + o`.
    pub fn plus(self, o: Iv) -> Iv {
        Iv {
            lo: down(self.lo + o.lo),
            hi: up(self.hi + o.hi),
        }
    }

    /// `self − o`.
    pub fn minus(self, o: Iv) -> Iv {
        Iv {
            lo: down(self.lo - o.hi),
            hi: up(self.hi - o.lo),
        }
    }

    /// `self × o`.
    pub fn times(self, o: Iv) -> Iv {
        let p = [
            self.lo * o.lo,
            self.lo * o.hi,
            self.hi * o.lo,
            self.hi * o.hi,
        ];
        Iv {
            lo: down(p.iter().copied().fold(f64::INFINITY, f64::min)),
            hi: up(p.iter().copied().fold(f64::NEG_INFINITY, f64::max)),
        }
    }

    /// `max(|lo|, |hi|)`: a bound of `|x|` over the interval.
    pub fn mag(self) -> f64 {
        self.lo.abs().max(self.hi.abs())
    }

    /// The smallest `|x|` over the interval (0 when it contains 0).
    pub fn mig(self) -> f64 {
        if self.lo <= 0.0 && self.hi >= 0.0 {
            0.0
        } else {
            self.lo.abs().min(self.hi.abs())
        }
    }

    /// Whether `x ∈ [lo, hi]`.
    pub fn contains(self, x: f64) -> bool {
        self.lo <= x && x <= self.hi
    }
}

/// Enclosures of `cos` and `sin` over `a`: with the midpoint `m` and half-width `h`,
/// `|cos x − cos m| ≤ min(h, |sin m|·h + h²/2)` (Taylor with Lagrange remainder, `|cos''| ≤ 1`),
/// and the same with the roles swapped for `sin`; the library values get
/// [`libm_margin`], and both are intersected with `[−1, 1]`.
pub fn cos_sin(a: Iv) -> (Iv, Iv) {
    let m = 0.5 * (a.lo + a.hi);
    let h = up(a.hi - m).max(up(m - a.lo));
    let (s, c) = m.sin_cos();
    let quad = up(0.5 * up(h * h));
    let dev = |other: f64| h.min(up(up(other.abs() * h) + quad));
    let enclose = |v: f64, d: f64| {
        let e = up(d + libm_margin(v));
        Iv::new(down(v - e).max(-1.0), up(v + e).min(1.0))
    };
    (enclose(c, dev(s)), enclose(s, dev(c)))
}

/// An interval matrix, row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct IvMat {
    /// Rows.
    pub rows: usize,
    /// Columns.
    pub cols: usize,
    /// The entries, row-major.
    pub v: Vec<Iv>,
}

impl IvMat {
    /// The `rows × cols` zero matrix.
    pub fn zeros(rows: usize, cols: usize) -> IvMat {
        IvMat {
            rows,
            cols,
            v: vec![Iv::zero(); rows * cols],
        }
    }

    /// A diagonal matrix with the given entries.
    pub fn diag(d: &[Iv]) -> IvMat {
        let n = d.len();
        let mut m = IvMat::zeros(n, n);
        for (i, x) in d.iter().enumerate() {
            m.v[i * n + i] = *x;
        }
        m
    }

    /// Entry `(i, j)`.
    pub fn at(&self, i: usize, j: usize) -> Iv {
        self.v[i * self.cols + j]
    }

    /// Sets entry `(i, j)`.
    pub fn set(&mut self, i: usize, j: usize, x: Iv) {
        self.v[i * self.cols + j] = x;
    }

    /// `W · self` for a point matrix `W` (row-major, `w_rows × self.rows`).
    pub fn left_point(&self, w: &[f64], w_rows: usize) -> IvMat {
        let k = self.rows;
        let mut out = IvMat::zeros(w_rows, self.cols);
        for i in 0..w_rows {
            let row = &w[i * k..(i + 1) * k];
            for j in 0..self.cols {
                let mut acc = Iv::zero();
                for (l, &wl) in row.iter().enumerate() {
                    if wl != 0.0 {
                        acc = acc.plus(Iv::point(wl).times(self.at(l, j)));
                    }
                }
                out.set(i, j, acc);
            }
        }
        out
    }

    /// `diag(d) · self` (row `i` times `d[i]`).
    pub fn scale_rows(&self, d: &[Iv]) -> IvMat {
        let mut out = self.clone();
        for i in 0..self.rows {
            for j in 0..self.cols {
                out.set(i, j, d[i].times(self.at(i, j)));
            }
        }
        out
    }

    /// `self · o`.
    pub fn mul(&self, o: &IvMat) -> IvMat {
        let mut out = IvMat::zeros(self.rows, o.cols);
        for i in 0..self.rows {
            for j in 0..o.cols {
                let mut acc = Iv::zero();
                for l in 0..self.cols {
                    acc = acc.plus(self.at(i, l).times(o.at(l, j)));
                }
                out.set(i, j, acc);
            }
        }
        out
    }

    /// `self + o`.
    pub fn add(&self, o: &IvMat) -> IvMat {
        IvMat {
            rows: self.rows,
            cols: self.cols,
            v: self.v.iter().zip(&o.v).map(|(a, b)| a.plus(*b)).collect(),
        }
    }

    /// `self − I` (square).
    pub fn minus_identity(&self) -> IvMat {
        let mut out = self.clone();
        for i in 0..self.rows.min(self.cols) {
            out.set(i, i, self.at(i, i).minus(Iv::point(1.0)));
        }
        out
    }

    /// Whether the point matrix `m` (row-major) lies in `self` entrywise.
    pub fn contains(&self, m: &[f64]) -> bool {
        self.v.iter().zip(m).all(|(a, x)| a.contains(*x))
    }

    /// An upper bound of `‖M‖₂` over every `M` in the interval matrix: the smaller of
    /// `‖ |M|max ‖₂` (entrywise magnitudes; the spectral norm is monotone on non-negative
    /// matrices and `‖M‖₂ ≤ ‖|M|‖₂`) and `‖M_c‖₂ + ‖R‖₂` (`M_c` the computed midpoints, `R` the
    /// entrywise distances to the ends, rounded up), both from
    /// [`spectral_norm_bound`] (an upper bound with its own margin).
    pub fn norm_bound(&self) -> f64 {
        let mags: Vec<f64> = self.v.iter().map(|a| a.mag()).collect();
        let mid: Vec<f64> = self.v.iter().map(|a| 0.5 * (a.lo + a.hi)).collect();
        let rad: Vec<f64> = self
            .v
            .iter()
            .zip(&mid)
            .map(|(a, c)| up(a.hi - c).max(up(c - a.lo)))
            .collect();
        let by_mag = spectral_norm_bound(&mags, self.rows, self.cols);
        let by_mid = up(spectral_norm_bound(&mid, self.rows, self.cols)
            + spectral_norm_bound(&rad, self.rows, self.cols));
        by_mag.min(by_mid)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arithmetic_encloses_sampled_values() {
        let a = Iv::new(-0.3, 0.7);
        let b = Iv::new(0.2, 1.1);
        for i in 0..=20 {
            for j in 0..=20 {
                let x = a.lo + (a.hi - a.lo) * i as f64 / 20.0;
                let y = b.lo + (b.hi - b.lo) * j as f64 / 20.0;
                assert!(a.plus(b).contains(x + y));
                assert!(a.minus(b).contains(x - y));
                assert!(a.times(b).contains(x * y));
            }
        }
        assert_eq!(a.mig(), 0.0);
        assert_eq!(b.mig(), 0.2);
        assert_eq!(a.mag(), 0.7);
    }

    #[test]
    fn cos_sin_enclose_the_functions() {
        for (lo, hi) in [
            (-0.1, 0.05),
            (1.0, 1.4),
            (3.0, 3.3),
            (-2.0, 2.0),
            (0.5, 0.5),
        ] {
            let (c, s) = cos_sin(Iv::new(lo, hi));
            for k in 0..=200 {
                let x: f64 = lo + (hi - lo) * k as f64 / 200.0;
                assert!(c.contains(x.cos()) && s.contains(x.sin()), "{lo} {hi} {x}");
            }
        }
        // Narrow intervals give narrow enclosures.
        let (c, _) = cos_sin(Iv::new(0.2, 0.21));
        assert!(c.hi - c.lo < 0.005);
    }

    #[test]
    fn norm_bound_dominates_members_and_is_exact_on_points() {
        // A rotation: |R| has norm √2, the midpoint form gives 1.
        let (s, c) = 0.7f64.sin_cos();
        let r = [c, -s, s, c];
        let m = IvMat {
            rows: 2,
            cols: 2,
            v: r.iter().map(|x| Iv::point(*x)).collect(),
        };
        let n = m.norm_bound();
        assert!((1.0..1.0 + 1e-8).contains(&n), "{n}");
        let wide = IvMat {
            rows: 2,
            cols: 2,
            v: vec![
                Iv::new(0.0, 1.0),
                Iv::new(-0.5, 0.5),
                Iv::new(0.2, 0.3),
                Iv::new(0.9, 1.0),
            ],
        };
        let nb = wide.norm_bound();
        for a in [0.0, 1.0] {
            for b in [-0.5, 0.5] {
                for cc in [0.2, 0.3] {
                    for d in [0.9, 1.0] {
                        let p = [a, b, cc, d];
                        assert!(wide.contains(&p));
                        assert!(spectral_norm_bound(&p, 2, 2) <= nb);
                    }
                }
            }
        }
        // Products enclose products of members.
        let p = wide.mul(&m);
        let member = [0.5, 0.1, 0.25, 0.95];
        let prod = [
            member[0] * r[0] + member[1] * r[2],
            member[0] * r[1] + member[1] * r[3],
            member[2] * r[0] + member[3] * r[2],
            member[2] * r[1] + member[3] * r[3],
        ];
        assert!(p.contains(&prod));
    }
}
