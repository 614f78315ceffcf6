//! The forward kernel of [`super::mlp`]: rows are processed in tiles of `T` rows held
//! feature-major (`a[k * T + r]` is feature `k` of row `r`), so every layer is a sequence of
//! broadcast–multiply–adds over `T` contiguous rows, which the compiler turns into SIMD
//! instructions; four outputs are accumulated at once so each loaded activation feeds four
//! multiply–adds.
//!
//! The kernel is written once over a small SIMD-register abstraction (`Lanes`) and instantiated
//! three times: AVX-512F (24-row tiles, eight outputs per pass: 24 of the 32 vector registers
//! hold accumulators), AVX2 + FMA (8-row tiles, four outputs per pass: 8 of 16) and a scalar
//! fallback; the widest one the CPU has is chosen at run time. (Tile shapes measured on the
//! 6–40–40–2 skills: AVX-512 ≈ 61 ns per row on one core, 1.6× AVX2's ≈ 98 ns.)
//! Every computation is in `f64`. Output `j` of a row is
//! `(…((b_j + w_j0 x_0) + w_j1 x_1) + …) + w_j,n−1 x_n−1`, summed in input order from the bias,
//! with fused multiply–adds where the CPU has them; the choice depends on the machine only, never
//! on the batch size, the tile position or the thread count.

use super::format::Activation;
use super::mlp::Layer;

/// `out = act(x Wᵀ + b)` for `n` rows through every layer: `x` row-major `(n, in)`, `out`
/// row-major `(n, out)`; `act` after every layer but the last.
pub(crate) fn forward(layers: &[Layer], act: Activation, x: &[f64], out: &mut [f64], n: usize) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: the CPU supports the feature the function is compiled for (checked just
            // above).
            return unsafe { x86::forward_avx512(layers, act, x, out, n) };
        }
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            // SAFETY: the CPU supports the features the function is compiled for (checked
            // just above).
            return unsafe { x86::forward_avx2(layers, act, x, out, n) };
        }
    }
    // SAFETY: the scalar lanes need no CPU feature.
    unsafe { forward_impl::<Scalar, 8, 4>(layers, act, x, out, n) }
}

/// A SIMD register of `N` doubles (the operations the kernel needs).
trait Lanes: Copy {
    /// Doubles per register.
    const N: usize;
    /// Every lane `v`.
    unsafe fn splat(v: f64) -> Self;
    /// `N` doubles from `p` (unaligned).
    unsafe fn load(p: *const f64) -> Self;
    /// `N` doubles to `p` (unaligned).
    unsafe fn store(self, p: *mut f64);
    /// `w * a + acc` per lane (fused where the instruction set has it).
    unsafe fn madd(w: Self, a: Self, acc: Self) -> Self;
    /// `max(self, 0)` per lane (0 for NaN, as `f64::max`).
    unsafe fn relu(self) -> Self;
}

/// One lane, no fused multiply–add: the portable fallback.
#[derive(Clone, Copy)]
struct Scalar(f64);

impl Lanes for Scalar {
    const N: usize = 1;
    #[inline(always)]
    unsafe fn splat(v: f64) -> Self {
        Scalar(v)
    }
    #[inline(always)]
    unsafe fn load(p: *const f64) -> Self {
        Scalar(*p)
    }
    #[inline(always)]
    unsafe fn store(self, p: *mut f64) {
        *p = self.0;
    }
    #[inline(always)]
    unsafe fn madd(w: Self, a: Self, acc: Self) -> Self {
        Scalar(w.0 * a.0 + acc.0)
    }
    #[inline(always)]
    unsafe fn relu(self) -> Self {
        Scalar(self.0.max(0.0))
    }
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    use std::arch::x86_64::*;

    use super::{forward_impl, Lanes};
    use crate::policy::format::Activation;
    use crate::policy::mlp::Layer;

