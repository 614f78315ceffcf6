//! End-to-end behaviour of `reach::run`: over-approximation of independent rollouts of the true
//! system in every mode, the transition semantics (horizon, stay failures, no self-loop, initial
//! check, horizon bound), closed forms, reproducibility and typed errors.

use skillweave_core::dynamics::noise::{seeded_rng, uniform, NoiseSource};
use skillweave_core::dynamics::{project_input, step, RobotParams, State};
use skillweave_core::reach::{
    run, BoxSet, ConstantInput, Dnf, FailedCheck, FeedbackLaw, GoToPoint, Mode, ProbabilityReport,
    ReachError, ReachParams, ReachSet, Start, System, Transition, Verdict,
};
use skillweave_core::scenario::Scenario;

fn paper() -> Scenario {
    Scenario::builtin("paper").unwrap()
}

fn idx(sc: &Scenario, n: &str) -> usize {
    sc.layout().region_index(n).unwrap()
}

fn sec5_box(sc: &Scenario) -> BoxSet {
    let s = sc.initial_set("sec5").unwrap();
    BoxSet::new(s.lower, s.upper).unwrap()
}

/// Stay: avoid l1, l4, l5; reach: l3 and none of them.
fn leg0(sc: &Scenario) -> (Dnf, Dnf) {
    let n = sc.regions().len();
    let (l1, l3, l4, l5) = (idx(sc, "l1"), idx(sc, "l3"), idx(sc, "l4"), idx(sc, "l5"));
    (
        Dnf::new(vec![(vec![], vec![l1, l4, l5])], n).unwrap(),
        Dnf::new(vec![(vec![l3], vec![l1, l4, l5])], n).unwrap(),
    )
}

fn params(mode: Mode, m: usize, horizon: usize) -> ReachParams {
    ReachParams {
        num_samples: m,
        epsilon: 0.03,
        horizon,
        mode,
        seed: 7,
        ..Default::default()
    }
}

/// Independent rollouts of the true (noisy) closed loop from uniform starts in the box.
fn rollouts(
    b: &BoxSet,
    law: &dyn FeedbackLaw,
    robot: &RobotParams,
    n: usize,
    steps: usize,
) -> Vec<Vec<State>> {
    let mut rng = seeded_rng(999, 0);
    let mut noise = NoiseSource::new(1234, 0, robot.noise_bound);
    (0..n)
        .map(|_| {
            let (lo, hi) = (b.lower(), b.upper());
            let mut x = [
                uniform(&mut rng, lo[0], hi[0]),
                uniform(&mut rng, lo[1], hi[1]),
                uniform(&mut rng, lo[2], hi[2]),
            ];
            let mut traj = vec![x];
            for _ in 0..steps {
                let mut u = [[0.0; 2]];
                law.inputs(&[x], &mut u);
                x = step(x, project_input(u[0], robot), noise.sample(), robot.tau);
                traj.push(x);
            }
            traj
        })
        .collect()
}

#[test]
fn padded_sets_contain_independent_rollouts_in_every_mode() {
    let sc = paper();
    let (stay, reach) = leg0(&sc);
    let law = GoToPoint::new(sc.region("l3").unwrap().centroid(), 7.5);
    let sys = System {
        robot: sc.robot(),
        law: &law,
        layout: sc.layout(),
    };
    let b = sec5_box(&sc);
    let truth = rollouts(&b, &law, sc.robot(), 2000, 7);
    for mode in [Mode::Segment, Mode::Step, Mode::Trajectory] {
        let res = run(
            sys,
            &Start::Set(ReachSet::Box(b)),
            Transition {
                stay: Some(&stay),
                reach: &reach,
            },
            &params(mode, 20_000, 7),
            &mut |_| true,
        )
        .unwrap();
        // Step mode pads every step anew (ε and the noise box accumulate): its sets are larger
        // and do not fit in l3 shrunk by the radius by step 7.
        let want = if mode == Mode::Step {
            Verdict::NotReached { horizon_bound: 7 }
        } else {
            Verdict::Verified { horizon: 7 }
        };
        assert_eq!(res.verdict, want, "{mode:?}");
        assert_eq!(res.steps.len(), 7);
        for rec in &res.steps {
            for traj in &truth {
                assert!(
                    rec.set.contains(traj[rec.step]),
                    "{mode:?}: rollout outside R̄_{}",
                    rec.step
                );
            }
        }
        assert_eq!(res.particles.is_some(), mode == Mode::Trajectory);
        match (&res.probability, mode) {
            (ProbabilityReport::Theorem { per_step, .. }, Mode::Step) => {
                assert_eq!(per_step.len(), 7)
            }
            (ProbabilityReport::PaperConvention(p), Mode::Segment | Mode::Trajectory) => {
                assert_eq!(p.sets, 7);
                assert!((p.value - 0.9996f64.powi(7)).abs() < 1e-15);
            }
            (p, m) => panic!("{m:?} gave {p:?}"),
        }
    }
}

