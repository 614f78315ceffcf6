//! Monte-Carlo rollouts of a certified strategy in the batch simulator: `N` robots start uniform
//! in X0, follow the strategy's skills (switching after each `H_k`) under bounded noise of a
//! chosen process ([`super::rollout_noise::NoiseKind`]: i.i.d. uniform, held or switching box
//! corners, or the adversary of [`super::rollout_adversary`], which plans every robot's noise
//! through the strategy to take it farthest outside one of the certified sets), and for each
//! robot the labels are fed to the task's DFA (read by kind, see [`super::labels`]). Each robot is checked against the time semantics ([`super::semantics`]):
//! the DFA must be in the certified state at every step and accept at the end; collisions
//! (obstacles touched, workspace left) and states outside the certified set of their step are
//! counted, per step and per leg, with the departures from the sets measured three ways (the
//! 3-D set in scaled coordinates, the position projection, the heading range). Robots are
//! stepped together (the skill evaluated in parallel batches) with one noise stream per robot.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::outcome::ChosenLeg;
use super::rollout_adversary::adversary_plans;
use super::rollout_noise::{corners, NoiseKind, RobotNoise};
use super::semantics::expected_states;
use super::verifier::ComposeSkill;
use super::ComposeError;
use crate::dfa::Dfa;
use crate::dynamics::noise::seeded_rng;
use crate::dynamics::{step_projected, Input, State};
use crate::geometry::relation::convex_distance;
use crate::reach::{project, Progress, ReachSet};
use crate::scenario::{InitialSet, Scenario};

/// One leg as the simulator runs it.
#[derive(Debug, Clone)]
pub struct PlanLeg {
    /// The leg (kind, skill index, horizon, states).
    pub leg: ChosenLeg,
    /// The certified sets R̄_1..R̄_H (empty: containment not checked for this leg).
    pub sets: Vec<ReachSet>,
}

/// Rollout settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RolloutConfig {
    /// N.
    pub robots: usize,
    /// Seed of the initial states and noise.
    pub seed: u64,
    /// The noise process (its values always within `[−V, V]³`).
    pub noise: NoiseKind,
    /// How many trajectories to return (the first ones).
    pub keep: usize,
}

/// The first robot that departed from the certified DFA run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FirstDeparture {
    /// The robot.
    pub robot: usize,
    /// The step.
    pub step: usize,
    /// The certified state.
    pub expected: usize,
    /// The state reached (`None`: a pruned letter).
    pub found: Option<usize>,
}

/// How far robots left the certified sets, by one measure.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct SetDepartures {
    /// Robots that were outside at some step.
    pub robots: usize,
    /// The first step at which some robot was outside (`None`: none ever was).
    pub first_step: Option<usize>,
    /// The largest distance outside over every robot and step (0 when none was outside).
    pub max_distance: f64,
}

impl SetDepartures {
    fn add(&mut self, step: usize, outside: usize, max: f64) {
        if outside > 0 && self.first_step.is_none() {
            self.first_step = Some(step);
        }
        self.max_distance = self.max_distance.max(max);
    }
}

/// Counts at one step `t` (robots outside at this step; task departures first seen at it).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StepCounts {
    /// The global step `t` (1..F).
    pub step: usize,
    /// The leg (index into the strategy).
    pub leg: usize,
    /// The step within the leg (1..H_k).
    pub leg_step: usize,
    /// Robots outside the certified set R̄_t (3-D, scaled coordinates).
    pub outside: usize,
    /// Robots whose position is outside the set's position projection.
    pub outside_position: usize,
    /// Robots whose heading is outside the set's heading range.
    pub outside_heading: usize,
    /// Robots whose DFA run first departed from the certified one at this step.
    pub task_departures: usize,
    /// Robots that first touched an obstacle or left the workspace at this step.
    pub collisions: usize,
}

