//! Step mode with local Lipschitz constants (`reach::run_with`, `LipschitzSource::Local`): δ_t
//! per set from the local constant of the set sampled, the global constant's δ_t beside it,
//! the default run unchanged, and a law without a local bound refused by name.

use std::path::PathBuf;
use std::sync::Arc;

use skillweave_core::policy::feedback::SkillLaw;
use skillweave_core::policy::{load_skill, PositionBox};
use skillweave_core::proof::LocalGrid;
use skillweave_core::reach::{
    run, run_with, BoxSet, Dnf, GoToPoint, LipschitzOptions, LipschitzSource, Mode,
    ProbabilityReport, ReachError, ReachParams, ReachResult, ReachSet, Start, System, Transition,
};
use skillweave_core::scenario::Scenario;

fn sec5_first_leg(
    law: &dyn skillweave_core::reach::FeedbackLaw,
    options: Option<LipschitzOptions>,
) -> Result<ReachResult, ReachError> {
    let sc = Scenario::builtin("paper").unwrap();
    let layout = sc.layout();
    let idx = |n: &str| layout.region_index(n).unwrap();
    let nr = layout.regions().len();
    let avoid = vec![idx("l1"), idx("l4"), idx("l5")];
    let stay = Dnf::new(vec![(vec![], avoid.clone())], nr).unwrap();
    let reach = Dnf::new(vec![(vec![idx("l3")], avoid)], nr).unwrap();
    let init = sc.initial_set("sec5").unwrap();
    let start = Start::Set(ReachSet::Box(BoxSet::new(init.lower, init.upper).unwrap()));
    let params = ReachParams {
        num_samples: 10_000,
        horizon: 3,
        mode: Mode::Step,
        ..Default::default()
    };
    let system = System {
        robot: sc.robot(),
        law,
        layout,
    };
    let tr = Transition {
        stay: Some(&stay),
        reach: &reach,
    };
    match options {
        Some(o) => run_with(system, &start, tr, &params, &o, &mut |_| true),
        None => run(system, &start, tr, &params, &mut |_| true),
    }
}

fn xi3() -> SkillLaw {
    let sc = Scenario::builtin("paper").unwrap();
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../agents/skills/paper/l3.safetensors");
    let skill = Arc::new(load_skill(&path, None).unwrap());
    let [x0, x1, y0, y1] = sc.layout().workspace().bounds();
    let r = sc.robot();
    SkillLaw::new(
        "xi3",
        skill,
        [r.u1_max, r.u2_max],
        &PositionBox::new(x0, x1, y0, y1).unwrap(),
    )
    .unwrap()
}

const SMALL: LipschitzOptions = LipschitzOptions {
    source: LipschitzSource::Local,
    grid: LocalGrid {
        cells: [2, 2, 2],
        refine: 60,
    },
};

#[test]
fn local_constants_give_delta_per_set_beside_the_global_ones() {
    let law = xi3();
    let local = sec5_first_leg(&law, Some(SMALL)).unwrap();
    let global = sec5_first_leg(&law, None).unwrap();
    let ProbabilityReport::Theorem {
        per_step,
        combined,
        lipschitz,
        local: Some(lc),
        ..
    } = &local.probability
    else {
        panic!("{:?}", local.probability)
    };
    let ProbabilityReport::Theorem {
        per_step: g_steps,
        combined: g_combined,
        local: None,
        ..
    } = &global.probability
    else {
        panic!("{:?}", global.probability)
    };
    // The same sets (same seeds): the global side of the local run is the global run's report.
    assert_eq!(&lc.global_per_step, g_steps);
    assert_eq!(&lc.global_combined, g_combined);
    assert_eq!(per_step.len(), lc.per_step.len());
    for (b, l) in per_step.iter().zip(&lc.per_step) {
        assert_eq!(b.step, l.step);
        assert!(
            l.lipschitz > 0.5 && l.lipschitz < 0.25 * lipschitz,
            "{l:?} vs {lipschitz}"
        );
        // ρ = ε / (2 L) with the local L: a larger ball, a smaller δ.
        assert!((b.rho - 0.03 / (2.0 * l.lipschitz)).abs() < 1e-12);
    }
    for (b, g) in per_step.iter().zip(g_steps) {
        assert!(b.log10_delta < g.log10_delta, "{b:?} vs {g:?}");
    }
    // The first set (X0) gives a non-vacuous δ at this small M with the local constant only.
    assert!(!per_step[0].vacuous() && g_steps[0].vacuous());
    assert!(combined.sum_delta.is_none() || combined.sum_delta >= Some(per_step[0].delta.unwrap()));
    // Serialised: the default run has no `local` key (certificates unchanged); the local run
    // has it.
    let gj = serde_json::to_value(&global.probability).unwrap();
    let lj = serde_json::to_value(&local.probability).unwrap();
    assert!(gj.get("local").is_none());
    assert_eq!(
        lj["local"]["per_step"].as_array().unwrap().len(),
        per_step.len()
    );
}

#[test]
fn a_law_without_local_bounds_and_an_empty_grid_are_refused_by_name() {
    let law = GoToPoint::new([1.0, 1.0], 7.5);
    let err = sec5_first_leg(&law, Some(SMALL)).unwrap_err();
    assert!(err.to_string().contains("lipschitz.source"), "{err}");
    let bad = LipschitzOptions {
        grid: LocalGrid {
            cells: [2, 0, 2],
            refine: 0,
        },
        ..SMALL
    };
    let err = sec5_first_leg(&xi3(), Some(bad)).unwrap_err();
    assert!(err.to_string().contains("lipschitz.grid.cells"), "{err}");
    assert_eq!(
        LipschitzSource::parse("local"),
        Some(LipschitzSource::Local)
    );
    assert_eq!(
        LipschitzSource::parse("global"),
        Some(LipschitzSource::Global)
    );
    assert_eq!(LipschitzSource::parse("Local"), None);
    // The global source accepts the hand-written law as before.
    let ok = sec5_first_leg(
        &law,
        Some(LipschitzOptions {
            source: LipschitzSource::Global,
            ..SMALL
        }),
    );
    assert!(ok.is_ok());
}
