//! `sin x` and `cos x` together, in `f64`: [`sin_cos`] for one value and [`sin_cos_slice`] for
//! many, lane-wise on the CPU's SIMD path (AVX-512F, AVX2 or scalar: the network kernel's
//! [`SimdPath`], see `policy/simd.rs`). Every path runs the same IEEE-754 operations in the same
//! order (additions, subtractions, multiplications, no fused multiply–add anywhere, sign-bit
//! logic), so the results are bit-identical between the paths, between CPUs and between one
//! value and a slice: the simulator (`dynamics::unicycle::step`), the observation
//! (`observation::ObservationTransform`) and the reachability engine, which all call this,
//! agree bit for bit.
//!
//! # Method
//!
//! For `|x| ≤` [`MAX_ARG`] (`2²⁰`): `a = |x|`, `k = round(a·2/π)` (to nearest, by adding and
//! subtracting `1.5·2⁵²`, whose low mantissa bits then hold `k mod 4`), and the reduced argument
//! `r = a − k·π/2` with a four-part Cody–Waite constant `π/2 ≈ C1 + C2 + C3 + C4` (`C1`–`C3`
//! with 33 significant bits each, so `k·Ci` is exact for `k < 2²⁰`; `C4` the next 53 bits;
//! residual below `2⁻¹⁵⁹`). `a − k·C1` is exact (Sterbenz); the two further subtractions are
//! error-free transformations (Knuth's two-sum), so `r` is a double-double `h + l` with an
//! absolute error below `2⁻¹²⁵` for every such `a`. On `|r| ≲ π/4` the Taylor polynomials
//! `sin r = r + r³·P(r²)` (through `r¹⁷`, truncation below `10⁻¹⁹·|r|`) and
//! `cos r = 1 − r²/2 + r⁴·Q(r²)` (through `r¹⁶`, below `3·10⁻¹⁸`), the tail `l` entering to
//! first order; `cos` adds `1 − r²/2` in two pieces (`w = 1 − r²/2` and the error of `w`), so
//! neither cancels. The quadrant `k mod 4` swaps and negates the two; `sin` takes the sign of
//! `x` (so `sin` is exactly odd, `cos` exactly even, `sin(±0) = ±0`).
//!
//! # Accuracy and domain
//!
//! For `|x| ≤ 2²⁰` both results are within 1 ulp of the exact values (measured, not proven:
//! against [`super::reference`] (double-double, about 100 correct bits) with
//! `examples/sincos_ulps.rs`) on 10⁷ seeded arguments in each of `|x| ≤ 100`, `|x| ≤ 10⁴` and
//! `|x| ≤ 2²⁰`, the largest errors were 0.778, 0.781 and 0.805 ulp (glibc's `sin_cos`: 0.515);
//! the test below asserts `< 1` ulp on a fixed seeded sample that also holds the doubles
//! around multiples of π/2 up to `10⁶`. The reduction stays
//! accurate near the zeros: no double lies within `2⁻⁶²` of a nonzero multiple of π/2 (the
//! worst case over all doubles is about `2⁻⁶¹`, Muller, *Elementary Functions*), so the
//! reduced argument's relative error stays below `2⁻⁶³`. Outside the domain (`|x| > 2²⁰`,
//! `±∞`, NaN) both functions return the platform libm's `f64::sin_cos` (every path does, so
//! they still agree): `±∞` and NaN give NaN.

use crate::policy::simd::{active_kernel, Kernel, SimdPath};

/// The largest `|x|` the reduction covers (`2²⁰`); beyond it, and for non-finite `x`, the
/// platform libm's `f64::sin_cos` is used.
pub const MAX_ARG: f64 = 1_048_576.0;

/// `1.5·2⁵²`: adding then subtracting it rounds a value below `2⁵¹` to the nearest integer
/// (ties to even), and the sum's low mantissa bits hold that integer.
const ROUNDER: f64 = 6_755_399_441_055_744.0;

