//! Step mode's Theorem 2 on the Sec. V legs (ξ3 from X0 into ℓ3, then ξ1 into ℓ1, avoiding ℓ4
//! and ℓ5; the guards of `scripts/reproduce_paper.paper_order_legs`) with the shipped paper
//! skills, δ per set with the local constant of each set beside the global one (the table of
//! `docs/lipschitz.md`, "Local constants", and the README).
//!
//! `cargo run --release --example lipschitz_sec5 -- [M] [eps] [grid] [refine] [skills dir]`
//! (defaults 600000, 0.03, 4, 2000, agents/skills/paper; `grid` pieces per coordinate of each
//! set's bounding box, `refine` evaluations splitting the worst pieces). Prints a Markdown
//! table.
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use skillweave_core::policy::feedback::SkillLaw;
use skillweave_core::policy::{load_skill, PositionBox};
use skillweave_core::proof::LocalGrid;
use skillweave_core::reach::probability::samples_needed;
use skillweave_core::reach::{
    run_with, BoxSet, Dnf, LipschitzOptions, LipschitzSource, Mode, ProbabilityReport, ReachParams,
    ReachSet, Start, System, Transition,
};
use skillweave_core::scenario::Scenario;

fn fmt_log(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.1}")
    } else {
        format!("{x}")
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let m: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(600_000);
    let eps: f64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(0.03);
    let n: usize = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(4);
    let refine: usize = args.get(4).and_then(|s| s.parse().ok()).unwrap_or(2_000);
    let dir = args.get(5).map(PathBuf::from).unwrap_or_else(|| {
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../agents/skills/paper")
    });
    let sc = Scenario::builtin("paper").expect("the paper scenario");
    let layout = sc.layout();
    let idx = |r: &str| layout.region_index(r).expect("region");
    let (l1, l3, l4, l5) = (idx("l1"), idx("l3"), idx("l4"), idx("l5"));
    let nr = layout.regions().len();
    let [x0, x1, y0, y1] = layout.workspace().bounds();
    let domain = PositionBox {
        xmin: x0,
        xmax: x1,
        ymin: y0,
        ymax: y1,
    };
    let robot = sc.robot();
    let init = sc.initial_set("sec5").expect("sec5 initial set");
    let mut start = Start::Set(ReachSet::Box(
        BoxSet::new(init.lower, init.upper).expect("X0"),
    ));
    let legs = [
        (
            "ξ3",
            "l3",
            vec![(vec![l3], vec![l1, l4, l5])],
            vec![(vec![], vec![l1, l4, l5])],
        ),
        (
            "ξ1",
            "l1",
            vec![(vec![l1], vec![l4, l5])],
            vec![(vec![], vec![l4, l5])],
        ),
    ];
    let options = LipschitzOptions {
        source: LipschitzSource::Local,
        grid: LocalGrid {
            cells: [n; 3],
            refine,
        },
    };
    println!(
        "M = {m}, ε = {eps}, grid {n}×{n}×{n} per set then {refine} refining evaluations, skills {}",
        dir.display()
    );
    println!();
    println!(
        "| leg | step t (samples R̄_(t−1)) | L global | L local | Lip(g − id) local | pieces | \
         straddling (max per piece) | log10 δ_t global | log10 δ_t local | Λ local | ln D local | \
         M for δ_t ≤ 10⁻³ (local) |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    let mut summary = Vec::new();
    for (k, (name, goal, reach, stay)) in legs.into_iter().enumerate() {
        let skill = load_skill(dir.join(format!("{goal}.safetensors")), None).expect("skill");
        let law = SkillLaw::new(name, Arc::new(skill), [robot.u1_max, robot.u2_max], &domain)
            .expect("law");
        let stay = Dnf::new(stay, nr).expect("stay guard");
        let reach = Dnf::new(reach, nr).expect("reach guard");
        let params = ReachParams {
            num_samples: m,
            epsilon: eps,
            horizon: 60,
            mode: Mode::Step,
            seed: k as u64,
            ..Default::default()
        };
        let t0 = Instant::now();
        let res = run_with(
            System {
                robot,
                law: &law,
                layout,
            },
            &start,
            Transition {
                stay: Some(&stay),
                reach: &reach,
            },
            &params,
            &options,
            &mut |_| true,
        )
        .expect("run");
        let wall = t0.elapsed().as_secs_f64();
        let ProbabilityReport::Theorem {
            per_step,
            combined,
            lipschitz,
            boundary_condition,
            local: Some(local),
            ..
        } = &res.probability
        else {
            panic!("step mode with a skill reports the theorem with local constants")
        };
        for ((b, g), l) in per_step
            .iter()
            .zip(&local.global_per_step)
            .zip(&local.per_step)
        {
            println!(
                "| {k} ({name}) | {} | {lipschitz:.2} | {:.3} | {:.3} | {} | {} | {} | {} | {:.2e} | {:.1} | {} |",
                b.step,
                l.lipschitz,
                l.delta_lipschitz,
                l.pieces,
                l.straddling,
                fmt_log(g.log10_delta),
                fmt_log(b.log10_delta),
                b.lambda,
                b.log_covering,
                samples_needed(b.log_covering, b.lambda, 1e-3)
                    .map_or("none".to_string(), |n| format!("{n:.2e}", n = n as f64)),
            );
        }
        summary.push(format!(
            "leg {k} ({name}): {:?}; {} sets; union bound local {:?} (Σδ {:?}), global {:?}; \
             boundary condition (local Lip(g − id) < 1 on every set) {boundary_condition}; \
             {wall:.1} s wall",
            res.verdict,
            per_step.len(),
            combined.union_bound,
            combined.sum_delta,
            local.global_combined.union_bound,
        ));
        match res.final_set {
            Some(set)
                if matches!(
                    res.verdict,
                    skillweave_core::reach::Verdict::Verified { .. }
                ) =>
            {
                start = Start::Set(set)
            }
            _ => break,
        }
    }
    println!();
    for s in summary {
        println!("- {s}");
    }
}
