//! The forward kernel of [`super::mlp`]: rows are processed in tiles of `T` rows held
//! feature-major (a tile is one `[V; C]` per feature: `C` SIMD registers of `V::N` rows each,
//! `T = V::N · C`), so every layer is a sequence of broadcast–multiply–adds over the tile's
//! registers; `G` outputs are accumulated at once (a register block of `G × C` accumulators), so
//! each activation register feeds `G` multiply–adds and each broadcast weight `C`.
//!
//! The kernel is written once over a small SIMD-register abstraction (`Lanes`, generic over the
//! element type, [`Element`]: `f64` or `f32`) and instantiated per instruction set and element
//! type: AVX-512F (3 registers per tile, eight outputs per block: 24 of the 32 vector registers
//! hold accumulators; 24-row tiles in `f64`, 48 in `f32`), AVX2 + FMA (4 registers per tile,
//! two outputs per block: 8 of the 16 registers, as many as the two FMA pipes need to hide the
//! FMA latency, and the 2-output last layer fills them too; 16-row tiles in `f64`, 32 in `f32`;
//! measured against 2 × 4, 3 × 4 (which spills) and 2 × 5 on an AVX2-only AMD EPYC with
//! `benches/closed_loop.rs`) and a scalar fallback. Output rows that do not fill a block of `G`
//! go in blocks of two, then one.
//! The path is a [`Kernel`] (see `simd.rs`): the widest the CPU has unless `SKILLWEAVE_SIMD`
//! forces another. The weights are repacked once per call, block by block, so the inner loop
//! reads the `G` weights of one input feature contiguously.
//!
//! Output `j` of a row is `(…((b_j + w_j0 x_0) + w_j1 x_1) + …) + w_j,n−1 x_n−1`, summed in
//! input order from the bias with a fused multiply–add at each term, in every instantiation (the
//! scalar fallback through `f64::mul_add` / `f32::mul_add`, correctly rounded on every target, in
//! software where the CPU lacks an FMA); the hidden ReLU is `v` when `v > 0` and `+0` otherwise.
//! So results are bit-identical between the paths and between CPUs, in both types. Nothing
//! depends on the batch size, the tile position, the block shape or the thread count.
//!
//! **Zero units are skipped.** After a ReLU layer, the input features that are zero on every
//! row of a tile are left out of the next layer's sums when at least a quarter are (on a
//! reachable set, whose states are close together, about a third of the paper skills' hidden
//! units are zero on whole tiles, so the network does about a third fewer multiply–adds). This
//! changes no bit: a skipped term is `fma(w, ±0, v)` with `w` finite (a layer with a non-finite
//! weight never skips), which is `v` unless `v` is a zero, whose sign it may flip; a later
//! nonzero term gives the same sum from either zero, so the two sums are equal or both zeros.
//! A hidden ReLU maps both zeros to `+0`; an output of the last layer with a zero lane is
//! computed again without skipping.
//!
//! `unsafe` is confined to the x86 register types (one macro): each lane operation executes
//! instructions that are only sound on a CPU with the path's features, and the loads and stores
//! take raw pointers. A register value can only be made from a zero-sized token
//! (`Avx2Token`, `Avx512Token`) that only a [`Kernel`] for that path yields, so holding one
//! proves the features; and the entry points compiled with the features are called once per
//! batch through the token. Everything else (tiles, weights, the loops) is safe Rust.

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
    /// Whether every weight of [`Element::weights`] is finite (computed once, by `Layer::new`).
    fn finite_weights(l: &Layer) -> bool;
    /// The hidden `tanh`.
    fn tanh(self) -> Self;
    /// `v` rounded to this type (to nearest).
    fn from_f64(v: f64) -> Self;
    /// The value in `f64` (exact).
    fn to_f64(self) -> f64;
    /// The network through every layer on `kernel`'s path for `n` rows that `io` fills and
    /// takes (see [`forward_io`]).
    fn forward<I: TileIo<Self>>(
        kernel: Kernel,
        layers: &[Layer],
        act: Activation,
        n: usize,
        io: &mut I,
    );
    /// [`CHAINS`] independent chains of `rounds` fused multiply–adds each, one register wide,
    /// on `kernel`'s path (the machine's multiply–add peak, see [`madd_chains`]): a value of
    /// the result, so that nothing is skipped, and the multiply–adds per round.
    fn chains(kernel: Kernel, rounds: usize) -> (Self, usize);
}

/// Where a tile's inputs come from and its outputs go: the kernel asks for `m ≤ t` rows at a
/// time, from row `t0` on, feature-major (`x[k * t + r]` is feature `k` of row `t0 + r`).
pub(crate) trait TileIo<E> {
    /// Writes rows `0..m` of every input feature into `x` (rows `m..t` are zero already).
    fn fill(&mut self, t0: usize, m: usize, t: usize, x: &mut [E]);
    /// Takes rows `0..m` of every output from `y`.
    fn emit(&mut self, t0: usize, m: usize, t: usize, y: &[E]);
}

/// Row-major input `(n, d)` and output `(n, o)` buffers as a [`TileIo`].
struct RowMajor<'a, E> {
    x: &'a [E],
    out: &'a mut [E],
    d: usize,
    o: usize,
}

