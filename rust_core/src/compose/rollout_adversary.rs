//! The adversary of validation rollouts ([`super::rollout_noise::NoiseKind::Adversarial`]): it
//! owns the planning of one robot's noise sequence through one leg.
//!
//! With every noise value chosen by the adversary the closed loop is deterministic, so a noise
//! sequence for the whole leg, planned at the leg's start, is followed exactly and its score
//! (the largest signed distance outside the leg's certified set of each step, [`leg_score`]) is
//! what the rollout then measures. Two planners:
//!
//! * [`corner_plan`]: every [`REPLAN`] steps, the corner of the box whose holding through the
//!   next [`LOOKAHEAD`] steps of the leg reaches farthest outside one of their sets (a receding
//!   horizon over held corners; the first `adversarial` of issue 14);
//! * [`search_plan`]: warm-started from the better of the corner plan and the best corner held
//!   through the whole leg, coordinate sweeps over blocks of steps ([`SWEEPS`]: 8, then 4, then
//!   2 steps per block): for each block in turn the eight corners are tried with the rest of
//!   the sequence fixed, and the best is kept when it raises the score. Every accepted move
//!   raises the score, so the result scores at least as high as the corner plan and every held
//!   corner (per robot and leg: a robot the corner plan takes outside a set is taken outside,
//!   at least as far). Corners suffice within a block only as a search space: the score is not
//!   convex in a multi-step sequence, and the search is a lower bound on the worst case, not
//!   the worst case.

use crate::dynamics::{step_projected, Input, RobotParams, State};
use crate::reach::{FeedbackLaw, ReachSet};

/// A skill's law as the rollouts hold it.
pub type Law = dyn FeedbackLaw + Send + Sync;

/// How often the corner plan re-plans (steps).
pub const REPLAN: usize = 4;
/// How far the corner plan looks ahead (steps, within the leg).
pub const LOOKAHEAD: usize = 30;
/// The block lengths of [`search_plan`]'s sweeps, in order.
pub const SWEEPS: [usize; 3] = [8, 4, 2];

/// The signed distance of `y` outside `set` (3-D, scaled coordinates; `+∞` for a diverged
/// state, `−∞` for a box set, which the adversary does not target).
#[inline]
pub fn distance(set: &ReachSet, y: State) -> f64 {
    match set {
        ReachSet::Padded(p) if y.iter().all(|v| v.is_finite()) => p.signed_distance(y),
        ReachSet::Padded(_) => f64::INFINITY,
        ReachSet::Box(_) => f64::NEG_INFINITY,
    }
}

/// The signed distance of the heading of `y` outside the heading range `(lo, hi)` of a set
/// ([`ReachSet::heading_range`]; `+∞` for a diverged state).
#[inline]
pub fn heading_excess((lo, hi): (f64, f64), y: State) -> f64 {
    if y.iter().all(|v| v.is_finite()) {
        (lo - y[2]).max(y[2] - hi)
    } else {
        f64::INFINITY
    }
}

/// What the adversary maximises: `score(h, y)`, the signed distance of the state `y` after
/// step `h + 1` of the leg outside that step's set (by one measure).
pub trait Score: Fn(usize, State) -> f64 + Sync {}
impl<F: Fn(usize, State) -> f64 + Sync> Score for F {}

/// The score of the noise sequence `seq` from `x`: the largest `score(h, ·)` of the state after
/// step `h + 1`, over the steps of `seq`.
pub fn leg_score(
    law: &Law,
    robot: &RobotParams,
    x: State,
    seq: &[State],
    score: &impl Score,
) -> f64 {
    let mut y = x;
    let mut u = [[0.0; 2]];
    let mut best = f64::NEG_INFINITY;
    for (h, v) in seq.iter().enumerate() {
        law.inputs(&[y], &mut u);
        y = step_projected(y, u[0], *v, robot);
        best = best.max(score(h, y));
    }
    best
}

/// The best corner of `cs` held through steps `from..to` from `x` (the state before step
/// `from + 1`), with its score (eight closed loops simulated together, one batch per step; with
/// one step ahead this is the exact one-step maximiser of the 3-D distance, which is convex in
/// the noise).
pub fn held_corner(
    law: &Law,
    robot: &RobotParams,
    x: State,
    (from, to): (usize, usize),
    score: &impl Score,
    cs: &[State; 8],
) -> (State, f64) {
    let mut ys = [x; 8];
    let mut us = [[0.0; 2]; 8];
    let mut best = [f64::NEG_INFINITY; 8];
    for h in from..to {
        law.inputs(&ys, &mut us);
        for c in 0..8 {
            ys[c] = step_projected(ys[c], us[c], cs[c], robot);
            best[c] = best[c].max(score(h, ys[c]));
        }
    }
    let k = (0..8).fold(0, |k, c| if best[c] > best[k] { c } else { k });
    (cs[k], best[k])
}

/// The receding-horizon corner plan of `steps` steps from `x` (see the module docs).
pub fn corner_plan(
    law: &Law,
    robot: &RobotParams,
    x: State,
    steps: usize,
    score: &impl Score,
    cs: &[State; 8],
) -> Vec<State> {
    let mut seq = Vec::with_capacity(steps);
    let mut y = x;
    let mut u = [[0.0; 2]];
    let mut c = [0.0; 3];
    for h in 0..steps {
        if h % REPLAN == 0 {
            c = held_corner(law, robot, y, (h, (h + LOOKAHEAD).min(steps)), score, cs).0;
        }
        seq.push(c);
        law.inputs(&[y], &mut u);
        y = step_projected(y, u[0], c, robot);
    }
    seq
}

