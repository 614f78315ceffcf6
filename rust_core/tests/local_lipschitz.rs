//! Soundness of the local Lipschitz bounds of the closed-loop step
//! (`skillweave_core::proof::lipschitz`): for random networks (ReLU and tanh, clip and tanh
//! squash, with and without normalisation) and the shipped skills, over random boxes and padded
//! hulls, the local bound is at least every sampled difference ratio of the implementation
//! (`Skill::skill_action` + `dynamics::step_projected`) on random and close pairs in the set,
//! and at most the global closed-loop bound over the workspace; the finite-difference Jacobian
//! at random points lies in the interval secant matrix.

mod policy_common;

use std::path::PathBuf;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use skillweave_core::dynamics::{step_projected, RobotParams};
use skillweave_core::policy::{load_skill, skill_from_container, PositionBox, Skill};
use skillweave_core::proof::{LocalGrid, ProvableSkill};
use skillweave_core::reach::probability::closed_loop_lipschitz;
use skillweave_core::reach::{sample_set, BoxSet, Hull, PaddedHull, ReachSet, Scaling};

fn random_skill(act: &str, kind: &str, normalize: bool, seed: u64) -> Skill {
    let sizes = [6, 40, 40, 2];
    let layers = policy_common::layers(&sizes, seed, 2.0);
    let meta = policy_common::meta(&sizes, act, kind, normalize);
    skill_from_container(policy_common::container(&sizes, &layers, &meta), None).unwrap()
}

fn shipped(goal: &str) -> Skill {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../agents/skills/paper")
        .join(format!("{goal}.safetensors"));
    load_skill(&path, None).unwrap()
}

const WORKSPACE: PositionBox = PositionBox {
    xmin: 0.0,
    xmax: 5.0,
    ymin: 0.0,
    ymax: 5.0,
};

struct Case {
    skill: Skill,
    prov: ProvableSkill,
    robot: RobotParams,
    global: f64,
}

impl Case {
    fn new(skill: Skill, s: &Scaling) -> Case {
        let robot = RobotParams::default();
        let prov = ProvableSkill::new(&skill, &robot).unwrap();
        let law = skill
            .lipschitz_state_to_input(&WORKSPACE, [robot.u1_max, robot.u2_max])
            .unwrap()
            .total;
        let global = closed_loop_lipschitz(&robot, s, law);
        Case {
            skill,
            prov,
            robot,
            global,
        }
    }

    /// The implementation's noise-free next states.
    fn step(&self, xs: &[[f64; 3]]) -> Vec<[f64; 3]> {
        let flat: Vec<f64> = xs.iter().flatten().copied().collect();
        let u = self
            .skill
            .skill_action(&flat, [self.robot.u1_max, self.robot.u2_max])
            .unwrap();
        xs.iter()
            .enumerate()
            .map(|(k, x)| step_projected(*x, [u[2 * k], u[2 * k + 1]], [0.0; 3], &self.robot))
            .collect()
    }

    /// The largest `‖S(g(x) − g(y))‖ / ‖S(x − y)‖` and the same for `g − id` over the pairs.
    fn ratios(&self, pairs: &[([f64; 3], [f64; 3])], s: &Scaling) -> (f64, f64) {
        let a: Vec<_> = pairs.iter().map(|p| p.0).collect();
        let b: Vec<_> = pairs.iter().map(|p| p.1).collect();
        let (ga, gb) = (self.step(&a), self.step(&b));
        let d = s.diag();
        let norm = |v: [f64; 3]| (0..3).map(|i| (v[i] * d[i]).powi(2)).sum::<f64>().sqrt();
        let mut worst = (0.0f64, 0.0f64);
        for k in 0..pairs.len() {
            let dx = [0, 1, 2].map(|i| a[k][i] - b[k][i]);
            let dg = [0, 1, 2].map(|i| ga[k][i] - gb[k][i]);
            let den = norm(dx);
            if den == 0.0 {
                continue;
            }
            worst.0 = worst.0.max(norm(dg) / den);
            worst.1 = worst.1.max(norm([0, 1, 2].map(|i| dg[i] - dx[i])) / den);
        }
        worst
    }
}

