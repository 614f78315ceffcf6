//! Numerical check of the `paper` scenario's design (see the comments in
//! `rust_core/scenarios/paper.toml`): a simple go-to-goal law reaches every goal of the three
//! experiments within the horizon without collision, the Sec. V route from l3 to l1 passes l4
//! farther than padding 0.03 and closer than padding 0.1 (l5 stays well away from it), and the
//! hardware path passes close to l4.
//!
//! The law: steer toward the goal's centroid, `u2 = clip(e, ±u2_max)` with `e` the heading error
//! wrapped to (−π, π], and drive `u1 = u1_max·max(0, cos e)`. A leg ends for a robot when its
//! position is inside the goal shrunk by `r + 0.03` (room for the padding ε = 0.03).

use skillweave_core::dynamics::{step_projected, NoiseSource, State};
use skillweave_core::geometry::Region;
use skillweave_core::scenario::Scenario;

const N: usize = 4000;
const PAD: f64 = 0.03;

fn law(x: State, goal: [f64; 2], u1_max: f64, u2_max: f64) -> [f64; 2] {
    let bearing = (goal[1] - x[1]).atan2(goal[0] - x[0]);
    let e = (bearing - x[2] + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
        - std::f64::consts::PI;
    [u1_max * e.cos().max(0.0), e.clamp(-u2_max, u2_max)]
}

struct Leg {
    /// Largest number of steps any robot needed.
    steps: usize,
    /// Least `sd − r` to each avoided region over all robots and steps before reaching.
    clearance: Vec<(String, f64)>,
    /// The states on reaching.
    end: Vec<State>,
}

/// Runs the law toward `goal` from every state; `drift` is added to the position each step in
/// the robot's right-hand direction (an unmodelled disturbance).
fn leg(
    s: &Scenario,
    starts: &[State],
    goal: &str,
    avoid: &[&str],
    horizon: usize,
    drift: f64,
) -> Leg {
    let p = *s.robot();
    let g = s.region(goal).unwrap();
    let centre = g.centroid();
    let avoid: Vec<&Region> = avoid.iter().map(|n| s.region(n).unwrap()).collect();
    let mut clearance = vec![f64::INFINITY; avoid.len()];
    let mut steps = 0;
    let mut end = Vec::with_capacity(starts.len());
    for (i, &x0) in starts.iter().enumerate() {
        let mut noise = NoiseSource::new(11, i as u64, p.noise_bound);
        let mut x = x0;
        let mut t = 0;
        while !g.contains([x[0], x[1]], -(p.radius + PAD)) {
            assert!(
                t < horizon,
                "{goal}: robot {i} from {x0:?} not there after {horizon} steps"
            );
            x = step_projected(x, law(x, centre, p.u1_max, p.u2_max), noise.sample(), &p);
            x[0] += drift * x[2].sin();
            x[1] -= drift * x[2].cos();
            t += 1;
            for (c, r) in clearance.iter_mut().zip(&avoid) {
                *c = c.min(r.signed_distance([x[0], x[1]]) - p.radius);
            }
            assert!(
                !s.in_collision([x[0], x[1]], 0) || drift != 0.0,
                "{goal}: robot {i} left the workspace at {x:?}"
            );
        }
        steps = steps.max(t);
        end.push(x);
    }
    eprintln!("-> {goal}: {steps} steps, clearance {clearance:?}");
    Leg {
        steps,
        clearance: avoid
            .iter()
            .map(|r| r.name().to_string())
            .zip(clearance)
            .collect(),
        end,
    }
}

fn min_clearance(l: &Leg) -> f64 {
    l.clearance
        .iter()
        .map(|c| c.1)
        .fold(f64::INFINITY, f64::min)
}

fn clearance_to(l: &Leg, name: &str) -> f64 {
    l.clearance.iter().find(|c| c.0 == name).unwrap().1
}

#[test]
fn sec5_reaches_l3_then_l1_passing_l4_between_the_paddings() {
    let s = Scenario::builtin("paper").unwrap();
    let x0 = s.initial_set("sec5").unwrap().sample(N, 1);
    let a = leg(&s, &x0, "l3", &["l1", "l4", "l5"], 10, 0.0);
    assert!(
        (6..=8).contains(&a.steps),
        "start -> l3 took {} steps (paper: 7)",
        a.steps
    );
    assert!(
        min_clearance(&a) > 0.1 + 0.1,
        "first transition must verify even with eps = 0.1"
    );
    let b = leg(&s, &a.end, "l1", &["l4", "l5"], 35, 0.0);
    assert!(
        (18..=30).contains(&b.steps),
        "l3 -> l1 took {} steps (paper: 26)",
        b.steps
    );
    let near = clearance_to(&b, "l4");
    assert!(
        near > PAD + 0.02 && near < 0.1 - 0.02,
        "l4 clearance {near}: {:?}",
        b.clearance
    );
    // l5 stands on the outer side of the trained xi1's arc, not on the law's straight route.
    assert!(clearance_to(&b, "l5") > 0.5, "{:?}", b.clearance);
}

#[test]
fn appendix_b_visits_l3_l2_l1_without_collision() {
    let s = Scenario::builtin("paper").unwrap();
    let x0 = s.initial_set("appendix_b").unwrap().sample(N, 2);
    let a = leg(&s, &x0, "l3", &["l1", "l2", "l4", "l5"], 15, 0.0);
    let b = leg(&s, &a.end, "l2", &["l1", "l4", "l5"], 25, 0.0);
    let c = leg(&s, &b.end, "l1", &["l4", "l5"], 35, 0.0);
    assert!(
        (7..=13).contains(&a.steps),
        "start -> l3: {} (paper: 11)",
        a.steps
    );
    assert!(
        (8..=20).contains(&b.steps),
        "l3 -> l2: {} (paper: 15)",
        b.steps
    );
    assert!(c.steps <= 30, "l2 -> l1: {} (paper: 11)", c.steps);
    for l in [&a, &b, &c] {
        assert!(min_clearance(l) > PAD + 0.02, "{:?}", l.clearance);
    }
}

#[test]
fn hardware_visits_l2_then_l1_passing_close_to_l4() {
    let s = Scenario::builtin("paper").unwrap();
    let x0 = s.initial_set("hardware").unwrap().sample(N, 3);
    let a = leg(&s, &x0, "l2", &["l1", "l4", "l5", "l6"], 30, 0.0);
    let b = leg(&s, &a.end, "l1", &["l4", "l5", "l6"], 35, 0.0);
    assert!(
        (10..=25).contains(&a.steps),
        "start -> l2: {} (paper: 23)",
        a.steps
    );
    assert!(b.steps <= 30, "l2 -> l1: {} (paper: 20)", b.steps);
    assert!(min_clearance(&a) > PAD + 0.05 && min_clearance(&b) > PAD + 0.05);
    let near = clearance_to(&a, "l4");
    assert!(
        near < 0.2,
        "l4 should be near the hardware path, clearance {near}"
    );
    // The oil-on-a-wheel run from x0 = (3, 3, 3.925): a persistent sideways slip of 0.05 m per
    // step to the right (25 V, not in the model) carries the robot into l4 although the law keeps
    // re-aiming at l2; without it the run clears l4.
    let clean = leg(&s, &[[3.0, 3.0, 3.925]], "l2", &["l4"], 60, 0.0);
    assert!(clearance_to(&clean, "l4") > 0.1);
    let oily = leg(&s, &[[3.0, 3.0, 3.925]], "l2", &["l4"], 60, 0.05);
    assert!(
        clearance_to(&oily, "l4") < 0.0,
        "drift should hit l4: {:?}",
        oily.clearance
    );
}
