//! Legs: the unit the searches ask the reachability oracle about. A leg runs one skill from a start
//! set, either along a reach-avoid edge (`q → q'`: the sets stay in X_{q→q} for `1 ≤ t < H` and
//! the set at `H ≤ H̄` lies in X_{q→q'}) or as a self-loop prefix (`steps` sets all in
//! X_{q→q}, the completeness extension of Remark 1 b.i). A [`LegRunner`] decides legs; the
//! searches treat its start sets as opaque values.

use std::collections::BTreeMap;
use std::sync::Arc;

use serde::{Deserialize, Serialize};

use super::ComposeError;

/// What a leg does.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum LegKind {
    /// Take reach-avoid edge `edge` (an index into [`super::TaskGraph::edges`]).
    Edge {
        /// The edge index.
        edge: usize,
    },
    /// Stay in the self-loop guard of `state` for exactly `steps` steps.
    Prefix {
        /// The DFA state whose self-loop is followed.
        state: usize,
        /// The number of steps (≥ 1).
        steps: usize,
    },
    /// No motion: the initial set already lies in the guard of edge `edge` out of q0, so reading
    /// L(x_0) takes that edge (`H = 0`, see [`super::semantics`]). Never sent to a runner.
    Jump {
        /// The edge index.
        edge: usize,
    },
}

/// A leg to decide: what, and with which skill.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct LegSpec {
    /// What the leg does.
    pub kind: LegKind,
    /// The skill index.
    pub skill: usize,
}

/// A guard the start set may be tested against (the `H = 0` cases of the time semantics).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum GuardRef {
    /// X_{q→q}.
    Stay {
        /// The state.
        state: usize,
    },
    /// The guard of reach-avoid edge `edge`.
    Edge {
        /// The edge index.
        edge: usize,
    },
}

/// The outcome of a guard test on a set.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct GuardTest {
    /// Whether the whole set satisfies the guard.
    pub holds: bool,
    /// Why not (empty when it holds).
    pub reason: String,
}

/// The verdict on one leg.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum LegVerdict {
    /// An edge leg: stay held for `1 ≤ t < horizon`, the edge guard at `horizon`. A prefix: stay
    /// held for `1 ≤ t ≤ horizon`.
    Verified {
        /// `H`.
        horizon: usize,
    },
    /// A condition failed at `step`.
    Failed {
        /// The step of the failing set.
        step: usize,
        /// `stay` (left X_{q→q}), `no_self_loop` (no self-loop and R̄_1 not in the edge guard),
        /// or `initial`.
        condition: String,
        /// The regions the set may be in under the counterexample.
        regions: Vec<String>,
        /// Whether the set may leave the workspace.
        leaves_workspace: bool,
        /// A sentence for people.
        reason: String,
    },
    /// The edge guard was not reached by H̄.
    NotReached {
        /// H̄.
        horizon_bound: usize,
    },
}

impl LegVerdict {
    /// The horizon when verified.
    pub fn horizon(&self) -> Option<usize> {
        match self {
            Self::Verified { horizon } => Some(*horizon),
            _ => None,
        }
    }

    /// One line for reports.
    pub fn describe(&self) -> String {
        match self {
            Self::Verified { horizon } => format!("verified with H = {horizon}"),
            Self::Failed { step, reason, .. } => format!("failed at step {step}: {reason}"),
            Self::NotReached { horizon_bound } => {
                format!("edge guard not reached by H̄ = {horizon_bound}")
            }
        }
    }
}

/// How an estimated set relates to the leg's guards (the colours of the paper's Fig. 4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SetStatus {
    /// The set satisfies the leg's target guard (green).
    Inside,
    /// The set satisfies the stay guard but not the target (yellow).
    Outside,
    /// The set violates the stay guard: it may hit a region to avoid (red).
    Violates,
}

/// One estimated set of a leg, summarised.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StepSummary {
    /// `t`.
    pub step: usize,
    /// The colour.
    pub status: SetStatus,
    /// The projected polygon of the set's hull in the position plane (physical units).
    pub polygon: Vec<[f64; 2]>,
    /// The disc radius the polygon is padded by (physical units).
    pub padding: f64,
    /// Per region: the distance by which the padded set misses the region inflated by the robot
    /// radius (`≤ 0`: they meet; see [`crate::reach::SetChecks::clearances`]).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub clearance: BTreeMap<String, f64>,
    /// The hull vertices `(x, y, θ)` (physical), when recorded.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub hull_vertices: Vec<[f64; 3]>,
    /// `proven` mode: the number of pieces whose union the set covers (absent otherwise).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pieces: Option<usize>,
}

