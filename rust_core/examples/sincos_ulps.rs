//! Accuracy and speed of `math::sin_cos` against the double-double reference and the platform
//! libm: `cargo run --release --example sincos_ulps -- [N] [SEED]` draws N seeded arguments
//! (default 10⁷) uniformly in each of |x| ≤ 100, 10⁴ and 2²⁰, and reports the largest error
//! in ulps of ours and of libm's `f64::sin_cos`, then times both (one thread).

use std::hint::black_box;
use std::time::Instant;

use skillweave_core::dynamics::noise::{seeded_rng, uniform};
use skillweave_core::math::reference::{sin_cos_dd, ulps};
use skillweave_core::math::{sin_cos, sin_cos_slice, MAX_ARG};

fn main() {
    let mut args = std::env::args().skip(1);
    let n: usize = args.next().map_or(10_000_000, |a| a.parse().expect("N"));
    let seed: u64 = args.next().map_or(0, |a| a.parse().expect("SEED"));
    for (i, range) in [100.0, 1e4, MAX_ARG].into_iter().enumerate() {
        let mut rng = seeded_rng(seed, i as u64);
        let (mut ours, mut libm) = ((0.0f64, 0.0), (0.0f64, 0.0));
        for _ in 0..n {
            let x = uniform(&mut rng, -range, range);
            let (rs, rc) = sin_cos_dd(x);
            let (s, c) = sin_cos(x);
            let e = ulps(s, rs).max(ulps(c, rc));
            if e > ours.0 {
                ours = (e, x);
            }
            let (s, c) = x.sin_cos();
            let e = ulps(s, rs).max(ulps(c, rc));
            if e > libm.0 {
                libm = (e, x);
            }
        }
        println!(
            "|x| <= {range:e}: {n} args, max error ours {:.4} ulp (x = {:e}), libm {:.4} ulp (x = {:e})",
            ours.0, ours.1, libm.0, libm.1
        );
    }
    let mut rng = seeded_rng(seed, 9);
    let x: Vec<f64> = (0..8192)
        .map(|_| uniform(&mut rng, -100.0, 100.0))
        .collect();
    let (mut s, mut c) = (vec![0.0; x.len()], vec![0.0; x.len()]);
    let reps = 2_000;
    let per = |t: Instant| t.elapsed().as_secs_f64() * 1e9 / (reps * x.len()) as f64;
    let t = Instant::now();
    for _ in 0..reps {
        for (i, v) in x.iter().enumerate() {
            (s[i], c[i]) = black_box(v).sin_cos();
        }
    }
    let libm_ns = per(t);
    let t = Instant::now();
    for _ in 0..reps {
        for (i, v) in x.iter().enumerate() {
            (s[i], c[i]) = sin_cos(*black_box(v));
        }
    }
    let scalar_ns = per(t);
    let t = Instant::now();
    for _ in 0..reps {
        sin_cos_slice(black_box(&x), &mut s, &mut c);
    }
    let slice_ns = per(t);
    println!(
        "ns per (sin, cos), |x| <= 100, one thread: libm {libm_ns:.2}, ours scalar {scalar_ns:.2}, \
         ours slice ({}) {slice_ns:.2}",
        skillweave_core::policy::SimdPath::active().map_or("?", |p| p.as_str())
    );
    black_box((&s, &c));
}