/// `2/π` rounded to `f64`.
const TWO_OVER_PI: f64 = std::f64::consts::FRAC_2_PI;

/// `π/2 = C1 + C2 + C3 + C4 + O(2⁻¹⁵⁹)`: `C1`–`C3` have 33 significant bits, `C4` 53.
const C1: f64 = f64::from_bits(0x3FF9_21FB_5440_0000);
const C2: f64 = f64::from_bits(0x3DD0_B461_1A60_0000);
const C3: f64 = f64::from_bits(0x3BA3_198A_2E00_0000);
const C4: f64 = f64::from_bits(0x397B_839A_2520_49C1);

/// The Taylor coefficients of `sin r = r + r³·(S[0] + r²·(S[1] + …))`: `(−1)ᵏ/(2k + 1)!` for
/// `k = 1..=8`, rounded to `f64`.
const S: [f64; 8] = [
    -1.0 / 6.0,
    1.0 / 120.0,
    -1.0 / 5_040.0,
    1.0 / 362_880.0,
    -1.0 / 39_916_800.0,
    1.0 / 6_227_020_800.0,
    -1.0 / 1_307_674_368_000.0,
    1.0 / 355_687_428_096_000.0,
];

/// The Taylor coefficients of `cos r = 1 − r²/2 + r⁴·(K[0] + r²·(K[1] + …))`: `(−1)ᵏ/(2k)!`
/// for `k = 2..=8`, rounded to `f64`.
const K: [f64; 7] = [
    1.0 / 24.0,
    -1.0 / 720.0,
    1.0 / 40_320.0,
    -1.0 / 3_628_800.0,
    1.0 / 479_001_600.0,
    -1.0 / 87_178_291_200.0,
    1.0 / 20_922_789_888_000.0,
];

/// The sign bit.
const SIGN: f64 = -0.0;

/// `(sin x, cos x)`, within 1 ulp each for `|x| ≤` [`MAX_ARG`] (see the module docs); the
/// same bits as [`sin_cos_slice`] on every SIMD path.
///
/// ```
/// use skillweave_core::math::sin_cos;
/// let (s, c) = sin_cos(0.5);
/// assert!((s - 0.5f64.sin()).abs() <= 2.5e-16 && (c - 0.5f64.cos()).abs() <= 2.5e-16);
/// assert_eq!(sin_cos(-0.0).0.to_bits(), (-0.0f64).to_bits());
/// ```
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    if in_domain(x) {
        let (s, c) = lanes::<Scalar>((), Scalar(x));
        (s.0, c.0)
    } else {
        x.sin_cos()
    }
}

/// Whether the reduction covers `x` (`|x| ≤` [`MAX_ARG`]; false for NaN).
#[inline(always)]
fn in_domain(x: f64) -> bool {
    x.abs() <= MAX_ARG
}

/// `sin[i], cos[i] = sin x[i], cos x[i]` ([`sin_cos`]'s bits) on the path network evaluations
/// use (`SKILLWEAVE_SIMD`, else the widest the CPU has; scalar when that setting is invalid:
/// the bits are the same). The three slices must have the same length.
pub fn sin_cos_slice(x: &[f64], sin: &mut [f64], cos: &mut [f64]) {
    sin_cos_slice_on(batch_kernel(), x, sin, cos)
}

/// The kernel [`sin_cos_slice`] runs on.
fn batch_kernel() -> Kernel {
    active_kernel()
        .or_else(|_| SimdPath::Scalar.supported_kernel())
        .expect("the scalar path is always supported")
}

/// [`sin_cos_slice`] on `kernel`'s path.
pub(crate) fn sin_cos_slice_on(kernel: Kernel, x: &[f64], sin: &mut [f64], cos: &mut [f64]) {
    assert!(
        sin.len() == x.len() && cos.len() == x.len(),
        "sin_cos_slice: slice lengths"
    );
    #[cfg(target_arch = "x86_64")]
    match kernel.path() {
        SimdPath::Avx512 => return x86::slice_avx512(kernel, x, sin, cos),
        SimdPath::Avx2 => return x86::slice_avx2(kernel, x, sin, cos),
        SimdPath::Scalar => {}
    }
    let _ = kernel;
    slice_impl::<Scalar>((), x, sin, cos)
}