impl<E: Copy> TileIo<E> for RowMajor<'_, E> {
    #[inline(always)]
    fn fill(&mut self, t0: usize, m: usize, t: usize, x: &mut [E]) {
        let rows = &self.x[t0 * self.d..(t0 + m) * self.d];
        for (r, row) in rows.chunks_exact(self.d).enumerate() {
            for (k, v) in row.iter().enumerate() {
                x[k * t + r] = *v;
            }
        }
    }
    #[inline(always)]
    fn emit(&mut self, t0: usize, m: usize, t: usize, y: &[E]) {
        let rows = &mut self.out[t0 * self.o..(t0 + m) * self.o];
        for (r, row) in rows.chunks_exact_mut(self.o).enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = y[j * t + r];
            }
        }
    }
}

impl Element for f64 {
    const ZERO: Self = 0.0;
    fn weights(l: &Layer) -> &[f64] {
        l.weight()
    }
    fn biases(l: &Layer) -> &[f64] {
        l.bias()
    }
    fn finite_weights(_: &Layer) -> bool {
        // `Layer::new` rejects a non-finite weight.
        true
    }
    fn tanh(self) -> Self {
        f64::tanh(self)
    }
    fn from_f64(v: f64) -> Self {
        v
    }
    fn to_f64(self) -> f64 {
        self
    }
    fn forward<I: TileIo<f64>>(
        kernel: Kernel,
        layers: &[Layer],
        act: Activation,
        n: usize,
        io: &mut I,
    ) {
        #[cfg(target_arch = "x86_64")]
        match kernel.path() {
            SimdPath::Avx512 => return x86::forward_avx512(kernel, layers, act, n, io),
            SimdPath::Avx2 => return x86::forward_avx2(kernel, layers, act, n, io),
            SimdPath::Scalar => {}
        }
        let _ = kernel;
        forward_impl::<Scalar, I, 8, 4>((), layers, act, n, io)
    }
    fn chains(kernel: Kernel, rounds: usize) -> (Self, usize) {
        #[cfg(target_arch = "x86_64")]
        match kernel.path() {
            SimdPath::Avx512 => return x86::chains_avx512(kernel, rounds),
            SimdPath::Avx2 => return x86::chains_avx2(kernel, rounds),
            SimdPath::Scalar => {}
        }
        let _ = kernel;
        chains_impl::<Scalar>((), rounds)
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
    fn finite_weights(l: &Layer) -> bool {
        l.weight_f32_finite()
    }
    /// Through `f64` (deterministic given `f64::tanh`, and within one `f32` rounding of the
    /// exact value).
    fn tanh(self) -> Self {
        f64::from(self).tanh() as f32
    }
    fn from_f64(v: f64) -> Self {
        v as f32
    }
    fn to_f64(self) -> f64 {
        f64::from(self)
    }
    fn forward<I: TileIo<f32>>(
        kernel: Kernel,
        layers: &[Layer],
        act: Activation,
        n: usize,
        io: &mut I,
    ) {
        #[cfg(target_arch = "x86_64")]
        match kernel.path() {
            SimdPath::Avx512 => return x86::forward_avx512_f32(kernel, layers, act, n, io),
            SimdPath::Avx2 => return x86::forward_avx2_f32(kernel, layers, act, n, io),
            SimdPath::Scalar => {}
        }
        let _ = kernel;
        forward_impl::<ScalarF32, I, 8, 4>((), layers, act, n, io)
    }
    fn chains(kernel: Kernel, rounds: usize) -> (Self, usize) {
        #[cfg(target_arch = "x86_64")]
        match kernel.path() {
            SimdPath::Avx512 => return x86::chains_avx512_f32(kernel, rounds),
            SimdPath::Avx2 => return x86::chains_avx2_f32(kernel, rounds),
            SimdPath::Scalar => {}
        }
        let _ = kernel;
        chains_impl::<ScalarF32>((), rounds)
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
    let d = layers[0].in_dim();
    let o = layers[layers.len() - 1].out_dim();
    assert!(
        x.len() >= n * d && out.len() >= n * o,
        "forward: buffer sizes"
    );
    let mut io = RowMajor { x, out, d, o };
    E::forward(kernel, layers, act, n, &mut io)
}

/// [`Element::chains`]: `rounds` rounds of [`CHAINS`] register-wide fused multiply–adds in `E` on
/// `kernel`'s path; returns a value of the result and the multiply–adds per round.
pub(crate) fn madd_chains<E: Element>(kernel: Kernel, rounds: usize) -> (E, usize) {
    E::chains(kernel, rounds)
}

/// The network through every layer for `n` rows that `io` fills (with the first layer's
/// `in_dim` features) and takes (the last layer's `out_dim` outputs), tile by tile, in the
/// element type `E`, on `kernel`'s path; `act` after every layer but the last.
pub(crate) fn forward_io<E: Element, I: TileIo<E>>(
    kernel: Kernel,
    layers: &[Layer],
    act: Activation,
    n: usize,
    io: &mut I,
) {
    E::forward(kernel, layers, act, n, io)
}

/// A SIMD register of `N` elements of type `E` (the operations the kernel needs). A value can
/// only be made through a `Token`, which proves the CPU has the register's instructions.
trait Lanes: Copy {
    /// The element type.
    type E: Element;
    /// The proof that the CPU has the instructions (zero-sized).
    type Token: Copy;
    /// Elements per register.
    const N: usize;
    /// Every lane `v`.
    fn splat(t: Self::Token, v: Self::E) -> Self;
    /// The first `N` elements of `v` (`v.len() >= N`).
    fn load(t: Self::Token, v: &[Self::E]) -> Self;
    /// The lanes into the first `N` elements of `out` (`out.len() >= N`).
    fn store(self, out: &mut [Self::E]);
    /// `w * a + acc` per lane (fused, see the module docs).
    fn madd(w: Self, a: Self, acc: Self) -> Self;
    /// `v` where `v > 0`, else `+0` (so `+0` for NaN and `−0`), per lane.
    fn relu(self) -> Self;
    /// Bit `i` set where lane `i` is zero (of either sign).
    fn zero_mask(self) -> u32;
    /// Whether every lane is zero.
    #[inline(always)]
    fn all_zero(self) -> bool {
        self.zero_mask() == (1u32 << Self::N) - 1
    }
    /// Whether some lane is zero.
    #[inline(always)]
    fn any_zero(self) -> bool {
        self.zero_mask() != 0
    }
}

/// One `f64` lane with a correctly rounded fused multiply–add (`f64::mul_add`): the portable
/// fallback, bit-identical to the SIMD instantiations.
#[derive(Clone, Copy)]
struct Scalar(f64);

impl Lanes for Scalar {
    type E = f64;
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
    fn madd(w: Self, a: Self, acc: Self) -> Self {
        Scalar(w.0.mul_add(a.0, acc.0))
    }
    #[inline(always)]
    fn relu(self) -> Self {
        Scalar(if self.0 > 0.0 { self.0 } else { 0.0 })
    }
    #[inline(always)]
    fn zero_mask(self) -> u32 {
        u32::from(self.0 == 0.0)
    }
}

/// One `f32` lane with a correctly rounded fused multiply–add (`f32::mul_add`): the portable
/// fallback, bit-identical to the SIMD instantiations.
#[derive(Clone, Copy)]
struct ScalarF32(f32);

impl Lanes for ScalarF32 {
    type E = f32;
    type Token = ();
    const N: usize = 1;
    #[inline(always)]
    fn splat(_: (), v: f32) -> Self {
        ScalarF32(v)
    }
    #[inline(always)]
    fn load(_: (), v: &[f32]) -> Self {
        ScalarF32(v[0])
    }
    #[inline(always)]
    fn store(self, out: &mut [f32]) {
        out[0] = self.0;
    }
    #[inline(always)]
    fn madd(w: Self, a: Self, acc: Self) -> Self {
        ScalarF32(w.0.mul_add(a.0, acc.0))
    }
    #[inline(always)]
    fn relu(self) -> Self {
        ScalarF32(if self.0 > 0.0 { self.0 } else { 0.0 })
    }
    #[inline(always)]
    fn zero_mask(self) -> u32 {
        u32::from(self.0 == 0.0)
    }
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    use std::arch::x86_64::*;

    use super::{chains_impl, forward_impl, Lanes, TileIo};
    use crate::policy::format::Activation;
    use crate::policy::mlp::Layer;
    use crate::policy::simd::{Avx2Token, Avx512Token, Kernel};

    /// A [`Lanes`] register type over one x86 vector width and element type, and the kernel
    /// entry point compiled for its target features. (`max(v, 0)` returns the second operand
    /// unless `v > 0`: `+0` for NaN and `−0`, as the scalar lanes do.) Every `unsafe` below is
    /// sound for the same reason: a register value or a token exists, so the CPU has the
    /// features (see the tokens), and a load or store covers `N` elements of a slice whose
    /// length was checked.
    macro_rules! x86_lanes {
        (
            $(#[$doc:meta])* $name:ident($reg:ty, $elem:ty, $n:literal), token = $token:ident,
            features = $features:literal, tile = ($c:literal, $g:literal),
            entry = $entry:ident / $inner:ident, chains = $chains:ident / $chains_inner:ident,
            ops = ($set1:ident, $loadu:ident, $storeu:ident, $fmadd:ident, $max:ident, $zero:ident,
                   $zmask:ident)
        ) => {
            $(#[$doc])*
            #[derive(Clone, Copy)]
            pub(super) struct $name($reg);

            impl Lanes for $name {
                type E = $elem;
                type Token = $token;
                const N: usize = $n;
                #[inline(always)]
                fn splat(_: $token, v: $elem) -> Self {
                    // SAFETY: the token proves the features.
                    $name(unsafe { $set1(v) })
                }
                #[inline(always)]
                fn load(_: $token, v: &[$elem]) -> Self {
                    let v = &v[..$n];
                    // SAFETY: the token proves the features; `v` holds `N` elements.
                    $name(unsafe { $loadu(v.as_ptr()) })
                }
                #[inline(always)]
                fn store(self, out: &mut [$elem]) {
                    let out = &mut out[..$n];
                    // SAFETY: `self` exists, so the features do; `out` holds `N` elements.
                    unsafe { $storeu(out.as_mut_ptr(), self.0) }
                }
                #[inline(always)]
                fn madd(w: Self, a: Self, acc: Self) -> Self {
                    // SAFETY: the operands exist, so the features do.
                    $name(unsafe { $fmadd(w.0, a.0, acc.0) })
                }
                #[inline(always)]
                fn relu(self) -> Self {
                    // SAFETY: `self` exists, so the features do.
                    $name(unsafe { $max(self.0, $zero()) })
                }
                #[inline(always)]
                fn zero_mask(self) -> u32 {
                    // SAFETY: `self` exists, so the features do.
                    unsafe { $zmask(self.0) }
                }
            }

            /// The kernel compiled with the path's features.
            #[target_feature(enable = $features)]
            fn $inner<I: TileIo<$elem>>(
                t: $token,
                layers: &[Layer],
                act: Activation,
                n: usize,
                io: &mut I,
            ) {
                forward_impl::<$name, I, $c, $g>(t, layers, act, n, io)
            }

            /// The kernel on this register type; `kernel` must be for this path.
            pub(super) fn $entry<I: TileIo<$elem>>(
                kernel: Kernel,
                layers: &[Layer],
                act: Activation,
                n: usize,
                io: &mut I,
            ) {
                let t = $token::of(kernel).expect("a kernel for this path");
                // SAFETY: the token proves the features `$inner` is compiled with.
                unsafe { $inner(t, layers, act, n, io) }
            }

            /// The multiply–add chains compiled with the path's features.
            #[target_feature(enable = $features)]
            fn $chains_inner(t: $token, rounds: usize) -> ($elem, usize) {
                chains_impl::<$name>(t, rounds)
            }

            /// The multiply–add chains on this register type; `kernel` must be for this path.
            pub(super) fn $chains(kernel: Kernel, rounds: usize) -> ($elem, usize) {
                let t = $token::of(kernel).expect("a kernel for this path");
                // SAFETY: the token proves the features `$chains_inner` is compiled with.
                unsafe { $chains_inner(t, rounds) }
            }
        };
    }

    /// The lanes equal to zero (either sign), as the low bits of a mask, per register type.
    #[inline]
    #[target_feature(enable = "avx")]
    fn zero_mask_pd256(v: __m256d) -> u32 {
        _mm256_movemask_pd(_mm256_cmp_pd::<_CMP_EQ_OQ>(v, _mm256_setzero_pd())) as u32
    }
    #[inline]
    #[target_feature(enable = "avx")]
    fn zero_mask_ps256(v: __m256) -> u32 {
        _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_EQ_OQ>(v, _mm256_setzero_ps())) as u32
    }
    #[inline]
    #[target_feature(enable = "avx512f")]
    fn zero_mask_pd512(v: __m512d) -> u32 {
        u32::from(_mm512_cmp_pd_mask::<_CMP_EQ_OQ>(v, _mm512_setzero_pd()))
    }
    #[inline]
    #[target_feature(enable = "avx512f")]
    fn zero_mask_ps512(v: __m512) -> u32 {
        u32::from(_mm512_cmp_ps_mask::<_CMP_EQ_OQ>(v, _mm512_setzero_ps()))
    }

    x86_lanes! {
        /// Four doubles (AVX2 + FMA); 16-row tiles, two outputs per block.
        Avx2(__m256d, f64, 4), token = Avx2Token, features = "avx2,fma", tile = (4, 2),
        entry = forward_avx2 / forward_avx2_tf, chains = chains_avx2 / chains_avx2_tf,
        ops = (_mm256_set1_pd, _mm256_loadu_pd, _mm256_storeu_pd, _mm256_fmadd_pd, _mm256_max_pd,
               _mm256_setzero_pd, zero_mask_pd256)
    }

    x86_lanes! {
        /// Eight doubles (AVX-512F, which includes the fused multiply–add); 24-row tiles, eight
        /// outputs per block.
        Avx512(__m512d, f64, 8), token = Avx512Token, features = "avx512f", tile = (3, 8),
        entry = forward_avx512 / forward_avx512_tf, chains = chains_avx512 / chains_avx512_tf,
        ops = (_mm512_set1_pd, _mm512_loadu_pd, _mm512_storeu_pd, _mm512_fmadd_pd, _mm512_max_pd,
               _mm512_setzero_pd, zero_mask_pd512)
    }

    x86_lanes! {
        /// Eight floats (AVX2 + FMA); 32-row tiles, two outputs per block.
        Avx2F32(__m256, f32, 8), token = Avx2Token, features = "avx2,fma", tile = (4, 2),
        entry = forward_avx2_f32 / forward_avx2_f32_tf,
        chains = chains_avx2_f32 / chains_avx2_f32_tf,
        ops = (_mm256_set1_ps, _mm256_loadu_ps, _mm256_storeu_ps, _mm256_fmadd_ps, _mm256_max_ps,
               _mm256_setzero_ps, zero_mask_ps256)
    }

    x86_lanes! {
        /// Sixteen floats (AVX-512F); 48-row tiles, eight outputs per block.
        Avx512F32(__m512, f32, 16), token = Avx512Token, features = "avx512f", tile = (3, 8),
        entry = forward_avx512_f32 / forward_avx512_f32_tf,
        chains = chains_avx512_f32 / chains_avx512_f32_tf,
        ops = (_mm512_set1_ps, _mm512_loadu_ps, _mm512_storeu_ps, _mm512_fmadd_ps, _mm512_max_ps,
               _mm512_setzero_ps, zero_mask_ps512)
    }
}

/// Independent chains of [`chains_impl`]: enough to keep two multiply–add pipes busy through a
/// latency of up to six cycles, few enough to stay in the 16 registers of AVX2 with the two
/// operands.
pub(crate) const CHAINS: usize = 12;

/// [`CHAINS`] registers, each `x ← 0.9999·x + 10⁻⁴` `rounds` times (independent chains, no
/// memory access: the path's multiply–add peak); the lanes summed, and the multiply–adds per
/// round.
#[inline(always)]
fn chains_impl<V: Lanes>(t: V::Token, rounds: usize) -> (V::E, usize) {
    let w = V::splat(t, V::E::from_f64(0.9999));
    let c = V::splat(t, V::E::from_f64(1e-4));
    let mut acc: [V; CHAINS] = std::array::from_fn(|i| V::splat(t, V::E::from_f64(i as f64)));
    for _ in 0..rounds {
        for a in &mut acc {
            *a = V::madd(w, *a, c);
        }
    }
    let mut buf = [V::E::ZERO; 16];
    let mut sum = 0.0;
    for a in acc {
        a.store(&mut buf);
        sum += buf[..V::N].iter().map(|v| v.to_f64()).sum::<f64>();
    }
    (V::E::from_f64(sum), CHAINS * V::N)
}

/// A layer's weights repacked for blocks of `G` outputs (then 2, then 1): for each block, the
/// block's weights of input feature 0, then feature 1, …, so a block reads `width` consecutive
/// weights per feature.
fn pack<E: Element, const G: usize>(l: &Layer) -> Vec<E> {
    let (rows, cols, w) = (l.out_dim(), l.in_dim(), E::weights(l));
    let mut p = Vec::with_capacity(rows * cols);
    let mut j = 0;
    while j < rows {
        let width = block_width::<G>(rows - j);
        for k in 0..cols {
            p.extend((0..width).map(|q| w[(j + q) * cols + k]));
        }
        j += width;
    }
    p
}

/// The outputs of the next block when `left` remain: `G`, else 2, else 1.
#[inline(always)]
fn block_width<const G: usize>(left: usize) -> usize {
    if left >= G {
        G
    } else if left >= 2 {
        2
    } else {
        1
    }
}

/// The kernel over tiles of `T = V::N * C` rows, `G` outputs accumulated together (see the
/// module docs).
#[inline(always)]
fn forward_impl<V: Lanes, I: TileIo<V::E>, const C: usize, const G: usize>(
    t: V::Token,
    layers: &[Layer],
    act: Activation,
    n: usize,
    io: &mut I,
) {
    let rows_per_tile = V::N * C;
    let d = layers[0].in_dim();
    let o = layers[layers.len() - 1].out_dim();
    let packed: Vec<Vec<V::E>> = layers.iter().map(pack::<V::E, G>).collect();
    // Layers whose input may skip the features that are zero on the whole tile: those after a
    // ReLU layer, with finite weights (see the module docs) and inputs indexable by `u16`.
    let sparse: Vec<bool> = layers
        .iter()
        .enumerate()
        .map(|(li, l)| {
            li > 0
                && act == Activation::Relu
                && l.in_dim() <= usize::from(u16::MAX)
                && V::E::finite_weights(l)
        })
        .collect();
    let width = layers.iter().map(Layer::out_dim).max().unwrap_or(0).max(d);
    let mut live: Vec<u16> = Vec::with_capacity(width);
    let zero = [V::splat(t, V::E::ZERO); C];
    let mut a = vec![zero; width];
    let mut b = vec![zero; width];
    let mut cols = vec![V::E::ZERO; width.max(o) * rows_per_tile];
    let last = layers.len() - 1;
    let mut t0 = 0;
    while t0 < n {
        let m = (n - t0).min(rows_per_tile);
        let x = &mut cols[..d * rows_per_tile];
        if m < rows_per_tile {
            x.fill(V::E::ZERO);
        }
        io.fill(t0, m, rows_per_tile, x);
        for (reg, col) in a[..d].iter_mut().zip(x.chunks_exact(rows_per_tile)) {
            *reg = std::array::from_fn(|c| V::load(t, &col[c * V::N..]));
        }
        for (li, (l, p)) in layers.iter().zip(&packed).enumerate() {
            let hidden = li < last;
            let (rows, cols) = (l.out_dim(), l.in_dim());
            let relu = hidden && act == Activation::Relu;
            let skip = sparse[li] && {
                live.clear();
                live.extend(
                    (0..cols)
                        .filter(|&k| !a[k].iter().all(|v| v.all_zero()))
                        .map(|k| k as u16),
                );
                // Skipping a few features does not pay for the indexed loop.
                4 * live.len() <= 3 * cols
            };
            let bias = V::E::biases(l);
            let used = if skip { Some(&live[..]) } else { None };
            layer::<V, C, G>(t, p, bias, &a[..cols], used, &mut b[..rows], relu);
            // Skipped terms can only change the sign of an exact zero sum, which the ReLU
            // removes; without one, an output with a zero lane is computed again in full.
            if skip && !relu && b[..rows].iter().flatten().any(|v| v.any_zero()) {
                layer::<V, C, G>(t, p, bias, &a[..cols], None, &mut b[..rows], relu);
            }
            if hidden && act == Activation::Tanh {
                let mut buf = [V::E::ZERO; 16];
                for reg in &mut b[..rows] {
                    for v in reg.iter_mut() {
                        v.store(&mut buf);
                        buf[..V::N].iter_mut().for_each(|e| *e = e.tanh());
                        *v = V::load(t, &buf);
                    }
                }
            }
            std::mem::swap(&mut a, &mut b);
        }
        let y = &mut cols[..o * rows_per_tile];
        for (reg, col) in a[..o].iter().zip(y.chunks_exact_mut(rows_per_tile)) {
            for (c, v) in reg.iter().enumerate() {
                v.store(&mut col[c * V::N..]);
            }
        }
        io.emit(t0, m, rows_per_tile, y);
        t0 += m;
    }
}

/// One layer on one tile: `input` one register row per input feature, `output` one per output;
/// `packed` the weights as [`pack`] lays them out for `G`.
#[inline(always)]
fn layer<V: Lanes, const C: usize, const G: usize>(
    t: V::Token,
    packed: &[V::E],
    bias: &[V::E],
    input: &[[V; C]],
    live: Option<&[u16]>,
    output: &mut [[V; C]],
    relu: bool,
) {
    let (rows, cols) = (output.len(), input.len());
    assert!(packed.len() == rows * cols && bias.len() == rows);
    let mut j = 0;
    while j < rows {
        let width = block_width::<G>(rows - j);
        let (w, out, b) = (
            &packed[j * cols..(j + width) * cols],
            &mut output[j..j + width],
            &bias[j..j + width],
        );
        match (width, live) {
            (2, None) => block::<V, C, 2>(t, w, b, input, out, relu),
            (1, None) => block::<V, C, 1>(t, w, b, input, out, relu),
            (_, None) => block::<V, C, G>(t, w, b, input, out, relu),
            (2, Some(k)) => block_live::<V, C, 2>(t, w, b, input, k, out, relu),
            (1, Some(k)) => block_live::<V, C, 1>(t, w, b, input, k, out, relu),
            (_, Some(k)) => block_live::<V, C, G>(t, w, b, input, k, out, relu),
        }
        j += width;
    }
}

/// `W` outputs of one tile: `w` the block's packed weights (`W` per input feature), `bias` and
/// `out` the block's `W` biases and output rows.
#[inline(always)]
fn block<V: Lanes, const C: usize, const W: usize>(
    t: V::Token,
    w: &[V::E],
    bias: &[V::E],
    input: &[[V; C]],
    out: &mut [[V; C]],
    relu: bool,
) {
    let (w, _) = w.as_chunks::<W>();
    assert!(w.len() == input.len() && bias.len() == W && out.len() == W);
    let mut acc: [[V; C]; W] = std::array::from_fn(|q| [V::splat(t, bias[q]); C]);
    for (av, wk) in input.iter().zip(w) {
        for (row, wq) in acc.iter_mut().zip(wk) {
            let wv = V::splat(t, *wq);
            for (v, a) in row.iter_mut().zip(av) {
                *v = V::madd(wv, *a, *v);
            }
        }
    }
    for (o, row) in out.iter_mut().zip(&acc) {
        *o = row.map(|v| if relu { v.relu() } else { v });
    }
}

/// [`block`] over the input features `live` only (ascending; the others are zero on the tile).
#[inline(always)]
fn block_live<V: Lanes, const C: usize, const W: usize>(
    t: V::Token,
    w: &[V::E],
    bias: &[V::E],
    input: &[[V; C]],
    live: &[u16],
    out: &mut [[V; C]],
    relu: bool,
) {
    let (w, _) = w.as_chunks::<W>();
    assert!(w.len() == input.len() && bias.len() == W && out.len() == W);
    let mut acc: [[V; C]; W] = std::array::from_fn(|q| [V::splat(t, bias[q]); C]);
    for &k in live {
        let (av, wk) = (&input[k as usize], &w[k as usize]);
        for (row, wq) in acc.iter_mut().zip(wk) {
            let wv = V::splat(t, *wq);
            for (v, a) in row.iter_mut().zip(av) {
                *v = V::madd(wv, *a, *v);
            }
        }
    }
    for (o, row) in out.iter_mut().zip(&acc) {
        *o = row.map(|v| if relu { v.relu() } else { v });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::policy::simd::active_kernel;

    fn kernel(path: SimdPath) -> Kernel {
        path.supported_kernel().unwrap()
    }

    /// The reference: every layer of one row as the ordered fused sum from the bias (`fma`, in
    /// the element type's weights), then the hidden activation (ReLU `v` for `v > 0`, else
    /// `+0`; `tanh` as [`Element::tanh`]).
    fn ordered<E: Element>(
        layers: &[Layer],
        act: Activation,
        row: &[E],
        fma: impl Fn(E, E, E) -> E,
    ) -> Vec<E> {
        let mut h = row.to_vec();
        for (li, l) in layers.iter().enumerate() {
            let (w, b) = (E::weights(l), E::biases(l));
            h = (0..l.out_dim())
                .map(|j| {
                    let mut v = b[j];
                    for (wk, hk) in w[j * l.in_dim()..(j + 1) * l.in_dim()].iter().zip(&h) {
                        v = fma(*wk, *hk, v);
                    }
                    match (li + 1 < layers.len(), act) {
                        (false, _) => v,
                        (true, Activation::Relu) if v.to_f64() > 0.0 => v,
                        (true, Activation::Relu) => E::ZERO,
                        (true, Activation::Tanh) => v.tanh(),
                    }
                })
                .collect();
        }
        h
    }

    /// A seeded stream of values in `[−1, 1)` (a 64-bit LCG: the tests' fixed data).
    fn uniform(seed: u64) -> impl FnMut() -> f64 {
        let mut s = seed;
        move || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        }
    }

    /// Layers of `sizes` with every weight `w_scale · next()` and every bias `b_scale · next()`.
    fn random_layers(
        sizes: &[usize],
        next: &mut impl FnMut() -> f64,
        w_scale: f64,
        b_scale: f64,
    ) -> Vec<Layer> {
        sizes
            .windows(2)
            .enumerate()
            .map(|(i, w)| {
                let weight = (0..w[0] * w[1]).map(|_| w_scale * next()).collect();
                let bias = (0..w[1]).map(|_| b_scale * next()).collect();
                Layer::new(i, weight, [w[1], w[0]], bias).unwrap()
            })
            .collect()
    }

    /// The `f64` instantiations equal the ordered sum with `f64::mul_add` bit for bit (scalar,
    /// AVX2 and AVX-512 alike), for tile remainders and output remainders.
    #[test]
    fn every_variant_matches_the_ordered_sum() {
        let sizes = [5usize, 9, 6, 3];
        let mut next = uniform(1);
        let layers = random_layers(&sizes, &mut next, 1.0, 1.0);
        for act in [Activation::Relu, Activation::Tanh] {
            for n in [0usize, 1, 7, 8, 9, 15, 16, 17, 25, 33, 70] {
                let x: Vec<f64> = (0..n * sizes[0]).map(|_| 3.0 * next()).collect();
                let want: Vec<f64> = x
                    .chunks_exact(sizes[0])
                    .flat_map(|row| ordered(&layers, act, row, f64::mul_add))
                    .collect();
                let o = sizes[sizes.len() - 1];
                for path in SimdPath::supported() {
                    let mut y = vec![0.0; n * o];
                    forward(kernel(path), &layers, act, &x, &mut y, n);
                    // The same fused sums in the same order on every path: bit for bit.
                    assert_eq!(y, want, "{path}, n = {n}");
                }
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
            }
        }
    }
    /// The `f32` instantiations equal the ordered sum with `f32::mul_add` (a correctly rounded
    /// fused multiply–add) bit for bit: scalar, AVX2 and AVX-512 alike, for tile remainders and
    /// output remainders, with both activations (the weights' `f32` copies are used).
    #[test]
    fn every_f32_variant_is_the_fused_ordered_sum_bit_for_bit() {
        let sizes = [6usize, 40, 17, 40, 2];
        let mut next = uniform(7);
        let layers = random_layers(&sizes, &mut next, 1.0, 1.0);
        let o = sizes[sizes.len() - 1];
        for act in [Activation::Relu, Activation::Tanh] {
            for n in [0usize, 1, 15, 16, 17, 31, 32, 33, 47, 48, 49, 65, 100] {
                let x: Vec<f32> = (0..n * sizes[0]).map(|_| (3.0 * next()) as f32).collect();
                let want: Vec<f32> = x
                    .chunks_exact(sizes[0])
                    .flat_map(|row| ordered(&layers, act, row, f32::mul_add))
                    .collect();
                let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                for path in SimdPath::supported() {
                    let mut y = vec![0.0f32; n * o];
                    forward(kernel(path), &layers, act, &x, &mut y, n);
                    assert_eq!(bits(&y), bits(&want), "{path} f32, n = {n}");
                }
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
            }
        }
    }

    /// Hidden units that are zero on whole tiles are skipped (see the module docs) without
    /// changing a bit: a net whose hidden units are dead on every row (a negative bias and
    /// small weights) or on some rows only, and an output with a `−0` bias fed by dead units
    /// only (skipping would leave `−0` where the full sum gives `+0`: that output is computed
    /// again in full), on every path, in both element types, against the ordered sum.
    #[test]
    fn skipping_zero_units_changes_no_bit() {
        let sizes = [6usize, 40, 40, 3];
        let mut next = uniform(11);
        let layers: Vec<Layer> = sizes
            .windows(2)
            .enumerate()
            .map(|(i, w)| {
                let (rows, cols) = (w[1], w[0]);
                let mut weight: Vec<f64> = (0..rows * cols).map(|_| next()).collect();
                let mut bias: Vec<f64> = (0..rows).map(|_| next()).collect();
                for j in 0..rows {
                    match (i, j % 4) {
                        // Dead on every row: tiny weights, a bias far below zero.
                        (0 | 1, 0 | 1) => {
                            weight[j * cols..(j + 1) * cols]
                                .iter_mut()
                                .for_each(|v| *v *= 1e-3);
                            bias[j] = -5.0;
                        }
                        // Dead on some rows (the input's sign decides).
                        (0, 2) => bias[j] = -0.5,
                        _ => {}
                    }
                }
                if i == 2 {
                    // Output 0 sees only units dead on every row, from a `−0` bias (the
                    // others through `−0` weights: their products keep a `−0` sum).
                    for (k, v) in weight[..cols].iter_mut().enumerate() {
                        if k % 4 >= 2 {
                            *v = -0.0;
                        }
                    }
                    weight[..cols]
                        .iter_mut()
                        .step_by(2)
                        .for_each(|v| *v = -v.abs());
                    bias[0] = -0.0;
                }
                Layer::new(i, weight, [rows, cols], bias).unwrap()
            })
            .collect();
        let o = sizes[sizes.len() - 1];
        for n in [1usize, 16, 17, 33, 64, 100] {
            let x: Vec<f64> = (0..n * sizes[0]).map(|_| 2.0 * next()).collect();
            let want: Vec<f64> = x
                .chunks_exact(sizes[0])
                .flat_map(|row| ordered(&layers, Activation::Relu, row, f64::mul_add))
                .collect();
            let x32: Vec<f32> = x.iter().map(|&v| v as f32).collect();
            let want32: Vec<f32> = x32
                .chunks_exact(sizes[0])
                .flat_map(|row| ordered(&layers, Activation::Relu, row, f32::mul_add))
                .collect();
            // The `−0`-bias output is an exact zero, and the full sum makes it `+0`.
            assert!(want.iter().step_by(o).all(|v| v.to_bits() == 0), "n = {n}");
            for path in SimdPath::supported() {
                let mut y = vec![0.0; n * o];
                forward(kernel(path), &layers, Activation::Relu, &x, &mut y, n);
                let bits = |v: &[f64]| v.iter().map(|e| e.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&y), bits(&want), "{path}, n = {n}");
                let mut y32 = vec![0.0f32; n * o];
                forward(kernel(path), &layers, Activation::Relu, &x32, &mut y32, n);
                let bits32 = |v: &[f32]| v.iter().map(|e| e.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits32(&y32), bits32(&want32), "{path} f32, n = {n}");
            }
        }
    }

    /// A weight finite in `f64` but beyond `f32::MAX` is infinite in the `f32` copy, and
    /// `inf · 0` is NaN: such a layer is never skipped, so the units dead on the tile still
    /// make the `f32` outputs they feed NaN, as in the ordered sum (the `f64` pass skips them).
    #[test]
    fn a_weight_infinite_in_f32_stops_the_skipping() {
        let sizes = [6usize, 8, 2];
        let mut next = uniform(5);
        let mut layers = random_layers(&sizes, &mut next, 1.0, 0.1);
        // Hidden units 0–2 dead on every row (enough for the kernel to skip them); output 1
        // weights unit 0 by 1e39.
        let (w0, mut b0) = (layers[0].weight().to_vec(), layers[0].bias().to_vec());
        b0[..3].fill(-100.0);
        layers[0] = Layer::new(0, w0, [8, 6], b0).unwrap();
        let (mut w1, b1) = (layers[1].weight().to_vec(), layers[1].bias().to_vec());
        w1[8] = 1e39;
        layers[1] = Layer::new(1, w1, [2, 8], b1).unwrap();
        assert!(!layers[1].weight_f32_finite() && layers[0].weight_f32_finite());
        let n = 40;
        let x: Vec<f64> = (0..n * 6).map(|_| next()).collect();
        let x32: Vec<f32> = x.iter().map(|&v| v as f32).collect();
        let want32: Vec<f32> = x32
            .chunks_exact(6)
            .flat_map(|row| ordered(&layers, Activation::Relu, row, f32::mul_add))
            .collect();
        assert!(want32.iter().skip(1).step_by(2).all(|v| v.is_nan()));
        let want: Vec<f64> = x
            .chunks_exact(6)
            .flat_map(|row| ordered(&layers, Activation::Relu, row, f64::mul_add))
            .collect();
        assert!(want.iter().all(|v| v.is_finite()));
        for path in SimdPath::supported() {
            let mut y32 = vec![0.0f32; n * 2];
            forward(kernel(path), &layers, Activation::Relu, &x32, &mut y32, n);
            // The same bits, and NaN where the ordered sum is NaN (of any payload).
            let bits32 = |v: &[f32]| {
                v.iter()
                    .map(|e| if e.is_nan() { None } else { Some(e.to_bits()) })
                    .collect::<Vec<_>>()
            };
            assert_eq!(bits32(&y32), bits32(&want32), "{path} f32");
            let mut y = vec![0.0; n * 2];
            forward(kernel(path), &layers, Activation::Relu, &x, &mut y, n);
            assert_eq!(y, want, "{path} f64");
        }
    }

    /// The `f32` pass agrees with the `f64` pass to single-precision accuracy (the weights here
    /// are not `f32` values, so this includes their rounding).
    #[test]
    fn f32_is_close_to_f64() {
        let sizes = [6usize, 40, 40, 2];
        let mut next = uniform(3);
        let layers = random_layers(&sizes, &mut next, 0.4, 0.1);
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
