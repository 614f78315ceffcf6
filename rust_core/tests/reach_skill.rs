//! A trained skill drives `reach::run` through the `FeedbackLaw` trait, and a skill that does not
//! fit the robot or workspace is rejected with a typed error naming the field, before anything
//! is computed.

use std::path::PathBuf;
use std::sync::Arc;

use skillweave_core::policy::feedback::SkillLaw;
use skillweave_core::policy::{load_skill, PositionBox, Skill};
use skillweave_core::reach::{
    run, BoxSet, Dnf, Mode, ReachError, ReachParams, ReachSet, Start, System, Transition, Verdict,
};
use skillweave_core::scenario::Scenario;

fn shipped(goal: &str) -> Option<Arc<Skill>> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../agents/skills/paper")
        .join(format!("{goal}.safetensors"));
    load_skill(&path, None).ok().map(Arc::new)
}

fn workspace_box(sc: &Scenario) -> PositionBox {
    let [x0, x1, y0, y1] = sc.layout().workspace().bounds();
    PositionBox::new(x0, x1, y0, y1).unwrap()
}

/// Runs one transition from the `sec5` initial set with `law`; counts the progress calls (0:
/// nothing computed).
fn run_from_sec5(
    sc: &Scenario,
    law: &SkillLaw,
    stay: Option<&Dnf>,
    reach: &Dnf,
    params: ReachParams,
) -> (Result<Verdict, ReachError>, usize) {
    let init = sc.initial_set("sec5").unwrap();
    let start = Start::Set(ReachSet::Box(BoxSet::new(init.lower, init.upper).unwrap()));
    let mut calls = 0;
    let res = run(
        System {
            robot: sc.robot(),
            law,
            layout: sc.layout(),
        },
        &start,
        Transition {
            stay: stay.map(|g| g as &dyn skillweave_core::reach::Guard),
            reach,
        },
        &params,
        &mut |_| {
            calls += 1;
            true
        },
    );
    (res.map(|r| r.verdict), calls)
}

/// Runs the first Sec. V transition with `law`.
fn first_leg(sc: &Scenario, law: &SkillLaw, m: usize) -> (Result<Verdict, ReachError>, usize) {
    let n = sc.regions().len();
    let i = |name: &str| sc.layout().region_index(name).unwrap();
    let stay = Dnf::new(vec![(vec![], vec![i("l1"), i("l4"), i("l5")])], n).unwrap();
    let reach = Dnf::new(vec![(vec![i("l3")], vec![i("l1"), i("l4"), i("l5")])], n).unwrap();
    let params = ReachParams {
        num_samples: m,
        horizon: 12,
        mode: Mode::Segment,
        ..Default::default()
    };
    run_from_sec5(sc, law, Some(&stay), &reach, params)
}

#[test]
fn a_shipped_skill_verifies_the_first_section_v_transition() {
    let sc = Scenario::builtin("paper").unwrap();
    let Some(skill) = shipped("l3") else {
        eprintln!("shipped skills not in this checkout: skipped");
        return;
    };
    let r = sc.robot();
    let law = SkillLaw::new("l3", skill, [r.u1_max, r.u2_max], &workspace_box(&sc)).unwrap();
    let (verdict, calls) = first_leg(&sc, &law, 20_000);
    // The skill drives straight into l3 (7 steps in the scenario's design notes).
    match verdict.unwrap() {
        Verdict::Verified { horizon } => assert!((5..=10).contains(&horizon), "H = {horizon}"),
        other => panic!("not verified: {other:?}"),
    }
    assert!(calls >= 5);
}

fn expect_mismatch(sc: &Scenario, law: &SkillLaw, field_part: &str, value_part: &str) {
    let (res, calls) = first_leg(sc, law, 1000);
    match res {
        Err(ReachError::LawMismatch { field, value, .. }) => {
            assert!(field.contains(field_part), "field {field:?}");
            assert!(value.contains(value_part), "value {value:?}");
        }
        other => panic!("expected a mismatch on {field_part}, got {other:?}"),
    }
    assert_eq!(calls, 0, "computed before the check");
    let msg = res_message(sc, law);
    assert!(msg.contains(value_part), "{msg}");
}

