//! The closed loop's per-chunk kernels on the shipped Section V skill `l3`
//! (`agents/skills/paper/l3.safetensors`, 6–40–40–2 ReLU): the network alone on 1,024 rows
//! (`Mlp::forward_on`, one thread, f64 and f32), the skill law on one engine chunk of 8,192
//! states (observation, normalisation, network, action map; `FeedbackLaw::inputs`, one thread),
//! and the noisy unicycle step on the same chunk (as the engine runs it, `step_projected_many`:
//! the chords' `sin`/`cos` a block at a time on the SIMD path; and one state at a time, as
//! the simulator runs it), all on the SIMD path `SKILLWEAVE_SIMD` names
//! (default: the widest the CPU has). Run with `cargo bench --bench closed_loop`; compare builds
//! with criterion's `--save-baseline NAME` / `--baseline NAME`, or run two builds' bench
//! binaries in alternation. Every benchmark runs on one thread and is measured in that thread's
//! CPU time (`CLOCK_THREAD_CPUTIME_ID`), not wall time, so that other work on a shared machine
//! disturbs the figures less (it still shares the caches and the memory bus).

use std::sync::Arc;

use criterion::measurement::{Measurement, ValueFormatter};
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use rand::RngExt;
use skillweave_core::dynamics::noise::{seeded_rng, NoiseSource};
use skillweave_core::dynamics::{step_projected, step_projected_many, RobotParams};
use skillweave_core::policy::feedback::SkillLaw;
use skillweave_core::policy::{load_skill, NetworkPrecision, PositionBox, SimdPath};
use skillweave_core::reach::FeedbackLaw;

const CHUNK: usize = 8192;
const ROWS: usize = 1024;

/// The calling thread's CPU time, in nanoseconds.
struct ThreadCpu;

fn thread_cpu_ns() -> u64 {
    let mut t = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `t` is a valid timespec to write; the clock id is a constant the OS defines.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut t) };
    assert_eq!(rc, 0, "clock_gettime(CLOCK_THREAD_CPUTIME_ID)");
    t.tv_sec as u64 * 1_000_000_000 + t.tv_nsec as u64
}

impl Measurement for ThreadCpu {
    type Intermediate = u64;
    type Value = u64;
    fn start(&self) -> u64 {
        thread_cpu_ns()
    }
    fn end(&self, i: u64) -> u64 {
        thread_cpu_ns() - i
    }
    fn add(&self, a: &u64, b: &u64) -> u64 {
        a + b
    }
    fn zero(&self) -> u64 {
        0
    }
    fn to_f64(&self, v: &u64) -> f64 {
        *v as f64
    }
    fn formatter(&self) -> &dyn ValueFormatter {
        &NsFormatter
    }
}

/// CPU nanoseconds shown as ns, µs or ms.
struct NsFormatter;

impl ValueFormatter for NsFormatter {
    fn scale_values(&self, typical: f64, values: &mut [f64]) -> &'static str {
        let (div, unit) = if typical < 1e3 {
            (1.0, "ns")
        } else if typical < 1e6 {
            (1e3, "µs")
        } else {
            (1e6, "ms")
        };
        values.iter_mut().for_each(|v| *v /= div);
        unit
    }
    fn scale_throughputs(&self, _: f64, t: &Throughput, values: &mut [f64]) -> &'static str {
        let n = match t {
            Throughput::Elements(n) | Throughput::Bytes(n) | Throughput::BytesDecimal(n) => *n,
            _ => 1,
        } as f64;
        values.iter_mut().for_each(|v| *v = n * 1e9 / *v);
        "elem/s (CPU)"
    }
    fn scale_for_machines(&self, _: &mut [f64]) -> &'static str {
        "ns"
    }
}

fn bench(c: &mut Criterion<ThreadCpu>) {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../agents/skills/paper/l3.safetensors"
    );
    let skill = Arc::new(load_skill(path, None).expect("the shipped skill l3"));
    let simd = SimdPath::active().expect("a SIMD path");
    println!("SIMD path: {simd}");
    let mut rng = seeded_rng(3, 0);
    let states: Vec<[f64; 3]> = (0..CHUNK)
        .map(|_| {
            [
                rng.random_range(0.0..4.0),
                rng.random_range(0.0..4.0),
                rng.random_range(-3.0..3.0),
            ]
        })
        .collect();
    let obs: Vec<f64> = (0..ROWS * 6).map(|_| rng.random_range(-2.0..2.0)).collect();
    let obs32: Vec<f32> = obs.iter().map(|&v| v as f32).collect();
    let mlp = skill.mlp();
    c.bench_function("forward f64, 1024 rows", |b| {
        b.iter(|| mlp.forward_on(simd, &obs).unwrap())
    });
    c.bench_function("forward f32, 1024 rows", |b| {
        b.iter(|| mlp.forward_f32_on(simd, &obs32).unwrap())
    });
    let robot = RobotParams::default();
    let domain = PositionBox::new(0.0, 4.0, 0.0, 4.0).unwrap();
    let mut u = vec![[0.0; 2]; CHUNK];
    for precision in [NetworkPrecision::F64, NetworkPrecision::F32] {
        let law = SkillLaw::new("l3", skill.clone(), [robot.u1_max, robot.u2_max], &domain)
            .unwrap()
            .with_precision(precision);
        c.bench_function(&format!("law inputs {precision:?}, 8192 states"), |b| {
            b.iter(|| law.inputs(&states, &mut u))
        });
    }
    // A reachable set's states (the Sec. V start box, whose first leg runs `l3`): most hidden
    // units are zero on every state of a tile there, which the kernel skips.
    let set: Vec<[f64; 3]> = (0..CHUNK)
        .map(|_| {
            [
                rng.random_range(3.2..3.3),
                rng.random_range(3.2..3.3),
                rng.random_range(4.24..4.26),
            ]
        })
        .collect();
    for precision in [NetworkPrecision::F64, NetworkPrecision::F32] {
        let law = SkillLaw::new("l3", skill.clone(), [robot.u1_max, robot.u2_max], &domain)
            .unwrap()
            .with_precision(precision);
        c.bench_function(
            &format!("law inputs {precision:?}, 8192 states of a set"),
            |b| b.iter(|| law.inputs(&set, &mut u)),
        );
    }
    let mut x = states.clone();
    c.bench_function("noisy step, 8192 states", |b| {
        b.iter(|| {
            let mut n = NoiseSource::new(1, 2, robot.noise_bound);
            step_projected_many(&mut x, &u, |block| n.fill(block), &robot);
        })
    });
    let mut x = states.clone();
    c.bench_function("noisy step one at a time, 8192 states", |b| {
        b.iter(|| {
            let mut n = NoiseSource::new(1, 2, robot.noise_bound);
            for (xi, ui) in x.iter_mut().zip(&u) {
                *xi = step_projected(*xi, *ui, n.sample(), &robot);
            }
        })
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .with_measurement(ThreadCpu)
        .sample_size(30)
        .measurement_time(std::time::Duration::from_secs(3));
    targets = bench
}
criterion_main!(benches);
