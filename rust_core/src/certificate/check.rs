//! Checking a certificate: the document is compared with the scenario and skills at hand (hashes,
//! automaton, strategy shape), then every leg is re-run with the certified parameters and the
//! certified seed (or another one) and must verify with the certified horizon. With the same seed
//! the re-run is identical (the engine is deterministic); with another seed the same strategy
//! verifies again with high probability. The re-run evaluates the networks in the certified
//! precision (`parameters.precision`, `f64` for documents without it). Any mismatch is reported
//! naming the field.

use serde::{Deserialize, Serialize};

use super::schema::{bound_of, BoundDoc, Certificate, LegDoc};
use super::CertificateError;
use crate::compose::leg::{GuardRef, LegKind, LegRunner, LegSpec};
use crate::compose::semantics::checked_guards;
use crate::compose::{ComposeSkill, SearchParams, Verifier, VerifyOptions};
use crate::reach::{Progress, ReachParams};
use crate::scenario::{InitialSet, Scenario};

/// What a successful check found.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CheckReport {
    /// The seed of the re-run.
    pub seed: u64,
    /// Whether it was the certified seed.
    pub same_seed: bool,
    /// Whether every re-run leg reproduced the certified record exactly (same seed only).
    pub identical: bool,
    /// The horizons re-verified.
    pub horizons: Vec<usize>,
    /// The bound of the re-run.
    pub bound: BoundDoc,
}

