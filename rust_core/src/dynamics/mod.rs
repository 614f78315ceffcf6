//! The robot model: the exact-discretised unicycle (TurtleBot3) step of the paper's ground-robot
//! equation (Sec. V-A, eq. (grob)), the input projection `Proj_U`, bounded uniform noise from seeded
//! ChaCha streams, batched stepping, and the Jacobian bounds the reachability engine needs.
//!
//! State `x = (x1, x2, θ)` ([`State`]), input `u = (u1, u2)` ([`Input`]): linear and angular velocity.
//! θ is kept unwrapped (reachable-set hulls must not tear at ±π); observations present it as
//! `(cos θ, sin θ)`.
//!
//! Files: [`params`] (the parameters and their validation), [`unicycle`] (`sinc`, the step and its
//! Jacobians), [`projection`] (`Proj_U`), [`noise`] (seeded noise streams), [`batch`] (stepping many
//! robots, rayon above [`batch::PAR_THRESHOLD`], the [`Simulator`] and the [`RobotBatch`] face it
//! shares), [`slip`] (the sim-to-real gap: a differential drive with one slipping wheel, and the
//! [`SlipSimulator`]: a [`Simulator`] whose robots step through their slip models).

pub mod batch;
pub mod noise;
pub mod params;
pub mod projection;
pub mod slip;
pub mod unicycle;

pub use batch::{step_batch, RobotBatch, Simulator, PAR_THRESHOLD};
pub use noise::{seeded_rng, uniform, NoiseSource};
pub use params::RobotParams;
pub use projection::project_input;
pub use slip::{SlipModel, SlipSimulator, Wheel, WheelGeometry};
pub use unicycle::{
    input_jacobian, input_jacobian_norm_bound, sinc, sinc_derivative, state_jacobian,
    state_jacobian_norm_bound, step, step_projected, step_projected_many, step_vec,
};

/// Robot state `(x1, x2, θ)`: position in metres, heading in radians (unwrapped).
pub type State = [f64; 3];

/// Physical input `(u1, u2)`: linear velocity (m per unit time) and angular velocity (rad per unit
/// time).
pub type Input = [f64; 2];

/// Errors of the dynamics module; every variant carries the offending value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DynamicsError {
    /// A robot parameter is negative, zero where it must be positive, or not finite.
    #[error("robot parameter `{field}` must be {requirement}, got {value}")]
    InvalidParam {
        /// Parameter name (`u1_max`, `u2_max`, `tau`, `noise_bound`, `radius`; for the slip model
        /// `wheel_radius`, `track`, `slip`).
        field: &'static str,
        /// What the value must satisfy.
        requirement: &'static str,
        /// The value received.
        value: f64,
    },
    /// Two batch arguments disagree in length.
    #[error("`{what}` has {got} rows, expected {expected}")]
    LengthMismatch {
        /// The argument with the wrong length.
        what: &'static str,
        /// The length required.
        expected: usize,
        /// The length received.
        got: usize,
    },
    /// A state, input or noise entry is NaN or infinite.
    #[error("`{what}` row {row} is not finite: {value:?}")]
    NonFinite {
        /// The argument holding the value.
        what: &'static str,
        /// The row index.
        row: usize,
        /// The row received.
        value: Vec<f64>,
    },
}
