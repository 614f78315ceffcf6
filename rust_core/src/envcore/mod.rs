//! The batched environment logic that the Gymnasium envs wrap: reach-a-goal episodes with shaped
//! reward, termination and same-step autoreset ([`ReachCore`]), and a single goal-free robot for
//! task evaluation ([`TaskCore`]). Python only converts arrays.
//!
//! Actions are in `[−1, 1]²` (clipped) and scaled to the input bounds:
//! `u = (a1·u1_max, a2·u2_max)` ([`action_to_input`]).
//!
//! Randomness: environment `i` draws its noise from stream `2i` and its start states from stream
//! `2i + 1` of the seed, so runs are reproducible and independent of the thread count.
//!
//! Files: [`reward`] ([`RewardConfig`]), [`reach`] ([`ReachCore`]), [`task`] ([`TaskCore`]).

pub mod reach;
pub mod reward;
pub mod task;

pub use reach::{ReachCore, ReachOptions};
pub use reward::RewardConfig;
pub use task::{TaskCore, TaskStep};

use crate::dynamics::{Input, RobotParams};
use crate::geometry::GeometryError;
use crate::scenario::ScenarioError;

/// Errors of the env core.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EnvError {
    /// A scenario lookup failed (unknown goal, avoid region or initial set).
    #[error(transparent)]
    Scenario(#[from] Box<ScenarioError>),
    /// The observation transform could not be built (unknown goal region).
    #[error(transparent)]
    Observation(#[from] crate::observation::ObservationError),
    /// No free start state could be sampled.
    #[error(transparent)]
    Geometry(#[from] GeometryError),
    /// A batch argument has the wrong number of rows.
    #[error("`{what}` has {got} rows, expected {expected}")]
    Rows {
        /// The argument.
        what: &'static str,
        /// Rows required.
        expected: usize,
        /// Rows given.
        got: usize,
    },
    /// An environment index is out of range.
    #[error("environment index {index} out of range for {num_envs} environments")]
    Index {
        /// The index given.
        index: usize,
        /// The number of environments.
        num_envs: usize,
    },
    /// A size over its limit (environments), refused before any work.
    #[error("{0}")]
    Limit(#[from] crate::limits::LimitError),
    /// A configuration value is invalid.
    #[error("`{field}` = {value}: {reason}")]
    Config {
        /// The field.
        field: &'static str,
        /// The value.
        value: String,
        /// What is wrong.
        reason: &'static str,
    },
}

/// Clips `a` to `[−1, 1]²` and scales it to the input bounds.
#[inline]
pub fn action_to_input(a: [f64; 2], params: &RobotParams) -> Input {
    [
        a[0].clamp(-1.0, 1.0) * params.u1_max,
        a[1].clamp(-1.0, 1.0) * params.u2_max,
    ]
}

/// The stream of environment `i`'s noise.
#[inline]
pub(crate) fn noise_stream(i: usize) -> u64 {
    2 * i as u64
}

/// The stream of environment `i`'s start states.
#[inline]
pub(crate) fn start_stream(i: usize) -> u64 {
    2 * i as u64 + 1
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn actions_are_clipped_and_scaled() {
        let p = RobotParams::default();
        assert_eq!(action_to_input([0.5, -0.5], &p), [0.11, -0.075]);
        assert_eq!(action_to_input([3.0, -7.0], &p), [0.22, -0.15]);
    }
}
