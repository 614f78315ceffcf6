//! The certified skill composer (paper Alg. 1-2, Sec. III-D, IV): given a task's DFA, the skills
//! and a reachability oracle, find a strategy — a sequence of legs, each running one skill for
//! `H_k` steps — whose estimated reachable sets satisfy the time semantics of [`semantics`], or
//! explain why none was found.
//!
//! The searches know nothing of hulls: they see a task graph ([`graph`]: the reach-avoid edges,
//! the unrolled tree D', the candidate skills of each edge) and a [`leg::LegRunner`] that decides
//! one leg from an opaque start set. [`reach_runner`] is the runner over the ε-RandUP engine
//! ([`crate::reach`]), with the result cache of [`cache`]; tests also use small table-driven
//! runners.
//!
//! Files: [`graph`] (task graph), [`leg`] (legs, verdicts, the runner trait), [`semantics`] (time
//! semantics and the expected DFA run of a strategy), [`search_paper`] (Alg. 2 as written),
//! [`search_complete`] (every skill, plus self-loop prefixes), [`search_best`] (best-first by
//! risk), [`outcome`] (strategy and diagnosis), [`cache`] (memo of leg results),
//! [`reach_runner`] (the concrete runner), [`proof_runner`] (the runner of `proven` mode: every
//! leg proven on pieces by [`crate::proof`]), [`certify`] (the certifying re-run of a chosen
//! strategy with fresh seeds), [`verifier`] (the session object tying scenario,
//! skills, cache and searches together), [`rollout`] (batch rollouts of a certified strategy), [`rollout_noise`] (their noise processes,
//! worst-case ones included).

pub mod bound;
pub mod cache;
pub mod certify;
pub mod graph;
pub mod labels;
pub mod leg;
pub mod outcome;
pub mod proof_probe;
pub mod proof_runner;
pub mod reach_runner;
pub mod rollout;
pub mod rollout_adversary;
pub mod rollout_noise;
pub mod search;
pub mod search_best;
pub mod search_complete;
pub mod search_paper;
pub mod semantics;
pub mod verifier;

use serde::{Deserialize, Serialize};
use thiserror::Error;

pub use graph::TaskGraph;
pub use leg::{LegKind, LegOutcome, LegRecord, LegRunner, LegSpec, LegVerdict};
pub use outcome::{Attempt, ChosenLeg, SearchResult};
pub use verifier::{ComposeSkill, TaskSpec, Verifier, VerifyOptions, VerifyRun};

/// Errors of the composer.
#[derive(Debug, Error)]
pub enum ComposeError {
    /// A size over its limit (rollouts), refused before any work.
    #[error("{0}")]
    Limit(#[from] crate::limits::LimitError),
    /// Stopped by an interrupt (Ctrl-C).
    #[error("{0}")]
    Interrupted(#[from] crate::limits::Interrupted),
    /// The task formula does not parse, is not co-safe, or its automaton is too large.
    #[error("task {task:?}: {source}")]
    Task {
        /// The task text.
        task: String,
        /// The cause.
        source: crate::dfa::DfaError,
    },
    /// The formula names a proposition that is not a region of the scenario.
    #[error(
        "task {task:?} names {name:?}, which is not a region of the scenario (regions: {regions})"
    )]
    UnknownProposition {
        /// The task text.
        task: String,
        /// The unknown name.
        name: String,
        /// The scenario's regions, comma-separated.
        regions: String,
    },
    /// A named item (initial set, task, skill) does not exist.
    #[error("unknown {what} {name:?} (known: {known})")]
    Unknown {
        /// What was looked up.
        what: &'static str,
        /// The name.
        name: String,
        /// The known names, comma-separated.
        known: String,
    },
    /// A parameter is out of range.
    #[error("parameter {field} = {value} is invalid: must be {requirement}")]
    Param {
        /// The parameter.
        field: &'static str,
        /// The value given.
        value: String,
        /// What it must be.
        requirement: &'static str,
    },
    /// The reachability engine failed (not a verdict: an error such as a degenerate set).
    #[error("reachability on {leg}: {source}")]
    Reach {
        /// The leg, as text.
        leg: String,
        /// The cause.
        source: crate::reach::ReachError,
    },
    /// A skill could not be used as a feedback law.
    #[error("skill {skill:?}: {reason}")]
    Skill {
        /// The skill's name.
        skill: String,
        /// What is wrong.
        reason: String,
    },
    /// The proof engine refused a skill or a parameter (`proven` mode): a skill without a
    /// sound relaxation (named with the part of its pipeline), a network of the wrong shape, a
    /// proof parameter out of range.
    #[error("proven mode: {0}")]
    Proof(#[from] crate::proof::ProofError),
    /// A leg refers to something the task graph does not have.
    #[error("leg {what} {index} out of range (there are {count})")]
    OutOfRange {
        /// What was indexed.
        what: &'static str,
        /// The index.
        index: usize,
        /// How many there are.
        count: usize,
    },
}

impl ComposeError {
    /// Whether this is a limit or an interrupt (of the composer or of a reachability run), not a
    /// finding about the task or its inputs.
    pub fn is_limit_or_interrupt(&self) -> bool {
        use crate::reach::ReachError;
        matches!(
            self,
            ComposeError::Limit(_)
                | ComposeError::Interrupted(_)
                | ComposeError::Reach {
                    source: ReachError::Limit(_) | ReachError::Interrupted(_),
                    ..
                }
                | ComposeError::Task {
                    source: crate::dfa::DfaError::Limit(_) | crate::dfa::DfaError::Interrupted(_),
                    ..
                }
        )
    }
}

impl ComposeError {
    /// A [`ComposeError::Param`].
    pub fn param(field: &'static str, requirement: &'static str, value: impl ToString) -> Self {
        Self::Param {
            field,
            value: value.to_string(),
            requirement,
        }
    }
}

/// Which search to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SearchMode {
    /// Alg. 2 as written: depth-first over D', random successor, first verifying skill kept.
    #[default]
    Paper,
    /// Every candidate skill, plus bounded self-loop prefixes (Remark 1 b.i, b.ii).
    Complete,
    /// Best-first over the complete space by risk (highest probability bound).
    Best,
}

impl SearchMode {
    /// Parses `"paper"`, `"complete"` or `"best"`.
    pub fn parse(name: &str) -> Result<Self, ComposeError> {
        match name {
            "paper" => Ok(Self::Paper),
            "complete" => Ok(Self::Complete),
            "best" => Ok(Self::Best),
            _ => Err(ComposeError::param(
                "search",
                "one of paper, complete, best",
                format!("{name:?}"),
            )),
        }
    }

    /// The mode's name.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Paper => "paper",
            Self::Complete => "complete",
            Self::Best => "best",
        }
    }
}

/// Parameters of a search (independent of the reachability parameters).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SearchParams {
    /// The search.
    pub mode: SearchMode,
    /// Seed of the random successor order (`paper`).
    pub seed: u64,
    /// Prefix lengths tried before an edge in `complete`/`best` (each ≤ H̄); empty: no prefixes.
    pub prefix_lengths: Vec<usize>,
    /// The most leg runs a search may request (cache hits included); beyond it the search stops
    /// and reports the budget as exhausted.
    pub max_runs: usize,
}

impl Default for SearchParams {
    fn default() -> Self {
        Self {
            mode: SearchMode::Paper,
            seed: 0,
            prefix_lengths: vec![2, 4, 8, 16],
            max_runs: 2_000,
        }
    }
}
