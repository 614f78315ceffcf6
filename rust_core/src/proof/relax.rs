//! Relaxations of the closed loop's non-affine scalar maps on affine forms: ReLU by DeepZ (Singh
//! et al., "Fast and Effective Robustness Certification", NeurIPS 2018), `tanh` by the DeepZ
//! parallelogram, and `clip` as two ReLUs. Each straddling case creates one fresh symbol (the
//! counter `fresh` hands out its index), so the error is shared by everything computed from the
//! same neuron.
//!
//! Soundness does not rest on the slope being the ideal one: for any slope `λ` used, the
//! offset band is computed from `λ` itself (see each function), so a rounded slope only costs
//! tightness.

use super::affine::{affine, lincomb, Aff, Domain};
use super::round::{down, libm_margin, up};

/// `max(a, 0)`. Stable neurons are exact; a straddling one (`l < 0 < u`) becomes
/// `λ·a + μ + μ·η` with `λ = u / (u − l)` and `μ` half the range of `relu(x) − λx` over
/// `[l, u]`, which is `[0, max(−λ·l, (1 − λ)·u)]` for every `λ ∈ [0, 1]` (the function is
/// piecewise linear with its extremes at `l`, `0`, `u`).
pub fn relu(a: &Aff, dom: &Domain, fresh: &mut usize) -> Aff {
    let (l, u) = a.range(dom);
    if u <= 0.0 {
        return Aff::constant(0.0);
    }
    if l >= 0.0 {
        return a.clone();
    }
    let lambda = (u / (u - l)).clamp(0.0, 1.0);
    let top = up(-lambda * l).max(up(up(1.0 - lambda) * u));
    let mu = up(0.5 * top);
    let j = *fresh;
    *fresh += 1;
    affine(a, lambda, mu, dom).with_symbol(j, mu)
}

/// `tanh`, lower and upper bounds with the library-function margin.
fn tanh_bounds(x: f64) -> (f64, f64) {
    let t = x.tanh();
    let m = libm_margin(t);
    (down(t - m).max(-1.0), up(t + m).min(1.0))
}

/// `tanh(a)`: with `λ` at most the smallest slope of `tanh` on `[l, u]` (at the endpoint of
/// larger magnitude; lowered by `10⁻¹⁴` for the rounding of `1 − t²`), `tanh(x) − λx` is
/// non-decreasing on `[l, u]`, so its range is `[tanh l − λl, tanh u − λu]`; the form is
/// `λ·a + mid + half·η`.
pub fn tanh(a: &Aff, dom: &Domain, fresh: &mut usize) -> Aff {
    let (l, u) = a.range(dom);
    let (tl, _) = tanh_bounds(l);
    let (_, tu) = tanh_bounds(u);
    let slope = |x: f64| {
        let t = x.tanh();
        1.0 - t * t
    };
    let lambda = (slope(l).min(slope(u)) - 1e-14).max(0.0);
    // The exact products lie within one ulp of the computed ones.
    let lo = down(tl - up(lambda * l));
    let hi = up(tu - down(lambda * u));
    let mid = 0.5 * (lo + hi);
    let half = up(hi - mid).max(up(mid - lo));
    let j = *fresh;
    *fresh += 1;
    affine(a, lambda, mid, dom).with_symbol(j, half)
}

/// `clamp(a, lo, hi)` (`lo < hi`): exact when the range lies inside, at or beyond a bound;
/// otherwise `a − relu(a − hi) + relu(lo − a)`.
pub fn clip(a: &Aff, lo: f64, hi: f64, dom: &Domain, fresh: &mut usize) -> Aff {
    let (l, u) = a.range(dom);
    if l >= lo && u <= hi {
        return a.clone();
    }
    if u <= lo {
        return Aff::constant(lo);
    }
    if l >= hi {
        return Aff::constant(hi);
    }
    let mut out = a.clone();
    if u > hi {
        let over = relu(&affine(a, 1.0, -hi, dom), dom, fresh);
        out = lincomb(&[1.0, -1.0], &[&out, &over], 0.0, dom);
    }
    if l < lo {
        let under = relu(&affine(a, -1.0, lo, dom), dom, fresh);
        out = lincomb(&[1.0, 1.0], &[&out, &under], 0.0, dom);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `x = 0.3 + 0.9·ε` over a one-generator domain, checked at many points.
    fn check(f: impl Fn(f64) -> f64, relax: impl Fn(&Aff, &Domain, &mut usize) -> Aff) {
        for (c, g) in [
            (0.3, 0.9),
            (-2.0, 0.5),
            (1.5, 3.0),
            (0.0, 1e-9),
            (-0.5, 0.4),
        ] {
            let dom = Domain::new(vec![[g, 0.0, 0.0]], [0.0; 3]);
            let x = Aff::state(0, c);
            let mut fresh = 0;
            let y = relax(&x, &dom, &mut fresh);
            for k in 0..=200 {
                let eps = -1.0 + k as f64 / 100.0;
                let xv = c + g * eps;
                let centre = y.c + y.d[0] * g * eps;
                let err = (f(xv) - centre).abs();
                let slack: f64 = y.e.iter().map(|v| v.abs()).sum::<f64>() + y.r;
                assert!(
                    err <= slack + 1e-15,
                    "c={c} g={g} eps={eps}: {err} > {slack}"
                );
            }
        }
    }

    #[test]
    fn relaxations_enclose_their_functions() {
        check(|x| x.max(0.0), relu);
        check(|x| x.tanh(), tanh);
        check(|x| x.clamp(-1.0, 1.0), |a, d, f| clip(a, -1.0, 1.0, d, f));
        check(|x| x.clamp(0.0, 0.2), |a, d, f| clip(a, 0.0, 0.2, d, f));
    }

    #[test]
    fn stable_neurons_are_exact() {
        let dom = Domain::new(vec![[0.1, 0.0, 0.0]], [0.0; 3]);
        let mut fresh = 0;
        let x = Aff::state(0, 1.0);
        assert_eq!(relu(&x, &dom, &mut fresh), x);
        assert_eq!(
            relu(&Aff::state(0, -1.0), &dom, &mut fresh),
            Aff::constant(0.0)
        );
        assert_eq!(clip(&x, -2.0, 2.0, &dom, &mut fresh), x);
        assert_eq!(fresh, 0, "no fresh symbol for a stable neuron");
    }
}