fn in_box(rng: &mut ChaCha8Rng, lo: [f64; 3], hi: [f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|i| rng.random_range(lo[i]..=hi[i]))
}

/// Random pairs and close pairs (finite differences along random directions) in the box.
fn box_pairs(
    rng: &mut ChaCha8Rng,
    lo: [f64; 3],
    hi: [f64; 3],
    n: usize,
) -> Vec<([f64; 3], [f64; 3])> {
    (0..n)
        .map(|k| {
            let a = in_box(rng, lo, hi);
            let b = if k % 2 == 0 {
                in_box(rng, lo, hi)
            } else {
                let h = 1e-6;
                [0, 1, 2].map(|i| (a[i] + rng.random_range(-h..h)).clamp(lo[i], hi[i]))
            };
            (a, b)
        })
        .collect()
}

fn random_box(rng: &mut ChaCha8Rng) -> ([f64; 3], [f64; 3]) {
    let c = [
        rng.random_range(0.5..4.5),
        rng.random_range(0.5..4.5),
        rng.random_range(-3.5..3.5),
    ];
    let w = rng.random_range(0.01..0.3);
    let h = [
        w,
        w * rng.random_range(0.3..1.0),
        rng.random_range(0.01..0.3),
    ];
    (
        [0, 1, 2].map(|i| c[i] - h[i]),
        [0, 1, 2].map(|i| c[i] + h[i]),
    )
}

#[test]
fn local_bounds_dominate_sampled_ratios_and_stay_below_the_global_bound_on_random_nets() {
    let mut rng = ChaCha8Rng::seed_from_u64(15);
    let scalings = [
        Scaling::default(),
        Scaling {
            position: 1.0,
            heading: 0.3,
        },
    ];
    let mut tighter = 0;
    let mut cases = 0;
    for act in ["relu", "tanh"] {
        for kind in ["clip", "tanh_squash"] {
            for (seed, normalize) in [(1u64, false), (2, true)] {
                for s in &scalings {
                    let case = Case::new(random_skill(act, kind, normalize, seed), s);
                    for _ in 0..3 {
                        let (lo, hi) = random_box(&mut rng);
                        let set = ReachSet::Box(BoxSet::new(lo, hi).unwrap());
                        let local = case.prov.local_lipschitz_set(
                            &set,
                            LocalGrid {
                                cells: [2, 2, 2],
                                refine: 0,
                            },
                            s,
                        );
                        let (seen, seen_d) = case.ratios(&box_pairs(&mut rng, lo, hi, 2_000), s);
                        let what = format!("{act}/{kind}/{normalize} {s:?} box {lo:?}..{hi:?}");
                        assert!(seen <= local.lipschitz, "{what}: ratio {seen} > {local:?}");
                        assert!(
                            seen_d <= local.delta_lipschitz,
                            "{what}: {seen_d} > {local:?}"
                        );
                        assert!(
                            local.lipschitz <= case.global,
                            "{what}: {local:?} > {}",
                            case.global
                        );
                        tighter += (local.lipschitz < 0.5 * case.global) as usize;
                        cases += 1;
                    }
                }
            }
        }
    }
    // Not just sound: on most boxes at least twice as tight as the global bound.
    assert!(2 * tighter > cases, "{tighter} of {cases}");
}

