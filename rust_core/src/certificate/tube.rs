//! Which tube a certificate's strategy is validated against ([`Tube`]), and the search's own
//! tube: the sets of the legs the search chose, regenerated from the seeds the document records.
//!
//! A certificate records the sets of the certifying re-run ([`crate::compose::certify`]: fresh
//! seeds, independent of the search). The search chose the strategy on sets of its own, computed
//! with the seeds recorded as `strategy[k].search_seed`; those sets were never certified, but an
//! audit may want to validate them (a worst-case noise figure measured before certificates were
//! re-run is a figure about them). [`search_tube`] re-runs the recorded strategy with the
//! recorded search seeds, leg after leg from X0 — [`crate::compose::certify::rerun`], the code
//! the certifying re-run and `check`'s regeneration use — and requires every leg to reproduce
//! its recorded `search_horizon`: the search's run of a leg is a pure function of its start set,
//! its skill and guards, the parameters and its seed, so the re-run is the search's leg exactly.

use serde::{Deserialize, Serialize};

use super::schema::Certificate;
use super::CertificateError;
use crate::compose::certify::rerun;
use crate::compose::rollout::PlanLeg;
use crate::compose::{ChosenLeg, ComposeError, ComposeSkill, Verifier};
use crate::reach::Progress;
use crate::scenario::Scenario;

/// The sets a validation measures departures from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Tube {
    /// The certified sets: the certifying re-run's, as the document records them.
    #[default]
    Certified,
    /// The search's own sets: its legs re-run with the recorded `search_seed`s ([`search_tube`]).
    Search,
}

impl Tube {
    /// Every tube.
    pub const ALL: [Tube; 2] = [Self::Certified, Self::Search];

    /// The tube's name.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Certified => "certified",
            Self::Search => "search",
        }
    }

    /// Parses a name of [`Tube::ALL`].
    pub fn parse(name: &str) -> Result<Self, ComposeError> {
        Self::ALL
            .into_iter()
            .find(|t| t.as_str() == name)
            .ok_or_else(|| ComposeError::param("tube", "one of certified, search", name))
    }
}

impl std::fmt::Display for Tube {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl Certificate {
    /// The rollout plan of the strategy over `skills` against the sets of `tube`: the recorded
    /// sets ([`Certificate::rollout_plan`]) or the search's ([`search_tube`]; in `proven` mode
    /// the recorded sets, which are the search's proven legs).
    pub fn validation_plan(
        &self,
        tube: Tube,
        scenario: &Scenario,
        skills: &[ComposeSkill],
        progress: &mut dyn FnMut(&str, Progress) -> bool,
    ) -> Result<Vec<PlanLeg>, CertificateError> {
        match tube {
            Tube::Certified => self.rollout_plan(skills),
            // Proven mode has no certifying re-run: the recorded legs are the search's own.
            Tube::Search if self.parameters.mode == crate::reach::Mode::Proven => {
                self.rollout_plan(skills)
            }
            Tube::Search => search_tube(self, scenario, skills, progress),
        }
    }
}

/// The search's own tube of `cert` as a rollout plan over `skills` (see the module docs): each
/// leg with its `search_horizon` and the sets of its re-run with its `search_seed`. Errors name
/// the field the re-run does not reproduce (`strategy[k].search_seed` when a leg does not verify
/// again, `strategy[k].search_horizon` when it verifies at another horizon).
pub fn search_tube(
    cert: &Certificate,
    scenario: &Scenario,
    skills: &[ComposeSkill],
    progress: &mut dyn FnMut(&str, Progress) -> bool,
) -> Result<Vec<PlanLeg>, CertificateError> {
    cert.inputs_match(scenario, skills)?;
    if !cert.verified {
        return Err(CertificateError::NotVerified);
    }
    let mut strategy = Vec::with_capacity(cert.strategy.len());
    for (k, leg) in cert.strategy.iter().enumerate() {
        let skill = cert.leg_skill(k, skills)?;
        let horizon = match (skill, leg.search_horizon) {
            (None, _) => leg.horizon,
            (Some(_), Some(h)) => h,
            (Some(_), None) => {
                return Err(CertificateError::field(
                    format!("strategy[{k}].search_horizon"),
                    "null",
                    "the horizon of the search's run of a moving leg",
                ))
            }
        };
        strategy.push(ChosenLeg {
            kind: leg.kind,
            skill,
            horizon,
            from_state: leg.from_state,
            to_state: leg.to_state,
            record: None,
        });
    }
    let seeds: Vec<Option<u64>> = cert.strategy.iter().map(|l| l.search_seed).collect();
    let seed_of = |k: usize, _: &crate::compose::LegSpec, _: &str| {
        seeds[k].ok_or_else(|| {
            ComposeError::param("search_seed", "the seed of the search's run", "null")
        })
    };
    let mut verifier = Verifier::new(scenario.clone(), skills.to_vec())?;
    let graph = verifier.graph(&cert.task.formula)?;
    let options = cert.parameters.verify_options();
    let rerun = verifier.with_runner(
        &graph,
        &cert.task.initial_set(),
        &options,
        progress,
        |runner| {
            rerun(
                runner,
                &strategy,
                &seed_of,
                &|seed| format!("the re-run with the recorded search seed {seed}"),
                "it is not the search's leg",
            )
        },
    )?;
    if let Some(why) = rerun.failure {
        let k = rerun.failed_leg.unwrap_or(0);
        return Err(CertificateError::field(
            format!("strategy[{k}].search_seed"),
            seeds
                .get(k)
                .copied()
                .flatten()
                .map_or("null".into(), |s| s.to_string()),
            why,
        ));
    }
    let mut plan = Vec::with_capacity(strategy.len());
    for (k, (want, got)) in strategy.iter().zip(&rerun.legs).enumerate() {
        if got.horizon != want.horizon {
            return Err(CertificateError::field(
                format!("strategy[{k}].search_horizon"),
                want.horizon,
                format!("{} (the re-run with the recorded search seed)", got.horizon),
            ));
        }
        let sets = match &got.record {
            Some(r) => cert.parameters.recorded_sets(k, &r.steps)?,
            None => vec![],
        };
        plan.push(PlanLeg {
            leg: ChosenLeg {
                record: None,
                ..got.clone()
            },
            sets,
        });
    }
    Ok(plan)
}
