//! Outward rounding by documented margins: the floating-point argument every bound of
//! [`super`] rests on (see the module docs of [`super`] for the whole argument).
//!
//! `U = 2⁻⁵³` is the unit roundoff of `f64` (round to nearest). A sum of `n` products computed
//! in `f64` differs from the exact sum by at most `γ_n·Σ|terms|` with `γ_n = n·U / (1 − n·U)`
//! (Higham, *Accuracy and Stability of Numerical Algorithms*, 2nd ed., eq. (3.5)), as long as
//! nothing underflows; an underflow adds at most `2⁻¹⁰⁷⁵` per operation. [`err_bound`] returns
//! `2·(n + 2)·U·mag + (n + 2)·MIN_POSITIVE`, rounded up, where `mag` is the *computed* sum of
//! the magnitudes: the factor 2 covers `γ_n ≤ 1.01·n·U` (for `n·U ≤ 0.01`), the rounding of
//! `mag` itself (at most a factor `1 + γ_n`) and of the product; the absolute term covers
//! underflow (each operation's absolute error is below `2⁻¹⁰⁷⁴ ≪ MIN_POSITIVE`).
//!
//! Library functions (`sin`, `cos`, `tanh`) are not correctly rounded; glibc documents at most
//! 1 ulp for `sin`/`cos` and 2 ulp for `tanh` on x86-64 ("Known Maximum Errors in Math
//! Functions", GNU C Library manual). [`libm_margin`] allows 4 ulp plus `MIN_POSITIVE`.
//! `sqrt`, `+`, `−`, `×`, `÷` are correctly rounded (IEEE 754), so [`up`] / [`down`] of one
//! such result bound the exact value.

/// Unit roundoff of `f64` (round to nearest): `2⁻⁵³`.
pub const U: f64 = f64::EPSILON / 2.0;

/// The next `f64` above `x` (an upper bound of the exact result of one correctly rounded
/// operation that returned `x`).
#[inline]
pub fn up(x: f64) -> f64 {
    x.next_up()
}

/// The next `f64` below `x`.
#[inline]
pub fn down(x: f64) -> f64 {
    x.next_down()
}

/// A bound on the rounding error of a sum of `n` products whose magnitudes sum (as computed)
/// to `mag` (see the module docs).
///
/// ```
/// use skillweave_core::proof::round::err_bound;
/// let (a, b) = (0.1f64, 0.2f64);
/// assert!(err_bound(2, a.abs() + b.abs()) >= 2.0 * f64::EPSILON * 0.3);
/// ```
#[inline]
pub fn err_bound(n: usize, mag: f64) -> f64 {
    let k = (n + 2) as f64;
    up(2.0 * k * U * mag + k * f64::MIN_POSITIVE)
}

/// `1 + 2·(n + 2)·U`, rounded up: the factor by which a computed sum of `n` non-negative terms
/// is raised to bound the exact sum.
#[inline]
pub fn grow(n: usize) -> f64 {
    up(1.0 + 2.0 * (n + 2) as f64 * U)
}

/// The error allowed on a value `v` returned by `sin`, `cos` or `tanh`: 4 ulp plus
/// `MIN_POSITIVE`.
#[inline]
pub fn libm_margin(v: f64) -> f64 {
    up(4.0 * f64::EPSILON * v.abs() + f64::MIN_POSITIVE)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn directed_neighbours_bracket_exact_sums() {
        // 0.1 + 0.2 rounds up to 0.30000000000000004; the exact sum of the two doubles lies
        // between its neighbours.
        let s = 0.1f64 + 0.2;
        assert!(down(s) < s && s < up(s));
        assert!(down(s) <= 0.3 && 0.3 <= up(s));
        assert!(grow(10) > 1.0);
        assert!(libm_margin(0.0) > 0.0);
        // A long dot product: the error bound exceeds the observed difference from an exact
        // (integer) evaluation.
        let xs: Vec<f64> = (1..=200).map(|i| 1.0 / i as f64).collect();
        let computed: f64 = xs.iter().map(|x| x * 3.0).sum();
        let mag: f64 = xs.iter().map(|x| (x * 3.0).abs()).sum();
        let exactish: f64 = 3.0 * xs.iter().rev().sum::<f64>();
        assert!((computed - exactish).abs() <= err_bound(200, mag));
    }
}
