//! Which Lipschitz constant step mode's Theorem 2 uses ([`LipschitzSource`]): the global
//! closed-loop bound over the workspace (the default), or the local bound of the closed-loop
//! step over each sampled set R̄_{t−1} ([`crate::proof::lipschitz`]), with both reported side by
//! side ([`LocalConstants`]). Derivation and soundness: `docs/lipschitz.md`, "Local constants".

use serde::{Deserialize, Serialize};

use super::probability::{Combined, StepBound};
use crate::proof::LocalGrid;

/// The constant δ_t is computed with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LipschitzSource {
    /// The law's global bound over the workspace, composed with the dynamics' Jacobian bounds
    /// ([`super::probability::closed_loop_lipschitz`]).
    #[default]
    Global,
    /// The law's local bound of the closed-loop step over each sampled set
    /// ([`super::FeedbackLaw::local_lipschitz`]); a law without one is an error.
    Local,
}

impl LipschitzSource {
    /// `"global"` or `"local"`.
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "global" => Some(Self::Global),
            "local" => Some(Self::Local),
            _ => None,
        }
    }

    /// The name [`LipschitzSource::parse`] reads.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Global => "global",
            Self::Local => "local",
        }
    }
}

impl std::fmt::Display for LipschitzSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Options of step mode's constant (a certificate's `parameters.lipschitz` in step mode).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct LipschitzOptions {
    /// Which constant δ_t uses.
    pub source: LipschitzSource,
    /// Pieces of each set's bounding box for the local bound.
    pub grid: LocalGrid,
}

impl LipschitzOptions {
    /// Checks the grid: three counts ≥ 1 (the error names `lipschitz.grid.cells`).
    pub fn validate(&self) -> Result<(), super::ReachError> {
        if self.grid.cells.contains(&0) {
            return Err(super::ReachError::param(
                "lipschitz.grid.cells",
                "three counts >= 1",
                format!("{:?}", self.grid.cells),
            ));
        }
        Ok(())
    }
}

/// The local constant of one set.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LocalStep {
    /// The step `t` (the set sampled is R̄_{t−1}).
    pub step: usize,
    /// The local bound of `Lip(g)` over R̄_{t−1} (scaled coordinates).
    pub lipschitz: f64,
    /// The local bound of `Lip(g − id)` over R̄_{t−1}.
    pub delta_lipschitz: f64,
    /// Pieces of the bounding box that meet the set.
    pub pieces: usize,
    /// The most straddling hidden neurons on a piece.
    pub straddling: usize,
}

/// Step mode with [`LipschitzSource::Local`]: the local constants per set, and the δ_t and
/// combination the global constant gives, side by side with the statement's (which uses the
/// local ones).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LocalConstants {
    /// The local constant of every sampled set.
    pub per_step: Vec<LocalStep>,
    /// δ_t with the global constant (what [`LipschitzSource::Global`] reports).
    pub global_per_step: Vec<StepBound>,
    /// Their union bound and product.
    pub global_combined: Combined,
}