fn res_message(sc: &Scenario, law: &SkillLaw) -> String {
    first_leg(sc, law, 1000).0.unwrap_err().to_string()
}

#[test]
fn a_skill_that_does_not_fit_the_robot_or_workspace_is_a_typed_error() {
    let sc = Scenario::builtin("paper").unwrap();
    let Some(skill) = shipped("l3") else {
        eprintln!("shipped skills not in this checkout: skipped");
        return;
    };
    let ws = workspace_box(&sc);
    // Input scaling of another robot.
    let law = SkillLaw::new("l3", skill.clone(), [0.3, 0.15], &ws).unwrap();
    expect_mismatch(&sc, &law, "u1_max", "0.3");
    // A Lipschitz bound over a larger domain still holds in the workspace (the composer checks
    // sets against the workspace shrunk by the robot radius): accepted.
    let big = PositionBox::new(-1.0, 6.0, -1.0, 6.0).unwrap();
    let law = SkillLaw::new("l3", skill.clone(), [0.22, 0.15], &big).unwrap();
    assert!(first_leg(&sc, &law, 1000).0.is_ok());
    // Lipschitz bound taken over a domain that misses part of the workspace.
    let small = PositionBox::new(0.0, 2.0, 0.0, 5.0).unwrap();
    let law = SkillLaw::new("l3", skill.clone(), [0.22, 0.15], &small).unwrap();
    expect_mismatch(&sc, &law, "Lipschitz domain", "2.0");
    // A workspace that does not contain the skill's observation goal point (2.6, 1.8), and a
    // layout without its goal region.
    let narrow = small_scenario(2.8, "l3");
    let law = SkillLaw::new("l3", skill.clone(), [0.22, 0.15], &workspace_box(&narrow)).unwrap();
    expect_mismatch(&narrow, &law, "observation.params", "2.6");
    let renamed = small_scenario(0.0, "l7");
    let law = SkillLaw::new("l3", skill, [0.22, 0.15], &workspace_box(&renamed)).unwrap();
    let (res, calls) = first_leg_renamed(&renamed, &law);
    match res {
        Err(ReachError::LawMismatch { field, value, .. }) => {
            assert_eq!(field, "goal");
            assert_eq!(value, "\"l3\"");
        }
        other => panic!("expected a goal mismatch, got {other:?}"),
    }
    assert_eq!(calls, 0);
}

/// A scenario with the paper's robot and Sec. V start, workspace `[xmin, 5] × [0, 5]`, and the
/// target of the first leg named `target`.
fn small_scenario(xmin: f64, target: &str) -> Scenario {
    let text = format!(
        r#"
name = "small"
description = "test"
[workspace]
xmin = {xmin}
xmax = 5.0
ymin = 0.0
ymax = 5.0
outside_is_collision = true
[robot]
u1_max = 0.22
u2_max = 0.15
tau = 1.0
noise_bound = 0.002
radius = 0.1
[[regions]]
name = "l1"
kind = "target"
rect = [3.0, 3.5, 4.0, 4.5]
[[regions]]
name = "{target}"
kind = "target"
rect = [3.0, 3.6, 1.4, 2.2]
[[regions]]
name = "l4"
kind = "obstacle"
rect = [4.0, 4.5, 0.5, 1.0]
[[regions]]
name = "l5"
kind = "obstacle"
rect = [4.0, 4.5, 2.4, 2.9]
[initial_sets.sec5]
lower = [3.2, 3.2, 4.24]
upper = [3.3, 3.3, 4.26]
"#
    );
    Scenario::from_toml(&text, "small").unwrap()
}