/// The lane operations of the method (see the module docs): IEEE-754 `+`, `−`, `×` and bit
/// logic, no fused multiply–add, so every implementation gives the same bits. A value can only
/// be made through a `Token`, which proves the CPU has the instructions.
trait Lanes: Copy {
    /// The proof that the CPU has the instructions (zero-sized).
    type Token: Copy;
    /// Elements per register.
    const N: usize;
    /// Every lane `v`.
    fn splat(t: Self::Token, v: f64) -> Self;
    /// The first `N` elements of `v` (`v.len() >= N`).
    fn load(t: Self::Token, v: &[f64]) -> Self;
    /// The lanes into the first `N` elements of `out` (`out.len() >= N`).
    fn store(self, out: &mut [f64]);
    /// `self + o` per lane.
    fn add(self, o: Self) -> Self;
    /// `self − o` per lane.
    fn sub(self, o: Self) -> Self;
    /// `self × o` per lane.
    fn mul(self, o: Self) -> Self;
    /// Bitwise and.
    fn and(self, o: Self) -> Self;
    /// Bitwise exclusive or.
    fn xor(self, o: Self) -> Self;
    /// The bits shifted left by 62 (bit 1 to the sign bit, bit 0 to bit 62).
    fn shl62(self) -> Self;
    /// The bits shifted left by 63 (bit 0 to the sign bit).
    fn shl63(self) -> Self;
    /// `b` where `mask`'s sign bit is set, else `a`, per lane.
    fn select(mask: Self, a: Self, b: Self) -> Self;
}

/// One lane: the portable path and [`sin_cos`] itself.
#[derive(Clone, Copy)]
struct Scalar(f64);

impl Lanes for Scalar {
    type Token = ();
    const N: usize = 1;
    #[inline(always)]
    fn splat(_: (), v: f64) -> Self {
        Scalar(v)
    }
    #[inline(always)]
    fn load(_: (), v: &[f64]) -> Self {
        Scalar(v[0])
    }
    #[inline(always)]
    fn store(self, out: &mut [f64]) {
        out[0] = self.0;
    }
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        Scalar(self.0 + o.0)
    }
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        Scalar(self.0 - o.0)
    }
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        Scalar(self.0 * o.0)
    }
    #[inline(always)]
    fn and(self, o: Self) -> Self {
        Scalar(f64::from_bits(self.0.to_bits() & o.0.to_bits()))
    }
    #[inline(always)]
    fn xor(self, o: Self) -> Self {
        Scalar(f64::from_bits(self.0.to_bits() ^ o.0.to_bits()))
    }
    #[inline(always)]
    fn shl62(self) -> Self {
        Scalar(f64::from_bits(self.0.to_bits() << 62))
    }
    #[inline(always)]
    fn shl63(self) -> Self {
        Scalar(f64::from_bits(self.0.to_bits() << 63))
    }
    #[inline(always)]
    fn select(mask: Self, a: Self, b: Self) -> Self {
        if mask.0.is_sign_negative() {
            b
        } else {
            a
        }
    }
}

/// Knuth's two-sum of `a` and `−b`: `(s, e)` with `s = fl(a − b)` and `s + e = a − b` exactly.
#[inline(always)]
fn two_diff<V: Lanes>(a: V, b: V) -> (V, V) {
    let s = a.sub(b);
    let bb = s.sub(a);
    (s, a.sub(s.sub(bb)).sub(b.add(bb)))
}

