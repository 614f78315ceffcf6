//! Scenarios compiled into the crate (`include_str!` of `rust_core/scenarios/*.toml`).

use super::{Scenario, ScenarioError};

/// `(name, TOML text)` of every built-in scenario.
const BUILTIN: &[(&str, &str)] = &[
    ("paper", include_str!("../../scenarios/paper.toml")),
    ("corridor", include_str!("../../scenarios/corridor.toml")),
];

/// Names of the built-in scenarios.
pub fn names() -> Vec<&'static str> {
    BUILTIN.iter().map(|(n, _)| *n).collect()
}

/// The TOML text of the built-in scenario `name`.
pub fn text(name: &str) -> Option<&'static str> {
    BUILTIN.iter().find(|(n, _)| *n == name).map(|(_, t)| *t)
}

/// Loads (and validates) the built-in scenario `name`; its source is `builtin:NAME`.
pub fn load(name: &str) -> Result<Scenario, ScenarioError> {
    let text = text(name).ok_or_else(|| ScenarioError::UnknownBuiltin {
        name: name.to_string(),
        known: names(),
    })?;
    Scenario::from_toml(text, &format!("builtin:{name}"))
}
