//! Region checks of the reachability engine against brute-force dense sampling of the sets, and
//! monotonicity of the three-valued answers and of guards under set inclusion.

use skillweave_core::dynamics::noise::{seeded_rng, uniform};
use skillweave_core::geometry::{Layout, Region, RegionKind, Shape, Workspace};
use skillweave_core::reach::sample::PaddedSampler;
use skillweave_core::reach::{
    check_set, evaluate, project, Dnf, Hull, PaddedHull, ReachSet, RegionAnswer, Scaling,
};

fn layout() -> Layout {
    let regions = vec![
        Region::new(
            "a",
            Some(RegionKind::Target),
            Shape::Rect([1.0, 2.0, 1.0, 2.0]),
        )
        .unwrap(),
        Region::new(
            "b",
            Some(RegionKind::Obstacle),
            Shape::Polygon(vec![[2.5, 0.5], [3.2, 0.9], [2.9, 1.6], [2.3, 1.2]]),
        )
        .unwrap(),
        Region::new("c", None, Shape::Rect([0.2, 0.6, 2.4, 3.4])).unwrap(),
    ];
    Layout::new(Workspace::new(0.0, 4.0, 0.0, 4.0).unwrap(), regions, true).unwrap()
}

/// A random padded hull around a random centre (heading coordinate scaled by `s_h`).
/// With `near_a` the set is centred in region `a` and small, so that "inside" answers occur.
fn random_set(rng: &mut rand_chacha::ChaCha8Rng, s_h: f64, near_a: bool) -> PaddedHull {
    let (lo, hi, smax) = if near_a {
        (1.2, 1.8, 0.25)
    } else {
        (0.0, 4.0, 0.6)
    };
    let c = [
        uniform(rng, lo, hi),
        uniform(rng, lo, hi),
        uniform(rng, -3.0, 3.0),
    ];
    let spread = uniform(rng, 0.02, smax);
    let s = Scaling {
        position: 1.0,
        heading: s_h,
    };
    let pts: Vec<[f64; 3]> = (0..12)
        .map(|_| {
            s.to_scaled([
                c[0] + uniform(rng, -spread, spread),
                c[1] + uniform(rng, -spread, spread),
                c[2] + uniform(rng, -0.3, 0.3),
            ])
        })
        .collect();
    let eps = uniform(rng, 0.005, 0.15);
    PaddedHull::new(Hull::of_points(&pts).unwrap(), eps, s).unwrap()
}

#[test]
fn every_region_answer_agrees_with_dense_sampling() {
    let lay = layout();
    let mut rng = seeded_rng(21, 0);
    let mut seen = [0usize; 3];
    for trial in 0..150 {
        let p = random_set(
            &mut rng,
            if trial % 2 == 0 { 1.0 } else { 0.3 },
            trial % 3 == 0,
        );
        let radius = uniform(&mut rng, 0.0, 0.2);
        let set = ReachSet::Padded(p.clone());
        let checks = check_set(&lay, radius, &project(&set));
        let sampler = PaddedSampler::new(p.hull(), p.radius(), 4096);
        let (z, _) = sampler.sample(6000, trial, 0);
        let pos: Vec<[f64; 2]> = z
            .iter()
            .map(|z| {
                let x = p.scaling().to_physical(*z);
                [x[0], x[1]]
            })
            .collect();
        for (j, region) in lay.regions().iter().enumerate() {
            match checks.answers[j] {
                RegionAnswer::Inside => {
                    seen[0] += 1;
                    assert!(
                        pos.iter().all(|q| region.contains(*q, -radius)),
                        "trial {trial} region {j}"
                    );
                }
                RegionAnswer::Disjoint => {
                    seen[1] += 1;
                    assert!(
                        pos.iter().all(|q| !region.contains(*q, radius)),
                        "trial {trial} region {j}"
                    );
                }
                RegionAnswer::Undetermined => {
                    seen[2] += 1;
                    // Both facts are witnessed by the set, up to the sampling resolution.
                    let tol = 0.03;
                    assert!(
                        pos.iter().any(|q| !region.contains(*q, -radius - tol)),
                        "trial {trial} region {j}"
                    );
                    assert!(
                        pos.iter().any(|q| region.contains(*q, radius + tol)),
                        "trial {trial} region {j}"
                    );
                }
            }
        }
        if let Some(inside) = checks.in_workspace {
            let ws = lay.workspace();
            if inside {
                assert!(pos.iter().all(|q| ws.contains(*q, -radius)));
            } else {
                assert!(pos.iter().any(|q| !ws.contains(*q, -radius - 0.03)));
            }
        }
    }
    // The random sets exercise all three answers.
    assert!(seen.iter().all(|&n| n > 5), "{seen:?}");
}

fn rng_bool(rng: &mut rand_chacha::ChaCha8Rng) -> bool {
    uniform(rng, 0.0, 1.0) < 0.4
}

#[test]
fn answers_and_guards_are_monotone_under_inclusion() {
    let lay = layout();
    let mut rng = seeded_rng(22, 0);
    let guards = [
        Dnf::new(vec![(vec![], vec![1, 2])], 3).unwrap(),
        Dnf::new(vec![(vec![0], vec![1])], 3).unwrap(),
        Dnf::new(vec![(vec![0], vec![]), (vec![], vec![0, 1])], 3).unwrap(),
    ];
    for _ in 0..200 {
        let near = rng_bool(&mut rng);
        let big = random_set(&mut rng, 1.0, near);
        // A subset: the hull of a subset of the big hull's vertices (pulled to its centroid),
        // padded by a smaller ε.
        let v = big.hull().vertices();
        let c = v
            .iter()
            .fold([0.0; 3], |a, x| [a[0] + x[0], a[1] + x[1], a[2] + x[2]]);
        let c = [
            c[0] / v.len() as f64,
            c[1] / v.len() as f64,
            c[2] / v.len() as f64,
        ];
        let k = uniform(&mut rng, 0.0, 1.0);
        let sub: Vec<[f64; 3]> = v
            .iter()
            .step_by(2)
            .map(|x| {
                [
                    c[0] + k * (x[0] - c[0]),
                    c[1] + k * (x[1] - c[1]),
                    c[2] + k * (x[2] - c[2]),
                ]
            })
            .collect();
        let small = PaddedHull::new(
            Hull::of_points(&sub).unwrap(),
            big.epsilon() * uniform(&mut rng, 0.1, 1.0),
            big.scaling(),
        )
        .unwrap();
        let r = 0.1;
        let cb = check_set(&lay, r, &project(&ReachSet::Padded(big)));
        let cs = check_set(&lay, r, &project(&ReachSet::Padded(small)));
        for j in 0..3 {
            match cb.answers[j] {
                RegionAnswer::Inside => assert_eq!(cs.answers[j], RegionAnswer::Inside),
                RegionAnswer::Disjoint => assert_eq!(cs.answers[j], RegionAnswer::Disjoint),
                RegionAnswer::Undetermined => {}
            }
        }
        if cb.in_workspace == Some(true) {
            assert_eq!(cs.in_workspace, Some(true));
        }
        for g in &guards {
            if evaluate(g, &cb.answers).holds() {
                assert!(evaluate(g, &cs.answers).holds());
            }
        }
    }
}
