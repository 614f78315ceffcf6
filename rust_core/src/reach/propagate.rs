//! The propagation modes and [`run`], which decides one DFA transition.
//!
//! * [`Mode::Segment`] (default; the paper's experiments): `M` samples drawn uniformly from the
//!   input set once, propagated step by step through the closed loop with sampled noise
//!   `ν ~ U[−V, V]³`; `R̄_t = H(x_t^i) ⊕ B(ε)`. The next transition samples afresh from R̄_H.
//! * [`Mode::Step`] (the method section's text; the mode with a finite-sample theorem): fresh
//!   uniform samples from R̄_{t−1} at every step, mapped by the noise-free closed-loop step `g`;
//!   the noise is added exactly: `R̄_t = H(g(x_i)) ⊕ [−V, V]³ ⊕ B(ε)`.
//! * [`Mode::Trajectory`] (plain RandUP): as `segment`, but a chained transition continues the
//!   same particles ([`Start::Particles`]) instead of resampling.
//!
//! All hulls, paddings and bounds live in the scaled coordinates of [`Scaling`].
//!
//! Time semantics of [`run`]: for `t = 1, 2, …, H̄` the set R̄_t is computed; the first `t` whose
//! set satisfies the reach guard is the horizon H (verified); otherwise the set must satisfy the
//! stay guard, or the run stops with the failing step, the regions and the check. Without a
//! self-loop (no stay guard) only H = 1 can verify. With `check_initial`, the input set R̄_0
//! must satisfy the stay guard too (the paper's eq. (5) ranges over `t ∈ [0, H−1]`); the default
//! is `false` because the composer's time semantics decides whether the input set was already
//! checked as the previous transition's R̄_H (it then satisfied that transition's reach guard).

use std::time::Instant;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::check::{check_set, guard_on_set};
use super::error::{check_finite, ReachError};
use super::guard::Guard;
use super::hull::Hull;
use super::law::FeedbackLaw;
use super::lipschitz_source::{LipschitzOptions, LipschitzSource, LocalConstants, LocalStep};
use super::probability::{
    closed_loop_lipschitz, combine, delta_lipschitz, set_constants, PaperConvention, StepBound,
    PAPER_CONFIDENCE,
};
use super::project::project;
use super::sample::{sample_set, stream_id, CHUNK};
use super::scaling::Scaling;
use super::set::{PaddedHull, ReachSet};
use super::verdict::{FailedCheck, ProbabilityReport, ReachResult, StepRecord, Timings, Verdict};
use crate::dynamics::noise::NoiseSource;
use crate::dynamics::{step_projected_many, Input, RobotParams, State};
use crate::geometry::Layout;
use crate::limits;

/// Stream purposes (see [`stream_id`]).
const SAMPLING: u64 = 1;
const NOISE: u64 = 2;

/// How samples are propagated (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    /// Sample once per transition, propagate with sampled noise.
    #[default]
    Segment,
    /// Resample every step; noise box added exactly.
    Step,
    /// Same particles through the whole strategy.
    Trajectory,
    /// Not a sampled mode: the composer proves every leg on pieces of X0 with the proof engine
    /// (`crate::compose::proof_runner`, `crate::proof`); [`run`] refuses it.
    Proven,
}

impl Mode {
    /// Parses `"segment"`, `"step"`, `"trajectory"` or `"proven"`.
    pub fn parse(name: &str) -> Result<Self, ReachError> {
        match name {
            "segment" => Ok(Self::Segment),
            "step" => Ok(Self::Step),
            "trajectory" => Ok(Self::Trajectory),
            "proven" => Ok(Self::Proven),
            _ => Err(ReachError::UnknownMode {
                name: name.to_string(),
            }),
        }
    }

    /// The mode's name.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Segment => "segment",
            Self::Step => "step",
            Self::Trajectory => "trajectory",
            Self::Proven => "proven",
        }
    }
}

/// Estimated bytes held per sample during a run (state, input, scaled copy, hull pre-filter).
pub const SAMPLE_BYTES: u128 = 160;

/// Parameters of a run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ReachParams {
    /// `M`, samples per set (≥ 1).
    pub num_samples: usize,
    /// `ε`, the padding radius in scaled coordinates (> 0).
    pub epsilon: f64,
    /// `H̄`, the horizon bound (≥ 1).
    pub horizon: usize,
    /// The propagation mode.
    pub mode: Mode,
    /// Seed of every random stream of the run (use a different seed per transition).
    pub seed: u64,
    /// The state scaling.
    pub scaling: Scaling,
    /// Whether R̄_0 must satisfy the stay guard (see the module docs).
    pub check_initial: bool,
    /// The per-set confidence of the paper's convention (segment/trajectory modes).
    pub confidence: f64,
}

