//! Times the hull stage of `segment` mode on the Section V task of the `paper` scenario with the
//! shipped skills (`agents/skills/paper/l3.safetensors`, then `l1.safetensors` from the first
//! transition's final set), the computation `scripts/bench_reach.py` times from Python.
//!
//! `cargo run --release --example hull_stage -- [engine|clouds] [M] [reps] [both|plain|seeded]`
//!
//! * `engine` (default): both transitions through [`run`] (M = 600,000, ε = 0.03, H̄ = 40,
//!   seeds 0 and 1 as `skillweave.reach.run_chain`), `reps` times; prints the verdicts, the
//!   stage timings, the hull stage per step and a digest of every step's hull (vertices, faces,
//!   triangles, slack and Steiner terms, bit for bit), to compare two builds' results.
//! * `clouds`: the clouds of the same transitions (the samples after each closed-loop step, in
//!   scaled coordinates), each hulled by [`Hull::of_points`] (no seed) and by
//!   [`Hull::of_points_tracked`] (seeded with the previous step's candidates, as `run` does),
//!   `reps` times each; prints the time per step of both, and checks that both give the same
//!   hull. With `plain` or `seeded` only that variant is timed (for `perf stat`).
use std::hash::{DefaultHasher, Hash, Hasher};
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use rayon::prelude::*;
use skillweave_core::dynamics::{step_projected, NoiseSource};
use skillweave_core::policy::feedback::SkillLaw;
use skillweave_core::policy::{load_skill, PositionBox};
use skillweave_core::reach::sample::stream_id;
use skillweave_core::reach::{
    run, sample_set, BoxSet, Dnf, FeedbackLaw, Hull, Mode, PaddedHull, ReachParams, ReachSet,
    Scaling, Start, StepRecord, System, Transition,
};
use skillweave_core::scenario::Scenario;

/// Steps of the two transitions with the shipped skills (H = 7 and 27).
const STEPS: [usize; 2] = [7, 27];

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let what = args.get(1).map(String::as_str).unwrap_or("engine");
    let m: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(600_000);
    let reps: usize = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(1);
    let sc = Scenario::builtin("paper").unwrap();
    let layout = sc.layout();
    let [x0, x1, y0, y1] = layout.workspace().bounds();
    let domain = PositionBox::new(x0, x1, y0, y1).unwrap();
    let r = sc.robot();
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../agents/skills/paper");
    let law = |name: &str| {
        let skill = Arc::new(load_skill(dir.join(format!("{name}.safetensors")), None).unwrap());
        SkillLaw::new(name, skill, [r.u1_max, r.u2_max], &domain).unwrap()
    };
    let laws = [law("l3"), law("l1")];
    let init = sc.initial_set("sec5").unwrap();
    let start = Start::Set(ReachSet::Box(BoxSet::new(init.lower, init.upper).unwrap()));
    match what {
        "engine" => {
            let idx = |n: &str| layout.region_index(n).unwrap();
            let (l1, l3, l4, l5) = (idx("l1"), idx("l3"), idx("l4"), idx("l5"));
            let nr = layout.regions().len();
            let guards = [
                (
                    vec![(vec![], vec![l1, l4, l5])],
                    vec![(vec![l3], vec![l1, l4, l5])],
                ),
                (vec![(vec![], vec![l4, l5])], vec![(vec![l1], vec![l4, l5])]),
            ];
            for rep in 0..reps {
                let mut current = start.clone();
                let (mut total, mut hull, mut steps) = (0.0, 0.0, 0);
                for (k, (law, (stay, reach))) in laws.iter().zip(&guards).enumerate() {
                    let stay = Dnf::new(stay.clone(), nr).unwrap();
                    let reach = Dnf::new(reach.clone(), nr).unwrap();
                    let params = ReachParams {
                        num_samples: m,
                        horizon: 40,
                        mode: Mode::Segment,
                        seed: k as u64,
                        ..Default::default()
                    };
                    let sys = System {
                        robot: r,
                        law,
                        layout,
                    };
                    let tr = Transition {
                        stay: Some(&stay),
                        reach: &reach,
                    };
                    let res = run(sys, &current, tr, &params, &mut |_| true).unwrap();
                    let n = res.steps.iter().filter(|s| s.step > 0).count();
                    let t = res.timings;
                    println!(
                        "rep {rep} leg {k}: {:?}, {n} steps, hulls {:016x}, total {:.3} s \
                         (sampling {:.3}, network {:.3}, dynamics {:.3}, hull {:.3} = {:.1} \
                         ms/step, checks {:.3})",
                        res.verdict,
                        digest(&res.steps),
                        t.total,
                        t.sampling,
                        t.network,
                        t.dynamics,
                        t.hull,
                        t.hull / n as f64 * 1e3,
                        t.checks,
                    );
                    total += t.total;
                    hull += t.hull;
                    steps += n;
                    current = Start::Set(res.final_set.unwrap());
                }
                println!(
                    "rep {rep}: {steps} steps, total {total:.3} s, hull {hull:.3} s \
                     ({:.1} ms/step)",
                    hull / steps as f64 * 1e3
                );
            }
        }
        "clouds" => {
            let variant = args.get(4).map(String::as_str).unwrap_or("both");
            clouds(&laws, &start, &sc, m, reps, variant)
        }
        other => panic!("unknown command {other:?} (engine or clouds)"),
    }
}