/// Checks `cert` against `scenario` and `skills`, re-running with `seed` (default: the
/// certified one).
pub fn check(
    cert: &Certificate,
    scenario: &Scenario,
    skills: &[ComposeSkill],
    seed: Option<u64>,
    progress: &mut dyn FnMut(&str, Progress) -> bool,
) -> Result<CheckReport, CertificateError> {
    if !cert.verified {
        return Err(CertificateError::NotVerified);
    }
    if cert.scenario.hash != scenario.hash() {
        return Err(CertificateError::field(
            "scenario.hash",
            &cert.scenario.hash,
            scenario.hash(),
        ));
    }
    let p = &cert.parameters;
    let r = scenario.robot();
    if p.noise_bound != r.noise_bound {
        return Err(CertificateError::field(
            "parameters.noise_bound",
            p.noise_bound,
            r.noise_bound,
        ));
    }
    if p.robot_radius != r.radius {
        return Err(CertificateError::field(
            "parameters.robot_radius",
            p.robot_radius,
            r.radius,
        ));
    }
    // Skills: by name, with matching hashes.
    let mut index = vec![];
    for (i, s) in cert.skills.iter().enumerate() {
        let Some(k) = skills.iter().position(|k| k.name == s.name) else {
            return Err(CertificateError::field(
                format!("skills[{i}].name"),
                &s.name,
                format!("one of the skills given ({})", names(skills)),
            ));
        };
        if skills[k].hash != s.hash {
            return Err(CertificateError::field(
                format!("skills[{i}].hash"),
                &s.hash,
                &skills[k].hash,
            ));
        }
        if skills[k].goal != s.goal {
            return Err(CertificateError::field(
                format!("skills[{i}].goal"),
                &s.goal,
                &skills[k].goal,
            ));
        }
        index.push(k);
    }
    let used: Vec<ComposeSkill> = index.iter().map(|&k| skills[k].clone()).collect();
    let mut verifier = Verifier::new(scenario.clone(), used.clone())?;
    let graph = verifier.graph(&cert.task.formula)?;
    // The automaton must be the one certified.
    if graph.dfa.num_states() != cert.dfa.states {
        return Err(CertificateError::field(
            "dfa.states",
            cert.dfa.states,
            graph.dfa.num_states(),
        ));
    }
    if graph.edges.len() != cert.dfa.edges.len() {
        return Err(CertificateError::field(
            "dfa.edges",
            cert.dfa.edges.len(),
            graph.edges.len(),
        ));
    }
    for (i, (e, d)) in graph.edges.iter().zip(&cert.dfa.edges).enumerate() {
        let checked = checked_guards(&graph, i);
        if checked != (d.rule, d.checked_stay.clone(), d.checked_reach.clone()) {
            return Err(CertificateError::field(
                format!("dfa.edges[{i}].rule"),
                format!("{:?} [{:?}] [{}]", d.rule, d.checked_stay, d.checked_reach),
                format!("{:?} [{:?}] [{}]", checked.0, checked.1, checked.2),
            ));
        }
        let stay = e.stay.as_ref().map(|g| g.to_string());
        if (e.source, e.target, e.reach.to_string(), stay.clone())
            != (d.source, d.target, d.reach.clone(), d.stay.clone())
        {
            return Err(CertificateError::field(
                format!("dfa.edges[{i}]"),
                format!(
                    "{} -> {} [{}] stay [{:?}]",
                    d.source, d.target, d.reach, d.stay
                ),
                format!(
                    "{} -> {} [{}] stay [{:?}]",
                    e.source, e.target, e.reach, stay
                ),
            ));
        }
    }
    // The strategy's shape: chained states, candidate skills, hashes, acceptance.
    let mut state = graph.dfa.initial();
    let mut specs = vec![];
    for (k, leg) in cert.strategy.iter().enumerate() {
        let f = |name: &str| format!("strategy[{k}].{name}");
        if leg.from_state != state {
            return Err(CertificateError::field(
                f("from_state"),
                leg.from_state,
                state,
            ));
        }
        let (src, dst) = match leg.kind {
            LegKind::Edge { edge } | LegKind::Jump { edge } => {
                let e = graph.edges.get(edge).ok_or_else(|| {
                    CertificateError::field(
                        f("kind.edge"),
                        edge,
                        format!("< {}", graph.edges.len()),
                    )
                })?;
                (e.source, e.target)
            }
            LegKind::Prefix { state: q, steps } => {
                if steps != leg.horizon {
                    return Err(CertificateError::field(f("horizon"), leg.horizon, steps));
                }
                (q, q)
            }
        };
        if src != state {
            return Err(CertificateError::field(
                f("kind"),
                format!("{:?}", leg.kind),
                format!("a leg from q{state}"),
            ));
        }
        if leg.to_state != dst {
            return Err(CertificateError::field(f("to_state"), leg.to_state, dst));
        }
        let skill = match (&leg.kind, &leg.skill) {
            (LegKind::Jump { .. }, None) => None,
            (LegKind::Jump { .. }, Some(s)) => {
                return Err(CertificateError::field(f("skill"), s, "none for a jump"))
            }
            (_, None) => return Err(CertificateError::field(f("skill"), "none", "a skill")),
            (kind, Some(name)) => {
                let Some(i) = used.iter().position(|s| &s.name == name) else {
                    return Err(CertificateError::field(
                        f("skill"),
                        name,
                        format!("one of {}", names(&used)),
                    ));
                };
                if let LegKind::Edge { edge } = kind {
                    if !graph.candidates[*edge].contains(&i) {
                        let cands: Vec<&str> = graph.candidates[*edge]
                            .iter()
                            .map(|&c| used[c].name.as_str())
                            .collect();
                        return Err(CertificateError::field(
                            f("skill"),
                            name,
                            format!("a candidate of the edge ({})", cands.join(", ")),
                        ));
                    }
                }
                if leg.skill_hash.as_deref() != Some(used[i].hash.as_str()) {
                    return Err(CertificateError::field(
                        f("skill_hash"),
                        leg.skill_hash.clone().unwrap_or_default(),
                        &used[i].hash,
                    ));
                }
                Some(i)
            }
        };
        specs.push((leg.kind, skill));
        state = dst;
    }
    if !graph.is_accepting(state) {
        return Err(CertificateError::field(
            "strategy",
            format!("ends in q{state}"),
            "an accepting state",
        ));
    }
    // Re-run.
    let seed = seed.unwrap_or(p.seed);
    let same_seed = seed == p.seed;
    let options = VerifyOptions {
        reach: ReachParams {
            num_samples: p.samples,
            epsilon: p.epsilon,
            horizon: p.horizon_bound,
            mode: p.mode,
            seed,
            scaling: p.scaling,
            check_initial: false,
            confidence: p.confidence,
        },
        search: SearchParams {
            mode: p.search,
            seed,
            prefix_lengths: p.prefix_lengths.clone(),
            max_runs: p.max_runs,
        },
        record_hulls: p.record_hulls,
        precision: p.precision,
    };
    let init = InitialSet {
        name: cert.task.init.clone(),
        lower: cert.task.init_lower,
        upper: cert.task.init_upper,
    };
    if let Some(known) = scenario.initial_sets().get(&init.name) {
        if known.lower != init.lower || known.upper != init.upper {
            return Err(CertificateError::field(
                "task.init_lower/init_upper",
                format!("{:?} {:?}", init.lower, init.upper),
                format!(
                    "{:?} {:?} (scenario initial set {:?})",
                    known.lower, known.upper, init.name
                ),
            ));
        }
    }
    let legs: Vec<LegDoc> =
        verifier.with_runner(&graph, &init, &options, progress, |runner| {
            let mut start = runner.initial();
            let mut out = vec![];
            // Leg 0's initial condition (X0 ⊆ X_{q0→q0}) unless the strategy starts with a jump.
            let q0 = graph.dfa.initial();
            if !matches!(specs.first(), Some((LegKind::Jump { .. }, _))) && graph.has_self_loop(q0)
            {
                let t = runner.start_in(&start, GuardRef::Stay { state: q0 })?;
                if !t.holds {
                    return Ok(Err(CertificateError::field(
                        "task.init",
                        &init.name,
                        format!("inside X_(q0->q0): {}", t.reason),
                    )));
                }
            }
            for (k, ((kind, skill), leg)) in specs.iter().zip(&cert.strategy).enumerate() {
                let f = |name: &str| format!("strategy[{k}].{name}");
                match (kind, skill) {
                    (LegKind::Jump { edge }, _) => {
                        let t = runner.start_in(&start, GuardRef::Edge { edge: *edge })?;
                        if !t.holds {
                            return Ok(Err(CertificateError::field(
                                f("kind"),
                                "a jump",
                                format!("X0 inside the edge guard: {}", t.reason),
                            )));
                        }
                        out.push(leg.clone());
                    }
                    (kind, Some(s)) => {
                        let spec = LegSpec {
                            kind: *kind,
                            skill: *s,
                        };
                        let (res, _) = runner.run(&start, &spec)?;
                        let got = res.record.verdict.horizon();
                        if got != Some(leg.horizon) {
                            return Ok(Err(CertificateError::field(
                                f("horizon"),
                                leg.horizon,
                                format!("the re-run's verdict: {}", res.record.verdict.describe()),
                            )));
                        }
                        if same_seed && leg.seed != Some(res.record.seed) {
                            return Ok(Err(CertificateError::field(
                                f("seed"),
                                format!("{:?}", leg.seed),
                                res.record.seed,
                            )));
                        }
                        out.push(LegDoc {
                            seed: Some(res.record.seed),
                            sets: res.record.sets,
                            risk: Some(res.record.risk).filter(|r| r.is_finite()),
                            verdict: Some(res.record.verdict.clone()),
                            probability: res.record.probability.clone(),
                            steps: res.record.steps.clone(),
                            ..leg.clone()
                        });
                        start = res.end.clone().expect("verified");
                    }
                    (_, None) => unreachable!("checked above"),
                }
            }
            Ok(Ok(out))
        })??;
    let identical = same_seed
        && legs
            .iter()
            .zip(&cert.strategy)
            .all(|(a, b)| a.steps == b.steps && a.sets == b.sets && a.probability == b.probability);
    Ok(CheckReport {
        seed,
        same_seed,
        identical,
        horizons: legs.iter().map(|l| l.horizon).collect(),
        bound: bound_of(&legs, p.mode, p.confidence),
    })
}

fn names(skills: &[ComposeSkill]) -> String {
    skills
        .iter()
        .map(|s| s.name.as_str())
        .collect::<Vec<_>>()
        .join(", ")
}
