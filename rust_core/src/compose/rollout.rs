//! Monte-Carlo rollouts of a certified strategy in the batch simulator: `N` robots start uniform
//! in X0, follow the strategy's skills (switching after each `H_k`) under uniform noise in the
//! bound, and for each robot the labels are fed to the task's DFA (read by kind, see
//! [`super::labels`]). Each robot is checked against the time semantics ([`super::semantics`]):
//! the DFA must be in the certified state at every step and accept at the end; collisions
//! (obstacles touched, workspace left) and states outside the certified set of their step are
//! counted. Robots are stepped together (the skill evaluated in parallel batches) with one noise
//! stream per robot.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::outcome::ChosenLeg;
use super::semantics::expected_states;
use super::verifier::ComposeSkill;
use super::ComposeError;
use crate::dfa::Dfa;
use crate::dynamics::noise::{seeded_rng, NoiseSource};
use crate::dynamics::{step_projected, Input, State};
use crate::reach::ReachSet;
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
    /// Whether to apply the noise (uniform in [−V, V]³).
    pub noise: bool,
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

/// Counts over the robots.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RolloutStats {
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
    /// Robots with a collision, a departure or no acceptance.
    pub violations: usize,
    /// The first departure, if any.
    pub first_departure: Option<FirstDeparture>,
    /// The kept trajectories, `keep × (F + 1)` states.
    pub trajectories: Vec<Vec<State>>,
}

/// Runs the rollouts.
pub fn rollout(
    scenario: &Scenario,
    skills: &[ComposeSkill],
    dfa: &Dfa,
    plan: &[PlanLeg],
    init: &InitialSet,
    cfg: &RolloutConfig,
) -> Result<RolloutStats, ComposeError> {
    if cfg.robots == 0 {
        return Err(ComposeError::param("robots", ">= 1", cfg.robots));
    }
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
    let mut noise: Vec<NoiseSource> = (0..n)
        .map(|i| NoiseSource::new(cfg.seed, 2 * i as u64 + 1, robot.noise_bound))
        .collect();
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
    let mut kept: Vec<Vec<State>> = x.iter().take(cfg.keep).map(|s| vec![*s]).collect();
    let mut t = 0;
    let mut observe = |t: usize, x: &[State], q: &mut [Option<usize>]| {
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
            collided[i] |= coll;
            if departed[i].is_none() && !next.is_some_and(|s| expected[t].admits(s)) {
                departed[i] = Some((t, next));
            }
        }
    };
    observe(0, &x, &mut q);
    let mut u: Vec<Input> = vec![[0.0; 2]; n];
    for p in plan {
        let Some(s) = p.leg.skill else { continue };
        let law = skills[s].law.as_ref();
        for h in 1..=p.leg.horizon {
            t += 1;
            x.par_chunks(1024)
                .zip(u.par_chunks_mut(1024))
                .for_each(|(xs, us)| law.inputs(xs, us));
            x.par_iter_mut()
                .zip(u.par_iter())
                .zip(noise.par_iter_mut())
                .for_each(|((xi, ui), ni)| {
                    let v = if cfg.noise { ni.sample() } else { [0.0; 3] };
                    *xi = step_projected(*xi, *ui, v, &robot);
                });
            if let Some(i) = x.iter().position(|s| !s.iter().all(|c| c.is_finite())) {
                return Err(ComposeError::Skill {
                    skill: skills[s].name.clone(),
                    reason: format!("robot {i} diverged at step {t}: {:?}", x[i]),
                });
            }
            if let Some(set) = p.sets.get(h - 1) {
                let out: Vec<bool> = x.par_iter().map(|s| !set.contains(*s)).collect();
                for (o, b) in outside.iter_mut().zip(out) {
                    *o |= b;
                }
            }
            observe(t, &x, &mut q);
            for (k, traj) in kept.iter_mut().enumerate() {
                traj.push(x[k]);
            }
        }
    }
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
        robots: n,
        steps: f,
        accepted: accepted.iter().filter(|a| **a).count(),
        collisions: collided.iter().filter(|c| **c).count(),
        departures: departed.iter().filter(|d| d.is_some()).count(),
        outside_sets: outside.iter().filter(|o| **o).count(),
        violations,
        first_departure: first,
        trajectories: kept,
    })
}
