//! The ε-RandUP reachability engine (paper Sec. III-C; Lew et al., L4DC 2022): sets (boxes and
//! ε-padded hulls), exact uniform sampling, propagation under a feedback law in three modes,
//! 3-D hulls, projection to the position plane, three-valued region checks and guard evaluation,
//! verdicts and the finite-sample probability bounds.
//!
//! The engine knows nothing of DFAs or skill files: a closed loop is a [`FeedbackLaw`] and a DFA
//! transition is two [`Guard`]s over region labels.
//!
//! Files: [`error`] ([`ReachError`]), [`vec3`] (3-vectors, point–triangle distance),
//! [`scaling`] (the diagonal state scaling), [`hull`] ([`Hull`]), [`set`] ([`ReachSet`]: box or
//! padded hull), [`sample`] (uniform sampling), [`project`] (hull to position-plane polygon),
//! [`law`] ([`FeedbackLaw`] and hand-written laws), [`guard`] ([`Guard`], [`Dnf`]),
//! [`probability`] (δ_t, bounds, sample size), [`verdict`] (results), [`propagate`] ([`run`]).

pub mod error;
pub mod hull;
pub mod sample;
pub mod scaling;
pub mod set;
pub mod vec3;

pub use error::ReachError;
pub use hull::{Hull, HullKind, Steiner};
pub use sample::{sample_set, PaddedSampler};
pub use scaling::Scaling;
pub use set::{BoxSet, PaddedHull, ReachSet};
