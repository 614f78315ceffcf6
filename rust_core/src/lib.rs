//! skillweave core: certified temporal composition of neural-network skills.
//!
//! The crate owns every computation of the method in `shared/paper.tex`; the Python packages only
//! orchestrate. Data flows one way through the modules below:
//!
//! - [`math`]: `sin`/`cos` written once (scalar and SIMD, bit-identical), which the simulator, the
//!   observation and the engine share.
//! - [`dynamics`]: the exact-discretised unicycle (TurtleBot3) step, input projection, bounded noise,
//!   batched stepping.
//! - [`geometry`]: workspace, regions, labelling, robot-radius shrink/inflate; every geometric
//!   predicate lives here, once.
//! - [`scenario`]: the TOML scenario schema, its validation, and the built-in scenarios.
//! - [`observation`]: the observation transform shared by the Gymnasium envs and the verifier.
//! - [`envcore`]: the batched reach/task environment logic (reward, termination, autoreset) that the
//!   Gymnasium envs wrap.
//! - [`ltl`]: co-safe LTL syntax, parser, printer and co-safety classification.
//! - [`dfa`]: LTL to DFA translation, minimisation, pruning and the reach-avoid decomposition.
//! - [`policy`]: the skill file format, validated loading, batched MLP inference, Lipschitz bounds.
//! - [`reach`]: the ε-RandUP reachability engine (sampling, hulls, padding, region checks, bounds).
//! - [`monitor`]: runtime assurance: the certified sets checked at every step, the stop fallback.
//! - [`compose`]: the searches over the DFA (paper, complete, best), caching, rollouts of a
//!   certified strategy.
//! - [`certificate`]: the versioned JSON certificate (or diagnosis) and its checking.
//! - [`limits`]: resource limits checked before work (memory budget, automaton work, file sizes)
//!   and the interrupt flag that every long loop polls.
//! - [`proof`]: proven tubes: sound closed-loop enclosures on pieces of X0 (DeepZ, outward
//!   rounding), chains of legs proven under every bounded noise sequence.
//!
//! The `python` feature adds the pyo3 binding layer (`src/python/`), one file per module above.
#![warn(missing_docs)]

pub mod certificate;
pub mod compose;
pub mod dfa;
pub mod dynamics;
pub mod envcore;
pub mod geometry;
pub mod limits;
pub mod ltl;
pub mod math;
pub mod monitor;
pub mod observation;
pub mod policy;
pub mod proof;
pub mod reach;
pub mod scenario;

#[cfg(feature = "python")]
pub mod python;