/// From step `from` on: the states before each step (`states[h]`, from `states[from]`) and the
/// scores after it (`scores[h]`) of the sequence `seq`.
fn trace(
    law: &Law,
    robot: &RobotParams,
    seq: &[State],
    from: usize,
    score: &impl Score,
    states: &mut [State],
    scores: &mut [f64],
) {
    let mut u = [[0.0; 2]];
    for h in from..seq.len() {
        law.inputs(&[states[h]], &mut u);
        let y = step_projected(states[h], u[0], seq[h], robot);
        scores[h] = score(h, y);
        if h + 1 < states.len() {
            states[h + 1] = y;
        }
    }
}

/// The searched plan of `steps` steps from `x` and its score (see the module docs): at least
/// [`corner_plan`]'s score and every held corner's.
pub fn search_plan(
    law: &Law,
    robot: &RobotParams,
    x: State,
    steps: usize,
    score: &impl Score,
    cs: &[State; 8],
) -> (Vec<State>, f64) {
    let n = steps;
    if n == 0 {
        return (Vec::new(), f64::NEG_INFINITY);
    }
    let mut seq = corner_plan(law, robot, x, n, score, cs);
    let (held, held_score) = held_corner(law, robot, x, (0, n), score, cs);
    if held_score > leg_score(law, robot, x, &seq, score) {
        seq = vec![held; n];
    }
    let mut states = vec![x; n];
    let mut scores = vec![f64::NEG_INFINITY; n];
    trace(law, robot, &seq, 0, score, &mut states, &mut scores);
    let max = |s: &[f64]| s.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let mut best = max(&scores);
    let mut us: [Input; 8] = [[0.0; 2]; 8];
    for block in SWEEPS {
        for start in (0..n).step_by(block) {
            let end = (start + block).min(n);
            let mut ys = [states[start]; 8];
            let mut m = [max(&scores[..start]); 8];
            for (h, rest) in seq.iter().enumerate().skip(start) {
                law.inputs(&ys, &mut us);
                for c in 0..8 {
                    let v = if h < end { cs[c] } else { *rest };
                    ys[c] = step_projected(ys[c], us[c], v, robot);
                    m[c] = m[c].max(score(h, ys[c]));
                }
            }
            let k = (0..8).fold(0, |k, c| if m[c] > m[k] { c } else { k });
            if m[k] > best {
                seq[start..end].fill(cs[k]);
                trace(law, robot, &seq, start, score, &mut states, &mut scores);
                best = max(&scores);
            }
        }
    }
    (seq, best)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::compose::rollout_noise::corners;
    use crate::reach::{GoToPoint, Hull, PaddedHull, Scaling};

    /// A tiny tube: the noise-free closed loop of a go-to law from `x`, each set a small box of
    /// points around the nominal state, padded.
    fn tube(law: &Law, robot: &RobotParams, x: State, steps: usize) -> Vec<ReachSet> {
        let mut y = x;
        let mut u = [[0.0; 2]];
        (0..steps)
            .map(|_| {
                law.inputs(&[y], &mut u);
                y = step_projected(y, u[0], [0.0; 3], robot);
                let w = 0.004;
                let pts: Vec<State> = (0..8)
                    .map(|k| {
                        let s = |b: usize| if k >> b & 1 == 1 { w } else { -w };
                        [y[0] + s(0), y[1] + s(1), y[2] + s(2)]
                    })
                    .collect();
                let hull = Hull::of_points(&pts).unwrap();
                ReachSet::Padded(PaddedHull::new(hull, 0.001, Scaling::default()).unwrap())
            })
            .collect()
    }

    #[test]
    fn the_search_scores_at_least_the_corner_plan_and_every_held_corner() {
        let robot = RobotParams::default();
        let law = GoToPoint::new([1.0, 0.6], 5.0);
        let cs = corners(robot.noise_bound);
        let mut beaten = 0;
        for (i, x) in [[0.1, 0.1, 0.0], [0.2, 0.0, 0.8], [0.0, 0.3, -0.5]]
            .into_iter()
            .enumerate()
        {
            let sets = tube(&law, &robot, x, 12 + 3 * i);
            let d = |h: usize, y: State| distance(&sets[h], y);
            let n = sets.len();
            let plan = corner_plan(&law, &robot, x, n, &d, &cs);
            let corner = leg_score(&law, &robot, x, &plan, &d);
            let (seq, score) = search_plan(&law, &robot, x, n, &d, &cs);
            assert_eq!(seq.len(), n);
            assert!(seq.iter().flatten().all(|c| c.abs() == robot.noise_bound));
            // The reported score is the sequence's, and it is never below the warm start.
            assert_eq!(score, leg_score(&law, &robot, x, &seq, &d));
            assert!(score >= corner, "{score} < {corner}");
            for c in cs {
                assert!(score >= leg_score(&law, &robot, x, &vec![c; n], &d));
            }
            beaten += usize::from(score > corner);
        }
        // Held corners and the receding plan are not the worst case: the search finds farther.
        assert!(beaten >= 1);
    }

    #[test]
    fn one_set_ahead_the_held_corner_is_the_one_step_maximiser() {
        let robot = RobotParams::default();
        let law = GoToPoint::new([1.0, 0.6], 5.0);
        let x = [0.1, 0.1, 0.2];
        let sets = tube(&law, &robot, x, 1);
        let cs = corners(robot.noise_bound);
        let d = |h: usize, y: State| distance(&sets[h], y);
        let (c, s) = held_corner(&law, &robot, x, (0, 1), &d, &cs);
        for k in cs {
            assert!(leg_score(&law, &robot, x, &[k], &d) <= s);
        }
        assert_eq!(search_plan(&law, &robot, x, 1, &d, &cs), (vec![c], s));
    }
}