#[test]
fn constant_input_image_is_covered_tightly() {
    // Noise-free robot, u = (0.2, 0): x' = x + 0.2 (cos θ, sin θ), θ' = θ.
    let sc = paper();
    let robot = RobotParams {
        noise_bound: 0.0,
        ..*sc.robot()
    };
    let law = ConstantInput { input: [0.2, 0.0] };
    let sys = System {
        robot: &robot,
        law: &law,
        layout: sc.layout(),
    };
    let b = sec5_box(&sc);
    let always = Dnf::always();
    let never = Dnf::default();
    let res = run(
        sys,
        &Start::Set(ReachSet::Box(b)),
        Transition {
            stay: Some(&always),
            reach: &never,
        },
        &params(Mode::Segment, 20_000, 1),
        &mut |_| true,
    )
    .unwrap();
    assert_eq!(res.verdict, Verdict::NotReached { horizon_bound: 1 });
    let set = &res.steps[0].set;
    let (lo, hi) = (b.lower(), b.upper());
    for i in 0..=10 {
        for j in 0..=10 {
            for k in 0..=10 {
                let x = [
                    lo[0] + (hi[0] - lo[0]) * i as f64 / 10.0,
                    lo[1] + (hi[1] - lo[1]) * j as f64 / 10.0,
                    lo[2] + (hi[2] - lo[2]) * k as f64 / 10.0,
                ];
                let y = step(x, [0.2, 0.0], [0.0; 3], 1.0);
                assert!(set.contains(y));
            }
        }
    }
    // Every hull vertex is an exact image of a point of the box.
    let ReachSet::Padded(p) = set else { panic!() };
    for v in p.physical_vertices() {
        let back = [v[0] - 0.2 * v[2].cos(), v[1] - 0.2 * v[2].sin(), v[2]];
        assert!(
            b.contains(back)
                || (0..3).all(|i| back[i] >= lo[i] - 1e-12 && back[i] <= hi[i] + 1e-12)
        );
    }
}

#[test]
fn transition_semantics() {
    let sc = paper();
    let n = sc.regions().len();
    let (stay, reach) = leg0(&sc);
    let law = GoToPoint::new(sc.region("l3").unwrap().centroid(), 7.5);
    let sys = System {
        robot: sc.robot(),
        law: &law,
        layout: sc.layout(),
    };
    let start = Start::Set(ReachSet::Box(sec5_box(&sc)));
    let p = params(Mode::Segment, 5000, 3);
    // Horizon bound too short.
    let r = run(
        sys,
        &start,
        Transition {
            stay: Some(&stay),
            reach: &reach,
        },
        &p,
        &mut |_| true,
    )
    .unwrap();
    assert_eq!(r.verdict, Verdict::NotReached { horizon_bound: 3 });
    // No self-loop: only H = 1 counts.
    let r = run(
        sys,
        &start,
        Transition {
            stay: None,
            reach: &reach,
        },
        &p,
        &mut |_| true,
    )
    .unwrap();
    assert!(
        matches!(
            r.verdict,
            Verdict::Failed {
                step: 1,
                check: FailedCheck::NoSelfLoop,
                ..
            }
        ),
        "{:?}",
        r.verdict
    );
    let free = Dnf::new(vec![(vec![], vec![idx(&sc, "l4"), idx(&sc, "l5")])], n).unwrap();
    let r = run(
        sys,
        &start,
        Transition {
            stay: None,
            reach: &free,
        },
        &p,
        &mut |_| true,
    )
    .unwrap();
    assert_eq!(r.verdict, Verdict::Verified { horizon: 1 });
    // Initial check: a stay guard the input set violates (it must be in l3).
    let in_l3 = Dnf::new(vec![(vec![idx(&sc, "l3")], vec![])], n).unwrap();
    let pi = ReachParams {
        check_initial: true,
        ..p
    };
    let r = run(
        sys,
        &start,
        Transition {
            stay: Some(&in_l3),
            reach: &reach,
        },
        &pi,
        &mut |_| true,
    )
    .unwrap();
    match &r.verdict {
        Verdict::Failed {
            step: 0,
            check: FailedCheck::Initial,
            ..
        } => {}
        v => panic!("{v:?}"),
    }
    assert_eq!(r.steps.len(), 1);
    // Driving straight out of the workspace: a stay failure naming the workspace.
    let out = ConstantInput { input: [0.22, 0.0] };
    let sys_out = System { law: &out, ..sys };
    let edge = Start::Set(ReachSet::Box(
        BoxSet::new([4.5, 2.0, 0.0], [4.55, 2.05, 0.01]).unwrap(),
    ));
    let always = Dnf::always();
    let r = run(
        sys_out,
        &edge,
        Transition {
            stay: Some(&always),
            reach: &in_l3,
        },
        &params(Mode::Segment, 2000, 10),
        &mut |_| true,
    )
    .unwrap();
    match &r.verdict {
        // 4.55 + 0.22 t + 0.03 > 5 − 0.1 from t = 2 on (centre line); the set leaves at step 2.
        Verdict::Failed {
            step: 2,
            check: FailedCheck::Stay,
            leaves_workspace: true,
            ..
        } => {}
        v => panic!("{v:?}"),
    }
    // Cancellation from the progress callback.
    let mut calls = 0;
    let e = run(
        sys,
        &start,
        Transition {
            stay: Some(&stay),
            reach: &reach,
        },
        &p,
        &mut |pr| {
            calls += 1;
            pr.step < 2
        },
    );
    assert_eq!(e.unwrap_err(), ReachError::Cancelled { step: 2 });
    assert_eq!(calls, 2);
}

