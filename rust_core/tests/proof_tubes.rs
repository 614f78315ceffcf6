//! Proven tubes on the paper's Sec. V task (arXiv 2311.10863) with the shipped skills: the first
//! leg (ξ3 into ℓ3) is proven on pieces, and every tracked trajectory — its own start and noise
//! substituted into its own piece's affine form, only error terms free — lies in its piece at
//! every step; an exhausted piece budget is a diagnosis naming the leg and the step.

use std::path::PathBuf;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use skillweave_core::dynamics::step_projected;
use skillweave_core::policy::{load_skill, Skill};
use skillweave_core::proof::{prove_strategy, NamedLeg, ProofOptions, ProofVerdict};
use skillweave_core::reach::BoxSet;
use skillweave_core::scenario::Scenario;

fn shipped(goal: &str) -> Skill {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../agents/skills/paper")
        .join(format!("{goal}.safetensors"));
    load_skill(&path, None).unwrap()
}

fn names(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| s.to_string()).collect()
}

/// The Sec. V legs (`scripts/reproduce_paper.paper_order_legs`): ξ3 into ℓ3, then ξ1 into ℓ1.
fn sec5_legs() -> Vec<NamedLeg> {
    vec![
        NamedLeg {
            skill: 0,
            reach: vec![(names(&["l3"]), names(&["l1", "l4", "l5"]))],
            stay: vec![(vec![], names(&["l1", "l4", "l5"]))],
            max_steps: 20,
        },
        NamedLeg {
            skill: 1,
            reach: vec![(names(&["l1"]), names(&["l4", "l5"]))],
            stay: vec![(vec![], names(&["l4", "l5"]))],
            max_steps: 40,
        },
    ]
}

fn x0(sc: &Scenario) -> BoxSet {
    let s = sc.initial_set("sec5").unwrap();
    BoxSet::new(s.lower, s.upper).unwrap()
}

#[test]
fn the_first_sec5_leg_is_proven_and_every_tracked_trajectory_lies_in_its_own_piece() {
    let sc = Scenario::builtin("paper").unwrap();
    let (xi3, xi1) = (shipped("l3"), shipped("l1"));
    let v = sc.robot().noise_bound;
    let opts = ProofOptions {
        noise: v,
        record: true,
        ..ProofOptions::default()
    };
    let legs = &sec5_legs()[..1];
    let rep = prove_strategy(&sc, &[&xi3, &xi1], &x0(&sc), legs, &opts).unwrap();
    assert_eq!(rep.verdict, ProofVerdict::Proven, "{:?}", rep.verdict);
    let h = rep.legs[0].horizon.unwrap();
    assert!((3..=12).contains(&h), "H = {h}");
    let tube = &rep.tubes[0];
    assert_eq!(tube.len(), h + 1);
    // Tracked trajectories: i.i.d. uniform, fixed-corner and switching-corner noise.
    let robot = *sc.robot();
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let init = sc.initial_set("sec5").unwrap();
    let mut checked = 0;
    for k in 0..300 {
        let mut x = init.sample_one(&mut rng);
        let start = x;
        let corner: [f64; 3] = [0, 1, 2].map(|_| if rng.random_bool(0.5) { v } else { -v });
        let mut noise = vec![];
        for (t, pieces) in tube.iter().enumerate().skip(1) {
            let nu = match k % 3 {
                0 => [0, 1, 2].map(|_| rng.random_range(-v..=v)),
                1 => corner,
                _ => [0, 1, 2].map(|_| if rng.random_bool(0.5) { v } else { -v }),
            };
            noise.push(nu);
            let u = xi3.skill_action(&x, [robot.u1_max, robot.u2_max]).unwrap();
            x = step_projected(x, [u[0], u[1]], nu, &robot);
            let owners: Vec<_> = pieces.iter().filter(|p| p.owns(start)).collect();
            assert!(
                !owners.is_empty(),
                "trajectory {k}: no piece owns its start at step {t}"
            );
            for p in owners {
                let (q, free) = p.substitute(start, &noise, v);
                for i in 0..3 {
                    assert!(
                        (x[i] - q[i]).abs() <= free[i] + 1e-12,
                        "trajectory {k} step {t} coordinate {i}: {} off, {} free",
                        (x[i] - q[i]).abs(),
                        free[i]
                    );
                }
                checked += 1;
            }
        }
    }
    assert!(checked >= 300 * h);
}

#[test]
fn an_exhausted_budget_names_the_leg_and_step() {
    let sc = Scenario::builtin("paper").unwrap();
    let (xi3, xi1) = (shipped("l3"), shipped("l1"));
    let opts = ProofOptions {
        noise: sc.robot().noise_bound,
        grid: [1, 1, 1],
        max_pieces: 1,
        ..ProofOptions::default()
    };
    let rep = prove_strategy(&sc, &[&xi3, &xi1], &x0(&sc), &sec5_legs(), &opts).unwrap();
    match &rep.verdict {
        ProofVerdict::Failed { leg, step, reason } => {
            assert!(
                reason.contains("budget") || reason.contains("reach guard"),
                "{reason}"
            );
            assert!(reason.contains(&format!("step {step}")), "{reason}");
            assert!(*step >= 1 && *leg <= 1);
        }
        other => panic!("a budget of one piece proved the task: {other:?}"),
    }
}

/// The paper's skills do not prove the task: ξ1's leg fails within its first steps whatever the
/// budget (the probes of issue 15 saw step 8; `docs/proven.md` has the measurements), and the
/// diagnosis names leg 1.
#[test]
fn the_sec5_chain_with_the_shipped_skills_fails_in_the_second_leg() {
    let sc = Scenario::builtin("paper").unwrap();
    let (xi3, xi1) = (shipped("l3"), shipped("l1"));
    let opts = ProofOptions {
        noise: sc.robot().noise_bound,
        max_pieces: 200,
        ..ProofOptions::default()
    };
    let rep = prove_strategy(&sc, &[&xi3, &xi1], &x0(&sc), &sec5_legs(), &opts).unwrap();
    assert!(rep.legs[0].horizon.is_some());
    match &rep.verdict {
        ProofVerdict::Failed { leg, step, .. } => assert!(
            *leg == 1 && (5..=12).contains(step),
            "leg {leg} step {step}"
        ),
        other => panic!("{other:?}"),
    }
    for l in &rep.legs {
        for s in &l.steps {
            assert!(s.pieces >= 1 && (0..3).all(|i| s.upper[i] > s.lower[i]));
        }
    }
}
