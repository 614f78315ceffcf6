//! The forward kernel of [`super::mlp`]: rows are processed in tiles of `T` rows held
//! feature-major (`a[k * T + r]` is feature `k` of row `r`), so every layer is a sequence of
//! broadcast–multiply–adds over `T` contiguous rows, which the compiler turns into SIMD
//! instructions; four outputs are accumulated at once so each loaded activation feeds four
//! multiply–adds.
//!
//! The kernel is written once over a small SIMD-register abstraction (`Lanes`, generic over the
//! element type, [`Element`]: `f64` or `f32`) and instantiated per instruction set and element
//! type. In `f64`: AVX-512F (24-row tiles, eight outputs per pass: 24 of the 32 vector registers
//! hold accumulators), AVX2 + FMA (8-row tiles, four outputs per pass: 8 of 16) and a scalar
//! fallback. In `f32` (twice the lanes per register): AVX-512F (48-row tiles, eight outputs per
//! pass), AVX2 + FMA (16-row tiles, four outputs per pass) and a scalar fallback. The path is a
//! [`Kernel`] (see `simd.rs`): the widest the CPU has unless `SKILLWEAVE_SIMD` forces another.
//! (Tile shapes measured on the 6–40–40–2 skills: AVX-512 ≈ 61 ns per row on one core in
//! `f64`, 1.6× AVX2's ≈ 98 ns.)
//!
//! Output `j` of a row is `(…((b_j + w_j0 x_0) + w_j1 x_1) + …) + w_j,n−1 x_n−1`, summed in
//! input order from the bias with a fused multiply–add at each term, in every instantiation (the
//! scalar fallback through `f64::mul_add` / `f32::mul_add`, correctly rounded on every target, in
//! software where the CPU lacks an FMA); the hidden ReLU is `v` when `v > 0` and `+0` otherwise.
//! So results are bit-identical between the paths and between CPUs, in both types. Nothing
//! depends on the batch size, the tile position or the thread count.
//!
//! `unsafe` here is what the intrinsics need: the lane operations are `unsafe` because they are
//! only sound on a CPU with the path's features (which a [`Kernel`] proves), loads and stores go
//! through raw pointers, and the inner loop reads the weights unchecked (the sizes are asserted
//! once per layer).

use super::format::Activation;
use super::mlp::Layer;
use super::simd::{Kernel, SimdPath};

/// A floating-point type the kernel runs in: where a layer keeps its weights in this type, and
/// the hidden `tanh`.
pub(crate) trait Element: Copy + Send + Sync + 'static {
    /// Zero.
    const ZERO: Self;
    /// The layer's row-major `(out, in)` weight in this type.
    fn weights(l: &Layer) -> &[Self];
    /// The layer's bias in this type.
    fn biases(l: &Layer) -> &[Self];
    /// The hidden `tanh`.
    fn tanh(self) -> Self;
    /// `out = act(x Wᵀ + b)` through every layer on `kernel`'s path (see [`forward`]).
    fn forward(
        kernel: Kernel,
        layers: &[Layer],
        act: Activation,
        x: &[Self],
        out: &mut [Self],
        n: usize,
    );
}

impl Element for f64 {
    const ZERO: Self = 0.0;
    fn weights(l: &Layer) -> &[f64] {
        l.weight()
    }
    fn biases(l: &Layer) -> &[f64] {
        l.bias()
    }
    fn tanh(self) -> Self {
        f64::tanh(self)
    }
    fn forward(
        kernel: Kernel,
        layers: &[Layer],
        act: Activation,
        x: &[f64],
        out: &mut [f64],
        n: usize,
    ) {
        match kernel.path() {
            #[cfg(target_arch = "x86_64")]
            // SAFETY: a `Kernel` is only made for a path the CPU supports (`simd.rs`).
            SimdPath::Avx512 => unsafe { x86::forward_avx512(layers, act, x, out, n) },
            #[cfg(target_arch = "x86_64")]
            // SAFETY: as above.
            SimdPath::Avx2 => unsafe { x86::forward_avx2(layers, act, x, out, n) },
            // SAFETY: the scalar lanes need no CPU feature (and no other path exists here).
            _ => unsafe { forward_impl::<Scalar, 8, 4>(layers, act, x, out, n) },
        }
    }
}