/// Everything a runner reports about one leg.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LegRecord {
    /// The leg.
    pub spec: LegSpec,
    /// The seed of the leg's random streams (derived from the session seed, the start set and
    /// the leg, so it does not depend on the search order).
    pub seed: u64,
    /// The verdict.
    pub verdict: LegVerdict,
    /// The number of sets computed.
    pub sets: usize,
    /// An additive risk: `−ln` of the leg's probability factor (the paper's convention, `step`
    /// mode without a bound) or Σδ_t (`step` mode with a bound); `∞` when vacuous.
    pub risk: f64,
    /// The engine's probability report (JSON).
    pub probability: serde_json::Value,
    /// Per-step summaries.
    pub steps: Vec<StepSummary>,
    /// Seconds per stage (JSON).
    pub timings: serde_json::Value,
}

/// A decided leg: its record and, when verified, the next leg's start.
#[derive(Debug, Clone)]
pub struct LegOutcome<S> {
    /// The record.
    pub record: LegRecord,
    /// The start of the next leg (R̄_H), when verified.
    pub end: Option<S>,
}

/// A runner's answer: the shared outcome and whether it came from a cache.
pub type RunAnswer<S> = Result<(Arc<LegOutcome<S>>, bool), ComposeError>;

/// What a runner says about a leg before (or instead of) deciding it: the lazy expansion of
/// `best` ([`super::search_best`]).
#[derive(Debug, Clone)]
pub enum Estimate<S> {
    /// Decided: the outcome [`LegRunner::run`] gives, and whether it came from a cache.
    Decided(Arc<LegOutcome<S>>, bool),
    /// Not decided yet: if [`LegRunner::run`] verifies the leg, its horizon is at least this.
    AtLeast(usize),
}

/// The answer of [`LegRunner::run_staged`], a first, cheaper try at deciding a leg.
#[derive(Debug, Clone)]
pub enum Staged<S> {
    /// Decided: the outcome [`LegRunner::run`] gives (and whether it came from a cache).
    Decided(Arc<LegOutcome<S>>, bool),
    /// Not decided within the stage's budget: the stage's failed outcome (for the log) and
    /// whether it came from a cache; only [`LegRunner::run`] decides the leg.
    Deferred(Arc<LegOutcome<S>>, bool),
}

/// Decides legs. Implementations must be deterministic functions of `(start, spec)` so that
/// every search sees the same answers (the searches' comparisons rely on it).
pub trait LegRunner {
    /// The start sets (opaque to the searches).
    type Start: Clone;

    /// The initial set X0.
    fn initial(&self) -> Self::Start;

    /// Whether the whole of `start` satisfies `guard`.
    fn start_in(&mut self, start: &Self::Start, guard: GuardRef)
        -> Result<GuardTest, ComposeError>;

    /// Decides `spec` from `start`. Never called with [`LegKind::Jump`].
    fn run(&mut self, start: &Self::Start, spec: &LegSpec) -> RunAnswer<Self::Start>;

    /// H̄.
    fn horizon_bound(&self) -> usize;

    /// The leg decided, or a lower bound on the horizon [`LegRunner::run`] would verify it with
    /// when deciding is costly. The default decides (`run`); a runner that answers
    /// [`Estimate::AtLeast`] must never answer more than the horizon `run` gives.
    fn estimate(
        &mut self,
        start: &Self::Start,
        spec: &LegSpec,
    ) -> Result<Estimate<Self::Start>, ComposeError> {
        let (out, cached) = self.run(start, spec)?;
        Ok(Estimate::Decided(out, cached))
    }

    /// A first try at deciding a leg with a smaller budget than [`LegRunner::run`]'s. The
    /// default decides (`run`); a runner that answers [`Staged::Decided`] must answer exactly
    /// what `run` would.
    fn run_staged(
        &mut self,
        start: &Self::Start,
        spec: &LegSpec,
    ) -> Result<Staged<Self::Start>, ComposeError> {
        let (out, cached) = self.run(start, spec)?;
        Ok(Staged::Decided(out, cached))
    }

    /// A lower bound on the sets still to compute from `start` in DFA state `q` before
    /// acceptance (the heuristic of `best`; `0`, the default, is always admissible).
    fn remaining_sets(&self, _q: usize, _start: &Self::Start) -> usize {
        0
    }

    /// The risk every set adds when it is the same for all sets (the paper's convention:
    /// `−ln p`); `0` (the default) when unknown.
    fn per_set_risk(&self) -> f64 {
        0.0
    }
}
