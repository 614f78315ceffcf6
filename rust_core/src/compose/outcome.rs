//! What a search returns: the strategy when one verified (the legs in order, each with its
//! record) or nothing, and in both cases the log of every leg tried, which is the diagnosis when
//! nothing verified.

use std::sync::Arc;

use serde::{Deserialize, Serialize};

use super::leg::{LegKind, LegRecord, LegVerdict, StepSummary};

/// One leg of a found strategy.
#[derive(Debug, Clone, PartialEq)]
pub struct ChosenLeg {
    /// What the leg does.
    pub kind: LegKind,
    /// The skill run (`None` for a [`LegKind::Jump`]).
    pub skill: Option<usize>,
    /// `H_k` (0 for a jump).
    pub horizon: usize,
    /// The DFA state during the leg.
    pub from_state: usize,
    /// The DFA state at its last step (= `from_state` for a prefix).
    pub to_state: usize,
    /// The runner's record (`None` for a jump).
    pub record: Option<Arc<LegRecord>>,
}

/// One leg tried during a search.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Attempt {
    /// The D' node the leg started from.
    pub node: usize,
    /// The DFA states along the D' path to that node.
    pub path: Vec<usize>,
    /// What the leg did.
    pub kind: LegKind,
    /// The skill.
    pub skill: usize,
    /// The DFA state during the leg.
    pub from_state: usize,
    /// The state it aimed for.
    pub to_state: usize,
    /// The verdict.
    pub verdict: LegVerdict,
    /// Whether the result came from the cache.
    pub cached: bool,
}

/// The result of a search.
#[derive(Debug, Clone, Default)]
pub struct SearchResult {
    /// The strategy, when one verified.
    pub strategy: Option<Vec<ChosenLeg>>,
    /// Every leg tried, in order.
    pub attempts: Vec<Attempt>,
    /// Leg runs requested (cache hits included).
    pub runs: usize,
    /// Legs only bounded, not decided, when first met ([`super::leg::Estimate::AtLeast`], the
    /// lazy expansion of `best`); each is a run later only if the search needs it.
    pub estimates: usize,
    /// Whether the search stopped on [`super::SearchParams::max_runs`].
    pub budget_exhausted: bool,
    /// Edges met during the search that no skill targets (Ξ_{q→q'} empty), by index.
    pub no_candidates: Vec<usize>,
    /// Why the initial set fits no guard out of q0 (then nothing was tried).
    pub initial_failure: Option<String>,
    /// The last leg tried that did not verify, with its sets (the diagnosis' figure).
    pub last_failure: Option<FailedLeg>,
}

/// A leg that did not verify, with the sets it computed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FailedLeg {
    /// Its index in [`SearchResult::attempts`].
    pub attempt: usize,
    /// Its sets, in order (the last is the one that failed, or the one at H̄).
    pub steps: Vec<StepSummary>,
}

impl SearchResult {
    /// Whether a strategy was found.
    pub fn verified(&self) -> bool {
        self.strategy.is_some()
    }
}

/// Σ risk over the legs of a strategy.
pub fn total_risk(legs: &[ChosenLeg]) -> f64 {
    legs.iter()
        .filter_map(|l| l.record.as_ref())
        .map(|r| r.risk)
        .sum()
}

/// F = Σ H_k.
pub fn total_horizon(legs: &[ChosenLeg]) -> usize {
    legs.iter().map(|l| l.horizon).sum()
}
