//! Timing of the Section V task with the shipped skills (not a timed test: `#[ignore]`d; run
//! with `cargo test --release --test reach_perf -- --ignored --nocapture`). Prints the stages of
//! both transitions in `segment` and `step` mode.

use std::path::PathBuf;
use std::sync::Arc;

use skillweave_core::policy::feedback::SkillLaw;
use skillweave_core::policy::{load_skill, PositionBox};
use skillweave_core::reach::{
    run, BoxSet, Dnf, Mode, ReachParams, ReachSet, Start, System, Timings, Transition,
};
use skillweave_core::scenario::Scenario;

fn skill_law(sc: &Scenario, goal: &str) -> Option<SkillLaw> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../agents/skills/paper")
        .join(format!("{goal}.safetensors"));
    let skill = load_skill(&path, None).ok()?;
    let [x0, x1, y0, y1] = sc.layout().workspace().bounds();
    let r = sc.robot();
    SkillLaw::new(
        goal,
        Arc::new(skill),
        [r.u1_max, r.u2_max],
        &PositionBox::new(x0, x1, y0, y1).unwrap(),
    )
    .ok()
}

fn add(a: &mut Timings, b: &Timings) {
    a.sampling += b.sampling;
    a.network += b.network;
    a.dynamics += b.dynamics;
    a.hull += b.hull;
    a.checks += b.checks;
    a.total += b.total;
}

#[test]
#[ignore = "a benchmark: run explicitly"]
fn section_v_with_shipped_skills() {
    let sc = Scenario::builtin("paper").unwrap();
    let (Some(l3), Some(l1)) = (skill_law(&sc, "l3"), skill_law(&sc, "l1")) else {
        eprintln!("shipped skills not found: skipped");
        return;
    };
    let n = sc.regions().len();
    let i = |name: &str| sc.layout().region_index(name).unwrap();
    let (r1, r3, r4, r5) = (i("l1"), i("l3"), i("l4"), i("l5"));
    let stay0 = Dnf::new(vec![(vec![], vec![r1, r4, r5])], n).unwrap();
    let reach0 = Dnf::new(vec![(vec![r3], vec![r1, r4, r5])], n).unwrap();
    let stay1 = Dnf::new(vec![(vec![], vec![r4, r5])], n).unwrap();
    let reach1 = Dnf::new(vec![(vec![r1], vec![r4, r5])], n).unwrap();
    let init = sc.initial_set("sec5").unwrap();
    let m: usize = std::env::var("REACH_M")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(600_000);
    for mode in [Mode::Segment, Mode::Step] {
        let params = ReachParams {
            num_samples: m,
            epsilon: 0.03,
            horizon: 40,
            mode,
            seed: 0,
            ..Default::default()
        };
        let mut total = Timings::default();
        let mut start = Start::Set(ReachSet::Box(BoxSet::new(init.lower, init.upper).unwrap()));
        let mut steps = Vec::new();
        for (k, (law, stay, reach)) in [(&l3, &stay0, &reach0), (&l1, &stay1, &reach1)]
            .into_iter()
            .enumerate()
        {
            let system = System {
                robot: sc.robot(),
                law,
                layout: sc.layout(),
            };
            let res = run(
                system,
                &start,
                Transition {
                    stay: Some(stay),
                    reach,
                },
                &ReachParams {
                    seed: k as u64,
                    ..params
                },
                &mut |_| true,
            )
            .unwrap();
            add(&mut total, &res.timings);
            steps.push(res.steps.iter().filter(|s| s.step > 0).count());
            println!("{mode:?} leg {k}: {:?}", res.verdict);
            let Some(f) = res.final_set else { break };
            start = Start::Set(f);
        }
        println!("{mode:?} M={m} steps {steps:?}: {total:?}");
    }
}

#[test]
#[ignore = "a benchmark: run explicitly"]
fn network_on_600k_states() {
    let sc = Scenario::builtin("paper").unwrap();
    let Some(law) = skill_law(&sc, "l3") else {
        return;
    };
    let m = 600_000;
    let states: Vec<f64> = (0..m)
        .flat_map(|i| {
            let t = i as f64 / m as f64;
            [3.2 + 0.1 * t, 3.2 + 0.05 * (t * 7.0).sin(), 4.25 + 0.01 * t]
        })
        .collect();
    for _ in 0..3 {
        let t = std::time::Instant::now();
        let u = law.skill().skill_action(&states, [0.22, 0.15]).unwrap();
        println!(
            "skill_action on {m} states: {:.4} s ({} inputs)",
            t.elapsed().as_secs_f64(),
            u.len() / 2
        );
    }
}
