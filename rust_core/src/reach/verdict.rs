//! What a run returns: per-step records, the verdict of the transition, the probability report
//! and the time spent in each stage.

use serde::Serialize;

use super::check::{GuardCheck, SetChecks};
use super::guard::GuardOutcome;
use super::probability::{Combined, PaperConvention, StepBound};
use super::project::Projection;
use super::set::ReachSet;
use crate::dynamics::State;

/// Which of the transition's conditions failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FailedCheck {
    /// The input set R̄_0 violates the stay guard (only with `check_initial`).
    Initial,
    /// Some R̄_t, `t < H`, violates the stay guard.
    Stay,
    /// No self-loop and R̄_1 does not satisfy the reach guard.
    NoSelfLoop,
}

/// The verdict on one DFA transition.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Verdict {
    /// R̄_t satisfied the stay guard for `1 ≤ t < horizon` (and R̄_0 if checked) and R̄_horizon
    /// the reach guard.
    Verified {
        /// The horizon H.
        horizon: usize,
    },
    /// A condition failed at `step` (0 for the input set).
    Failed {
        /// The step of the failing set.
        step: usize,
        /// Which condition failed.
        check: FailedCheck,
        /// The regions the set may be in under the counterexample (indices, layout order), or
        /// empty when the reason is the workspace or too many undetermined regions.
        regions: Vec<usize>,
        /// Whether the failure is (also) that the set may leave the workspace.
        leaves_workspace: bool,
        /// A sentence for people.
        reason: String,
    },
    /// No R̄_t with `t ≤ horizon_bound` satisfied the reach guard, and every one the stay guard.
    NotReached {
        /// H̄.
        horizon_bound: usize,
    },
}

impl Verdict {
    /// Whether the transition was verified.
    pub fn verified(&self) -> bool {
        matches!(self, Self::Verified { .. })
    }

    /// Builds the [`Verdict::Failed`] of a failed guard check.
    pub fn failed(step: usize, check: FailedCheck, outcome: &GuardCheck, names: &[String]) -> Self {
        let what = match check {
            FailedCheck::Initial => "the input set violates the stay guard".to_string(),
            FailedCheck::Stay => format!("R̄_{step} violates the stay guard"),
            FailedCheck::NoSelfLoop => {
                "no self-loop: R̄_1 must satisfy the reach guard and does not".to_string()
            }
        };
        let name = |i: usize| names.get(i).cloned().unwrap_or_else(|| format!("#{i}"));
        match outcome {
            GuardCheck::LeavesWorkspace => Self::Failed {
                step,
                check,
                regions: vec![],
                leaves_workspace: true,
                reason: format!("{what}: it may leave the workspace (shrunk by the robot radius)"),
            },
            GuardCheck::Fails(GuardOutcome::TooManyUndetermined { count }) => Self::Failed {
                step,
                check,
                regions: vec![],
                leaves_workspace: false,
                reason: format!(
                    "{what}: {count} regions undetermined (more than the {} enumerated), reported as not holding",
                    super::guard::MAX_UNDETERMINED
                ),
            },
            GuardCheck::Fails(GuardOutcome::Fails { assignment }) => {
                let regions: Vec<usize> = assignment
                    .iter()
                    .enumerate()
                    .filter(|(_, v)| **v)
                    .map(|(i, _)| i)
                    .collect();
                let list: Vec<String> = regions.iter().map(|&i| name(i)).collect();
                Self::Failed {
                    step,
                    check,
                    regions,
                    leaves_workspace: false,
                    reason: if list.is_empty() {
                        format!("{what}: the guard fails where the set is in no region")
                    } else {
                        format!("{what}: the set may be in {}", list.join(", "))
                    },
                }
            }
            GuardCheck::Fails(GuardOutcome::Holds) | GuardCheck::Holds => Self::Failed {
                step,
                check,
                regions: vec![],
                leaves_workspace: false,
                reason: what,
            },
        }
    }
}

/// One estimated set and what was decided on it.
#[derive(Debug, Clone)]
pub struct StepRecord {
    /// `t` (0: the input set, recorded only with `check_initial`).
    pub step: usize,
    /// The set R̄_t.
    pub set: ReachSet,
    /// Its position-plane projection.
    pub projection: Projection,
    /// The region answers.
    pub checks: SetChecks,
    /// The stay guard on the set (`None` without self-loop, or not evaluated).
    pub stay: Option<GuardCheck>,
    /// The reach guard on the set (`None` for R̄_0).
    pub reach: Option<GuardCheck>,
    /// Step mode: accepted samples / candidates drawn when sampling the set this one came from.
    pub acceptance: Option<f64>,
}

/// Seconds spent per stage.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct Timings {
    /// Drawing samples from sets.
    pub sampling: f64,
    /// Evaluating the feedback law.
    pub network: f64,
    /// Stepping the dynamics (with noise in segment/trajectory modes).
    pub dynamics: f64,
    /// Hulls, Minkowski sums with the noise box, scaling.
    pub hull: f64,
    /// Projection, region checks, guards and bounds.
    pub checks: f64,
    /// The whole run.
    pub total: f64,
}

/// The probability statement of a run.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum ProbabilityReport {
    /// `step` mode with a Lipschitz bound: ε-RandUP's Theorem 2 per set and their combinations.
    Theorem {
        /// δ_t for every computed set R̄_1..R̄_T.
        per_step: Vec<StepBound>,
        /// Union bound and product over those sets.
        combined: Combined,
        /// The closed-loop Lipschitz bound L (scaled coordinates).
        lipschitz: f64,
        /// The bound on `Lip(g − id)`.
        delta_lipschitz: f64,
        /// Whether `Lip(g − id) < 1` (sufficient for `∂Y ⊆ f(∂X)`, which the theorem needs),
        /// with the constant `per_step` uses (local: on every sampled set).
        boundary_condition: bool,
        /// With [`super::LipschitzSource::Local`]: `per_step` and `combined` use the local
        /// constant of each set, listed here with the global constant's δ_t beside them;
        /// absent (and not serialised) with the global constant.
        #[serde(skip_serializing_if = "Option::is_none")]
        local: Option<super::LocalConstants>,
    },
    /// `step` mode, but the law has no Lipschitz bound: no finite-sample statement.
    NoLipschitzBound,
    /// `segment`/`trajectory`: the paper's convention, not a theorem.
    PaperConvention(PaperConvention),
}

/// Everything a run computed.
#[derive(Debug, Clone)]
pub struct ReachResult {
    /// The mode used.
    pub mode: super::propagate::Mode,
    /// The sets, in order (R̄_0 first when checked).
    pub steps: Vec<StepRecord>,
    /// The verdict.
    pub verdict: Verdict,
    /// The last set computed (R̄_H when verified): the next transition's input set.
    pub final_set: Option<ReachSet>,
    /// `trajectory` mode: the particles at the last step (to continue the same particles).
    pub particles: Option<Vec<State>>,
    /// The probability statement.
    pub probability: ProbabilityReport,
    /// Time per stage.
    pub timings: Timings,
}
