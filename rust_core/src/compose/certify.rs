//! The certifying re-run (no selected bound): once a search has chosen a strategy, exactly that
//! strategy is run again, leg after leg from X0, with fresh seeds that are derived independently
//! of the search's ([`certify_seed`]: the session seed, the leg's position, kind and skill, under
//! a label of its own), and the certificate's sets and bound are those of this re-run.
//!
//! Why: the search decides many legs and keeps those that verified, so the sets it kept are
//! selected on their own samples; a bound computed from them covers only the legs finally
//! chosen (a selection effect). The re-run's samples are drawn after the choice and play no part
//! in it, so its sets are an ordinary ε-RandUP estimate of the chosen strategy. A re-run leg
//! finds its own horizon (the first step whose set lies in the edge guard); when a leg does not
//! verify again, nothing is certified and the diagnosis says which leg and why.

use super::cache::{key_u64, KeyBuilder};
use super::leg::{LegKind, LegRunner, LegSpec};
use super::outcome::ChosenLeg;
use super::reach_runner::ReachRunner;
use super::ComposeError;
use std::sync::Arc;

/// The seed of leg `k` (spec `spec`, skill hash `skill_hash`) in the certifying re-run of a
/// session with seed `session_seed`. It does not depend on the start set or on anything the
/// search computed, and the label `certify` keeps it apart from every search seed.
pub fn certify_seed(session_seed: u64, k: usize, spec: &LegSpec, skill_hash: &str) -> u64 {
    let kind = match spec.kind {
        LegKind::Edge { edge } => format!("edge {edge}"),
        LegKind::Prefix { state, steps } => format!("prefix {state} {steps}"),
        LegKind::Jump { edge } => format!("jump {edge}"),
    };
    key_u64(
        &KeyBuilder::default()
            .part("certify", &session_seed.to_le_bytes())
            .part("leg", &(k as u64).to_le_bytes())
            .part("kind", kind.as_bytes())
            .part("skill", skill_hash.as_bytes())
            .finish(),
    )
}

/// The outcome of a certifying re-run.
#[derive(Debug, Clone)]
pub struct Certified {
    /// The re-run legs (jumps as chosen; every moving leg with the re-run's record), when every
    /// leg verified again.
    pub legs: Vec<ChosenLeg>,
    /// Why the re-run does not certify the strategy (the first leg that failed), if so.
    pub failure: Option<String>,
    /// The index of that leg.
    pub failed_leg: Option<usize>,
}

/// Re-runs `strategy` with [`certify_seed`]s of `session_seed` (see the module docs).
pub fn certify(
    runner: &mut ReachRunner<'_>,
    strategy: &[ChosenLeg],
    session_seed: u64,
) -> Result<Certified, ComposeError> {
    rerun(
        runner,
        strategy,
        &|k, spec, hash| Ok(certify_seed(session_seed, k, spec, hash)),
        &|seed| format!("the certifying re-run (fresh seed {seed})"),
        "the search's sets are not certified",
    )
}

/// Re-runs `strategy` leg after leg from X0, moving leg `k` (spec `spec`, skill hash `hash`)
/// with the seed `seed_of(k, spec, hash)`, each leg from the previous re-run leg's end set and
/// finding its own horizon; the jumps as given. The one re-run of a chosen strategy: the
/// certifying re-run ([`certify`]) and the re-run of the search's own legs from their recorded
/// seeds (`crate::certificate::tube`). A leg that does not verify again ends the re-run with a
/// failure naming it (`what(seed)` names the re-run, `consequence` says what follows).
pub fn rerun(
    runner: &mut ReachRunner<'_>,
    strategy: &[ChosenLeg],
    seed_of: &dyn Fn(usize, &LegSpec, &str) -> Result<u64, ComposeError>,
    what: &dyn Fn(u64) -> String,
    consequence: &str,
) -> Result<Certified, ComposeError> {
    let mut start = runner.initial();
    let mut legs = Vec::with_capacity(strategy.len());
    for (k, leg) in strategy.iter().enumerate() {
        let Some(skill) = leg.skill else {
            legs.push(ChosenLeg {
                record: None,
                ..leg.clone()
            });
            continue;
        };
        let spec = LegSpec {
            kind: leg.kind,
            skill,
        };
        let hash = runner.skills.get(skill).map_or("", |s| s.hash.as_str());
        let seed = seed_of(k, &spec, hash)?;
        let out = runner.run_fresh(&start, &spec, seed)?;
        let Some(horizon) = out.record.verdict.horizon() else {
            return Ok(Certified {
                legs: vec![],
                failed_leg: Some(k),
                failure: Some(format!(
                    "{} of leg {k} (q{} -> q{} with {}) {}; {consequence}",
                    what(seed),
                    leg.from_state,
                    leg.to_state,
                    runner.skills.get(skill).map_or("?", |s| s.name.as_str()),
                    out.record.verdict.describe()
                )),
            });
        };
        legs.push(ChosenLeg {
            horizon,
            record: Some(Arc::new(out.record.clone())),
            ..leg.clone()
        });
        start = out.end.clone().expect("a verified leg has an end set");
    }
    Ok(Certified {
        legs,
        failure: None,
        failed_leg: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn certify_seeds_differ_by_leg_session_and_skill() {
        let spec = LegSpec {
            kind: LegKind::Edge { edge: 1 },
            skill: 0,
        };
        let a = certify_seed(0, 0, &spec, "h");
        assert_eq!(a, certify_seed(0, 0, &spec, "h"));
        assert_ne!(a, certify_seed(1, 0, &spec, "h"));
        assert_ne!(a, certify_seed(0, 1, &spec, "h"));
        assert_ne!(a, certify_seed(0, 0, &spec, "g"));
        let prefix = LegSpec {
            kind: LegKind::Prefix { state: 0, steps: 2 },
            skill: 0,
        };
        assert_ne!(a, certify_seed(0, 0, &prefix, "h"));
    }
}
