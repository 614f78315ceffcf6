//! The adversary of validation rollouts ([`super::rollout_noise::NoiseKind::Adversarial`]): it
//! owns the planning of every robot's noise sequence through a certified strategy.
//!
//! With every noise value chosen by the adversary the closed loop is deterministic, so a noise
//! sequence planned before the first step is followed exactly and its score (the largest signed
//! distance outside the certified set of each step, [`leg_score`]) is what the rollout then
//! measures. The planners, over a sequence of steps each moved by its own law ([`Laws`]):
//!
//! * [`corner_plan`]: every [`REPLAN`] steps, the corner of the box whose holding through the
//!   next [`LOOKAHEAD`] steps reaches farthest outside one of their sets (a receding horizon
//!   over held corners; the first `adversarial` of issue 14);
//! * [`search_plan`]: warm-started from the best of the corner plan, the best corner held
//!   throughout and a given sequence, coordinate sweeps ([`moves`]): first every switch (the
//!   sequence up to a step, then one corner held to the end: from a held corner, the audit's
//!   one-switch family), then blocks of [`SWEEPS`] steps (8, 4, 2); each move tries the eight
//!   corners with the rest of the sequence fixed and keeps the best when it raises the score.
//!   Every accepted move raises the score, so the result scores at least as high as every warm
//!   start. Corners suffice within a block only as a search space: the score is not convex in a
//!   multi-step sequence, and the search is a lower bound on the worst case, not the worst case;
//! * [`adversary_plans`]: per robot, the leg plans (each leg searched at its start from where
//!   the robot then is, against the leg's sets), then, from their concatenation, the search
//!   through the whole strategy against all its sets (noise in one leg may push the robot out
//!   of a later leg's sets), both on the 3-D distance and on the heading's distance outside the
//!   sets' heading ranges ([`best_plan`] picks one per robot). Each phase runs over all robots
//!   in parallel (rayon; a robot's plan depends on that robot alone, so the plans do not depend
//!   on the thread count), reporting robots planned and stopping on an interrupt.

use std::time::Instant;

use rayon::prelude::*;

use super::rollout::PlanLeg;
use super::verifier::ComposeSkill;
use crate::dynamics::{step_projected, Input, RobotParams, State};
use crate::limits::Interrupted;
use crate::reach::{FeedbackLaw, Progress, ReachSet};

/// A skill's law as the rollouts hold it.
pub type Law = dyn FeedbackLaw + Send + Sync;

/// The law of every step of a plan (`laws[h]` moves the robot at step `h + 1`): one skill's
/// law through a leg, or the legs' laws one after another through a whole strategy.
pub type Laws<'a> = [&'a Law];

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
    laws: &Laws<'_>,
    robot: &RobotParams,
    x: State,
    seq: &[State],
    score: &impl Score,
) -> f64 {
    let mut y = x;
    let mut u = [[0.0; 2]];
    let mut best = f64::NEG_INFINITY;
    for (h, v) in seq.iter().enumerate() {
        laws[h].inputs(&[y], &mut u);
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
    laws: &Laws<'_>,
    robot: &RobotParams,
    x: State,
    (from, to): (usize, usize),
    score: &impl Score,
    cs: &[State; 8],
) -> (State, f64) {
    let mut ys = [x; 8];
    let mut us = [[0.0; 2]; 8];
    let mut best = [f64::NEG_INFINITY; 8];
    for (h, law) in laws.iter().enumerate().take(to).skip(from) {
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
    laws: &Laws<'_>,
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
            c = held_corner(laws, robot, y, (h, (h + LOOKAHEAD).min(steps)), score, cs).0;
        }
        seq.push(c);
        laws[h].inputs(&[y], &mut u);
        y = step_projected(y, u[0], c, robot);
    }
    seq
}