/// Counts over the robots.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RolloutStats {
    /// The noise process.
    pub noise: NoiseKind,
    /// N.
    pub robots: usize,
    /// F.
    pub steps: usize,
    /// Robots whose word the DFA accepts at the end.
    pub accepted: usize,
    /// Robots that touched an obstacle or left the workspace.
    pub collisions: usize,
    /// Robots whose DFA run departed from the certified one.
    pub departures: usize,
    /// Robots with some state outside the certified set of its step.
    pub outside_sets: usize,
    /// Robots with a collision, a departure or no acceptance (task violations).
    pub violations: usize,
    /// Departures from the 3-D sets (distance in the certificate's scaled coordinates).
    pub set_departures: SetDepartures,
    /// Departures from the sets' position projections (metres outside the padded polygon).
    pub position_departures: SetDepartures,
    /// Departures from the sets' heading ranges (radians outside the padded range).
    pub heading_departures: SetDepartures,
    /// Per step `t = 1..F`.
    pub per_step: Vec<StepCounts>,
    /// Per leg: robots outside one of the leg's sets at some step.
    pub per_leg_outside: Vec<usize>,
    /// The first departure, if any.
    pub first_departure: Option<FirstDeparture>,
    /// The kept trajectories, `keep × (F + 1)` states.
    pub trajectories: Vec<Vec<State>>,
}

/// Estimated bytes held per robot (state, noise stream, per-leg flags and distances).
pub const ROBOT_BYTES: u128 = 512;

/// Runs the rollouts.
pub fn rollout(
    scenario: &Scenario,
    skills: &[ComposeSkill],
    dfa: &Dfa,
    plan: &[PlanLeg],
    init: &InitialSet,
    cfg: &RolloutConfig,
) -> Result<RolloutStats, ComposeError> {
    rollout_reporting(scenario, skills, dfa, plan, init, cfg, &mut |_, _| true)
}