#[test]
fn chaining_and_reproducibility() {
    let sc = paper();
    let (stay, reach) = leg0(&sc);
    let law = GoToPoint::new(sc.region("l3").unwrap().centroid(), 7.5);
    let sys = System {
        robot: sc.robot(),
        law: &law,
        layout: sc.layout(),
    };
    let start = Start::Set(ReachSet::Box(sec5_box(&sc)));
    let tr = Transition {
        stay: Some(&stay),
        reach: &reach,
    };
    let one = |threads: usize, mode: Mode| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            run(
                sys,
                &start,
                tr,
                &params(mode, 3 * 8192 + 11, 7),
                &mut |_| true,
            )
            .unwrap()
        })
    };
    for mode in [Mode::Segment, Mode::Step] {
        let (a, b) = (one(1, mode), one(2, mode));
        for (x, y) in a.steps.iter().zip(&b.steps) {
            let (ReachSet::Padded(p), ReachSet::Padded(q)) = (&x.set, &y.set) else {
                panic!()
            };
            assert_eq!(p.hull().vertices(), q.hull().vertices(), "{mode:?}");
        }
    }
    // Trajectory mode continues the same particles; segment/step refuse particles.
    let t = one(2, Mode::Trajectory);
    let parts = t.particles.clone().unwrap();
    assert_eq!(parts.len(), 3 * 8192 + 11);
    let always = Dnf::always();
    let never = Dnf::default();
    let cont = run(
        sys,
        &Start::Particles(parts.clone()),
        Transition {
            stay: Some(&always),
            reach: &never,
        },
        &params(Mode::Trajectory, 10, 1),
        &mut |_| true,
    )
    .unwrap();
    assert_eq!(cont.particles.unwrap().len(), parts.len());
    let e = run(
        sys,
        &Start::Particles(parts),
        tr,
        &params(Mode::Segment, 10, 1),
        &mut |_| true,
    );
    assert!(matches!(
        e,
        Err(ReachError::ModeMismatch {
            mode: "segment",
            ..
        })
    ));
    // Segment mode chains from the final set.
    let next = run(
        sys,
        &Start::Set(t.final_set.unwrap()),
        Transition {
            stay: Some(&always),
            reach: &never,
        },
        &params(Mode::Segment, 5000, 1),
        &mut |_| true,
    );
    assert!(next.is_ok());
}

