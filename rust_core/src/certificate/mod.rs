//! The certificate: a versioned JSON document recording a verification (scenario and task, the
//! DFA, the strategy, every parameter, the probability bound with its ingredients, per-step set
//! summaries, timings, software version), or, when nothing verified, the diagnosis (every leg
//! tried and why it failed). [`schema`] defines and builds the document; [`check`] re-runs a
//! certificate and rejects tampered ones naming the field.

pub mod check;
pub mod schema;

use thiserror::Error;

pub use check::{check, CheckReport};
pub use schema::{Certificate, FORMAT, VERSION};

/// Errors of reading and checking certificates.
#[derive(Debug, Error)]
pub enum CertificateError {
    /// Not JSON, or not this schema.
    #[error("not a skillweave certificate: {reason}")]
    Json {
        /// The parser's message.
        reason: String,
    },
    /// A field does not match what the re-run or the scenario says.
    #[error("certificate field {field}: found {found}, expected {expected}")]
    Field {
        /// The field path, e.g. `strategy[1].horizon`.
        field: String,
        /// The certificate's value.
        found: String,
        /// The value recomputed or required.
        expected: String,
    },
    /// The document records a failed verification.
    #[error("the document is a diagnosis (verified = false): there is nothing to check")]
    NotVerified,
    /// Re-running failed with an error.
    #[error(transparent)]
    Compose(#[from] crate::compose::ComposeError),
}

impl CertificateError {
    /// A [`CertificateError::Field`].
    pub fn field(field: impl Into<String>, found: impl ToString, expected: impl ToString) -> Self {
        Self::Field {
            field: field.into(),
            found: found.to_string(),
            expected: expected.to_string(),
        }
    }
}
