//! `cos`, `sin` and `sinc` of affine forms: first-order Taylor at the centre with a Lagrange
//! remainder. With `t = a − a_c` and `ρ ≥ |t|` over the domain,
//! `f(a) = f(a_c) + f'(a_c)·t + f''(ξ)·t²/2`, `ξ` between `a_c` and `a`. For `cos`/`sin`,
//! `|f''(ξ)| ≤ min(1, |f''(a_c)| + ρ)` (`f''` is 1-Lipschitz); for `sinc z = ∫₀¹ cos(zs) ds`,
//! `|sinc''| ≤ ∫₀¹ s² ds = 1/3`. The values and slopes at the centre come from the library
//! with their margins ([`super::round::libm_margin`]; for `sinc`, see [`sinc`]): a value error
//! `m₀` and a slope error `m₁` add `m₀ + m₁·ρ` to the radius. The Lagrange remainder is a fresh
//! symbol (shared by everything computed from the value).

use super::affine::{affine, Aff, Domain};
use super::round::{libm_margin, up};
use crate::dynamics::sinc as sinc_value;

/// `(cos a, sin a)`.
pub fn cos_sin(a: &Aff, dom: &Domain, fresh: &mut usize) -> (Aff, Aff) {
    let t = a.deviation();
    let rho = t.radius(dom);
    let (s0, c0) = a.c.sin_cos();
    let (ms, mc) = (libm_margin(s0), libm_margin(c0));
    let rem = |f2: f64| up(up(f2.min(1.0) * rho) * rho * 0.5);
    // cos'' = −cos, sin'' = −sin.
    let (cos_rem, sin_rem) = (rem(up(c0.abs() + mc + rho)), rem(up(s0.abs() + ms + rho)));
    let j = *fresh;
    *fresh += 2;
    (
        affine(&t, -s0, c0, dom)
            .widen(up(mc + up(ms * rho)))
            .with_symbol(j, cos_rem),
        affine(&t, c0, s0, dom)
            .widen(up(ms + up(mc * rho)))
            .with_symbol(j + 1, sin_rem),
    )
}

/// `sinc'(z)`: its Taylor polynomial `−z/3 + z³/30 − z⁵/840 + z⁷/45360` for `|z| < 0.1`
/// (truncation below `z⁹/3991680 < 3·10⁻¹⁶`), `(z cos z − sin z)/z²` otherwise (absolute error
/// below `10⁻¹³` for `|z| ≥ 0.1`: the numerator's error of a few ulp of `|z| + 1` over `z²`).
fn sinc_slope(z: f64) -> f64 {
    if z.abs() < 0.1 {
        let z2 = z * z;
        z * (-1.0 / 3.0 + z2 * (1.0 / 30.0 + z2 * (-1.0 / 840.0 + z2 / 45_360.0)))
    } else {
        (z * z.cos() - z.sin()) / (z * z)
    }
}

/// `sinc a`, with the value margin `10⁻¹⁵` (the crate's `sinc`: Taylor truncation below
/// `2.6·10⁻¹⁸` near 0, else `sin z / z` within a few ulp of a value of magnitude ≤ 1) and the
/// slope margin `10⁻¹²` (see `sinc_slope`).
pub fn sinc(a: &Aff, dom: &Domain, fresh: &mut usize) -> Aff {
    let t = a.deviation();
    let rho = t.radius(dom);
    let (v0, s0) = (sinc_value(a.c), sinc_slope(a.c));
    let rem = up(up(rho * rho) / 6.0 * (1.0 + 1e-15));
    let j = *fresh;
    *fresh += 1;
    affine(&t, s0, v0, dom)
        .widen(up(1e-15 + up(1e-12 * rho)))
        .with_symbol(j, rem)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn taylor_forms_enclose_the_functions() {
        for (c, g) in [
            (0.3, 0.2),
            (2.0, 0.05),
            (-3.0, 1.0),
            (0.0, 0.075),
            (0.15, 0.1),
        ] {
            let dom = Domain::new(vec![[0.0, 0.0, g]], [0.0; 3]);
            let a = Aff::state(2, c);
            let mut fresh = 0;
            let (co, si) = cos_sin(&a, &dom, &mut fresh);
            let sc = sinc(&a, &dom, &mut fresh);
            for k in 0..=100 {
                let eps = -1.0 + k as f64 / 50.0;
                let x = c + g * eps;
                for (f, form) in [(x.cos(), &co), (x.sin(), &si), (sinc_value(x), &sc)] {
                    let centre = form.c + form.d[2] * g * eps;
                    let slack = form.r + form.e.iter().map(|v| v.abs()).sum::<f64>();
                    assert!((f - centre).abs() <= slack, "c={c} g={g} x={x}");
                }
            }
        }
        for z in [0.0, 0.05, 0.099, 0.1, 0.7, -2.0] {
            let h = 1e-6;
            let fd = (sinc_value(z + h) - sinc_value(z - h)) / (2.0 * h);
            assert!((sinc_slope(z) - fd).abs() < 1e-8);
        }
    }
}