/// `(sin x, cos x)` of every lane, for lanes with `|x| ≤` [`MAX_ARG`] (other lanes get
/// unspecified values, which the callers replace). See the module docs for the method.
#[inline(always)]
fn lanes<V: Lanes>(t: V::Token, x: V) -> (V, V) {
    let c = |v: f64| V::splat(t, v);
    let sign = x.and(c(SIGN));
    let a = x.xor(sign);
    // k = round(a·2/π); `shifted`'s low mantissa bits are k.
    let shifted = a.mul(c(TWO_OVER_PI)).add(c(ROUNDER));
    let k = shifted.sub(c(ROUNDER));
    // r = a − k·π/2 as h + l: a − k·C1 exact, then two exact differences and the small rest.
    let r1 = a.sub(k.mul(c(C1)));
    let (b, be) = two_diff(r1, k.mul(c(C2)));
    let (r2, re) = two_diff(b, k.mul(c(C3)));
    let rest = be.add(re).sub(k.mul(c(C4)));
    let h = r2.add(rest);
    let l = rest.sub(h.sub(r2));
    let z = h.mul(h);
    let hz = c(0.5).mul(z);
    // sin r ≈ h + (h·z·P(z) + (l − hz·l)).
    let mut p = c(S[7]);
    for s in S[..7].iter().rev() {
        p = c(*s).add(z.mul(p));
    }
    let sin_r = h.add(h.mul(z).mul(p).add(l.sub(hz.mul(l))));
    // cos r ≈ w + (((1 − w) − hz) + (z²·Q(z) − h·l)) with w = 1 − hz.
    let mut q = c(K[6]);
    for k in K[..6].iter().rev() {
        q = c(*k).add(z.mul(q));
    }
    let one = c(1.0);
    let w = one.sub(hz);
    let cos_r = w.add(one.sub(w).sub(hz).add(z.mul(z).mul(q).sub(h.mul(l))));
    // Quadrant k mod 4: odd k swaps; sin is negated for k = 2, 3, cos for k = 1, 2.
    let swap = shifted.shl63();
    let s = V::select(swap, sin_r, cos_r);
    let co = V::select(swap, cos_r, sin_r);
    let bit1 = shifted.shl62();
    let neg_sin = bit1.and(c(SIGN));
    let neg_cos = bit1.xor(swap).and(c(SIGN));
    (s.xor(neg_sin).xor(sign), co.xor(neg_cos))
}