/// From step `from` on: the states before each step (`states[h]`, from `states[from]`) and the
/// scores after it (`scores[h]`) of the sequence `seq`.
fn trace(
    laws: &Laws<'_>,
    robot: &RobotParams,
    seq: &[State],
    from: usize,
    score: &impl Score,
    states: &mut [State],
    scores: &mut [f64],
) {
    let mut u = [[0.0; 2]];
    for h in from..seq.len() {
        laws[h].inputs(&[states[h]], &mut u);
        let y = step_projected(states[h], u[0], seq[h], robot);
        scores[h] = score(h, y);
        if h + 1 < states.len() {
            states[h + 1] = y;
        }
    }
}

/// The moves of [`search_plan`]'s sweeps over a sequence of `n` steps, in order: each sets the
/// steps `start..end` to one corner. First the switches (`start..n` for every `start ≥ 1`: the
/// sequence so far up to `start`, then one corner held to the end; from a held corner this is
/// the one-switch family of issue 14's audit), then the blocks of [`SWEEPS`].
pub fn moves(n: usize) -> impl Iterator<Item = (usize, usize)> {
    (1..n).map(move |s| (s, n)).chain(
        SWEEPS
            .into_iter()
            .flat_map(move |b| (0..n).step_by(b).map(move |s| (s, (s + b).min(n)))),
    )
}

/// The searched plan of `steps` steps from `x` and its score (see the module docs): at least
/// [`corner_plan`]'s score, every held corner's and that of `warm` (another plan of `steps`
/// steps to start from, if given).
pub fn search_plan(
    laws: &Laws<'_>,
    robot: &RobotParams,
    x: State,
    steps: usize,
    score: &impl Score,
    cs: &[State; 8],
    warm: Option<&[State]>,
) -> (Vec<State>, f64) {
    let n = steps;
    if n == 0 {
        return (Vec::new(), f64::NEG_INFINITY);
    }
    let mut seq = corner_plan(laws, robot, x, n, score, cs);
    let mut seq_score = leg_score(laws, robot, x, &seq, score);
    let (held, held_score) = held_corner(laws, robot, x, (0, n), score, cs);
    if held_score > seq_score {
        seq = vec![held; n];
        seq_score = held_score;
    }
    if let Some(w) = warm.filter(|w| w.len() == n) {
        if leg_score(laws, robot, x, w, score) > seq_score {
            seq = w.to_vec();
        }
    }
    let mut states = vec![x; n];
    let mut scores = vec![f64::NEG_INFINITY; n];
    trace(laws, robot, &seq, 0, score, &mut states, &mut scores);
    let max = |s: &[f64]| s.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let mut best = max(&scores);
    let mut us: [Input; 8] = [[0.0; 2]; 8];
    for (start, end) in moves(n) {
        let mut ys = [states[start]; 8];
        let mut m = [max(&scores[..start]); 8];
        for (h, rest) in seq.iter().enumerate().skip(start) {
            laws[h].inputs(&ys, &mut us);
            for c in 0..8 {
                let v = if h < end { cs[c] } else { *rest };
                ys[c] = step_projected(ys[c], us[c], v, robot);
                m[c] = m[c].max(score(h, ys[c]));
            }
        }
        let k = (0..8).fold(0, |k, c| if m[c] > m[k] { c } else { k });
        if m[k] > best {
            seq[start..end].fill(cs[k]);
            trace(laws, robot, &seq, start, score, &mut states, &mut scores);
            best = max(&scores);
        }
    }
    (seq, best)
}

/// The adversary's noise for a robot at `x` through `laws.len()` steps scored by `d3` (the 3-D
/// distance outside the step's set) and `dh` (the heading's distance outside its heading range):
/// [`search_plan`] on each (from `warm`, if given); the heading plan when it takes the robot
/// outside a heading range (hence outside the set) farther than the 3-D plan does, else the 3-D
/// plan. Either way the robot leaves a set whenever the 3-D plan takes it out.
pub fn best_plan(
    laws: &Laws<'_>,
    robot: &RobotParams,
    x: State,
    (d3, dh): (&impl Score, &impl Score),
    cs: &[State; 8],
    warm: Option<&[State]>,
) -> Vec<State> {
    let n = laws.len();
    let (set_plan, _) = search_plan(laws, robot, x, n, d3, cs, warm);
    let (heading_plan, heading) = search_plan(laws, robot, x, n, dh, cs, warm);
    if heading > leg_score(laws, robot, x, &set_plan, dh).max(0.0) {
        heading_plan
    } else {
        set_plan
    }
}

