//! A strategy of a scenario proven end to end: skills prepared for the scenario's robot, guards
//! given by region names over the composer's point-robot layout of by-kind labels
//! ([`crate::compose::labels::verification_layout`], `docs/semantics.md`), and [`prove_chain`].

use super::closed_loop::ProvableSkill;
use super::error::ProofError;
use super::tube::{prove_chain, ProofLeg, ProofOptions, ProofReport};
use crate::compose::labels::verification_layout;
use crate::geometry::Layout;
use crate::policy::Skill;
use crate::reach::{BoxSet, Dnf};
use crate::scenario::Scenario;

/// A guard as `(positive, negative)` region-name terms (a DNF).
pub type NamedGuard = Vec<(Vec<String>, Vec<String>)>;

/// One leg by names: the skill index, the checked reach and stay guards, and H̄.
#[derive(Debug, Clone, PartialEq)]
pub struct NamedLeg {
    /// Index into the skills.
    pub skill: usize,
    /// The guard of the last set.
    pub reach: NamedGuard,
    /// The guard of the sets before it.
    pub stay: NamedGuard,
    /// H̄.
    pub max_steps: usize,
}

fn dnf(layout: &Layout, g: &NamedGuard) -> Result<Dnf, ProofError> {
    let mut terms = vec![];
    for (pos, neg) in g {
        let idx = |names: &Vec<String>| {
            names
                .iter()
                .map(|n| {
                    layout
                        .region_index(n)
                        .map_err(|e| ProofError::Compose(format!("guard region `{n}`: {e}")))
                })
                .collect::<Result<Vec<_>, _>>()
        };
        terms.push((idx(pos)?, idx(neg)?));
    }
    Dnf::new(terms, layout.regions().len()).map_err(|e| ProofError::Compose(e.to_string()))
}

/// Proves `legs` of `scenario` from `x0` with `skills` (see [`prove_chain`]); the noise bound is
/// `opts.noise` (callers usually set it to the scenario's `robot.noise_bound`).
pub fn prove_strategy(
    scenario: &Scenario,
    skills: &[&Skill],
    x0: &BoxSet,
    legs: &[NamedLeg],
    opts: &ProofOptions,
) -> Result<ProofReport, ProofError> {
    let (layout, _) =
        verification_layout(scenario).map_err(|e| ProofError::Compose(e.to_string()))?;
    let robot = scenario.robot();
    let prepared = skills
        .iter()
        .map(|s| ProvableSkill::new(s, robot))
        .collect::<Result<Vec<_>, _>>()?;
    let legs = legs
        .iter()
        .map(|l| {
            Ok(ProofLeg {
                skill: l.skill,
                stay: dnf(&layout, &l.stay)?,
                reach: dnf(&layout, &l.reach)?,
                max_steps: l.max_steps,
            })
        })
        .collect::<Result<Vec<_>, ProofError>>()?;
    prove_chain(&layout, &prepared, x0, &legs, opts)
}
