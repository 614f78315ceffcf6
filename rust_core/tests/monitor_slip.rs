//! The runtime monitor over sets the reachability engine certified: on the paper's first leg
//! (X0 of Sec. V, go to l3, segment mode), nominal rollouts of the true noisy closed loop never
//! leave the certified tube, rollouts with a slipping wheel do, and the online monitor with the
//! stop fallback agrees with the offline first departures.

use std::sync::Arc;

use skillweave_core::dynamics::noise::{seeded_rng, uniform, NoiseSource};
use skillweave_core::dynamics::{RobotParams, SlipModel, State, Wheel, WheelGeometry};
use skillweave_core::monitor::{first_departures, CertifiedTube, Monitor};
use skillweave_core::reach::{
    run, BoxSet, Dnf, FeedbackLaw, GoToPoint, Mode, ReachParams, ReachSet, Scaling, Start, System,
    Transition, Verdict,
};
use skillweave_core::scenario::Scenario;

const H: usize = 7;

/// Robot-major trajectories (`n × (steps + 1)` states) of the law under `model`, optionally
/// stopping each robot from its alarm on (the online monitor).
fn rollouts(
    b: &BoxSet,
    law: &dyn FeedbackLaw,
    robot: &RobotParams,
    model: SlipModel,
    n: usize,
    monitor: Option<&mut Monitor>,
) -> Vec<State> {
    let mut rng = seeded_rng(999, 0);
    let (lo, hi) = (b.lower(), b.upper());
    let mut x: Vec<State> = (0..n)
        .map(|_| std::array::from_fn(|i| uniform(&mut rng, lo[i], hi[i])))
        .collect();
    let mut noise: Vec<NoiseSource> = (0..n)
        .map(|i| NoiseSource::new(1234, i as u64, robot.noise_bound))
        .collect();
    let mut out = vec![[0.0; 3]; n * (H + 1)];
    let mut mon = monitor;
    for t in 0..=H {
        for i in 0..n {
            out[i * (H + 1) + t] = x[i];
        }
        if let Some(m) = mon.as_deref_mut() {
            m.observe(t, &x).unwrap();
        }
        if t == H {
            break;
        }
        let mut u = vec![[0.0; 2]; n];
        law.inputs(&x, &mut u);
        if let Some(m) = mon.as_deref() {
            m.apply_fallback(&mut u).unwrap();
        }
        for i in 0..n {
            x[i] = model.step(x[i], u[i], noise[i].sample(), robot);
        }
    }
    out
}

#[test]
fn nominal_rollouts_stay_in_the_certified_tube_slipping_ones_leave() {
    let sc = Scenario::builtin("paper").unwrap();
    let idx = |n: &str| sc.layout().region_index(n).unwrap();
    let r = sc.regions().len();
    let avoid = vec![idx("l1"), idx("l4"), idx("l5")];
    let stay = Dnf::new(vec![(vec![], avoid.clone())], r).unwrap();
    let reach = Dnf::new(vec![(vec![idx("l3")], avoid)], r).unwrap();
    let init = sc.initial_set("sec5").unwrap();
    let b = BoxSet::new(init.lower, init.upper).unwrap();
    let law = GoToPoint::new(sc.region("l3").unwrap().centroid(), 7.5);
    let sys = System {
        robot: sc.robot(),
        law: &law,
        layout: sc.layout(),
    };
    let params = ReachParams {
        num_samples: 20_000,
        epsilon: 0.03,
        horizon: H,
        mode: Mode::Segment,
        seed: 7,
        ..Default::default()
    };
    let res = run(
        sys,
        &Start::Set(ReachSet::Box(b)),
        Transition {
            stay: Some(&stay),
            reach: &reach,
        },
        &params,
        &mut |_| true,
    )
    .unwrap();
    assert_eq!(res.verdict, Verdict::Verified { horizon: H });
    let sets: Vec<ReachSet> = res.steps.iter().map(|s| s.set.clone()).collect();
    let tube = Arc::new(
        CertifiedTube::from_legs(Some(ReachSet::Box(b)), [sets], Scaling::default()).unwrap(),
    );
    assert_eq!((tube.first_step(), tube.last_step()), (0, H));

    let robot = sc.robot();
    let geometry = WheelGeometry::default();
    let n = 500;
    let nominal = SlipModel::new(geometry, Wheel::Right, 0.0).unwrap();
    let xs = rollouts(&b, &law, robot, nominal, n, None);
    let alarms = first_departures(&tube, &xs, n).unwrap();
    assert!(
        alarms.iter().all(|a| a.is_none()),
        "a nominal rollout left the tube"
    );

    let slipping = SlipModel::new(geometry, Wheel::Right, 0.3).unwrap();
    let ys = rollouts(&b, &law, robot, slipping, n, None);
    let off = first_departures(&tube, &ys, n).unwrap();
    assert!(
        off.iter().all(|a| a.is_some()),
        "a slipping rollout stayed in the tube"
    );
    // Online, with the stop fallback: the same first departures (the trajectories agree up to
    // the alarm), and from then on the robot only moves by the noise.
    let mut m = Monitor::new(tube.clone(), n);
    let zs = rollouts(&b, &law, robot, slipping, n, Some(&mut m));
    assert_eq!(m.alarms(), off.as_slice());
    let v = robot.noise_bound;
    for (i, a) in off.iter().enumerate() {
        let k = a.unwrap().step;
        for t in k..H {
            let (p, q) = (zs[i * (H + 1) + t], zs[i * (H + 1) + t + 1]);
            assert!((0..3).all(|j| (q[j] - p[j]).abs() <= v + 1e-15));
        }
    }
}