/// One phase of [`adversary_plans`]: `plan(i, &mut items[i])` for every robot `i`, in parallel
/// over the robots (rayon; each robot's plan depends on that robot alone, so the result does not
/// depend on the thread count), in chunks of [`CHUNK`] robots per thread. Before each chunk and
/// at the end `progress(what, robots planned, robots)` is called; a pending interrupt or a
/// `false` from `progress` stops the phase (the robots not yet started are skipped) with
/// [`Interrupted`].
fn phase<T: Send>(
    what: &str,
    items: &mut [T],
    plan: impl Fn(usize, &mut T) + Sync,
    progress: &mut dyn FnMut(&str, Progress) -> bool,
    t0: Instant,
) -> Result<(), Interrupted> {
    let n = items.len();
    let chunk = CHUNK * rayon::current_num_threads().max(1);
    let mut report = |done: usize| {
        let p = Progress {
            step: done,
            horizon: n,
            elapsed: t0.elapsed().as_secs_f64(),
        };
        if progress(what, p) {
            crate::limits::check_interrupt()
        } else {
            Err(Interrupted)
        }
    };
    for (k, part) in items.chunks_mut(chunk).enumerate() {
        report(k * chunk)?;
        part.par_iter_mut().enumerate().for_each(|(j, item)| {
            if !crate::limits::interrupt::requested() {
                plan(k * chunk + j, item);
            }
        });
    }
    report(n)
}

/// Robots per thread between two progress reports of [`adversary_plans`].
pub const CHUNK: usize = 16;

/// The adversary's noise for every robot (initial states `x0`) through the moving legs of
/// `plan`, one state per step `t = 1..F`. Per robot, first the leg plans: at each leg's start,
/// from where the robot then is, [`best_plan`] through the leg against the leg's sets (no noise
/// through a leg without sets). Then, from that sequence as a warm start, [`best_plan`] through
/// the whole strategy against all its sets, so that noise early in one leg may push the robot
/// out of a later leg's sets (the audit's held corner with one switch crosses legs). Every move
/// the search keeps raises its score, so the whole-strategy plan takes a robot outside whenever
/// the leg plans do, at least as far in 3-D or in heading. The two phases run one after the
/// other over all robots, each in parallel over the robots; `progress(what, robots planned,
/// robots)` reports each ([`PHASES`]), and an interrupt (or `false` from `progress`) stops
/// planning within one robot's search per thread.
pub fn adversary_plans(
    skills: &[ComposeSkill],
    plan: &[PlanLeg],
    robot: &RobotParams,
    x0: &[State],
    cs: &[State; 8],
    progress: &mut dyn FnMut(&str, Progress) -> bool,
) -> Result<Vec<Vec<State>>, Interrupted> {
    let t0 = Instant::now();
    let mut laws: Vec<&Law> = vec![];
    let mut sets: Vec<Option<&ReachSet>> = vec![];
    let mut legs: Vec<(usize, usize, bool)> = vec![];
    for p in plan {
        let Some(s) = p.leg.skill else { continue };
        let start = laws.len();
        for h in 0..p.leg.horizon {
            laws.push(skills[s].law.as_ref());
            sets.push(p.sets.get(h));
        }
        legs.push((start, laws.len(), !p.sets.is_empty()));
    }
    let headings: Vec<Option<(f64, f64)>> = sets
        .iter()
        .map(|s| s.map(ReachSet::heading_range))
        .collect();
    let d3 = |h: usize, y: State| sets[h].map_or(f64::NEG_INFINITY, |s| distance(s, y));
    let dh = |h: usize, y: State| headings[h].map_or(f64::NEG_INFINITY, |r| heading_excess(r, y));
    let leg_plans = |i: usize, warm: &mut Vec<State>| {
        warm.reserve(laws.len());
        let mut y = x0[i];
        let mut u = [[0.0; 2]];
        for &(a, b, has_sets) in &legs {
            let seg = if has_sets {
                let d3a = |h: usize, y: State| d3(a + h, y);
                let dha = |h: usize, y: State| dh(a + h, y);
                best_plan(&laws[a..b], robot, y, (&d3a, &dha), cs, None)
            } else {
                vec![[0.0; 3]; b - a]
            };
            for (h, v) in seg.iter().enumerate() {
                laws[a + h].inputs(&[y], &mut u);
                y = step_projected(y, u[0], *v, robot);
            }
            warm.extend(seg);
        }
    };
    // Each robot's leg plans, then in their place its whole-strategy plan started from them.
    let mut plans: Vec<Vec<State>> = vec![Vec::new(); x0.len()];
    phase(PHASES[0], &mut plans, leg_plans, progress, t0)?;
    let whole = |i: usize, p: &mut Vec<State>| {
        *p = best_plan(&laws, robot, x0[i], (&d3, &dh), cs, Some(p));
    };
    phase(PHASES[1], &mut plans, whole, progress, t0)?;
    Ok(plans)
}

