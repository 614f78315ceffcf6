//! The world a certificate carries (schema version 3): the scenario's canonical TOML written
//! into `scenario.toml` ([`carried_toml`]), the scenario read back from it and checked against
//! the recorded hash ([`Certificate::scenario`]), and the comparison of a scenario given instead
//! with the recorded one, naming the first physical difference ([`Certificate::scenario_mismatch`],
//! via [`Scenario::difference`]).
//!
//! A version-2 document carries no scenario: it names one, which is read only when it is built
//! in; a name that is not built in is never opened as a path (the caller gives the file).

use super::Certificate;
use super::CertificateError;
use crate::scenario::{builtin, Scenario};

/// The label a carried scenario's errors name.
pub const CARRIED_SOURCE: &str = "<certificate scenario.toml>";

/// The text stored in `scenario.toml`: the canonical TOML without the `[skills]` table (its
/// paths are relative to a file the certificate does not carry).
pub fn carried_toml(scenario: &Scenario) -> String {
    let mut bare = scenario.clone();
    bare.skills.clear();
    bare.to_toml()
}

impl Certificate {
    /// The scenario the document carries: its `scenario.toml` (version 3), which must load and
    /// have the recorded `scenario.hash`, or (version 2) the built-in scenario it names. Errors
    /// name the field: `scenario.toml` (absent, not a scenario, another hash) or `scenario.name`
    /// (a version-2 name that is not built in).
    pub fn scenario(&self) -> Result<Scenario, CertificateError> {
        let doc = &self.scenario;
        let Some(text) = &doc.toml else {
            if self.version >= 3 {
                return Err(CertificateError::field(
                    "scenario.toml",
                    "(absent)",
                    "the scenario's canonical TOML",
                ));
            }
            if builtin::names().contains(&doc.name.as_str()) {
                return Scenario::builtin(&doc.name).map_err(|e| {
                    CertificateError::field("scenario.name", &doc.name, format!("{e}"))
                });
            }
            return Err(CertificateError::field(
                "scenario.name",
                &doc.name,
                format!(
                    "a built-in scenario ({}): a version-{} certificate carries no scenario, \
                     give its scenario file (--scenario FILE)",
                    builtin::names().join(", "),
                    self.version
                ),
            ));
        };
        let carried = Scenario::from_toml(text, CARRIED_SOURCE).map_err(|e| {
            CertificateError::field("scenario.toml", "a text that is not a scenario", e)
        })?;
        if carried.hash() != doc.hash {
            return Err(CertificateError::field(
                "scenario.toml",
                format!("a scenario of hash {}", carried.hash()),
                format!("the scenario of the recorded scenario.hash {}", doc.hash),
            ));
        }
        Ok(carried)
    }

    /// `None` when `given` has the recorded hash; else `(found, expected)` for the field
    /// `scenario.hash`: the recorded hash, and the given one with what physically differs from
    /// the carried scenario (when the document carries one that loads).
    pub fn scenario_mismatch(&self, given: &Scenario) -> Option<(String, String)> {
        if self.scenario.hash == given.hash() {
            return None;
        }
        let what = self
            .scenario
            .toml
            .as_deref()
            .and_then(|t| Scenario::from_toml(t, CARRIED_SOURCE).ok())
            .and_then(|c| c.difference(given))
            .map_or_else(String::new, |d| {
                format!(" (scenario {:?} given: {d})", given.name())
            });
        Some((
            self.scenario.hash.clone(),
            format!("{}{what}", given.hash()),
        ))
    }
}
