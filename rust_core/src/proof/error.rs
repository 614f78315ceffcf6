//! Errors of the proof engine.

/// What a relaxation is missing for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Unsupported {
    /// A hidden activation.
    Activation,
    /// An action post-processing kind.
    ActionKind,
    /// An observation transform.
    Observation,
    /// A feedback law without a network (a hand-written law).
    Law,
}

impl std::fmt::Display for Unsupported {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::Activation => "activation",
            Self::ActionKind => "action kind",
            Self::Observation => "observation transform",
            Self::Law => "feedback law",
        })
    }
}

/// Errors of [`super`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ProofError {
    /// A skill uses a map the engine has no sound relaxation for.
    #[error("skill `{skill}`: no relaxation for the {what} `{name}` (supported: {supported})")]
    NoRelaxation {
        /// The skill (its goal).
        skill: String,
        /// Which part of the pipeline.
        what: Unsupported,
        /// The name found.
        name: String,
        /// The names supported.
        supported: String,
    },
    /// A skill's network does not fit the pipeline (input or output size).
    #[error("skill `{skill}`: {reason}")]
    Shape {
        /// The skill (its goal).
        skill: String,
        /// What is wrong.
        reason: String,
    },
    /// A parameter is out of range.
    #[error("proof parameter `{field}` must be {requirement}, got {value}")]
    Param {
        /// The parameter.
        field: &'static str,
        /// What it must satisfy.
        requirement: &'static str,
        /// The value given.
        value: String,
    },
    /// A leg names a skill index that does not exist.
    #[error("leg {leg} names skill {skill}, but only {count} skills were given")]
    SkillIndex {
        /// The leg.
        leg: usize,
        /// The index.
        skill: usize,
        /// How many skills there are.
        count: usize,
    },
    /// The scenario or a guard could not be prepared (the composer's error, as text).
    #[error("{0}")]
    Compose(String),
}
