//! Probes of `proven` mode: a few sampled *real* trajectories (starts in X0, admissible noise,
//! the implementation's skill and exact dynamics) carried along the strategy beside the proven
//! pieces, which refute a candidate leg before its proof is run.
//!
//! Why this never changes what is certified: a refuted leg is a failed attempt, as an unproven
//! one is; only a leg the proof engine established is ever certified, and `check` re-runs the
//! same deterministic probes and proofs. Why a refuted leg could not have been proven: a probe
//! is a real trajectory, so at every step it lies in one of the proof's pieces (induction over
//! the proven legs before it); if at step `t` it is in neither the stay nor the reach guard and
//! has not been in the reach guard at an earlier step `≥ min_steps` (where the proof could have
//! ended), the piece containing it fails both guards at `t` and every half it is split into does
//! too, so the proof exhausts its budget; a probe never in the reach guard by H̄ means the proof
//! cannot end by H̄. The guard tests on a probe are those of the proof on a zero-width piece
//! (its projection padded only by the rounding disc), so the one loss is a probe within that
//! rounding of a boundary: the search then skips a candidate the proof might barely have
//! proven — completeness, never soundness.
//!
//! The probes also give a lower bound on the horizon the proof would establish
//! ([`ProbeOutcome::Passed::horizon`], the ordering of `best`'s lazy search): the proof ends at the
//! first step `t ≥ min_steps` where the reach guard holds on every piece; a probe lies in one of
//! them, so at that step the guard holds at the probe's (exact) state. The bound is the first
//! step `≥ min_steps` at which the reach guard *may* hold at every probe: tested on the probe's
//! position padded by [`BOUND_SLACK`] (far above the rounding of a float trajectory against the
//! exact one), a region left undetermined by that disc taking either value, the workspace
//! ignored. Any test that can only say "may hold" more often keeps the bound below the proof's
//! horizon; the bound never decides a leg, only when its proof is run.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::ComposeError;
use crate::dynamics::{step_projected, RobotParams, State};
use crate::geometry::Layout;
use crate::policy::Skill;
use crate::proof::Piece;
use crate::reach::{check_answers, guard_on_set, BoxSet, Dnf, Guard, Projection, RegionAnswer};

/// Probes carried along a strategy (X0's 8 corners, its centre and seeded uniform starts).
pub const PROBES: usize = 64;

/// The slack (metres) of the "may hold" test behind the horizon bound: a probe within it of a
/// region's boundary counts as possibly on either side.
pub const BOUND_SLACK: f64 = 1e-6;

/// The probes from X0: its corners and centre first, then seeded uniform starts.
pub fn initial_probes(x0: &BoxSet, seed: u64) -> Vec<State> {
    let (lo, hi) = (x0.lower(), x0.upper());
    let mut out: Vec<State> = (0..8)
        .map(|c| [0, 1, 2].map(|i| if c >> i & 1 == 1 { hi[i] } else { lo[i] }))
        .collect();
    out.push([0, 1, 2].map(|i| 0.5 * (lo[i] + hi[i])));
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    while out.len() < PROBES {
        out.push([0, 1, 2].map(|i| lo[i] + (hi[i] - lo[i]) * rng.random::<f64>()));
    }
    out
}

/// What the probes say about a leg.
#[derive(Debug, Clone, PartialEq)]
pub enum ProbeOutcome {
    /// No probe refutes it: their states at every step (`states[t - 1][k]`, probe `k` after
    /// `t` steps), to carry the probes past the leg's proven horizon.
    Passed {
        /// Per step, the probes' states.
        states: Vec<Vec<State>>,
        /// A lower bound on the horizon the proof can establish (see the module docs): the first
        /// step `≥ min_steps` where the reach guard may hold at every probe (`max_steps` when
        /// there is none: the proof then cannot end either).
        horizon: usize,
    },
    /// A probe refutes the leg: the proof cannot establish it.
    Refuted {
        /// The step.
        step: usize,
        /// Why, naming the probe and its state.
        reason: String,
    },
}

