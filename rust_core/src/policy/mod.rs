//! Skills: the neural-network controllers that the verifier composes. This module owns the skill
//! file format (one `.safetensors` file, weights `layers.{i}.weight`/`.bias` plus a JSON metadata
//! document), loading with validation, the batched MLP forward pass in `f64` (or `f32`), the SB3-exact action
//! post-processing, and sound Lipschitz bounds (paper Sec. V-A; derivation in `docs/lipschitz.md`).
//!
//! - [`container`]: the raw safetensors layout (read/write).
//! - [`format`]: the metadata schema and its field-precise reader.
//! - [`load`]: file → validated [`Skill`].
//! - [`mlp`]: layers and the batched forward pass; `tile`: its SIMD kernel.
//! - [`normalize`]: VecNormalize observation normalisation.
//! - [`action`]: clip / tanh-squash post-processing and input scaling.
//! - [`observation`]: the [`ObservationFn`] seam and the stand-in `goal_relative_v1` transform.
//! - [`lipschitz`]: spectral-norm bounds.
//! - [`peak`]: [`madd_peak`], the machine's multiply–add peak on the kernel's path, measured now
//!   (a calibration for benchmarks).
//! - [`precision`]: [`NetworkPrecision`], the arithmetic the network is evaluated in (`f64` or
//!   `f32`).
//! - [`simd`]: [`SimdPath`], the instruction set the kernel runs on (and the `SKILLWEAVE_SIMD`
//!   setting that forces one).
//! - [`skill`]: the loaded skill and its evaluation pipeline.
//! - [`feedback`]: a skill as the reachability engine's feedback law (glue).

pub mod action;
pub mod container;
pub mod error;
pub mod feedback;
pub mod format;
pub mod lipschitz;
pub mod load;
pub mod mlp;
pub mod normalize;
pub mod observation;
pub mod peak;
pub mod precision;
pub mod simd;
pub mod skill;
mod tile;

pub use error::PolicyError;
pub use format::{
    ActionKind, ActionSpec, Activation, NormalizeSpec, ObservationSpec, SkillMetadata,
    TrainingSummary, FORMAT_VERSION, METADATA_KEY,
};
pub use load::{load_skill, skill_from_bytes, skill_from_container, ACTION_DIM};
pub use observation::{goal_relative_v1, ObservationFn, PositionBox};
pub use peak::{madd_peak, MaddPeak};
pub use precision::NetworkPrecision;
pub use simd::{SimdPath, SIMD_ENV};
pub use skill::{Skill, SkillLipschitz};
