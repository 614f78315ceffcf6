//! Affine forms over one step's variables: the state deviation `δ = x − c` (three coordinates,
//! ranging over the piece's zonotope, [`Domain`]) and fresh symbols `η_j ∈ [−1, 1]` created by
//! relaxations within the step, plus an interval radius `r` (rounding and remainders):
//!
//! ```text
//! a = c + d·δ + Σ_j e_j·η_j + [−r, r]
//! ```
//!
//! Every operation returns a form that encloses the exact real result for every admissible
//! `(δ, η)`; the rounding of its own arithmetic goes into `r` ([`super::round`]).

use super::round::{down, err_bound, grow, up};

/// The range of `δ`: the piece's zonotope `Σ_k G_k·ε_k ⊕ [−rb, rb]` (about its centre).
#[derive(Debug, Clone, PartialEq)]
pub struct Domain {
    gens: Vec<[f64; 3]>,
    rb: [f64; 3],
    delta: [f64; 3],
}

impl Domain {
    /// The zonotope with generator columns `gens` and box radius `rb` (non-negative).
    pub fn new(gens: Vec<[f64; 3]>, rb: [f64; 3]) -> Self {
        let mut delta = rb;
        for g in &gens {
            for i in 0..3 {
                delta[i] += g[i].abs();
            }
        }
        let n = gens.len() + 1;
        let delta = delta.map(|v| up(v * grow(n)));
        Domain { gens, rb, delta }
    }

    /// A bound on `|δ_i|` over the domain.
    pub fn delta(&self) -> [f64; 3] {
        self.delta
    }

    /// An upper bound of `max |d·δ|` over the domain: `Σ_k |d·G_k| + Σ_i |d_i|·rb_i`.
    pub fn linear_radius(&self, d: &[f64; 3]) -> f64 {
        if d == &[0.0; 3] {
            return 0.0;
        }
        let mut s = 0.0;
        let mut mag = 0.0;
        for g in &self.gens {
            s += (d[0] * g[0] + d[1] * g[1] + d[2] * g[2]).abs();
            mag += (d[0] * g[0]).abs() + (d[1] * g[1]).abs() + (d[2] * g[2]).abs();
        }
        for i in 0..3 {
            s += (d[i] * self.rb[i]).abs();
            mag += (d[i] * self.rb[i]).abs();
        }
        up(s * grow(self.gens.len() + 3) + err_bound(3 * self.gens.len() + 6, mag))
    }
}

/// An affine form `c + d·δ + e·η ± r` (see the module docs). `e` may be shorter than the number
/// of fresh symbols: missing coefficients are zero.
#[derive(Debug, Clone, PartialEq)]
pub struct Aff {
    /// Centre.
    pub c: f64,
    /// Coefficients of `δ`.
    pub d: [f64; 3],
    /// Coefficients of the fresh symbols.
    pub e: Vec<f64>,
    /// Interval radius (≥ 0).
    pub r: f64,
}

impl Aff {
    /// The constant `c` (exact).
    pub fn constant(c: f64) -> Self {
        Aff {
            c,
            d: [0.0; 3],
            e: vec![],
            r: 0.0,
        }
    }

    /// The state coordinate `x_i = centre_i + δ_i` (exact).
    pub fn state(i: usize, centre: f64) -> Self {
        let mut d = [0.0; 3];
        d[i] = 1.0;
        Aff {
            c: centre,
            d,
            e: vec![],
            r: 0.0,
        }
    }

    /// An upper bound of `|a − c|` over the domain.
    pub fn radius(&self, dom: &Domain) -> f64 {
        let s: f64 = self.e.iter().map(|v| v.abs()).sum();
        up((dom.linear_radius(&self.d) + s * grow(self.e.len()) + self.r) * grow(3))
    }

    /// An enclosure `[lo, hi]` of the form's values over the domain.
    pub fn range(&self, dom: &Domain) -> (f64, f64) {
        let rad = self.radius(dom);
        (down(self.c - rad), up(self.c + rad))
    }

    /// An upper bound of `|a|` over the domain.
    pub fn max_abs(&self, dom: &Domain) -> f64 {
        let (lo, hi) = self.range(dom);
        lo.abs().max(hi.abs())
    }

    /// The sum of `|coefficient| × bound of its symbol` (for rounding-error bounds): `|c| +
    /// Σ|d_i|·Δ_i + Σ|e_j|` (without `r`).
    fn magnitude(&self, dom: &Domain) -> f64 {
        let dl = dom.delta();
        let mut m = self.c.abs();
        for i in 0..3 {
            m += self.d[i].abs() * dl[i];
        }
        for v in &self.e {
            m += v.abs();
        }
        m
    }

    /// The form with `δ`'s part and the fresh part kept and the centre set to zero: `a − c`
    /// (exact).
    pub fn deviation(&self) -> Self {
        Aff {
            c: 0.0,
            ..self.clone()
        }
    }

    /// Adds `extra ≥ 0` to the interval radius (rounded up).
    pub fn widen(mut self, extra: f64) -> Self {
        self.r = up(self.r + extra);
        self
    }

