//! The reachability engine's error type: every variant carries the offending value, and the
//! message quotes it.

/// Errors of the [`crate::reach`] module.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ReachError {
    /// A parameter is out of its range (`num_samples`, `epsilon`, `horizon`, scaling, ...).
    #[error("reach parameter `{field}` must be {requirement}, got {value}")]
    InvalidParam {
        /// The parameter's name (field path).
        field: &'static str,
        /// What the value must satisfy.
        requirement: &'static str,
        /// The value received, formatted.
        value: String,
    },
    /// A size over its limit (samples, horizon), refused before any work.
    #[error("{0}")]
    Limit(#[from] crate::limits::LimitError),
    /// Stopped by an interrupt (Ctrl-C).
    #[error("{0}")]
    Interrupted(#[from] crate::limits::Interrupted),
    /// A box set is empty, inverted or not finite.
    #[error("box set is invalid: lower {lower:?}, upper {upper:?} (need finite lower < upper in every coordinate)")]
    InvalidBox {
        /// Lower corner.
        lower: [f64; 3],
        /// Upper corner.
        upper: [f64; 3],
    },
    /// A point (vertex, particle, state) is NaN or infinite.
    #[error("`{what}` row {row} is not finite: {value:?}")]
    NonFinite {
        /// The argument holding the value.
        what: &'static str,
        /// The row index.
        row: usize,
        /// The row received.
        value: [f64; 3],
    },
    /// A point set that must not be empty is empty.
    #[error("`{what}` is empty: at least one point is needed")]
    Empty {
        /// The argument.
        what: &'static str,
    },
    /// The feedback law produced a NaN or infinite input.
    #[error("feedback law `{law}` returned a non-finite input {input:?} at state {state:?}")]
    NonFiniteInput {
        /// The law's name.
        law: String,
        /// The state the law was evaluated at.
        state: [f64; 3],
        /// The input returned.
        input: [f64; 2],
    },
    /// The feedback law does not fit the system it is asked to drive (checked before any
    /// computation): e.g. a skill whose observation transform or input scaling was made for
    /// another robot or workspace.
    #[error(
        "feedback law `{law}` does not match the system: its {field} is {value}, but {expected}"
    )]
    LawMismatch {
        /// The law's name.
        law: String,
        /// The law's field that does not fit (e.g. `observation.params (goal_x, goal_y)`).
        field: String,
        /// The law's value, formatted.
        value: String,
        /// What the robot or workspace requires, with the scenario's value.
        expected: String,
    },
    /// A propagated state left the finite range (the law or dynamics diverged).
    #[error("state of particle {index} became non-finite at step {step}: {value:?}")]
    Diverged {
        /// The step.
        step: usize,
        /// The particle.
        index: usize,
        /// The state.
        value: [f64; 3],
    },
    /// The mode and the start do not fit together (e.g. particles given to `step` mode).
    #[error("mode `{mode}` cannot start from {start}: {hint}")]
    ModeMismatch {
        /// The mode.
        mode: &'static str,
        /// What was given.
        start: &'static str,
        /// What to do instead.
        hint: &'static str,
    },
    /// A region index in a guard or check is out of range.
    #[error("region index {index} out of range: the layout has {count} regions")]
    RegionIndex {
        /// The index given.
        index: usize,
        /// The number of regions.
        count: usize,
    },
    /// An unknown mode name.
    #[error(
        "unknown reach mode {name:?}: expected \"segment\", \"step\", \"trajectory\" or \"proven\""
    )]
    UnknownMode {
        /// The name given.
        name: String,
    },
    /// The robot parameters are invalid.
    #[error(transparent)]
    Dynamics(#[from] crate::dynamics::DynamicsError),
    /// The run was cancelled by the progress callback.
    #[error("run cancelled at step {step}")]
    Cancelled {
        /// The step at which the callback asked to stop.
        step: usize,
    },
}

impl ReachError {
    /// Shorthand for [`ReachError::InvalidParam`].
    pub fn param(field: &'static str, requirement: &'static str, value: impl ToString) -> Self {
        Self::InvalidParam {
            field,
            requirement,
            value: value.to_string(),
        }
    }
}

/// Checks that every row is finite, naming the argument and the first bad row.
pub fn check_finite(what: &'static str, points: &[[f64; 3]]) -> Result<(), ReachError> {
    match points
        .iter()
        .position(|p| !(p[0].is_finite() && p[1].is_finite() && p[2].is_finite()))
    {
        Some(row) => Err(ReachError::NonFinite {
            what,
            row,
            value: points[row],
        }),
        None => Ok(()),
    }
}
