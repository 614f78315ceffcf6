//! Step mode's sampler: M = 600,000 uniform points of a padded hull shaped like Section V's sets
//! (the hull of 600,000 points of a bent, turning sheet, plus a noise box, padded by ε = 0.03),
//! by the Steiner pieces (`SteinerSampler`, the engine's) and by the former grid rejection
//! (`PaddedSampler`), each building its tables per call as the engine does at every step.
//! Run with `cargo bench --bench padded_sampling`; the piece count and acceptance are printed
//! first. Compare the two in the same run (the machine may be shared).

use criterion::{criterion_group, criterion_main, Criterion};
use rand::RngExt;
use skillweave_core::dynamics::noise::seeded_rng;
use skillweave_core::reach::sample::GRID_CELLS;
use skillweave_core::reach::{Hull, PaddedHull, PaddedSampler, Scaling, SteinerSampler};

const M: usize = 600_000;

fn section_v_like() -> PaddedHull {
    let mut rng = seeded_rng(7, 0);
    let pts: Vec<[f64; 3]> = (0..M)
        .map(|_| {
            let (x, y, z): (f64, f64, f64) = (rng.random(), rng.random(), rng.random());
            let (x, y) = (2.0 * x - 1.0, 0.4 * (2.0 * y - 1.0));
            let (s, c) = (0.5f64).sin_cos();
            [
                c * x - s * y,
                s * x + c * y,
                0.3 * x * x - 0.5 * y + 0.05 * z,
            ]
        })
        .collect();
    let hull = Hull::of_points(&pts)
        .unwrap()
        .minkowski_box([0.01, 0.01, 0.005])
        .unwrap();
    PaddedHull::new(hull, 0.03, Scaling::default()).unwrap()
}

fn bench(c: &mut Criterion) {
    let p = section_v_like();
    let (h, r) = (p.hull(), p.radius());
    let s = SteinerSampler::new(h, r);
    let (_, tries) = PaddedSampler::new(h, r, GRID_CELLS).sample(M, 1, 0);
    println!(
        "hull: {} faces, {} edges, {} vertices; Steiner pieces {}; grid acceptance {:.3}",
        h.faces().len(),
        h.edges().len(),
        h.vertices().len(),
        s.pieces(),
        M as f64 / tries as f64
    );
    let mut g = c.benchmark_group("padded_sampling_600k");
    g.sample_size(10);
    g.bench_function("steiner", |b| {
        b.iter(|| SteinerSampler::new(h, r).sample(M, 1, 0))
    });
    g.bench_function("grid_rejection", |b| {
        b.iter(|| PaddedSampler::new(h, r, GRID_CELLS).sample(M, 1, 0))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
