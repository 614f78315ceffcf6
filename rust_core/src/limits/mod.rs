//! Resource limits and interruption, checked *before* work starts: every size that scales memory
//! or time (samples, rollouts, environments, horizon, automaton construction work, regions,
//! vertices, file sizes) is compared with a documented limit, and a refusal is a typed
//! [`LimitError`] naming the parameter, its value, the limit and how to raise it.
//!
//! - [`memory`]: the process-wide memory budget (`max_memory`, default half of the machine's
//!   physical memory, `SKILLWEAVE_MAX_MEMORY` or [`set_max_memory`] to change it) and the
//!   estimate-before-allocating check the batch computations call.
//! - [`work`]: the automaton-construction work budget (letters evaluated by formula progression).
//! - [`interrupt`]: the process-wide interrupt flag that every long loop polls (the Python binding
//!   sets it on Ctrl-C; the core itself never touches Python).
//! - [`file`]: reading input files: regular files only, with a size cap.

pub mod file;
pub mod interrupt;
pub mod memory;
pub mod work;

use thiserror::Error;

pub use file::{read_regular, read_regular_text, write_atomic, FileError};
pub use interrupt::{check_interrupt, Interrupted};
pub use memory::{check_memory, max_memory, set_max_memory};
pub use work::{max_dfa_work, set_max_dfa_work};

/// Largest horizon bound `H̄` (steps of τ per leg): a leg that has not reached after this many
/// steps is not going to be certified by running longer.
pub const MAX_HORIZON: usize = 100_000;
/// Largest scenario file (TOML text).
pub const MAX_SCENARIO_BYTES: u64 = 4 << 20;
/// Largest certificate file (JSON text; recorded hulls included).
pub const MAX_CERTIFICATE_BYTES: u64 = 256 << 20;
/// Largest skill file (`.safetensors`).
pub const MAX_SKILL_BYTES: u64 = 256 << 20;
/// Largest automaton file (HOA text).
pub const MAX_AUTOMATON_BYTES: u64 = 16 << 20;

/// The fixed limits by name (for `get_limits` and the docs).
pub const FIXED: &[(&str, u64)] = &[
    ("max_horizon", MAX_HORIZON as u64),
    ("max_regions", crate::geometry::MAX_REGIONS as u64),
    (
        "max_vertices",
        crate::geometry::polygon::MAX_VERTICES as u64,
    ),
    ("max_scenario_bytes", MAX_SCENARIO_BYTES),
    ("max_certificate_bytes", MAX_CERTIFICATE_BYTES),
    ("max_skill_bytes", MAX_SKILL_BYTES),
    ("max_automaton_bytes", MAX_AUTOMATON_BYTES),
];

/// What a [`LimitError`] says.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LimitDetail {
    /// The parameter (an argument, a file field or a computed quantity).
    pub parameter: String,
    /// Its value.
    pub value: u128,
    /// The largest accepted value.
    pub limit: u128,
    /// Why the limit is what it is (e.g. the memory estimate), with a leading separator.
    pub why: String,
    /// How to raise the limit (or that it is fixed).
    pub raise: String,
}

impl std::fmt::Display for LimitDetail {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} = {} is over the limit of {}{}; {}",
            self.parameter, self.value, self.limit, self.why, self.raise
        )
    }
}

/// A size over its limit, refused before any work was done (boxed: error enums stay small).
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("{0}")]
pub struct LimitError(pub Box<LimitDetail>);

impl std::ops::Deref for LimitError {
    type Target = LimitDetail;
    fn deref(&self) -> &LimitDetail {
        &self.0
    }
}

impl From<LimitDetail> for LimitError {
    fn from(d: LimitDetail) -> Self {
        Self(Box::new(d))
    }
}

impl LimitError {
    /// A fixed limit (not a matter of resources).
    pub fn fixed(parameter: impl Into<String>, value: u128, limit: u128, reason: &str) -> Self {
        LimitDetail {
            parameter: parameter.into(),
            value,
            limit,
            why: String::new(),
            raise: format!("this limit is fixed ({reason})"),
        }
        .into()
    }
}

/// Checks `value <= limit` for a fixed limit.
pub fn check_fixed(
    parameter: &str,
    value: u128,
    limit: u128,
    reason: &str,
) -> Result<(), LimitError> {
    if value > limit {
        Err(LimitError::fixed(parameter, value, limit, reason))
    } else {
        Ok(())
    }
}

/// Formats a byte count for messages (`1.5 GiB`).
pub fn human_bytes(bytes: u128) -> String {
    const UNITS: [&str; 5] = ["B", "KiB", "MiB", "GiB", "TiB"];
    let mut v = bytes as f64;
    let mut u = 0;
    while v >= 1024.0 && u + 1 < UNITS.len() {
        v /= 1024.0;
        u += 1;
    }
    if u == 0 {
        format!("{bytes} B")
    } else {
        format!("{v:.1} {}", UNITS[u])
    }
}