impl Default for ReachParams {
    fn default() -> Self {
        Self {
            num_samples: 600_000,
            epsilon: 0.03,
            horizon: 50,
            mode: Mode::Segment,
            seed: 0,
            scaling: Scaling::default(),
            check_initial: false,
            confidence: PAPER_CONFIDENCE,
        }
    }
}

impl ReachParams {
    /// Checks every field's range.
    pub fn validate(&self) -> Result<(), ReachError> {
        if self.num_samples < 1 {
            return Err(ReachError::param("num_samples", ">= 1", self.num_samples));
        }
        if !(self.epsilon.is_finite() && self.epsilon > 0.0) {
            return Err(ReachError::param("epsilon", "finite and > 0", self.epsilon));
        }
        if self.horizon < 1 {
            return Err(ReachError::param("horizon", ">= 1", self.horizon));
        }
        limits::check_fixed(
            "horizon",
            self.horizon as u128,
            limits::MAX_HORIZON as u128,
            "a leg not reached in that many steps will not be certified by running longer",
        )?;
        // Particles, their inputs, scaled copies and the hull pre-filter's work arrays.
        limits::check_memory("samples", self.num_samples as u128, SAMPLE_BYTES, 0)?;
        if !(self.confidence > 0.0 && self.confidence <= 1.0) {
            return Err(ReachError::param(
                "confidence",
                "in (0, 1]",
                self.confidence,
            ));
        }
        self.scaling.validate()
    }
}

/// Where a transition starts.
#[derive(Debug, Clone)]
pub enum Start {
    /// A set to sample from (box or padded hull).
    Set(ReachSet),
    /// `trajectory` mode only: the particles of the previous transition.
    Particles(Vec<State>),
}

/// The two guards of a DFA transition `q → q'`.
#[derive(Clone, Copy)]
pub struct Transition<'a> {
    /// `X_{q→q}`, or `None` when `q` has no self-loop.
    pub stay: Option<&'a dyn Guard>,
    /// `X_{q→q'}`.
    pub reach: &'a dyn Guard,
}

/// The fixed context of a run: the closed loop and the regions.
#[derive(Clone, Copy)]
pub struct System<'a> {
    /// The robot (input bounds, τ, noise bound V, radius).
    pub robot: &'a RobotParams,
    /// The feedback law.
    pub law: &'a dyn FeedbackLaw,
    /// The workspace and regions (labels in its order).
    pub layout: &'a Layout,
}

/// What the progress callback sees each step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    /// The step about to be computed.
    pub step: usize,
    /// H̄.
    pub horizon: usize,
    /// Seconds since the run started.
    pub elapsed: f64,
}

/// Decides one transition (see the module docs). `progress` is called before every step; when
/// it returns `false` the run stops with [`ReachError::Cancelled`].
pub fn run(
    system: System<'_>,
    start: &Start,
    transition: Transition<'_>,
    params: &ReachParams,
    progress: &mut dyn FnMut(Progress) -> bool,
) -> Result<ReachResult, ReachError> {
    run_with(
        system,
        start,
        transition,
        params,
        &LipschitzOptions::default(),
        progress,
    )
}

