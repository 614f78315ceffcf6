//! Seeded randomness: bounded uniform process noise `ν ∈ [−V, V]³` from ChaCha8 streams.
//!
//! A stream is identified by `(seed, stream)`: ChaCha's 64-bit stream id gives independent,
//! reproducible sequences per robot or per purpose (start states, noise) from a single `u64` seed,
//! independent of thread scheduling.

use rand::{RngExt, SeedableRng};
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
    fn zero_bound_gives_zero_noise() {
        assert_eq!(NoiseSource::new(1, 0, 0.0).sample(), [0.0; 3]);
    }
}
