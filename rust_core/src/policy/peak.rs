//! The machine's multiply–add peak on the network kernel's path, measured now: a calibration
//! for benchmarks. A network evaluation is almost only fused multiply–adds (1,920 per sample and
//! step for a 6-40-40-2 MLP), so the rate that independent, register-resident chains of them reach
//! on the same path, in the same precision and on as many threads, measured in the same run, is
//! what the kernel's speed can be compared with on a machine whose speed varies (a shared virtual
//! machine, a busy sibling of a core).
//!
//! ```
//! use skillweave_core::policy::{madd_peak, NetworkPrecision};
//! let p = madd_peak(NetworkPrecision::F32, 1, 0.01).unwrap();
//! assert!(p.per_second > 1e6 && p.threads == 1);
//! assert!(madd_peak(NetworkPrecision::F32, 0, 0.01).is_err());
//! ```

use std::sync::Barrier;
use std::time::Instant;

use super::error::PolicyError;
use super::precision::NetworkPrecision;
use super::simd::{active_kernel, Kernel, SimdPath};
use super::tile::madd_chains;

/// Rounds of chains between two looks at the clock (about a tenth of a millisecond).
const ROUNDS: usize = 1 << 13;

/// The most threads [`madd_peak`] starts.
pub const MAX_THREADS: usize = 1024;

/// The longest [`madd_peak`] runs, in seconds.
pub const MAX_SECONDS: f64 = 60.0;

/// What [`madd_peak`] measured.
#[derive(Debug, Clone, PartialEq)]
pub struct MaddPeak {
    /// The path the chains ran on (the network kernel's).
    pub path: SimdPath,
    /// The element type.
    pub precision: NetworkPrecision,
    /// Threads run at once.
    pub threads: usize,
    /// Wall time of the measurement (the slowest thread's).
    pub seconds: f64,
    /// Fused multiply–adds per second, all threads together (one per lane).
    pub per_second: f64,
    /// Each thread's multiply–adds per second.
    pub per_thread: Vec<f64>,
}

/// Runs independent chains of fused multiply–adds, one register wide, on the network kernel's
/// path (`SKILLWEAVE_SIMD`, else the widest the CPU has) in `precision`, on `threads` threads
/// started together, for about `seconds`; the rate they reach.
///
/// `threads` in `1..=MAX_THREADS` and `seconds` finite in `(0, MAX_SECONDS]`, else a
/// [`PolicyError::BadArgument`] naming the argument; [`PolicyError::UnsupportedSimd`] where the
/// setting names a path the CPU lacks.
pub fn madd_peak(
    precision: NetworkPrecision,
    threads: usize,
    seconds: f64,
) -> Result<MaddPeak, PolicyError> {
    if !(1..=MAX_THREADS).contains(&threads) {
        return Err(PolicyError::BadArgument {
            argument: "threads".into(),
            value: threads.to_string(),
            expected: format!("an integer in 1..={MAX_THREADS}"),
        });
    }
    if !(seconds.is_finite() && seconds > 0.0 && seconds <= MAX_SECONDS) {
        return Err(PolicyError::BadArgument {
            argument: "seconds".into(),
            value: seconds.to_string(),
            expected: format!("a number of seconds in (0, {MAX_SECONDS}]"),
        });
    }
    let kernel = active_kernel()?;
    let start = Barrier::new(threads);
    let runs: Vec<(u64, f64)> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..threads)
            .map(|_| s.spawn(|| chains_for(kernel, precision, seconds, &start)))
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("a multiply–add thread does not panic"))
            .collect()
    });
    let wall = runs.iter().map(|r| r.1).fold(0.0, f64::max);
    let total: u64 = runs.iter().map(|r| r.0).sum();
    Ok(MaddPeak {
        path: kernel.path(),
        precision,
        threads,
        seconds: wall,
        per_second: total as f64 / wall,
        per_thread: runs.iter().map(|(n, t)| *n as f64 / t).collect(),
    })
}

/// One thread's chains until `seconds` have passed: the multiply–adds done and the seconds.
fn chains_for(
    kernel: Kernel,
    precision: NetworkPrecision,
    seconds: f64,
    start: &Barrier,
) -> (u64, f64) {
    start.wait();
    let t0 = Instant::now();
    let mut done = 0u64;
    loop {
        // The rounds through `black_box`: otherwise the same pure call in every pass of the
        // loop could be computed once.
        let rounds = std::hint::black_box(ROUNDS);
        let per_round = match precision {
            NetworkPrecision::F64 => std::hint::black_box(madd_chains::<f64>(kernel, rounds)).1,
            NetworkPrecision::F32 => std::hint::black_box(madd_chains::<f32>(kernel, rounds)).1,
        };
        done += (per_round * ROUNDS) as u64;
        let t = t0.elapsed().as_secs_f64();
        if t >= seconds {
            return (done, t);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The chains do their work on every path the CPU has (a value that only the whole chain
    /// gives), and a SIMD register holds twice as many f32 lanes as f64 lanes.
    #[test]
    fn chains_compute_on_every_path() {
        for path in SimdPath::supported() {
            let k = path.supported_kernel().unwrap();
            let (v64, n64) = madd_chains::<f64>(k, 100);
            let (v32, n32) = madd_chains::<f32>(k, 100);
            // Chain i starts at i and moves towards 1 by the factor 0.9999 per round.
            let chains = super::super::tile::CHAINS;
            let want = |per_round: usize| -> f64 {
                let lanes = (per_round / chains) as f64;
                (0..chains)
                    .map(|i| lanes * (1.0 + (i as f64 - 1.0) * 0.9999f64.powi(100)))
                    .sum()
            };
            let (w64, w32) = (want(n64), want(n32));
            assert!((v64 - w64).abs() < 1e-9 * w64, "{path}: {v64} vs {w64}");
            assert!(
                (f64::from(v32) - w32).abs() < 1e-3 * w32,
                "{path}: {v32} vs {w32}"
            );
            let ratio = if path == SimdPath::Scalar { 1 } else { 2 };
            assert_eq!(n32, ratio * n64, "{path}");
        }
    }

    #[test]
    fn bad_arguments_are_named() {
        for (threads, seconds, arg) in [
            (0, 0.1, "threads"),
            (MAX_THREADS + 1, 0.1, "threads"),
            (1, 0.0, "seconds"),
            (1, f64::NAN, "seconds"),
            (1, MAX_SECONDS * 2.0, "seconds"),
        ] {
            let e = madd_peak(NetworkPrecision::F64, threads, seconds).unwrap_err();
            assert!(
                matches!(&e, PolicyError::BadArgument { argument, .. } if argument == arg),
                "{e}"
            );
        }
    }

    #[test]
    fn two_threads_are_measured_each() {
        let p = madd_peak(NetworkPrecision::F64, 2, 0.02).unwrap();
        assert_eq!(p.per_thread.len(), 2);
        assert!(p.seconds >= 0.02);
        let sum: f64 = p.per_thread.iter().sum();
        // The total is over the slowest thread's time, so at most the sum of the rates.
        assert!(p.per_second <= sum * (1.0 + 1e-12) && p.per_second > 0.4 * sum);
    }
}