/// As [`first_leg`] over a layout whose target is `l7`.
fn first_leg_renamed(sc: &Scenario, law: &SkillLaw) -> (Result<Verdict, ReachError>, usize) {
    let n = sc.regions().len();
    let i = |name: &str| sc.layout().region_index(name).unwrap();
    let reach = Dnf::new(vec![(vec![i("l7")], vec![])], n).unwrap();
    let params = ReachParams {
        num_samples: 1000,
        horizon: 3,
        ..Default::default()
    };
    run_from_sec5(sc, law, None, &reach, params)
}

#[test]
fn the_engine_refuses_an_f32_network_in_step_mode_before_computing() {
    let sc = Scenario::builtin("paper").unwrap();
    let Some(skill) = shipped("l3") else {
        eprintln!("shipped skills not in this checkout: skipped");
        return;
    };
    let r = sc.robot();
    let law = SkillLaw::new("l3", skill, [r.u1_max, r.u2_max], &workspace_box(&sc))
        .unwrap()
        .with_precision(skillweave_core::policy::NetworkPrecision::F32);
    let n = sc.regions().len();
    let reach = Dnf::new(
        vec![(vec![sc.layout().region_index("l3").unwrap()], vec![])],
        n,
    )
    .unwrap();
    let params = |mode| ReachParams {
        num_samples: 500,
        horizon: 3,
        mode,
        ..Default::default()
    };
    let (res, calls) = run_from_sec5(&sc, &law, None, &reach, params(Mode::Step));
    match res {
        Err(ReachError::InvalidParam { field, .. }) => assert_eq!(field, "precision"),
        other => panic!("expected the precision refusal, got {other:?}"),
    }
    assert_eq!(calls, 0, "computed before the check");
    // Segment mode takes the f32 network.
    let (res, _) = run_from_sec5(&sc, &law, None, &reach, params(Mode::Segment));
    assert!(res.is_ok(), "{res:?}");
}

/// The law's in-place path (`FeedbackLaw::inputs`) gives the bits of `Skill::skill_action_in`
/// in both precisions, below and above its parallel threshold, and NaN inputs for a non-finite
/// state (which the engine reports).
#[test]
fn the_law_gives_the_skills_inputs_bit_for_bit_and_nan_for_a_bad_state() {
    use skillweave_core::policy::feedback::PARALLEL_ABOVE;
    use skillweave_core::policy::NetworkPrecision;
    use skillweave_core::reach::FeedbackLaw;
    let sc = Scenario::builtin("paper").unwrap();
    let Some(skill) = shipped("l3") else {
        panic!("the shipped skill l3 is part of the repository");
    };
    let r = sc.robot();
    let u_max = [r.u1_max, r.u2_max];
    for precision in [NetworkPrecision::F64, NetworkPrecision::F32] {
        let law = SkillLaw::new("l3", skill.clone(), u_max, &workspace_box(&sc))
            .unwrap()
            .with_precision(precision);
        for m in [5usize, PARALLEL_ABOVE + 37] {
            let states: Vec<[f64; 3]> = (0..m)
                .map(|i| {
                    let t = i as f64;
                    [
                        0.3 + (t * 0.37) % 2.5,
                        0.2 + (t * 0.61) % 2.5,
                        (t * 0.13) % 6.0 - 3.0,
                    ]
                })
                .collect();
            let mut u = vec![[0.0; 2]; m];
            law.inputs(&states, &mut u);
            let want = skill
                .skill_action_in(states.as_flattened(), u_max, precision)
                .unwrap();
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(u.as_flattened()), bits(&want), "{precision}, M = {m}");
            let mut bad = states.clone();
            bad[m / 2][2] = f64::NAN;
            law.inputs(&bad, &mut u);
            assert!(
                u.iter().any(|v| v[0].is_nan() && v[1].is_nan()),
                "{precision}"
            );
        }
    }
}