/// The `what` of [`adversary_plans`]'s progress reports: the leg plans, then the search through
/// the whole strategy (the step and horizon reported are robots planned and robots).
pub const PHASES: [&str; 2] = [
    "adversary: robots planned, per leg",
    "adversary: robots planned, whole strategy",
];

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
            let laws: Vec<&Law> = vec![&law; n];
            let plan = corner_plan(&laws, &robot, x, n, &d, &cs);
            let corner = leg_score(&laws, &robot, x, &plan, &d);
            let (seq, score) = search_plan(&laws, &robot, x, n, &d, &cs, None);
            assert_eq!(seq.len(), n);
            assert!(seq.iter().flatten().all(|c| c.abs() == robot.noise_bound));
            // The reported score is the sequence's, and it is never below the warm starts.
            assert_eq!(score, leg_score(&laws, &robot, x, &seq, &d));
            assert!(score >= corner, "{score} < {corner}");
            for c in cs {
                assert!(score >= leg_score(&laws, &robot, x, &vec![c; n], &d));
            }
            beaten += usize::from(score > corner);
            // A given warm start is never lost: from the searched plan itself, nothing changes
            // for the worse; from a one-switch sequence, the result scores at least as high.
            let one_switch: Vec<State> = (0..n)
                .map(|h| if h < n / 2 { cs[1] } else { cs[6] })
                .collect();
            let w = leg_score(&laws, &robot, x, &one_switch, &d);
            let (_, from_switch) = search_plan(&laws, &robot, x, n, &d, &cs, Some(&one_switch));
            assert!(from_switch >= w.max(corner), "{from_switch} < {w}");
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
        let laws: [&Law; 1] = [&law];
        let (c, s) = held_corner(&laws, &robot, x, (0, 1), &d, &cs);
        for k in cs {
            assert!(leg_score(&laws, &robot, x, &[k], &d) <= s);
        }
        assert_eq!(
            search_plan(&laws, &robot, x, 1, &d, &cs, None),
            (vec![c], s)
        );
    }

    #[test]
    fn the_moves_cover_every_switch_then_the_blocks() {
        let m: Vec<(usize, usize)> = moves(5).collect();
        assert_eq!(&m[..4], &[(1, 5), (2, 5), (3, 5), (4, 5)]);
        // blocks of 8, 4, 2 over 5 steps: (0,5); (0,4),(4,5); (0,2),(2,4),(4,5).
        assert_eq!(&m[4..], &[(0, 5), (0, 4), (4, 5), (0, 2), (2, 4), (4, 5)]);
        assert!(moves(1).eq([(0, 1), (0, 1), (0, 1)]));
    }
}