    /// A [`Lanes`] register type over one x86 vector width and the kernel entry point compiled
    /// for its target features. (The max instructions return the second operand when either is
    /// NaN, as `f64::max(NaN, 0)` does.)
    macro_rules! x86_lanes {
        (
            $(#[$doc:meta])* $name:ident($reg:ty, $n:literal), features = $features:literal,
            tile = ($c:literal, $g:literal), entry = $entry:ident,
            ops = ($set1:ident, $loadu:ident, $storeu:ident, $fmadd:ident, $max:ident, $zero:ident)
        ) => {
            $(#[$doc])*
            #[derive(Clone, Copy)]
            pub(super) struct $name($reg);

            impl Lanes for $name {
                const N: usize = $n;
                #[inline(always)]
                unsafe fn splat(v: f64) -> Self {
                    $name($set1(v))
                }
                #[inline(always)]
                unsafe fn load(p: *const f64) -> Self {
                    $name($loadu(p))
                }
                #[inline(always)]
                unsafe fn store(self, p: *mut f64) {
                    $storeu(p, self.0)
                }
                #[inline(always)]
                unsafe fn madd(w: Self, a: Self, acc: Self) -> Self {
                    $name($fmadd(w.0, a.0, acc.0))
                }
                #[inline(always)]
                unsafe fn relu(self) -> Self {
                    $name($max(self.0, $zero()))
                }
            }

            /// The kernel on this register type.
            ///
            /// # Safety
            #[doc = concat!("The CPU must support `", $features, "`.")]
            #[target_feature(enable = $features)]
            pub(super) unsafe fn $entry(
                layers: &[Layer],
                act: Activation,
                x: &[f64],
                out: &mut [f64],
                n: usize,
            ) {
                forward_impl::<$name, $c, $g>(layers, act, x, out, n)
            }
        };
    }

    x86_lanes! {
        /// Four doubles (AVX2 + FMA); 8-row tiles, four outputs per pass.
        Avx2(__m256d, 4), features = "avx2,fma", tile = (2, 4), entry = forward_avx2,
        ops = (_mm256_set1_pd, _mm256_loadu_pd, _mm256_storeu_pd, _mm256_fmadd_pd, _mm256_max_pd,
               _mm256_setzero_pd)
    }

    x86_lanes! {
        /// Eight doubles (AVX-512F, which includes the fused multiply–add); 24-row tiles, eight
        /// outputs per pass.
        Avx512(__m512d, 8), features = "avx512f", tile = (3, 8), entry = forward_avx512,
        ops = (_mm512_set1_pd, _mm512_loadu_pd, _mm512_storeu_pd, _mm512_fmadd_pd, _mm512_max_pd,
               _mm512_setzero_pd)
    }
}

/// The kernel over tiles of `T = V::N * C` rows, `G` outputs accumulated together (see the
/// module docs).
///
/// # Safety
/// `V`'s instructions must be supported by the CPU.
#[inline(always)]
unsafe fn forward_impl<V: Lanes, const C: usize, const G: usize>(
    layers: &[Layer],
    act: Activation,
    x: &[f64],
    out: &mut [f64],
    n: usize,
) {
    let t = V::N * C;
    let d = layers[0].in_dim();
    let o = layers[layers.len() - 1].out_dim();
    assert!(
        x.len() >= n * d && out.len() >= n * o,
        "forward: buffer sizes"
    );
    let width = layers.iter().map(Layer::out_dim).max().unwrap_or(0).max(d);
    let mut a = vec![0.0; width * t];
    let mut b = vec![0.0; width * t];
    let last = layers.len() - 1;
    let mut t0 = 0;
    while t0 < n {
        let m = (n - t0).min(t);
        for k in 0..d {
            let col = &mut a[k * t..(k + 1) * t];
            for (r, v) in col.iter_mut().enumerate() {
                *v = if r < m { x[(t0 + r) * d + k] } else { 0.0 };
            }
        }
        for (li, l) in layers.iter().enumerate() {
            let hidden = li < last;
            let (rows, cols) = (l.out_dim(), l.in_dim());
            layer::<V, C, G>(
                l,
                &a[..cols * t],
                &mut b[..rows * t],
                hidden && act == Activation::Relu,
            );
            if hidden && act == Activation::Tanh {
                b[..rows * t].iter_mut().for_each(|v| *v = v.tanh());
            }
            std::mem::swap(&mut a, &mut b);
        }
        for r in 0..m {
            for j in 0..o {
                out[(t0 + r) * o + j] = a[j * t + r];
            }
        }
        t0 += m;
    }
}

/// One layer on one tile: `input` is `cols × T`, `output` `rows × T` (feature-major); `G`
/// outputs per pass over the input.
///
/// # Safety
/// `V`'s instructions must be supported; the slices must have exactly those sizes.
#[inline(always)]
unsafe fn layer<V: Lanes, const C: usize, const G: usize>(
    l: &Layer,
    input: &[f64],
    output: &mut [f64],
    relu: bool,
) {
    let t = V::N * C;
    let (rows, cols, w, bias) = (l.out_dim(), l.in_dim(), l.weight(), l.bias());
    assert!(input.len() == cols * t && output.len() == rows * t && w.len() == rows * cols);
    let (ip, op) = (input.as_ptr(), output.as_mut_ptr());
    let finish = |v: V| if relu { v.relu() } else { v };
    let mut j = 0;
    while j + G <= rows {
        let mut acc = [[V::splat(0.0); C]; G];
        for (q, row) in acc.iter_mut().enumerate() {
            *row = [V::splat(bias[j + q]); C];
        }
        for k in 0..cols {
            // SAFETY (all pointer reads and writes below): `k < cols`, `c < C`, `j + q < rows`,
            // and the sizes were asserted above.
            let av: [V; C] = std::array::from_fn(|c| V::load(ip.add(k * t + c * V::N)));
            for (q, row) in acc.iter_mut().enumerate() {
                let wv = V::splat(*w.get_unchecked((j + q) * cols + k));
                for c in 0..C {
                    row[c] = V::madd(wv, av[c], row[c]);
                }
            }
        }
        for (q, row) in acc.iter().enumerate() {
            for (c, v) in row.iter().enumerate() {
                finish(*v).store(op.add((j + q) * t + c * V::N));
            }
        }
        j += G;
    }
    while j < rows {
        let mut acc = [V::splat(bias[j]); C];
        for k in 0..cols {
            let wv = V::splat(*w.get_unchecked(j * cols + k));
            for (c, v) in acc.iter_mut().enumerate() {
                *v = V::madd(wv, V::load(ip.add(k * t + c * V::N)), *v);
            }
        }
        for (c, v) in acc.iter().enumerate() {
            finish(*v).store(op.add(j * t + c * V::N));
        }
        j += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The instantiations agree with the textbook sum in input order (exactly without
    /// FMA; within the FMA rounding otherwise), for tile remainders and output remainders.
    #[test]
    fn every_variant_matches_the_ordered_sum() {
        let sizes = [5usize, 9, 6, 3];
        let mut s = 1u64;
        let mut next = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        let layers: Vec<Layer> = sizes
            .windows(2)
            .enumerate()
            .map(|(i, w)| {
                let weight = (0..w[0] * w[1]).map(|_| next()).collect();
                let bias = (0..w[1]).map(|_| next()).collect();
                Layer::new(i, weight, [w[1], w[0]], bias).unwrap()
            })
            .collect();
        for act in [Activation::Relu, Activation::Tanh] {
            for n in [0usize, 1, 7, 8, 9, 33, 70] {
                let x: Vec<f64> = (0..n * sizes[0]).map(|_| 3.0 * next()).collect();
                let want: Vec<f64> = x
                    .chunks_exact(sizes[0])
                    .flat_map(|row| {
                        let mut h = row.to_vec();
                        for (li, l) in layers.iter().enumerate() {
                            h = (0..l.out_dim())
                                .map(|j| {
                                    let mut v = l.bias()[j];
                                    let row = &l.weight()[j * l.in_dim()..(j + 1) * l.in_dim()];
                                    for (w, hk) in row.iter().zip(&h) {
                                        v += w * hk;
                                    }
                                    match (li + 1 < layers.len(), act) {
                                        (false, _) => v,
                                        (true, Activation::Relu) => v.max(0.0),
                                        (true, Activation::Tanh) => v.tanh(),
                                    }
                                })
                                .collect();
                        }
                        h
                    })
                    .collect();
                let o = sizes[sizes.len() - 1];
                let mut plain = vec![0.0; n * o];
                // SAFETY: scalar lanes need no CPU feature.
                unsafe { forward_impl::<Scalar, 8, 4>(&layers, act, &x, &mut plain, n) };
                assert_eq!(plain, want, "baseline, n = {n}");
                let mut dispatched = vec![0.0; n * o];
                forward(&layers, act, &x, &mut dispatched, n);
                for (c, b) in dispatched.iter().zip(&want) {
                    assert!((c - b).abs() <= 1e-13 * (1.0 + b.abs()), "{c} vs {b}");
                }
                #[cfg(target_arch = "x86_64")]
                if std::arch::is_x86_feature_detected!("avx2")
                    && std::arch::is_x86_feature_detected!("fma")
                {
                    let mut avx2 = vec![0.0; n * o];
                    // SAFETY: the features were detected.
                    unsafe { x86::forward_avx2(&layers, act, &x, &mut avx2, n) };
                    for (c, b) in avx2.iter().zip(&want) {
                        assert!((c - b).abs() <= 1e-13 * (1.0 + b.abs()), "{c} vs {b}");
                    }
                    if std::arch::is_x86_feature_detected!("avx512f") {
                        let mut avx512 = vec![0.0; n * o];
                        // SAFETY: the feature was detected.
                        unsafe { x86::forward_avx512(&layers, act, &x, &mut avx512, n) };
                        // The same fused sums in the same order as AVX2 + FMA: bit for bit.
                        assert_eq!(avx512, avx2, "AVX-512 vs AVX2, n = {n}");
                    }
                }
            }
        }
    }
}