/// [`rollout`], with `progress(what, done, total)` called while the adversary plans (robots
/// planned per phase, [`super::rollout_adversary::PHASES`]); `false` from it stops the run with
/// [`ComposeError::Interrupted`].
pub fn rollout_reporting(
    scenario: &Scenario,
    skills: &[ComposeSkill],
    dfa: &Dfa,
    plan: &[PlanLeg],
    init: &InitialSet,
    cfg: &RolloutConfig,
    progress: &mut dyn FnMut(&str, Progress) -> bool,
) -> Result<RolloutStats, ComposeError> {
    if cfg.robots == 0 {
        return Err(ComposeError::param("robots", ">= 1", cfg.robots));
    }
    crate::limits::check_memory("rollouts", cfg.robots as u128, ROBOT_BYTES, 0)?;
    for p in plan {
        if let Some(s) = p.leg.skill {
            if s >= skills.len() {
                return Err(ComposeError::OutOfRange {
                    what: "skill",
                    index: s,
                    count: skills.len(),
                });
            }
        }
    }
    let n = cfg.robots;
    let robot = *scenario.robot();
    let layout = scenario.layout();
    let legs: Vec<ChosenLeg> = plan.iter().map(|p| p.leg.clone()).collect();
    let expected = expected_states(dfa, &legs);
    let f = expected.len() - 1;
    // Initial states and noise streams, one per robot.
    let mut x: Vec<State> = (0..n)
        .into_par_iter()
        .map(|i| init.sample_one(&mut seeded_rng(cfg.seed, 2 * i as u64)))
        .collect();
    let mut noise: Vec<RobotNoise> = (0..n)
        .map(|i| RobotNoise::new(cfg.noise, robot.noise_bound, f, cfg.seed, 2 * i as u64 + 1))
        .collect();
    let box_corners = corners(robot.noise_bound);
    let mut planned: Vec<Vec<State>> = vec![Vec::new(); n];
    // Region index → DFA proposition bit.
    let names = layout.region_names();
    let bit: Vec<u64> = names.iter().map(|nm| dfa.letter([nm.as_str()])).collect();
    let letter = |s: &State| -> u64 {
        let l = layout.label_by_kind([s[0], s[1]], robot.radius);
        (0..names.len())
            .filter(|&i| l >> i & 1 == 1)
            .fold(0, |a, i| a | bit[i])
    };
    let avoid = scenario.obstacle_mask();
    let mut q: Vec<Option<usize>> = vec![Some(dfa.initial()); n];
    let mut departed: Vec<Option<(usize, Option<usize>)>> = vec![None; n];
    let mut collided = vec![false; n];
    let mut outside = vec![false; n];
    let mut pos_out = vec![false; n];
    let mut head_out = vec![false; n];
    let mut kept: Vec<Vec<State>> = x.iter().take(cfg.keep).map(|s| vec![*s]).collect();
    let mut t = 0;
    let mut observe = |t: usize, x: &[State], q: &mut [Option<usize>]| {
        let (mut dep, mut col) = (0, 0);
        let results: Vec<(Option<usize>, bool)> = x
            .par_iter()
            .zip(q.par_iter())
            .map(|(s, qi)| {
                let next = qi.and_then(|c| dfa.step(c, letter(s)).ok().flatten());
                (next, layout.in_collision([s[0], s[1]], avoid, robot.radius))
            })
            .collect();
        for (i, (next, coll)) in results.into_iter().enumerate() {
            q[i] = next;
            if coll && !collided[i] {
                col += 1;
            }
            collided[i] |= coll;
            if departed[i].is_none() && !next.is_some_and(|s| expected[t].admits(s)) {
                departed[i] = Some((t, next));
                dep += 1;
            }
        }
        (dep, col)
    };
    // Step 0 (x_0 in X0): departures and collisions there count in the totals only.
    observe(0, &x, &mut q);
    let mut u: Vec<Input> = vec![[0.0; 2]; n];
    let mut per_step = Vec::with_capacity(f);
    let mut per_leg_outside = vec![0usize; plan.len()];
    let mut outside_leg = vec![false; n];
    let (mut in_set, mut in_pos, mut in_head) = (
        SetDepartures::default(),
        SetDepartures::default(),
        SetDepartures::default(),
    );
    // The adversary plans each robot's noise through the whole strategy before the first step
    // (the closed loop is deterministic under it, so the plan is followed exactly).
    let adversarial =
        cfg.noise == NoiseKind::Adversarial && plan.iter().any(|p| !p.sets.is_empty());
    if adversarial {
        planned = adversary_plans(skills, plan, &robot, &x, &box_corners, progress)?;
    }
    for (k, p) in plan.iter().enumerate() {
        let Some(s) = p.leg.skill else { continue };
        let law = skills[s].law.as_ref();
        outside_leg.iter_mut().for_each(|o| *o = false);
        for h in 1..=p.leg.horizon {
            t += 1;
            crate::limits::check_interrupt()?;
            let set = p.sets.get(h - 1);
            x.par_chunks(1024)
                .zip(u.par_chunks_mut(1024))
                .for_each(|(xs, us)| law.inputs(xs, us));
            x.par_iter_mut()
                .zip(u.par_iter())
                .zip(noise.par_iter_mut())
                .zip(planned.par_iter())
                .for_each(|(((xi, ui), ni), seq)| {
                    let v = if adversarial {
                        seq.get(t - 1).copied().unwrap_or([0.0; 3])
                    } else {
                        ni.at(t)
                    };
                    *xi = step_projected(*xi, *ui, v, &robot);
                });
            if let Some(i) = x.iter().position(|s| !s.iter().all(|c| c.is_finite())) {
                return Err(ComposeError::Skill {
                    skill: skills[s].name.clone(),
                    reason: format!("robot {i} diverged at step {t}: {:?}", x[i]),
                });
            }
            let mut counts = StepCounts {
                step: t,
                leg: k,
                leg_step: h,
                outside: 0,
                outside_position: 0,
                outside_heading: 0,
                task_departures: 0,
                collisions: 0,
            };
            if let Some(set) = set {
                let m = measure(set, &x);
                for (i, o) in m.outside.iter().enumerate() {
                    outside[i] |= *o;
                    outside_leg[i] |= *o;
                }
                counts.outside = m.outside.iter().filter(|o| **o).count();
                counts.outside_position = m.position.iter().filter(|d| **d > 0.0).count();
                counts.outside_heading = m.heading.iter().filter(|d| **d > 0.0).count();
                in_set.add(t, counts.outside, m.set_max);
                in_pos.add(
                    t,
                    counts.outside_position,
                    m.position.iter().copied().fold(0.0, f64::max),
                );
                in_head.add(
                    t,
                    counts.outside_heading,
                    m.heading.iter().copied().fold(0.0, f64::max),
                );
                for (i, d) in m.position.iter().enumerate() {
                    pos_out[i] |= *d > 0.0;
                }
                for (i, d) in m.heading.iter().enumerate() {
                    head_out[i] |= *d > 0.0;
                }
            }
            let (dep, col) = observe(t, &x, &mut q);
            counts.task_departures = dep;
            counts.collisions = col;
            per_step.push(counts);
            for (r, traj) in kept.iter_mut().enumerate() {
                traj.push(x[r]);
            }
        }
        per_leg_outside[k] = outside_leg.iter().filter(|o| **o).count();
    }
    in_set.robots = outside.iter().filter(|o| **o).count();
    in_pos.robots = pos_out.iter().filter(|o| **o).count();
    in_head.robots = head_out.iter().filter(|o| **o).count();
    debug_assert_eq!(t, f);
    let accepted: Vec<bool> = q
        .iter()
        .map(|qi| qi.is_some_and(|s| dfa.is_accepting(s)))
        .collect();
    let first = departed.iter().enumerate().find_map(|(i, d)| {
        d.map(|(step, found)| FirstDeparture {
            robot: i,
            step,
            expected: expected[step].state,
            found,
        })
    });
    let violations = (0..n)
        .filter(|&i| collided[i] || departed[i].is_some() || !accepted[i])
        .count();
    Ok(RolloutStats {
        noise: cfg.noise,
        robots: n,
        steps: f,
        accepted: accepted.iter().filter(|a| **a).count(),
        collisions: collided.iter().filter(|c| **c).count(),
        departures: departed.iter().filter(|d| d.is_some()).count(),
        outside_sets: outside.iter().filter(|o| **o).count(),
        violations,
        set_departures: in_set,
        position_departures: in_pos,
        heading_departures: in_head,
        per_step,
        per_leg_outside,
        first_departure: first,
        trajectories: kept,
    })
}