impl Element for f32 {
    const ZERO: Self = 0.0;
    fn weights(l: &Layer) -> &[f32] {
        l.weight_f32()
    }
    fn biases(l: &Layer) -> &[f32] {
        l.bias_f32()
    }
    /// Through `f64` (deterministic given `f64::tanh`, and within one `f32` rounding of the
    /// exact value).
    fn tanh(self) -> Self {
        f64::from(self).tanh() as f32
    }
    fn forward(
        kernel: Kernel,
        layers: &[Layer],
        act: Activation,
        x: &[f32],
        out: &mut [f32],
        n: usize,
    ) {
        match kernel.path() {
            #[cfg(target_arch = "x86_64")]
            // SAFETY: a `Kernel` is only made for a path the CPU supports (`simd.rs`).
            SimdPath::Avx512 => unsafe { x86::forward_avx512_f32(layers, act, x, out, n) },
            #[cfg(target_arch = "x86_64")]
            // SAFETY: as above.
            SimdPath::Avx2 => unsafe { x86::forward_avx2_f32(layers, act, x, out, n) },
            // SAFETY: the scalar lanes need no CPU feature (and no other path exists here).
            _ => unsafe { forward_impl::<ScalarF32, 8, 4>(layers, act, x, out, n) },
        }
    }
}

/// `out = act(x Wᵀ + b)` for `n` rows through every layer: `x` row-major `(n, in)`, `out`
/// row-major `(n, out)`; `act` after every layer but the last; in the element type `E`, on
/// `kernel`'s path.
pub(crate) fn forward<E: Element>(
    kernel: Kernel,
    layers: &[Layer],
    act: Activation,
    x: &[E],
    out: &mut [E],
    n: usize,
) {
    E::forward(kernel, layers, act, x, out, n)
}

/// A SIMD register of `N` elements of type `E` (the operations the kernel needs).
trait Lanes: Copy {
    /// The element type.
    type E: Element;
    /// Elements per register.
    const N: usize;
    /// Every lane `v`.
    unsafe fn splat(v: Self::E) -> Self;
    /// `N` elements from `p` (unaligned).
    unsafe fn load(p: *const Self::E) -> Self;
    /// `N` elements to `p` (unaligned).
    unsafe fn store(self, p: *mut Self::E);
    /// `w * a + acc` per lane (fused where the instantiation says so, see the module docs).
    unsafe fn madd(w: Self, a: Self, acc: Self) -> Self;
    /// `v` where `v > 0`, else `+0` (so `+0` for NaN and `−0`), per lane.
    unsafe fn relu(self) -> Self;
}

/// One `f64` lane with a correctly rounded fused multiply–add (`f64::mul_add`): the portable
/// fallback, bit-identical to the SIMD instantiations.
#[derive(Clone, Copy)]
struct Scalar(f64);

impl Lanes for Scalar {
    type E = f64;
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
        Scalar(w.0.mul_add(a.0, acc.0))
    }
    #[inline(always)]
    unsafe fn relu(self) -> Self {
        Scalar(if self.0 > 0.0 { self.0 } else { 0.0 })
    }
}

/// One `f32` lane with a correctly rounded fused multiply–add (`f32::mul_add`): the portable
/// fallback, bit-identical to the SIMD instantiations.
#[derive(Clone, Copy)]
struct ScalarF32(f32);

impl Lanes for ScalarF32 {
    type E = f32;
    const N: usize = 1;
    #[inline(always)]
    unsafe fn splat(v: f32) -> Self {
        ScalarF32(v)
    }
    #[inline(always)]
    unsafe fn load(p: *const f32) -> Self {
        ScalarF32(*p)
    }
    #[inline(always)]
    unsafe fn store(self, p: *mut f32) {
        *p = self.0;
    }
    #[inline(always)]
    unsafe fn madd(w: Self, a: Self, acc: Self) -> Self {
        ScalarF32(w.0.mul_add(a.0, acc.0))
    }
    #[inline(always)]
    unsafe fn relu(self) -> Self {
        ScalarF32(if self.0 > 0.0 { self.0 } else { 0.0 })
    }
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    use std::arch::x86_64::*;

    use super::{forward_impl, Lanes};
    use crate::policy::format::Activation;
    use crate::policy::mlp::Layer;