#[test]
fn the_finite_difference_jacobian_lies_in_the_secant_matrix() {
    let mut rng = ChaCha8Rng::seed_from_u64(16);
    let s = Scaling {
        position: 1.0,
        heading: 0.5,
    };
    for (act, kind, normalize) in [("relu", "clip", true), ("tanh", "tanh_squash", false)] {
        let case = Case::new(random_skill(act, kind, normalize, 3), &s);
        for _ in 0..6 {
            let (lo, hi) = random_box(&mut rng);
            let (j, _) = case.prov.secant_matrix(lo, hi, &s);
            for _ in 0..20 {
                let x = in_box(&mut rng, lo, hi);
                let h = 1e-7;
                let d = s.diag();
                let mut jac = [0.0; 9];
                for c in 0..3 {
                    let mut p = x;
                    let mut m = x;
                    p[c] += h / d[c];
                    m[c] -= h / d[c];
                    let g = case.step(&[p, m]);
                    for r in 0..3 {
                        jac[r * 3 + c] = d[r] * (g[0][r] - g[1][r]) / (2.0 * h);
                    }
                }
                for (k, v) in jac.iter().enumerate() {
                    let e = j.v[k];
                    assert!(
                        e.lo - 1e-5 <= *v && *v <= e.hi + 1e-5,
                        "{act}/{kind}: entry {k} = {v} outside [{}, {}] at {x:?}",
                        e.lo,
                        e.hi
                    );
                }
            }
        }
    }
}

#[test]
fn shipped_skills_local_bounds_on_boxes_and_padded_hulls() {
    let mut rng = ChaCha8Rng::seed_from_u64(17);
    let s = Scaling::default();
    for goal in ["l1", "l2", "l3"] {
        let case = Case::new(shipped(goal), &s);
        // A tube-sized padded hull: the hull of a few points, padded by ε = 0.03.
        let c = [
            rng.random_range(1.0..4.0),
            rng.random_range(1.0..4.0),
            rng.random_range(-3.0..3.0),
        ];
        let pts: Vec<[f64; 3]> = (0..12)
            .map(|_| {
                [
                    c[0] + rng.random_range(-0.15..0.15),
                    c[1] + rng.random_range(-0.05..0.05),
                    c[2] + rng.random_range(-0.1..0.1),
                ]
            })
            .collect();
        let hull = Hull::of_points(&pts).unwrap();
        let set = ReachSet::Padded(PaddedHull::new(hull, 0.03, s).unwrap());
        let local = case
            .prov
            .local_lipschitz_set(&set, LocalGrid::default(), &s);
        let grid_only = case.prov.local_lipschitz_set(
            &set,
            LocalGrid {
                cells: [6, 6, 6],
                refine: 0,
            },
            &s,
        );
        let (xs, _) = sample_set(&set, 4_000, 5, 0);
        let mut pairs: Vec<_> = xs.chunks_exact(2).map(|p| (p[0], p[1])).collect();
        // Close pairs inside the set too.
        pairs.extend(xs.iter().take(1_000).filter_map(|x| {
            let y = [0, 1, 2].map(|i| x[i] + rng.random_range(-1e-6..1e-6));
            set.contains(y).then_some((*x, y))
        }));
        let (seen, seen_d) = case.ratios(&pairs, &s);
        assert!(
            seen <= local.lipschitz && seen_d <= local.delta_lipschitz,
            "{goal}: {seen} {local:?}"
        );
        assert!(
            local.lipschitz < case.global,
            "{goal}: {local:?} vs {}",
            case.global
        );
        // Pieces of the bounding box that cannot meet the thin set are skipped.
        assert!(grid_only.pieces < 216, "{goal}: {grid_only:?}");
        // Refining the worst pieces tightens the bound further than a finer fixed grid.
        assert!(
            seen <= grid_only.lipschitz && local.lipschitz <= grid_only.lipschitz,
            "{goal}: {local:?} vs {grid_only:?}"
        );
        // Boxes.
        for _ in 0..3 {
            let (lo, hi) = random_box(&mut rng);
            let set = ReachSet::Box(BoxSet::new(lo, hi).unwrap());
            let local = case.prov.local_lipschitz_set(
                &set,
                LocalGrid {
                    cells: [3, 3, 3],
                    refine: 40,
                },
                &s,
            );
            let (seen, _) = case.ratios(&box_pairs(&mut rng, lo, hi, 2_000), &s);
            assert!(
                seen <= local.lipschitz && local.lipschitz <= case.global,
                "{goal}: {seen} {local:?}"
            );
        }
    }
}
