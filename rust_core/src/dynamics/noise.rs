//! Seeded randomness: bounded uniform process noise `ν ∈ [−V, V]³` from ChaCha8 streams.
//!
//! A stream is identified by `(seed, stream)`: ChaCha's 64-bit stream id gives independent,
//! reproducible sequences per robot or per purpose (start states, noise) from a single `u64` seed,
//! independent of thread scheduling.

use rand::{Rng, RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::State;

/// A ChaCha8 generator seeded from `seed` and positioned on stream `stream`.
pub fn seeded_rng(seed: u64, stream: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(stream);
    rng
}

/// A uniform draw in `[lo, hi)` (returns `lo` when `hi <= lo`; never panics).
#[inline]
pub fn uniform(rng: &mut ChaCha8Rng, lo: f64, hi: f64) -> f64 {
    let u: f64 = rng.random();
    if hi > lo {
        lo + (hi - lo) * u
    } else {
        lo
    }
}

/// A noise generator: every component uniform in `[−V, V]`, independently.
#[derive(Debug, Clone)]
pub struct NoiseSource {
    rng: ChaCha8Rng,
    bound: f64,
}

impl NoiseSource {
    /// Noise with bound `bound` (V) from stream `stream` of `seed`.
    pub fn new(seed: u64, stream: u64, bound: f64) -> Self {
        Self {
            rng: seeded_rng(seed, stream),
            bound,
        }
    }

    /// The bound V.
    pub fn bound(&self) -> f64 {
        self.bound
    }

    /// Restarts the sequence from `(seed, stream)`.
    pub fn reseed(&mut self, seed: u64, stream: u64) {
        self.rng = seeded_rng(seed, stream);
    }

    /// One noise vector `(ν1, ν2, ν3)`, each in `[−V, V]` (zero when V = 0).
    #[inline]
    pub fn sample(&mut self) -> State {
        let v = self.bound;
        if v == 0.0 {
            return [0.0; 3];
        }
        [
            uniform(&mut self.rng, -v, v),
            uniform(&mut self.rng, -v, v),
            uniform(&mut self.rng, -v, v),
        ]
    }

    /// `out.len()` noise vectors at once: the same values, in the same order, as that many
    /// [`NoiseSource::sample`] calls, and the generator left in the same position. The 64-bit
    /// words are read from the stream in one pass (a ChaCha stream's next words, little-endian,
    /// are its next `u64` draws) and mapped to `[−V, V]` in another, which vectorises.
    pub fn fill(&mut self, out: &mut [State]) {
        let v = self.bound;
        if v == 0.0 {
            out.fill([0.0; 3]);
            return;
        }
        let mut bytes = [0u8; 8 * FILL_WORDS];
        for block in out.chunks_mut(FILL_WORDS / 3) {
            let bytes = &mut bytes[..24 * block.len()];
            self.rng.fill_bytes(bytes);
            for (x, b) in block.iter_mut().zip(bytes.as_chunks::<24>().0) {
                let (w, _) = b.as_chunks::<8>();
                *x = std::array::from_fn(|k| from_word(u64::from_le_bytes(w[k]), -v, v));
            }
        }
    }
}

/// The 64-bit words [`NoiseSource::fill`] reads at a time (a multiple of 3).
const FILL_WORDS: usize = 192;

/// [`uniform`]'s value for the 64-bit draw `word`: `rand`'s `[0, 1)` float from its 53 high
/// bits, `u = (word >> 11) · 2⁻⁵³`, mapped to `[lo, hi)`. `u` is computed without an
/// integer-to-float conversion (which has no vector instruction before AVX-512), by steps that
/// are each exact, so it is the same number: with `w = word >> 11 = t·2⁵² + m` (`t` its top bit,
/// `m < 2⁵²`), the float with exponent 52 and mantissa `m` is `2⁵² + m`; times `2⁻⁵³` it is
/// `½ + m·2⁻⁵³`, minus `½` it is `m·2⁻⁵³`, and plus `t·½` it is `(2⁵²t + m)·2⁻⁵³`, 53 significant
/// bits at most.
#[inline(always)]
fn from_word(word: u64, lo: f64, hi: f64) -> f64 {
    const TWO_52: u64 = 0x4330_0000_0000_0000;
    const HALF: u64 = 0x3FE0_0000_0000_0000;
    let w = word >> 11;
    let m = f64::from_bits(TWO_52 | (w & ((1 << 52) - 1)));
    let top = f64::from_bits(0u64.wrapping_sub(w >> 52) & HALF);
    let u = (m * (1.0 / (1u64 << 53) as f64) - 0.5) + top;
    if hi > lo {
        lo + (hi - lo) * u
    } else {
        lo
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn noise_stays_within_the_bound_and_fills_it() {
        let mut n = NoiseSource::new(7, 0, 0.002);
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        let mut mean = [0.0; 3];
        let m = 100_000;
        for _ in 0..m {
            let v = n.sample();
            for i in 0..3 {
                assert!(v[i].abs() <= 0.002);
                lo[i] = lo[i].min(v[i]);
                hi[i] = hi[i].max(v[i]);
                mean[i] += v[i] / m as f64;
            }
        }
        for i in 0..3 {
            assert!(
                lo[i] < -0.00199 && hi[i] > 0.00199,
                "component {i} does not fill [-V, V]"
            );
            // Standard error of the mean: V/sqrt(3m) ≈ 3.7e-6.
            assert!(mean[i].abs() < 2e-5, "component {i} mean {}", mean[i]);
        }
    }

    #[test]
    fn same_seed_same_sequence_and_streams_differ() {
        let mut a = NoiseSource::new(3, 1, 0.01);
        let mut b = NoiseSource::new(3, 1, 0.01);
        let mut c = NoiseSource::new(3, 2, 0.01);
        let mut d = NoiseSource::new(4, 1, 0.01);
        let (va, vb, vc, vd) = (a.sample(), b.sample(), c.sample(), d.sample());
        assert_eq!(va, vb);
        assert_ne!(va, vc);
        assert_ne!(va, vd);
        a.reseed(3, 1);
        assert_eq!(a.sample(), va);
    }

    #[test]
    fn a_fill_draws_what_as_many_samples_draw() {
        // Lengths across the fill's word blocks (64 vectors each), odd and even, mixed with
        // single draws, so that a fill starts anywhere in the generator's 32-word buffer.
        for (seed, lens) in [(1, vec![1, 5, 64, 65, 200]), (9, vec![63, 2, 128, 7, 1000])] {
            let mut one = NoiseSource::new(seed, 4, 0.002);
            let mut many = NoiseSource::new(seed, 4, 0.002);
            for len in lens {
                let mut out = vec![[f64::NAN; 3]; len];
                many.fill(&mut out);
                for (i, v) in out.iter().enumerate() {
                    let w = one.sample();
                    assert_eq!(
                        v.map(f64::to_bits),
                        w.map(f64::to_bits),
                        "vector {i} of {len}"
                    );
                }
                assert_eq!(many.sample(), one.sample(), "after a fill of {len}");
            }
        }
        // The draw in full: rand's float from the same word.
        let mut a = seeded_rng(5, 6);
        let mut b = seeded_rng(5, 6);
        for _ in 0..1000 {
            assert_eq!(
                uniform(&mut a, -0.5, 0.25),
                from_word(b.next_u64(), -0.5, 0.25)
            );
        }
        // Edge words (either top bit, all ones, only low bits) against rand's formula.
        let scale = 1.0 / (1u64 << 53) as f64;
        for w in [
            0,
            1 << 11,
            (1 << 63) - 1,
            1 << 63,
            (1 << 63) | (1 << 11),
            u64::MAX,
            0x7ff,
        ] {
            let u = (w >> 11) as f64 * scale;
            assert_eq!(from_word(w, -0.5, 0.25), -0.5 + 0.75 * u, "word {w:#x}");
            assert_eq!(from_word(w, 0.0, 1.0).to_bits(), u.to_bits(), "word {w:#x}");
        }
        let mut out = [[1.0; 3]; 3];
        NoiseSource::new(1, 0, 0.0).fill(&mut out);
        assert_eq!(out, [[0.0; 3]; 3]);
    }

    #[test]
    fn zero_bound_gives_zero_noise() {
        assert_eq!(NoiseSource::new(1, 0, 0.0).sample(), [0.0; 3]);
    }
}
