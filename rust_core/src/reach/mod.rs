//! The ε-RandUP reachability engine (paper Sec. III-C; Lew et al., L4DC 2022): sets (boxes and
//! ε-padded hulls), exact uniform sampling, propagation under a feedback law in three modes,
//! 3-D hulls, projection to the position plane, three-valued region checks and guard evaluation,
//! verdicts and the finite-sample probability bounds.
//!
//! The engine knows nothing of DFAs or skill files: a closed loop is a [`FeedbackLaw`] and a DFA
//! transition is two [`Guard`]s over region labels.
//!
//! Files: [`error`] ([`ReachError`]), [`vec3`] (3-vectors, point–triangle distance),
//! [`scaling`] (the diagonal state scaling), [`hull`] ([`Hull`]; its exact pre-filter in
//! `prefilter`), [`steiner`] (the pieces of a padded hull and their volumes), [`set`]
//! ([`ReachSet`]: box or padded hull), [`sample`] (uniform sampling; the padded hull's by its
//! Steiner pieces in [`sample_steiner`]), [`project`] (hull to position-plane polygon), [`law`]
//! ([`FeedbackLaw`] and hand-written laws), [`guard`] ([`Guard`], [`Dnf`]),
//! [`probability`] (δ_t, bounds, sample size), [`verdict`] (results), [`propagate`] ([`run`]).

pub mod check;
pub mod error;
pub mod guard;
pub mod hull;
pub mod law;
pub mod lipschitz_source;
mod prefilter;
pub mod probability;
pub mod project;
pub mod propagate;
pub mod sample;
pub mod sample_steiner;
pub mod scaling;
pub mod set;
pub mod steiner;
pub mod vec3;
pub mod verdict;

pub use check::{check_answers, check_set, guard_on_set, GuardCheck, SetChecks};
pub use error::ReachError;
pub use guard::{evaluate, Dnf, Guard, GuardOutcome, RegionAnswer};
pub use hull::{Hull, HullKind, TrackedHull};
pub use law::{ConstantInput, FeedbackLaw, GoToPoint};
pub use lipschitz_source::{LipschitzOptions, LipschitzSource, LocalConstants, LocalStep};
pub use probability::{sample_size, Combined, PaperConvention, StepBound};
pub use project::{project, Projection};
pub use propagate::{run, run_with, Mode, Progress, ReachParams, Start, System, Transition};
pub use sample::{sample_set, PaddedSampler};
pub use sample_steiner::SteinerSampler;
pub use scaling::Scaling;
pub use set::{BoxSet, PaddedHull, ReachSet};
pub use steiner::{Edge, Steiner};
pub use verdict::{FailedCheck, ProbabilityReport, ReachResult, StepRecord, Timings, Verdict};
