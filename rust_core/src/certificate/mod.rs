//! The certificate: a versioned JSON document recording a verification (scenario and task, the
//! DFA, the strategy, every parameter, the probability bound with its ingredients, per-step set
//! summaries, timings, software version), or, when nothing verified, the diagnosis (every leg
//! tried and why it failed). [`schema`] defines, reads and builds the document; [`mod@check`]
//! regenerates a certificate from its recorded inputs and compares it with the given one
//! ([`structure`]: the strategy's structure by the time semantics; [`diff`]: the field-by-field
//! comparison naming the first differing path; [`tube`]: the sets a validation measures, the
//! certified ones or the search's own); [`world`] is the scenario a document carries;
//! [`hints`] what a diagnosis suggests trying.

pub mod check;
pub mod diff;
pub mod hints;
pub mod schema;
pub mod structure;
pub mod tube;
pub mod world;

use thiserror::Error;

pub use check::{check, check_json, CheckReport, Reseeded};
pub use diff::{Mismatch, SET_TOLERANCE};
pub use schema::{BoundKind, Certificate, FORMAT, NUMERICS_SINCE, READABLE, VERSION};
pub use tube::{search_tube, Tube};

/// Errors of reading and checking certificates.
#[derive(Debug, Error)]
pub enum CertificateError {
    /// Not JSON.
    #[error("not a skillweave certificate: not JSON: {reason}")]
    Json {
        /// The parser's message.
        reason: String,
    },
    /// JSON, but not a document of this schema and version: the field named is missing, of the
    /// wrong type or value.
    #[error("malformed certificate: field {field}: {reason}")]
    Malformed {
        /// The field path (`version`, `strategy[1].horizon`, `(document)`).
        field: String,
        /// What is wrong with it.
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