/// [`run`] with the choice of step mode's Lipschitz constant ([`LipschitzOptions`]; other modes
/// ignore it). With [`LipschitzSource::Local`] a law without a local bound is
/// [`ReachError::InvalidParam`] naming `lipschitz.source`.
pub fn run_with(
    system: System<'_>,
    start: &Start,
    transition: Transition<'_>,
    params: &ReachParams,
    lipschitz: &LipschitzOptions,
    progress: &mut dyn FnMut(Progress) -> bool,
) -> Result<ReachResult, ReachError> {
    params.validate()?;
    lipschitz.validate()?;
    if params.mode == Mode::Proven {
        return Err(ReachError::ModeMismatch {
            mode: "proven",
            start: "a sampled run",
            hint: "proven legs are decided by the proof engine (skillweave verify --mode proven)",
        });
    }
    if params.mode == Mode::Step && !system.law.exact() {
        return Err(ReachError::param(
            "precision",
            "\"f64\" in step mode (the finite-sample theorem needs the Lipschitz bound of the \
             exact map; use f32 with segment or trajectory mode)",
            format!("a law not evaluated in f64 ({})", system.law.name()),
        ));
    }
    system.robot.validate()?;
    system.law.check_system(system.robot, system.layout)?;
    let t_run = Instant::now();
    let mut tm = Timings::default();
    let s = params.scaling;
    let names = system.layout.region_names();
    let radius = system.robot.radius;
    let noise_half = {
        let v = system.robot.noise_bound;
        let d = s.diag();
        [v * d[0], v * d[1], v * d[2]]
    };
    match (params.mode, start) {
        (Mode::Trajectory, _) | (_, Start::Set(_)) => {}
        (m, Start::Particles(_)) => {
            return Err(ReachError::ModeMismatch {
                mode: m.as_str(),
                start: "particles",
                hint: "segment and step modes sample from a set: pass the previous final_set",
            })
        }
    }
    if let Start::Set(ReachSet::Padded(p)) = start {
        if p.scaling() != s {
            return Err(ReachError::param(
                "scaling",
                "equal to the input set's scaling",
                format!("{s:?} (the set has {:?})", p.scaling()),
            ));
        }
    }
    let pad = |hull: Hull| PaddedHull::new(hull, params.epsilon, s).map(ReachSet::Padded);

    // The input set as a set (for the initial check and step mode).
    let mut current: ReachSet = match start {
        Start::Set(set) => set.clone(),
        Start::Particles(p) => {
            if p.is_empty() {
                return Err(ReachError::Empty { what: "particles" });
            }
            check_finite("particles", p)?;
            let t = Instant::now();
            let h = Hull::of_points(&s.scaled_points(p))?;
            tm.hull += t.elapsed().as_secs_f64();
            pad(h)?
        }
    };
    let mut steps: Vec<StepRecord> = Vec::new();
    let mut verdict = None;
    if params.check_initial {
        if let Some(stay) = transition.stay {
            let t = Instant::now();
            let projection = project(&current);
            let checks = check_set(system.layout, radius, &projection);
            let outcome = guard_on_set(stay, &checks);
            tm.checks += t.elapsed().as_secs_f64();
            if !outcome.holds() {
                verdict = Some(Verdict::failed(0, FailedCheck::Initial, &outcome, &names));
            }
            steps.push(StepRecord {
                step: 0,
                set: current.clone(),
                projection,
                checks,
                stay: Some(outcome),
                reach: None,
                acceptance: None,
            });
        }
    }

    // Particles for segment/trajectory.
    let mut particles: Vec<State> = Vec::new();
    if params.mode != Mode::Step && verdict.is_none() {
        particles = match start {
            Start::Particles(p) => p.clone(),
            Start::Set(set) => {
                let t = Instant::now();
                let (x, _) = sample_set(
                    set,
                    params.num_samples,
                    params.seed,
                    stream_id(SAMPLING, 0, 0),
                );
                tm.sampling += t.elapsed().as_secs_f64();
                x
            }
        };
    }

    let law_l = system.law.lipschitz_bound();
    let big_l = law_l.map(|l| closed_loop_lipschitz(system.robot, &s, l));
    let mut bounds: Vec<StepBound> = Vec::new();
    let local_wanted = params.mode == Mode::Step && lipschitz.source == LipschitzSource::Local;
    let mut local_bounds: Vec<StepBound> = Vec::new();
    let mut local_steps: Vec<LocalStep> = Vec::new();
    // Segment/trajectory: indices of the particles that were the last hull's candidates (its
    // vertices and the points near them); their images seed the next hull's pre-filter (the
    // particle array keeps its order).
    let mut seed: Vec<usize> = Vec::new();
    // The inputs of every particle, reused from step to step (every entry is written by the law).
    let mut inputs: Vec<Input> = Vec::new();
    let mut t = 0;
    while verdict.is_none() && t < params.horizon {
        t += 1;
        limits::check_interrupt()?;
        if !progress(Progress {
            step: t,
            horizon: params.horizon,
            elapsed: t_run.elapsed().as_secs_f64(),
        }) {
            return Err(ReachError::Cancelled { step: t });
        }
        let mut acceptance = None;
        let next = match params.mode {
            // `Proven` is refused at the top of `run`.
            Mode::Segment | Mode::Trajectory | Mode::Proven => {
                advance(
                    &mut particles,
                    &mut inputs,
                    system,
                    Some((params.seed, t)),
                    t,
                    &mut tm,
                )?;
                let t0 = Instant::now();
                let tracked = Hull::of_points_tracked(&s.scaled_points(&particles), &seed)?;
                seed = tracked.candidates;
                tm.hull += t0.elapsed().as_secs_f64();
                pad(tracked.hull)?
            }
            Mode::Step => {
                let t0 = Instant::now();
                let (mut x, tries) = sample_set(
                    &current,
                    params.num_samples,
                    params.seed,
                    stream_id(SAMPLING, t as u64, 0),
                );
                tm.sampling += t0.elapsed().as_secs_f64();
                acceptance = Some(params.num_samples as f64 / tries.max(1) as f64);
                if let Some(l) = big_l {
                    bounds.push(step_bound(&current, &s, params, l, t));
                }
                if local_wanted {
                    let t1 = Instant::now();
                    let b = system
                        .law
                        .local_lipschitz(system.robot, &s, &current, lipschitz.grid)
                        .ok_or_else(|| {
                            ReachError::param(
                                "lipschitz.source",
                                "\"global\" for a law without a local bound (local needs a \
                                 skill evaluated in f64)",
                                system.law.name(),
                            )
                        })?;
                    local_bounds.push(step_bound(&current, &s, params, b.lipschitz, t));
                    local_steps.push(LocalStep {
                        step: t,
                        lipschitz: b.lipschitz,
                        delta_lipschitz: b.delta_lipschitz,
                        pieces: b.pieces,
                        straddling: b.straddling,
                    });
                    tm.checks += t1.elapsed().as_secs_f64();
                }
                advance(&mut x, &mut inputs, system, None, t, &mut tm)?;
                let t1 = Instant::now();
                let h = Hull::of_points(&s.scaled_points(&x))?.minkowski_box(noise_half)?;
                tm.hull += t1.elapsed().as_secs_f64();
                pad(h)?
            }
        };
        let t2 = Instant::now();
        let projection = project(&next);
        let checks = check_set(system.layout, radius, &projection);
        let reach = guard_on_set(transition.reach, &checks);
        let stay = transition.stay.map(|g| guard_on_set(g, &checks));
        tm.checks += t2.elapsed().as_secs_f64();
        if reach.holds() {
            verdict = Some(Verdict::Verified { horizon: t });
        } else {
            match &stay {
                None => verdict = Some(Verdict::failed(t, FailedCheck::NoSelfLoop, &reach, &names)),
                Some(o) if !o.holds() => {
                    verdict = Some(Verdict::failed(t, FailedCheck::Stay, o, &names))
                }
                _ => {}
            }
        }
        steps.push(StepRecord {
            step: t,
            set: next.clone(),
            projection,
            checks,
            stay,
            reach: Some(reach),
            acceptance,
        });
        current = next;
    }
    let verdict = verdict.unwrap_or(Verdict::NotReached {
        horizon_bound: params.horizon,
    });
    let computed = steps.iter().filter(|r| r.step > 0).count();
    let probability = match (params.mode, big_l, law_l) {
        (Mode::Step, Some(l), Some(ll)) => {
            let dl = delta_lipschitz(system.robot, &s, ll);
            if local_wanted {
                ProbabilityReport::Theorem {
                    combined: combine(&local_bounds),
                    per_step: local_bounds,
                    lipschitz: l,
                    delta_lipschitz: dl,
                    boundary_condition: local_steps.iter().all(|b| b.delta_lipschitz < 1.0),
                    local: Some(LocalConstants {
                        per_step: local_steps,
                        global_combined: combine(&bounds),
                        global_per_step: bounds,
                    }),
                }
            } else {
                ProbabilityReport::Theorem {
                    combined: combine(&bounds),
                    per_step: bounds,
                    lipschitz: l,
                    delta_lipschitz: dl,
                    boundary_condition: dl < 1.0,
                    local: None,
                }
            }
        }
        (Mode::Step, _, _) => ProbabilityReport::NoLipschitzBound,
        _ => ProbabilityReport::PaperConvention(PaperConvention::new(params.confidence, computed)),
    };
    tm.total = t_run.elapsed().as_secs_f64();
    let final_set = steps
        .iter()
        .rev()
        .find(|r| r.step > 0)
        .map(|r| r.set.clone());
    Ok(ReachResult {
        mode: params.mode,
        steps,
        verdict,
        final_set,
        particles: (params.mode == Mode::Trajectory && !particles.is_empty()).then_some(particles),
        probability,
        timings: tm,
    })
}