    /// A [`Lanes`] register type over one x86 vector width and element type, and the kernel
    /// entry point compiled for its target features. (`max(v, 0)` returns the second operand
    /// unless `v > 0`: `+0` for NaN and `−0`, as the scalar lanes do.)
    macro_rules! x86_lanes {
        (
            $(#[$doc:meta])* $name:ident($reg:ty, $elem:ty, $n:literal), features = $features:literal,
            tile = ($c:literal, $g:literal), entry = $entry:ident,
            ops = ($set1:ident, $loadu:ident, $storeu:ident, $fmadd:ident, $max:ident, $zero:ident)
        ) => {
            $(#[$doc])*
            #[derive(Clone, Copy)]
            pub(super) struct $name($reg);

            impl Lanes for $name {
                type E = $elem;
                const N: usize = $n;
                #[inline(always)]
                unsafe fn splat(v: $elem) -> Self {
                    $name($set1(v))
                }
                #[inline(always)]
                unsafe fn load(p: *const $elem) -> Self {
                    $name($loadu(p))
                }
                #[inline(always)]
                unsafe fn store(self, p: *mut $elem) {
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
                x: &[$elem],
                out: &mut [$elem],
                n: usize,
            ) {
                forward_impl::<$name, $c, $g>(layers, act, x, out, n)
            }
        };
    }

    x86_lanes! {
        /// Four doubles (AVX2 + FMA); 8-row tiles, four outputs per pass.
        Avx2(__m256d, f64, 4), features = "avx2,fma", tile = (2, 4), entry = forward_avx2,
        ops = (_mm256_set1_pd, _mm256_loadu_pd, _mm256_storeu_pd, _mm256_fmadd_pd, _mm256_max_pd,
               _mm256_setzero_pd)
    }

    x86_lanes! {
        /// Eight doubles (AVX-512F, which includes the fused multiply–add); 24-row tiles, eight
        /// outputs per pass.
        Avx512(__m512d, f64, 8), features = "avx512f", tile = (3, 8), entry = forward_avx512,
        ops = (_mm512_set1_pd, _mm512_loadu_pd, _mm512_storeu_pd, _mm512_fmadd_pd, _mm512_max_pd,
               _mm512_setzero_pd)
    }

    x86_lanes! {
        /// Eight floats (AVX2 + FMA); 16-row tiles, four outputs per pass.
        Avx2F32(__m256, f32, 8), features = "avx2,fma", tile = (2, 4), entry = forward_avx2_f32,
        ops = (_mm256_set1_ps, _mm256_loadu_ps, _mm256_storeu_ps, _mm256_fmadd_ps, _mm256_max_ps,
               _mm256_setzero_ps)
    }

    x86_lanes! {
        /// Sixteen floats (AVX-512F); 48-row tiles, eight outputs per pass.
        Avx512F32(__m512, f32, 16), features = "avx512f", tile = (3, 8),
        entry = forward_avx512_f32,
        ops = (_mm512_set1_ps, _mm512_loadu_ps, _mm512_storeu_ps, _mm512_fmadd_ps, _mm512_max_ps,
               _mm512_setzero_ps)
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
    x: &[V::E],
    out: &mut [V::E],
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
    let mut a = vec![V::E::ZERO; width * t];
    let mut b = vec![V::E::ZERO; width * t];
    let last = layers.len() - 1;
    let mut t0 = 0;
    while t0 < n {
        let m = (n - t0).min(t);
        for k in 0..d {
            let col = &mut a[k * t..(k + 1) * t];
            for (r, v) in col.iter_mut().enumerate() {
                *v = if r < m {
                    x[(t0 + r) * d + k]
                } else {
                    V::E::ZERO
                };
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
                b[..rows * t]
                    .iter_mut()
                    .for_each(|v| *v = Element::tanh(*v));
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
    input: &[V::E],
    output: &mut [V::E],
    relu: bool,
) {
    let t = V::N * C;
    let (rows, cols) = (l.out_dim(), l.in_dim());
    let (w, bias) = (V::E::weights(l), V::E::biases(l));
    assert!(input.len() == cols * t && output.len() == rows * t && w.len() == rows * cols);
    let (ip, op) = (input.as_ptr(), output.as_mut_ptr());
    let finish = |v: V| if relu { v.relu() } else { v };
    let mut j = 0;
    while j + G <= rows {
        let mut acc = [[V::splat(V::E::ZERO); C]; G];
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
    use crate::policy::simd::active_kernel;

    /// The `f64` instantiations equal the ordered sum with `f64::mul_add` bit for bit (scalar,
    /// AVX2 and AVX-512 alike), for tile remainders and output remainders.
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
                                        v = w.mul_add(*hk, v);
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
                forward(
                    active_kernel().unwrap(),
                    &layers,
                    act,
                    &x,
                    &mut dispatched,
                    n,
                );
                assert_eq!(dispatched, want, "dispatched, n = {n}");
                #[cfg(target_arch = "x86_64")]
                if std::arch::is_x86_feature_detected!("avx2")
                    && std::arch::is_x86_feature_detected!("fma")
                {
                    let mut avx2 = vec![0.0; n * o];
                    // SAFETY: the features were detected.
                    unsafe { x86::forward_avx2(&layers, act, &x, &mut avx2, n) };
                    assert_eq!(avx2, want, "AVX2, n = {n}");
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
    /// The `f32` instantiations equal the ordered sum with `f32::mul_add` (a correctly rounded
    /// fused multiply–add) bit for bit: scalar, AVX2 and AVX-512 alike, for tile remainders and
    /// output remainders, with both activations (the weights' `f32` copies are used).
    #[test]
    fn every_f32_variant_is_the_fused_ordered_sum_bit_for_bit() {
        let sizes = [6usize, 40, 17, 40, 2];
        let mut s = 7u64;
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
        let o = sizes[sizes.len() - 1];
        for act in [Activation::Relu, Activation::Tanh] {
            for n in [0usize, 1, 15, 16, 17, 47, 48, 49, 100] {
                let x: Vec<f32> = (0..n * sizes[0]).map(|_| (3.0 * next()) as f32).collect();
                let want: Vec<f32> = x
                    .chunks_exact(sizes[0])
                    .flat_map(|row| {
                        let mut h = row.to_vec();
                        for (li, l) in layers.iter().enumerate() {
                            h = (0..l.out_dim())
                                .map(|j| {
                                    let mut v = l.bias_f32()[j];
                                    let w = &l.weight_f32()[j * l.in_dim()..(j + 1) * l.in_dim()];
                                    for (w, hk) in w.iter().zip(&h) {
                                        v = w.mul_add(*hk, v);
                                    }
                                    match (li + 1 < layers.len(), act) {
                                        (false, _) => v,
                                        (true, Activation::Relu) => {
                                            if v > 0.0 {
                                                v
                                            } else {
                                                0.0
                                            }
                                        }
                                        (true, Activation::Tanh) => (v as f64).tanh() as f32,
                                    }
                                })
                                .collect();
                        }
                        h
                    })
                    .collect();
                let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                let mut plain = vec![0.0f32; n * o];
                // SAFETY: scalar lanes need no CPU feature.
                unsafe { forward_impl::<ScalarF32, 8, 4>(&layers, act, &x, &mut plain, n) };
                assert_eq!(bits(&plain), bits(&want), "scalar f32, n = {n}");
                let mut dispatched = vec![0.0f32; n * o];
                forward(
                    active_kernel().unwrap(),
                    &layers,
                    act,
                    &x,
                    &mut dispatched,
                    n,
                );
                assert_eq!(bits(&dispatched), bits(&want), "dispatched f32, n = {n}");
                #[cfg(target_arch = "x86_64")]
                if std::arch::is_x86_feature_detected!("avx2")
                    && std::arch::is_x86_feature_detected!("fma")
                {
                    let mut avx2 = vec![0.0f32; n * o];
                    // SAFETY: the features were detected.
                    unsafe { x86::forward_avx2_f32(&layers, act, &x, &mut avx2, n) };
                    assert_eq!(bits(&avx2), bits(&want), "AVX2 f32, n = {n}");
                    if std::arch::is_x86_feature_detected!("avx512f") {
                        let mut avx512 = vec![0.0f32; n * o];
                        // SAFETY: the feature was detected.
                        unsafe { x86::forward_avx512_f32(&layers, act, &x, &mut avx512, n) };
                        assert_eq!(bits(&avx512), bits(&want), "AVX-512 f32, n = {n}");
                    }
                }
            }
        }
    }

    /// The `f32` pass agrees with the `f64` pass to single-precision accuracy (the weights here
    /// are not `f32` values, so this includes their rounding).
    #[test]
    fn f32_is_close_to_f64() {
        let sizes = [6usize, 40, 40, 2];
        let mut s = 3u64;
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
                let weight = (0..w[0] * w[1]).map(|_| 0.4 * next()).collect();
                let bias = (0..w[1]).map(|_| 0.1 * next()).collect();
                Layer::new(i, weight, [w[1], w[0]], bias).unwrap()
            })
            .collect();
        let n = 200;
        let x: Vec<f64> = (0..n * 6).map(|_| (2.0 * next()) as f32 as f64).collect();
        let x32: Vec<f32> = x.iter().map(|&v| v as f32).collect();
        let (mut y64, mut y32) = (vec![0.0; n * 2], vec![0.0f32; n * 2]);
        let k = active_kernel().unwrap();
        forward(k, &layers, Activation::Relu, &x, &mut y64, n);
        forward(k, &layers, Activation::Relu, &x32, &mut y32, n);
        let scale = y64.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let worst = y64
            .iter()
            .zip(&y32)
            .fold(0.0f64, |m, (a, b)| m.max((a - f64::from(*b)).abs()));
        assert!(worst <= 1e-5 * scale, "{worst} vs scale {scale}");
        assert!(worst > 0.0, "the f32 path is really single precision");
    }
}