/// A slice on one register type: whole registers, then the rest one lane at a time (the same
/// operations), then the lanes outside the domain through libm, as [`sin_cos`] does.
#[inline(always)]
fn slice_impl<V: Lanes>(t: V::Token, x: &[f64], sin: &mut [f64], cos: &mut [f64]) {
    let whole = x.len() / V::N * V::N;
    for ((xs, ss), cs) in x[..whole]
        .chunks_exact(V::N)
        .zip(sin[..whole].chunks_exact_mut(V::N))
        .zip(cos[..whole].chunks_exact_mut(V::N))
    {
        let (s, c) = lanes::<V>(t, V::load(t, xs));
        s.store(ss);
        c.store(cs);
    }
    for ((xi, si), ci) in x[whole..]
        .iter()
        .zip(&mut sin[whole..])
        .zip(&mut cos[whole..])
    {
        (*si, *ci) = sin_cos(*xi);
    }
    for ((xi, si), ci) in x[..whole]
        .iter()
        .zip(&mut sin[..whole])
        .zip(&mut cos[..whole])
    {
        if !in_domain(*xi) {
            (*si, *ci) = xi.sin_cos();
        }
    }
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    use std::arch::x86_64::*;

    use super::{slice_impl, Lanes};
    use crate::policy::simd::{Avx2Token, Avx512Token, Kernel};

    /// A [`Lanes`] register type over one x86 vector width, and the slice entry point compiled
    /// for its target features. Every `unsafe` below is sound for the same reason: a register
    /// value or a token exists, so the CPU has the features (see the tokens in
    /// `policy/simd.rs`), and a load or store covers `N` elements of a slice whose length was
    /// checked.
    macro_rules! x86_lanes {
        (
            $(#[$doc:meta])* $name:ident($reg:ty, $n:literal), token = $token:ident,
            features = $features:literal, entry = $entry:ident / $inner:ident,
            ops = ($set1:ident, $loadu:ident, $storeu:ident, $add:ident, $sub:ident, $mul:ident),
            bits = ($and:ident, $xor:ident, $shl62:ident, $shl63:ident, $select:ident)
        ) => {
            $(#[$doc])*
            #[derive(Clone, Copy)]
            pub(super) struct $name($reg);

            impl Lanes for $name {
                type Token = $token;
                const N: usize = $n;
                #[inline(always)]
                fn splat(_: $token, v: f64) -> Self {
                    // SAFETY: the token proves the features.
                    $name(unsafe { $set1(v) })
                }
                #[inline(always)]
                fn load(_: $token, v: &[f64]) -> Self {
                    let v = &v[..$n];
                    // SAFETY: the token proves the features; `v` holds `N` elements.
                    $name(unsafe { $loadu(v.as_ptr()) })
                }
                #[inline(always)]
                fn store(self, out: &mut [f64]) {
                    let out = &mut out[..$n];
                    // SAFETY: `self` exists, so the features do; `out` holds `N` elements.
                    unsafe { $storeu(out.as_mut_ptr(), self.0) }
                }
                #[inline(always)]
                fn add(self, o: Self) -> Self {
                    // SAFETY: the operands exist, so the features do.
                    $name(unsafe { $add(self.0, o.0) })
                }
                #[inline(always)]
                fn sub(self, o: Self) -> Self {
                    // SAFETY: as `add`.
                    $name(unsafe { $sub(self.0, o.0) })
                }
                #[inline(always)]
                fn mul(self, o: Self) -> Self {
                    // SAFETY: as `add`.
                    $name(unsafe { $mul(self.0, o.0) })
                }
                #[inline(always)]
                fn and(self, o: Self) -> Self {
                    // SAFETY: as `add`.
                    $name(unsafe { $and(self.0, o.0) })
                }
                #[inline(always)]
                fn xor(self, o: Self) -> Self {
                    // SAFETY: as `add`.
                    $name(unsafe { $xor(self.0, o.0) })
                }
                #[inline(always)]
                fn shl62(self) -> Self {
                    // SAFETY: as `add`.
                    $name(unsafe { $shl62(self.0) })
                }
                #[inline(always)]
                fn shl63(self) -> Self {
                    // SAFETY: as `add`.
                    $name(unsafe { $shl63(self.0) })
                }
                #[inline(always)]
                fn select(mask: Self, a: Self, b: Self) -> Self {
                    // SAFETY: as `add`.
                    $name(unsafe { $select(mask.0, a.0, b.0) })
                }
            }

            /// The slice loop compiled with the path's features.
            #[target_feature(enable = $features)]
            fn $inner(t: $token, x: &[f64], sin: &mut [f64], cos: &mut [f64]) {
                slice_impl::<$name>(t, x, sin, cos)
            }

            /// The slice loop on this register type; `kernel` must be for this path.
            pub(super) fn $entry(kernel: Kernel, x: &[f64], sin: &mut [f64], cos: &mut [f64]) {
                let t = $token::of(kernel).expect("a kernel for this path");
                // SAFETY: the token proves the features `$inner` is compiled with.
                unsafe { $inner(t, x, sin, cos) }
            }
        };
    }

    /// The bit logic of the AVX2 lanes (safe functions with the features: callable where the
    /// features are proven).
    #[inline]
    #[target_feature(enable = "avx2")]
    fn shl62_256(v: __m256d) -> __m256d {
        _mm256_castsi256_pd(_mm256_slli_epi64::<62>(_mm256_castpd_si256(v)))
    }
    #[inline]
    #[target_feature(enable = "avx2")]
    fn shl63_256(v: __m256d) -> __m256d {
        _mm256_castsi256_pd(_mm256_slli_epi64::<63>(_mm256_castpd_si256(v)))
    }
    #[inline]
    #[target_feature(enable = "avx2")]
    fn select_256(m: __m256d, a: __m256d, b: __m256d) -> __m256d {
        _mm256_blendv_pd(a, b, m)
    }

    /// The bit logic of the AVX-512F lanes, through the 64-bit integer forms (AVX-512F has no
    /// `and_pd`), and the blend through a mask of the lanes whose sign bit is set.
    #[inline]
    #[target_feature(enable = "avx512f")]
    fn and_512(a: __m512d, b: __m512d) -> __m512d {
        _mm512_castsi512_pd(_mm512_and_epi64(
            _mm512_castpd_si512(a),
            _mm512_castpd_si512(b),
        ))
    }
    #[inline]
    #[target_feature(enable = "avx512f")]
    fn xor_512(a: __m512d, b: __m512d) -> __m512d {
        _mm512_castsi512_pd(_mm512_xor_epi64(
            _mm512_castpd_si512(a),
            _mm512_castpd_si512(b),
        ))
    }
    #[inline]
    #[target_feature(enable = "avx512f")]
    fn shl62_512(v: __m512d) -> __m512d {
        _mm512_castsi512_pd(_mm512_slli_epi64::<62>(_mm512_castpd_si512(v)))
    }
    #[inline]
    #[target_feature(enable = "avx512f")]
    fn shl63_512(v: __m512d) -> __m512d {
        _mm512_castsi512_pd(_mm512_slli_epi64::<63>(_mm512_castpd_si512(v)))
    }
    #[inline]
    #[target_feature(enable = "avx512f")]
    fn select_512(m: __m512d, a: __m512d, b: __m512d) -> __m512d {
        let negative = _mm512_cmplt_epi64_mask(_mm512_castpd_si512(m), _mm512_setzero_si512());
        _mm512_mask_blend_pd(negative, a, b)
    }

    x86_lanes! {
        /// Four doubles (AVX2).
        Avx2(__m256d, 4), token = Avx2Token, features = "avx2,fma",
        entry = slice_avx2 / slice_avx2_tf,
        ops = (_mm256_set1_pd, _mm256_loadu_pd, _mm256_storeu_pd, _mm256_add_pd, _mm256_sub_pd,
               _mm256_mul_pd),
        bits = (_mm256_and_pd, _mm256_xor_pd, shl62_256, shl63_256, select_256)
    }

    x86_lanes! {
        /// Eight doubles (AVX-512F).
        Avx512(__m512d, 8), token = Avx512Token, features = "avx512f",
        entry = slice_avx512 / slice_avx512_tf,
        ops = (_mm512_set1_pd, _mm512_loadu_pd, _mm512_storeu_pd, _mm512_add_pd, _mm512_sub_pd,
               _mm512_mul_pd),
        bits = (and_512, xor_512, shl62_512, shl63_512, select_512)
    }
}

#[cfg(test)]
mod tests {
    use super::super::reference::{sin_cos_dd, ulps};
    use super::*;
    use crate::dynamics::noise::{seeded_rng, uniform};
    use std::f64::consts::FRAC_PI_2;

    /// A fixed seeded sample: the dynamics' range, wider ranges up to `2²⁰`, small magnitudes,
    /// the doubles around multiples of π/2, and edge values.
    fn sample() -> Vec<f64> {
        let mut rng = seeded_rng(20, 1);
        let mut x = vec![];
        for (n, r) in [(60_000, 100.0), (20_000, 1e4), (10_000, MAX_ARG)] {
            x.extend((0..n).map(|_| uniform(&mut rng, -r, r)));
        }
        x.extend((0..5_000).map(|_| {
            let m = uniform(&mut rng, -1.0, 1.0);
            m * 2f64.powf(uniform(&mut rng, -60.0, 0.0))
        }));
        for k in (1..3_000).chain((1..200).map(|j| j * 3_331)) {
            let mut v = k as f64 * FRAC_PI_2;
            for _ in 0..3 {
                v = v.next_down();
            }
            for _ in 0..7 {
                x.extend([v, -v]);
                v = v.next_up();
            }
        }
        x.extend([
            0.0, -0.0, 1e-300, -1e-300, 5e-324, 0.785, 0.786, MAX_ARG, -MAX_ARG,
        ]);
        x
    }

    #[test]
    fn within_one_ulp_of_the_double_double_reference() {
        let mut worst = (0.0f64, 0.0);
        for &x in &sample() {
            let (s, c) = sin_cos(x);
            let (rs, rc) = sin_cos_dd(x);
            let e = ulps(s, rs).max(ulps(c, rc));
            if e > worst.0 {
                worst = (e, x);
            }
        }
        // The documented bound (module docs): faithfully rounded, below 1 ulp.
        assert!(worst.0 < 1.0, "{} ulp at x = {:e}", worst.0, worst.1);
        // The measurement is real: the polynomial errors show up.
        assert!(worst.0 > 0.5, "{} ulp", worst.0);
    }

    #[test]
    fn every_path_gives_the_scalar_bits() {
        let mut x = sample();
        x.extend([
            f64::NAN,
            f64::INFINITY,
            -f64::INFINITY,
            3e6,
            -1e300,
            MAX_ARG.next_up(),
        ]);
        let bits = |v: &[f64]| v.iter().map(|e| e.to_bits()).collect::<Vec<_>>();
        let want: (Vec<f64>, Vec<f64>) = x.iter().map(|v| sin_cos(*v)).unzip();
        for path in SimdPath::supported() {
            let kernel = path.supported_kernel().unwrap();
            // Every remainder of the register width.
            for n in [x.len(), x.len() - 1, x.len() - 3, x.len() - 7, 5, 1, 0] {
                let (mut s, mut c) = (vec![9.0; n], vec![9.0; n]);
                sin_cos_slice_on(kernel, &x[..n], &mut s, &mut c);
                assert_eq!(bits(&s), bits(&want.0[..n]), "{path} sin, n = {n}");
                assert_eq!(bits(&c), bits(&want.1[..n]), "{path} cos, n = {n}");
            }
        }
        let (mut s, mut c) = (vec![0.0; x.len()], vec![0.0; x.len()]);
        sin_cos_slice(&x, &mut s, &mut c);
        assert_eq!((bits(&s), bits(&c)), (bits(&want.0), bits(&want.1)));
    }

    #[test]
    fn signs_symmetry_and_values_outside_the_domain() {
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        assert!(sin_cos(-0.0).0.is_sign_negative() && sin_cos(-0.0).1 == 1.0);
        assert_eq!(sin_cos(1e-300).0, 1e-300);
        for x in sample() {
            let ((s, c), (sm, cm)) = (sin_cos(x), sin_cos(-x));
            assert_eq!(
                (sm.to_bits(), cm.to_bits()),
                ((-s).to_bits(), c.to_bits()),
                "{x}"
            );
        }
        for x in [f64::NAN, f64::INFINITY, -f64::INFINITY] {
            let (s, c) = sin_cos(x);
            assert!(s.is_nan() && c.is_nan(), "{x}");
        }
        for x in [3e6, -1e300, MAX_ARG.next_up()] {
            assert_eq!(sin_cos(x), x.sin_cos(), "{x}");
        }
        // Quadrants: exact values at the multiples of π/2 up to the rounding of π/2 itself.
        let (s, c) = sin_cos(FRAC_PI_2);
        assert_eq!(s, 1.0);
        assert!((c - 6.123233995736766e-17).abs() < 1e-32, "{c}");
        let (s, c) = sin_cos(3.0 * FRAC_PI_2);
        assert!(s == -1.0 && c.abs() < 1e-15, "{s} {c}");
    }

    /// The reference agrees with libm to within libm's own error (a check of the check).
    #[test]
    fn the_reference_agrees_with_libm() {
        for x in sample() {
            let (rs, rc) = sin_cos_dd(x);
            assert!(ulps(x.sin(), rs) <= 1.0 && ulps(x.cos(), rc) <= 1.0, "{x}");
        }
    }
}