/// δ_t for sampling `set` (the set R̄_{t−1} that step `t` samples from).
fn step_bound(set: &ReachSet, s: &Scaling, params: &ReachParams, l: f64, t: usize) -> StepBound {
    let rho = params.epsilon / (2.0 * l);
    let (lambda, radius) = set_constants(set, s, rho);
    StepBound::new(t, params.epsilon, l, lambda, radius, params.num_samples)
}

/// One closed-loop step of every particle, in one parallel pass over chunks of [`CHUNK`]
/// particles: the law's inputs for the chunk (written into `u`, resized to the particles), then
/// at once, while the chunk is in cache, `Proj_U` and the dynamics with noise from stream
/// `(seed, NOISE, t, chunk)` when `noise` is given. Each chunk checks its inputs and new states
/// for non-finite values; the error names the first such particle (a non-finite input first).
/// The pass's wall time is split between `network` and `dynamics` in proportion to the time the
/// chunks spent in each.
fn advance(
    x: &mut [State],
    u: &mut Vec<Input>,
    system: System<'_>,
    noise: Option<(u64, usize)>,
    t: usize,
    tm: &mut Timings,
) -> Result<(), ReachError> {
    let t0 = Instant::now();
    u.resize(x.len(), [0.0; 2]);
    let robot = *system.robot;
    let chunk = |(c, (xs, us)): (usize, (&mut [State], &mut [Input]))| {
        let t_law = Instant::now();
        system.law.inputs(xs, us);
        let bad = first_non_finite(us);
        let law = t_law.elapsed().as_secs_f64();
        if let Some(i) = bad {
            return Outcome {
                bad_input: Some(c * CHUNK + i),
                diverged: None,
                law,
                dynamics: 0.0,
            };
        }
        let t_dyn = Instant::now();
        match noise {
            Some((seed, t)) => {
                let mut n = NoiseSource::new(
                    seed,
                    stream_id(NOISE, t as u64, c as u64),
                    robot.noise_bound,
                );
                step_projected_many(xs, us, |block| n.fill(block), &robot);
            }
            None => step_projected_many(xs, us, |block| block.fill([0.0; 3]), &robot),
        }
        let diverged = first_non_finite(xs).map(|i| c * CHUNK + i);
        Outcome {
            bad_input: None,
            diverged,
            law,
            dynamics: t_dyn.elapsed().as_secs_f64(),
        }
    };
    let o = x
        .par_chunks_mut(CHUNK)
        .zip(u.par_chunks_mut(CHUNK))
        .enumerate()
        .map(chunk)
        .reduce(Outcome::default, Outcome::merge);
    let wall = t0.elapsed().as_secs_f64();
    let busy = o.law + o.dynamics;
    let law_share = if busy > 0.0 { o.law / busy } else { 1.0 };
    tm.network += wall * law_share;
    tm.dynamics += wall * (1.0 - law_share);
    if let Some(i) = o.bad_input {
        // The states of the chunks with a bad input were not advanced: `x[i]` is the state the
        // law was given.
        return Err(ReachError::NonFiniteInput {
            law: system.law.name().to_string(),
            state: x[i],
            input: u[i],
        });
    }
    if let Some(index) = o.diverged {
        return Err(ReachError::Diverged {
            step: t,
            index,
            value: x[index],
        });
    }
    Ok(())
}