/// Per robot at one step: outside the 3-D set, and the distances outside the position
/// projection and the heading range (0 inside), with the largest 3-D distance outside.
struct Measured {
    outside: Vec<bool>,
    position: Vec<f64>,
    heading: Vec<f64>,
    set_max: f64,
}

fn measure(set: &ReachSet, x: &[State]) -> Measured {
    let proj = project(set);
    let (lo, hi) = set.heading_range();
    let rows: Vec<(bool, f64, f64, f64)> = x
        .par_iter()
        .map(|s| {
            let inside = set.contains(*s);
            let d3 = match (inside, set) {
                (true, _) => 0.0,
                (false, ReachSet::Padded(p)) => p.signed_distance(*s).max(0.0),
                (false, ReachSet::Box(_)) => 0.0,
            };
            let dp = (convex_distance(&proj.polygon, &[[s[0], s[1]]]) - proj.padding).max(0.0);
            let dh = (lo - s[2]).max(s[2] - hi).max(0.0);
            (!inside, dp, dh, d3)
        })
        .collect();
    Measured {
        outside: rows.iter().map(|r| r.0).collect(),
        position: rows.iter().map(|r| r.1).collect(),
        heading: rows.iter().map(|r| r.2).collect(),
        set_max: rows.iter().map(|r| r.3).fold(0.0, f64::max),
    }
}