#[test]
fn step_mode_bound_is_finite_for_a_tame_loop_and_vacuous_when_it_should_be() {
    let sc = paper();
    let always = Dnf::always();
    let never = Dnf::default();
    let tr = Transition {
        stay: Some(&always),
        reach: &never,
    };
    let start = Start::Set(ReachSet::Box(sec5_box(&sc)));
    let tame = ConstantInput { input: [0.1, 0.05] };
    let sys = System {
        robot: sc.robot(),
        law: &tame,
        layout: sc.layout(),
    };
    let r = run(sys, &start, tr, &params(Mode::Step, 20_000, 2), &mut |_| {
        true
    })
    .unwrap();
    let ProbabilityReport::Theorem {
        per_step,
        combined,
        boundary_condition,
        lipschitz,
        ..
    } = &r.probability
    else {
        panic!()
    };
    assert!(*boundary_condition);
    assert!(*lipschitz >= 1.0);
    assert!(!per_step[0].vacuous(), "{per_step:?}");
    let u = combined.union_bound.expect("union bound");
    assert!(u > 0.0 && u <= 1.0);
    // The go-to-point law's Lipschitz bound is large: with M = 2000 the bound is vacuous and
    // reported as such (no number).
    let law = GoToPoint::new([1.0, 1.0], 7.5);
    let sys = System { law: &law, ..sys };
    let r = run(sys, &start, tr, &params(Mode::Step, 2000, 2), &mut |_| true).unwrap();
    let ProbabilityReport::Theorem {
        per_step, combined, ..
    } = &r.probability
    else {
        panic!()
    };
    assert!(per_step.iter().all(|s| s.vacuous() && s.log10_delta > 0.0));
    assert_eq!(combined.union_bound, None);
}

#[test]
fn bad_parameters_are_typed_errors() {
    let sc = paper();
    let law = ConstantInput { input: [0.1, 0.0] };
    let sys = System {
        robot: sc.robot(),
        law: &law,
        layout: sc.layout(),
    };
    let always = Dnf::always();
    let tr = Transition {
        stay: Some(&always),
        reach: &always,
    };
    let start = Start::Set(ReachSet::Box(sec5_box(&sc)));
    for (p, field) in [
        (
            ReachParams {
                num_samples: 0,
                ..Default::default()
            },
            "num_samples",
        ),
        (
            ReachParams {
                epsilon: 0.0,
                ..Default::default()
            },
            "epsilon",
        ),
        (
            ReachParams {
                epsilon: f64::NAN,
                ..Default::default()
            },
            "epsilon",
        ),
        (
            ReachParams {
                horizon: 0,
                ..Default::default()
            },
            "horizon",
        ),
    ] {
        match run(sys, &start, tr, &p, &mut |_| true) {
            Err(ReachError::InvalidParam { field: f, .. }) => assert_eq!(f, field),
            other => panic!("{field}: {other:?}"),
        }
    }
    assert!(matches!(
        BoxSet::new([0.0, 0.0, f64::NAN], [1.0; 3]),
        Err(ReachError::InvalidBox { .. })
    ));
    let nan_law = ConstantInput {
        input: [f64::NAN, 0.0],
    };
    let e = run(
        System {
            law: &nan_law,
            ..sys
        },
        &start,
        tr,
        &params(Mode::Segment, 10, 1),
        &mut |_| true,
    );
    assert!(matches!(e, Err(ReachError::NonFiniteInput { .. })));
}

/// A law that is non-finite where `x > 2` and a constant elsewhere.
struct NanBeyond;

impl FeedbackLaw for NanBeyond {
    fn inputs(&self, states: &[State], out: &mut [skillweave_core::dynamics::Input]) {
        for (x, u) in states.iter().zip(out) {
            *u = if x[0] > 2.0 {
                [f64::NAN, 0.0]
            } else {
                [0.1, 0.0]
            };
        }
    }
    fn lipschitz_bound(&self) -> Option<f64> {
        None
    }
    fn name(&self) -> &str {
        "nan_beyond"
    }
}

/// A non-finite input names the FIRST bad particle, whichever chunk of the parallel loop finds
/// one first: bad particles late in one chunk and early in the next two.
#[test]
fn non_finite_inputs_name_the_first_bad_particle() {
    let sc = paper();
    let always = Dnf::always();
    let tr = Transition {
        stay: Some(&always),
        reach: &Dnf::default(),
    };
    let chunk = 8192;
    let bad = [chunk - 1, chunk + 5, 2 * chunk + 1];
    let mut parts = vec![[1.0, 1.0, 0.0]; 3 * chunk + 11];
    for (k, &i) in bad.iter().enumerate() {
        parts[i] = [2.5 + k as f64, 1.0, 0.0];
    }
    let law = NanBeyond;
    let sys = System {
        robot: sc.robot(),
        law: &law,
        layout: sc.layout(),
    };
    let p = params(Mode::Trajectory, parts.len(), 3);
    match run(sys, &Start::Particles(parts.clone()), tr, &p, &mut |_| true) {
        Err(ReachError::NonFiniteInput { law, state, input }) => {
            assert_eq!(law, "nan_beyond");
            assert_eq!(state, parts[bad[0]]);
            assert!(input[0].is_nan());
        }
        other => panic!("{other:?}"),
    }
}