/// The index of the first row with a non-finite entry: one pass without an early exit (which
/// vectorises), then the search only where there is one.
fn first_non_finite<const N: usize>(rows: &[[f64; N]]) -> Option<usize> {
    let finite = rows.iter().flatten().fold(true, |ok, v| ok & v.is_finite());
    if finite {
        return None;
    }
    rows.iter().position(|r| !r.iter().all(|v| v.is_finite()))
}

/// What the chunks of [`advance`] report: the first particle with a non-finite input and the
/// first with a non-finite new state, and the seconds spent in the law and the dynamics.
#[derive(Default)]
struct Outcome {
    bad_input: Option<usize>,
    diverged: Option<usize>,
    law: f64,
    dynamics: f64,
}

impl Outcome {
    fn merge(a: Self, b: Self) -> Self {
        let first = |p: Option<usize>, q: Option<usize>| match (p, q) {
            (Some(i), Some(j)) => Some(i.min(j)),
            (p, q) => p.or(q),
        };
        Outcome {
            bad_input: first(a.bad_input, b.bad_input),
            diverged: first(a.diverged, b.diverged),
            law: a.law + b.law,
            dynamics: a.dynamics + b.dynamics,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::first_non_finite;

    #[test]
    fn the_first_non_finite_row_is_found_in_any_component() {
        let mut rows = vec![[1.0, -2.0, 3.0]; 100];
        assert_eq!(first_non_finite(&rows), None);
        assert_eq!(first_non_finite::<3>(&[]), None);
        rows[70][1] = f64::NEG_INFINITY;
        assert_eq!(first_non_finite(&rows), Some(70));
        rows[41][2] = f64::NAN;
        assert_eq!(first_non_finite(&rows), Some(41));
        rows[3][0] = f64::INFINITY;
        assert_eq!(first_non_finite(&rows), Some(3));
        assert_eq!(first_non_finite(&[[0.0, f64::NAN]]), Some(0));
    }
}
