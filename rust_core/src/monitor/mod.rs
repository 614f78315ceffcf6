//! Runtime assurance over a certificate (beyond the paper): a monitor that, at every step `t`,
//! checks that the actual state lies in the certified set R̄_t of that step, and on the first
//! departure reports the step and the distance outside and switches the robot to a safe fallback
//! (stop: zero inputs).
//!
//! The certified sets are the reachability engine's own [`ReachSet`]s (the initial box and the
//! ε-padded hulls `H ⊕ B(ε)` in the certificate's scaled coordinates), and membership is the
//! engine's exact test ([`ReachSet::contains`]: inside the hull or within ε of it), so the
//! monitor fires exactly when the state leaves the set the certificate speaks about. The
//! probability bound of a certificate assumes the modelled dynamics (noise within V); a state
//! outside its certified set is evidence that the model no longer holds, e.g. the slipping wheel
//! of [`crate::dynamics::slip`].
//!
//! Files: [`certificate`] (the tube of a certificate), [`tube`] ([`CertifiedTube`]: the sets in step order, membership and the distance
//! outside), [`runtime`] ([`Monitor`]: the online monitor of N robots with the stop fallback),
//! [`offline`] (first departures and distances over recorded trajectories, in parallel).

pub mod certificate;
pub mod offline;
pub mod runtime;
pub mod tube;

pub use certificate::tube_from_certificate;
pub use offline::{distances_outside, distances_outside_at, first_departures};
pub use runtime::Monitor;
pub use tube::{Alarm, CertifiedTube, Check};

use crate::reach::{ReachSet, Scaling};

/// Below this many robots the batch checks run serially; from it on with rayon.
pub const PAR_THRESHOLD: usize = 256;

/// Errors of the monitor module; every variant carries the offending value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MonitorError {
    /// A tube needs at least one certified set.
    #[error("a certified tube needs at least one set, got none")]
    Empty,
    /// A padded hull of the tube was computed in other scaled coordinates than the tube's.
    #[error(
        "certified set {index} uses scaling (position {got_position}, heading {got_heading}), \
         the tube uses (position {position}, heading {heading})"
    )]
    ScalingMismatch {
        /// Index of the set in the tube.
        index: usize,
        /// The tube's position factor.
        position: f64,
        /// The tube's heading factor.
        heading: f64,
        /// The set's position factor.
        got_position: f64,
        /// The set's heading factor.
        got_heading: f64,
    },
    /// The tube's scaling is invalid.
    #[error("tube scaling: {0}")]
    Scaling(crate::reach::ReachError),
    /// A certificate cannot be monitored (a diagnosis, hulls not recorded, steps missing).
    #[error("certificate cannot be monitored: {reason}")]
    NotCertified {
        /// What is missing or wrong, with the field path.
        reason: String,
    },
    /// A state is NaN or infinite.
    #[error("`{what}` row {row} is not finite: {value:?}")]
    NonFinite {
        /// The argument holding the value.
        what: &'static str,
        /// The row index (robot, or robot·steps + step for trajectories).
        row: usize,
        /// The row received.
        value: [f64; 3],
    },
    /// A batch argument has the wrong number of rows.
    #[error("`{what}` has {got} rows, expected {expected}")]
    LengthMismatch {
        /// The argument.
        what: &'static str,
        /// The number required.
        expected: usize,
        /// The number received.
        got: usize,
    },
}

/// Checks every row is finite, naming the argument and the first bad row.
pub(crate) fn check_finite(what: &'static str, states: &[[f64; 3]]) -> Result<(), MonitorError> {
    match states.iter().position(|x| !x.iter().all(|v| v.is_finite())) {
        Some(row) => Err(MonitorError::NonFinite {
            what,
            row,
            value: states[row],
        }),
        None => Ok(()),
    }
}

/// Checks that every padded hull in `sets` uses `scaling`.
pub(crate) fn check_scaling(sets: &[ReachSet], scaling: Scaling) -> Result<(), MonitorError> {
    scaling.validate().map_err(MonitorError::Scaling)?;
    for (index, set) in sets.iter().enumerate() {
        if let ReachSet::Padded(p) = set {
            let s = p.scaling();
            if s != scaling {
                return Err(MonitorError::ScalingMismatch {
                    index,
                    position: scaling.position,
                    heading: scaling.heading,
                    got_position: s.position,
                    got_heading: s.heading,
                });
            }
        }
    }
    Ok(())
}