/// A digest of the hulls of `steps`, bit for bit (see the module docs).
fn digest(steps: &[StepRecord]) -> u64 {
    let mut h = DefaultHasher::new();
    for r in steps {
        let ReachSet::Padded(p) = &r.set else {
            continue;
        };
        let hull = p.hull();
        let bits = |v: &[f64; 3]| v.map(f64::to_bits);
        r.step.hash(&mut h);
        hull.vertices().iter().for_each(|v| bits(v).hash(&mut h));
        for f in hull.faces() {
            (bits(&f.normal), f.offset.to_bits(), f.first, f.count).hash(&mut h);
        }
        hull.triangles()
            .iter()
            .flatten()
            .for_each(|v| bits(v).hash(&mut h));
        let st = hull.steiner();
        [hull.slack(), st.volume, st.area, st.curvature]
            .map(f64::to_bits)
            .hash(&mut h);
    }
    h.finish()
}

/// The `clouds` command (see the module docs).
fn clouds(
    laws: &[SkillLaw; 2],
    start: &Start,
    sc: &Scenario,
    m: usize,
    reps: usize,
    variant: &str,
) {
    let (run_plain, run_seeded) = (variant != "seeded", variant != "plain");
    let s = Scaling::default();
    let robot = *sc.robot();
    let Start::Set(first) = start else {
        unreachable!()
    };
    let mut set = first.clone();
    let (mut plain_total, mut seeded_total, mut n) = (0.0, 0.0, 0);
    for (k, law) in laws.iter().enumerate() {
        let (mut x, _) = sample_set(&set, m, k as u64, stream_id(1, 0, 0));
        let mut seed: Vec<usize> = Vec::new();
        let mut last = None;
        for t in 1..=STEPS[k] {
            let mut u = vec![[0.0; 2]; x.len()];
            x.par_chunks(8192)
                .zip(u.par_chunks_mut(8192))
                .for_each(|(xs, us)| law.inputs(xs, us));
            x.par_chunks_mut(8192)
                .zip(u.par_chunks(8192))
                .enumerate()
                .for_each(|(c, (xs, us))| {
                    let mut noise = NoiseSource::new(
                        k as u64,
                        stream_id(2, t as u64, c as u64),
                        robot.noise_bound,
                    );
                    for (xi, ui) in xs.iter_mut().zip(us) {
                        *xi = step_projected(*xi, *ui, noise.sample(), &robot);
                    }
                });
            let z: Vec<[f64; 3]> = x.par_iter().map(|p| s.to_scaled(*p)).collect();
            let t0 = Instant::now();
            let mut plain = None;
            for _ in 0..reps * usize::from(run_plain) {
                plain = Some(Hull::of_points(&z).unwrap());
            }
            let tp = t0.elapsed().as_secs_f64() / reps as f64;
            let t1 = Instant::now();
            let mut seeded = None;
            for _ in 0..reps * usize::from(run_seeded) {
                let t = Hull::of_points_tracked(&z, &seed).unwrap();
                seeded = Some((t.hull, t.candidates));
            }
            let ts = t1.elapsed().as_secs_f64() / reps as f64;
            let (plain, (hull, next)) = match (plain, seeded) {
                (Some(p), Some(s)) => (p, s),
                (Some(p), None) => (p.clone(), (p, Vec::new())),
                (None, Some(s)) => (s.0.clone(), s),
                (None, None) => unreachable!(),
            };
            let same = plain.vertices() == hull.vertices()
                && plain.faces() == hull.faces()
                && plain.triangles() == hull.triangles()
                && plain.slack() == hull.slack();
            println!(
                "leg {k} step {t:2}: {} vertices, seed {:5}; of_points {:6.2} ms, seeded {:6.2} ms{}",
                hull.vertices().len(),
                seed.len(),
                tp * 1e3,
                ts * 1e3,
                if same { "" } else { "  HULLS DIFFER" }
            );
            plain_total += tp;
            seeded_total += ts;
            n += 1;
            seed = next;
            last = Some(hull);
        }
        set = ReachSet::Padded(PaddedHull::new(last.unwrap(), 0.03, s).unwrap());
    }
    println!(
        "{n} clouds: of_points {:.1} ms/step, seeded {:.1} ms/step",
        plain_total / n as f64 * 1e3,
        seeded_total / n as f64 * 1e3
    );
}