    /// Sets the coefficient of fresh symbol `j` (which must be new to this form).
    pub fn with_symbol(mut self, j: usize, coefficient: f64) -> Self {
        if self.e.len() <= j {
            self.e.resize(j + 1, 0.0);
        }
        self.e[j] = coefficient;
        self
    }
}

/// `b + Σ_j w_j·x_j` with the rounding error of every coefficient added to the radius.
pub fn lincomb(w: &[f64], xs: &[&Aff], b: f64, dom: &Domain) -> Aff {
    let m = xs.iter().map(|x| x.e.len()).max().unwrap_or(0);
    let mut out = Aff {
        c: b,
        d: [0.0; 3],
        e: vec![0.0; m],
        r: 0.0,
    };
    let (mut mag, mut rr) = (b.abs(), 0.0);
    for (&wj, x) in w.iter().zip(xs) {
        if wj == 0.0 {
            continue;
        }
        out.c += wj * x.c;
        for i in 0..3 {
            out.d[i] += wj * x.d[i];
        }
        for (o, v) in out.e.iter_mut().zip(&x.e) {
            *o += wj * v;
        }
        mag += wj.abs() * x.magnitude(dom);
        rr += wj.abs() * x.r;
    }
    let n = w.len() + 1;
    out.r = up(rr * grow(n) + err_bound(n, mag));
    out
}

/// `a + b`.
pub fn add(a: &Aff, b: &Aff, dom: &Domain) -> Aff {
    lincomb(&[1.0, 1.0], &[a, b], 0.0, dom)
}

/// `k·a + b` for constants `k`, `b`.
pub fn affine(a: &Aff, k: f64, b: f64, dom: &Domain) -> Aff {
    lincomb(&[k], &[a], b, dom)
}

/// `k·a` for a constant `k` known only to lie in `[k_lo, k_hi]`: the midpoint's product, and the
/// half-width times `max |a|` in the radius.
pub fn scale_interval(a: &Aff, k_lo: f64, k_hi: f64, dom: &Domain) -> Aff {
    let mid = 0.5 * (k_lo + k_hi);
    let half = up(k_hi - mid).max(up(mid - k_lo));
    let am = a.max_abs(dom);
    affine(a, mid, 0.0, dom).widen(up(half * am))
}

/// `a·b`: the linear terms `a_c·(b − b_c) + b_c·(a − a_c)`, and `(a − a_c)·(b − b_c)` (bounded
/// by the product of the radii) as a fresh symbol, so that everything computed from the product
/// shares it.
pub fn mul(a: &Aff, b: &Aff, dom: &Domain, fresh: &mut usize) -> Aff {
    let (ra, rb) = (a.radius(dom), b.radius(dom));
    let (da, db) = (a.deviation(), b.deviation());
    let mut out = lincomb(&[b.c, a.c], &[&da, &db], 0.0, dom);
    let cc = a.c * b.c;
    out.c = cc;
    // The centre product's rounding in the radius; the quadratic remainder as a fresh symbol.
    let j = *fresh;
    *fresh += 1;
    out.widen(err_bound(1, cc.abs()))
        .with_symbol(j, up(ra * rb))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dom() -> Domain {
        Domain::new(
            vec![[0.1, 0.0, 0.02], [0.0, 0.05, -0.01]],
            [1e-3, 1e-3, 0.0],
        )
    }

    /// Evaluates `a` at `(δ, η)` exactly enough (the tests stay far from the rounding level).
    fn eval(a: &Aff, delta: [f64; 3], eta: &[f64]) -> f64 {
        a.c + (0..3).map(|i| a.d[i] * delta[i]).sum::<f64>()
            + a.e.iter().zip(eta).map(|(x, y)| x * y).sum::<f64>()
    }

    #[test]
    fn products_and_ranges_enclose_point_values() {
        let d = dom();
        let x = Aff::state(0, 1.0);
        let y = Aff::state(1, -2.0).with_symbol(0, 0.01);
        let mut fresh = 1;
        let p = mul(&x, &y, &d, &mut fresh);
        let s = scale_interval(&add(&x, &y, &d), 0.5, 0.5000001, &d);
        for a in [-1.0, -0.3, 0.0, 0.7, 1.0] {
            for b in [-1.0, 0.2, 1.0] {
                for eta in [-1.0, 1.0] {
                    let delta = [0.1 * a, 0.05 * b, 0.02 * a - 0.01 * b];
                    let (xv, yv) = (1.0 + delta[0], -2.0 + delta[1] + 0.01 * eta);
                    let pv = eval(&p, delta, &[eta]);
                    assert!(
                        (xv * yv - pv).abs() <= p.r + p.e[1].abs(),
                        "{} vs {pv}",
                        xv * yv
                    );
                    let (lo, hi) = p.range(&d);
                    assert!(lo <= xv * yv && xv * yv <= hi);
                    let sv = eval(&s, delta, &[eta]);
                    assert!(((xv + yv) * 0.50000005 - sv).abs() <= s.r);
                }
            }
        }
        // The linear radius is exact for a zonotope: d = (1, 0, 0) gives 0.1 + 1e-3.
        let r = d.linear_radius(&[1.0, 0.0, 0.0]);
        assert!((0.101..0.101 + 1e-12).contains(&r));
    }
}