/// A guard on one point, as the proof tests it on a zero-width piece.
fn holds(layout: &Layout, guard: &Dnf, x: State) -> bool {
    let checks = check_answers(layout, 0.0, &Piece::from_box(x, x).project());
    guard_on_set(guard, &checks).holds()
}

/// Whether `guard` may hold at `x`: some label assignment consistent with the regions' answers
/// on `x`'s position padded by [`BOUND_SLACK`] satisfies it (too many undetermined regions to
/// enumerate: it may).
fn may_hold(layout: &Layout, guard: &Dnf, x: State) -> bool {
    let disc = Projection {
        polygon: vec![[x[0], x[1]]],
        padding: BOUND_SLACK,
    };
    let answers = check_answers(layout, 0.0, &disc).answers;
    let free: Vec<usize> = (0..answers.len())
        .filter(|&j| answers[j] == RegionAnswer::Undetermined)
        .collect();
    if free.len() > crate::reach::guard::MAX_UNDETERMINED {
        return true;
    }
    let mut label: Vec<bool> = answers.iter().map(|a| *a == RegionAnswer::Inside).collect();
    (0u32..(1u32 << free.len())).any(|bits| {
        for (k, &j) in free.iter().enumerate() {
            label[j] = bits >> k & 1 == 1;
        }
        guard.eval(&label)
    })
}

/// Runs the probes `start` through one leg (`stay`, `reach`, `min_steps..=max_steps` as in
/// [`crate::proof::prove_leg`]) under `skill` (named `name`) with seeded noise: half the probes draw i.i.d.
/// uniform noise in `[−V, V]³`, half hold one random corner of it (the worst cases of
/// issue 15 are corner sequences).
#[allow(clippy::too_many_arguments)]
pub fn run_probes(
    layout: &Layout,
    name: &str,
    skill: &Skill,
    robot: &RobotParams,
    start: &[State],
    stay: &Dnf,
    reach: &Dnf,
    min_steps: usize,
    max_steps: usize,
    seed: u64,
) -> Result<ProbeOutcome, ComposeError> {
    let v = robot.noise_bound;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let corners: Vec<State> = start
        .iter()
        .map(|_| [0, 1, 2].map(|_| if rng.random::<bool>() { v } else { -v }))
        .collect();
    let mut x: Vec<State> = start.to_vec();
    let mut reached = vec![false; x.len()];
    let mut states = Vec::with_capacity(max_steps);
    let mut horizon = None;
    for t in 1..=max_steps {
        let flat: Vec<f64> = x.iter().flatten().copied().collect();
        let u = skill
            .skill_action(&flat, [robot.u1_max, robot.u2_max])
            .map_err(|e| ComposeError::Skill {
                skill: name.to_string(),
                reason: e.to_string(),
            })?;
        for (k, s) in x.iter_mut().enumerate() {
            let nu = if k % 2 == 0 {
                [0, 1, 2].map(|_| v * (2.0 * rng.random::<f64>() - 1.0))
            } else {
                corners[k]
            };
            *s = step_projected(*s, [u[2 * k], u[2 * k + 1]], nu, robot);
        }
        for (k, s) in x.iter().enumerate() {
            if reached[k] {
                continue;
            }
            let in_reach = holds(layout, reach, *s);
            if in_reach && t >= min_steps {
                reached[k] = true;
            } else if !in_reach && !holds(layout, stay, *s) {
                return Ok(ProbeOutcome::Refuted {
                    step: t,
                    reason: format!(
                        "refuted by probe {k} (a sampled trajectory, at ({:.3}, {:.3}, {:.3})): \
                         in neither the stay nor the reach guard at step {t}",
                        s[0], s[1], s[2]
                    ),
                });
            }
        }
        if horizon.is_none() && t >= min_steps && x.iter().all(|s| may_hold(layout, reach, *s)) {
            horizon = Some(t);
        }
        states.push(x.clone());
    }
    if let Some(k) = reached.iter().position(|r| !r) {
        return Ok(ProbeOutcome::Refuted {
            step: max_steps,
            reason: format!("refuted by probe {k} (a sampled trajectory): not in the reach guard by step {max_steps}"),
        });
    }
    Ok(ProbeOutcome::Passed {
        states,
        horizon: horizon.unwrap_or(max_steps),
    })
}
