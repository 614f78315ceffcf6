//! Checking a certificate: regenerate it from its recorded inputs and compare, field by field.
//!
//! The inputs are the scenario (the document's own `scenario.toml`, which must load and have the
//! recorded hash, [`Certificate::scenario`]; a scenario given is compared with it by hash and
//! the first physical difference named; a version-2 document names a built-in scenario or is
//! given its scenario), the skills (matched by name, goal and hash) and the folder they were
//! recorded from (an input taken as recorded), the task (formula, the scenario task's name when given by name, X0) and the
//! parameters (M, ε, H̄, mode, search, seed, scaling, confidence, prefix lengths, run budget,
//! hull recording, precision). From them [`check`] re-derives everything else: the DFA and its
//! edges (rule, guards, candidates), then, before any re-run, the strategy's structure by the
//! time semantics ([`super::structure`]: the rule a forged strategy breaks is named), then the
//! whole verification — the search, with its attempt log, and the certifying re-run of the
//! chosen strategy with its fresh seeds ([`crate::compose::certify`]) — and rebuilds the whole
//! document. The given document must equal the rebuilt one at every path ([`super::diff`]:
//! floats in the recorded sets within [`SET_TOLERANCE`], everything else exact, unknown keys
//! rejected; only wall-clock seconds and cache statistics, [`IGNORED`], are not compared).
//! Nothing the document says is trusted unless the re-run reproduces it.
//!
//! Outcomes: a [`CheckReport`] with `checks = true`; a [`CheckReport`] naming the first
//! [`Mismatch`] (the document does not check); or a [`CertificateError`] when the input is not
//! a readable document of this schema (malformed, wrong version). A genuine diagnosis
//! (`verified = false`) is reproduced but certifies nothing: `checks = false`, no mismatch.
//! A document of a version before [`NUMERICS_SINCE`] was computed with the platform libm's
//! `sin`/`cos`: it is regenerated like any other, and a mismatch in it says that this build
//! computes its own (so it checks only where the last bits did not matter, e.g. no later leg).
//!
//! `reseed` additionally re-runs the chosen strategy with the certifying seeds of another session
//! seed (a robustness check reported beside the verdict, which it does not change; none in
//! `proven` mode, which has no seeds).

use serde::{Deserialize, Serialize};
use serde_json::Value;

use super::diff::{first_difference, Mismatch, IGNORED, SET_TOLERANCE};
use super::schema::{BoundDoc, Certificate, NUMERICS_SINCE, VERSION};
use super::structure::first_violation;
use super::world::CARRIED_SOURCE;
use super::CertificateError;
use crate::compose::certify::certify;
use crate::compose::{ComposeError, ComposeSkill, TaskSpec, Verifier};
use crate::reach::Progress;
use crate::scenario::Scenario;

/// The re-run of the strategy with another session seed's certifying seeds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Reseeded {
    /// The session seed whose certifying seeds were used.
    pub seed: u64,
    /// Whether every leg verified again.
    pub verified: bool,
    /// The horizons it found (empty when it failed).
    pub horizons: Vec<usize>,
    /// Why not, if it failed.
    pub failure: Option<String>,
}

/// What [`check`] found.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CheckReport {
    /// Whether the document checks: it regenerates exactly and is a verified certificate.
    pub checks: bool,
    /// The first difference from the regeneration (or the structural rule broken), if any.
    pub mismatch: Option<Mismatch>,
    /// Whether the regenerated document is a verified certificate.
    pub verified: bool,
    /// One sentence for people.
    pub message: String,
    /// The horizons of the regenerated strategy.
    pub horizons: Vec<usize>,
    /// The regenerated bound (`None` when regeneration did not get that far).
    pub bound: Option<BoundDoc>,
    /// The tolerance of floats in the recorded sets.
    pub set_tolerance: f64,
    /// The paths not compared.
    pub ignored: Vec<String>,
    /// The re-run with another seed, when asked.
    pub reseeded: Option<Reseeded>,
}

impl CheckReport {
    fn differs(m: Mismatch, bound: Option<BoundDoc>) -> Self {
        Self {
            checks: false,
            message: format!("certificate does not check: {m}"),
            mismatch: Some(m),
            verified: false,
            horizons: vec![],
            bound,
            set_tolerance: SET_TOLERANCE,
            ignored: IGNORED.iter().map(|s| s.to_string()).collect(),
            reseeded: None,
        }
    }
}

/// The field a composer error during regeneration points at.
fn compose_field(e: &ComposeError) -> &'static str {
    match e {
        ComposeError::Task { .. } | ComposeError::UnknownProposition { .. } => "task.formula",
        ComposeError::Param { .. }
        | ComposeError::Reach { .. }
        | ComposeError::Limit(_)
        | ComposeError::Interrupted(_) => "parameters",
        ComposeError::Skill { .. } | ComposeError::Unknown { .. } => "skills",
        ComposeError::OutOfRange { .. } => "strategy",
        ComposeError::Proof(crate::proof::ProofError::Param { .. }) => "parameters.proof",
        ComposeError::Proof(_) => "skills",
    }
}

/// Checks the document `doc` (JSON text) with `skills`, against `scenario` when one is given
/// (else the one the document carries); see the module docs.
pub fn check_json(
    doc: &str,
    scenario: Option<&Scenario>,
    skills: &[ComposeSkill],
    reseed: Option<u64>,
    progress: &mut dyn FnMut(&str, Progress) -> bool,
) -> Result<CheckReport, CertificateError> {
    check(
        &Certificate::json_value(doc)?,
        scenario,
        skills,
        reseed,
        progress,
    )
}

/// Checks the document `doc` (a JSON value) against `scenario` and `skills`; see the module
/// docs. `Err` only for malformed input.
pub fn check(
    doc: &Value,
    scenario: Option<&Scenario>,
    skills: &[ComposeSkill],
    reseed: Option<u64>,
    progress: &mut dyn FnMut(&str, Progress) -> bool,
) -> Result<CheckReport, CertificateError> {
    let cert = Certificate::from_value(doc)?;
    let noted = |m: Mismatch| older_numerics(m, cert.version);
    match regenerate(doc, &cert, scenario, skills, reseed, progress) {
        Ok(r) => Ok(r),
        Err(Stop::Differs(b)) => Ok(CheckReport::differs(noted(b.0), b.1)),
        // A limit or an interrupt is not a finding about the document.
        Err(Stop::Compose(e)) if e.is_limit_or_interrupt() => Err(e.into()),
        Err(Stop::Compose(e)) => Ok(CheckReport::differs(
            noted(Mismatch::new(
                compose_field(&e),
                "a document the re-run fails on",
                e,
            )),
            None,
        )),
    }
}

/// `m` with the reason an older document may differ added to its expected value, for a
/// document of a version before [`NUMERICS_SINCE`] (computed with the platform libm's
/// `sin`/`cos`, not this crate's).
fn older_numerics(mut m: Mismatch, version: u32) -> Mismatch {
    if version < NUMERICS_SINCE {
        m.expected = format!(
            "{} (a version-{version} document, computed with the platform libm's sin/cos; this \
             build computes its own, since version {NUMERICS_SINCE}, and a later leg's seed \
             derives from its start set's bits: re-verify to get a version-{VERSION} \
             certificate)",
            m.expected
        );
    }
    m
}

/// A [`CertificateError::Field`] as a [`Mismatch`] (any other error as one on `(document)`).
fn field_mismatch(e: CertificateError) -> Mismatch {
    match e {
        CertificateError::Field {
            field,
            found,
            expected,
        } => Mismatch::new(field, found, expected),
        other => Mismatch::new("(document)", "a document that does not read", other),
    }
}

/// Why the carried scenario is refused, naming the edited field when a scenario given tells
/// which it is: `scenario.hash` when the given one has the hash of `scenario.toml`,
/// `scenario.toml` (with what differs) when it has the recorded hash.
fn carried_mismatch(cert: &Certificate, given: Option<&Scenario>, e: CertificateError) -> Mismatch {
    let carried = cert
        .scenario
        .toml
        .as_deref()
        .and_then(|t| Scenario::from_toml(t, CARRIED_SOURCE).ok());
    if let (Some(g), Some(c)) = (given, carried) {
        if g.hash() == c.hash() {
            return Mismatch::new(
                "scenario.hash",
                &cert.scenario.hash,
                format!(
                    "{} (the hash of scenario.toml and of the scenario given)",
                    g.hash()
                ),
            );
        }
        if g.hash() == cert.scenario.hash {
            let what = c.difference(g).unwrap_or_default();
            return Mismatch::new(
                "scenario.toml",
                format!("a scenario of hash {} ({what})", c.hash()),
                format!(
                    "the scenario given, of the recorded hash {}",
                    cert.scenario.hash
                ),
            );
        }
    }
    field_mismatch(e)
}

/// The regenerated document as version 2 wrote it: no `scenario.toml`, no `skills_folder`.
fn as_version_2(value: &mut Value) {
    value["version"] = Value::from(2);
    if let Some(o) = value.as_object_mut() {
        o.remove("skills_folder");
    }
    if let Some(o) = value["scenario"].as_object_mut() {
        o.remove("toml");
    }
}

enum Stop {
    Differs(Box<(Mismatch, Option<BoundDoc>)>),
    Compose(ComposeError),
}

impl From<ComposeError> for Stop {
    fn from(e: ComposeError) -> Self {
        Self::Compose(e)
    }
}

fn differs<T>(m: Mismatch) -> Result<T, Stop> {
    Err(Stop::Differs(Box::new((m, None))))
}

fn regenerate(
    doc: &Value,
    cert: &Certificate,
    scenario: Option<&Scenario>,
    skills: &[ComposeSkill],
    reseed: Option<u64>,
    progress: &mut dyn FnMut(&str, Progress) -> bool,
) -> Result<CheckReport, Stop> {
    // Inputs: the scenario (the document's own copy, `scenario.toml`, which must load and have
    // the recorded hash; a scenario given instead must have that hash, the first physical
    // difference named otherwise; the regeneration uses the carried one, so names, tasks and
    // initial sets are the document's; a version-2 document uses the one given or the built-in
    // one it names), the skills by name, goal and hash.
    let carried = match (cert.scenario(), scenario) {
        (Ok(c), _) => c,
        (Err(_), Some(given)) if cert.scenario.toml.is_none() && cert.version < 3 => given.clone(),
        (Err(e), given) => return differs(carried_mismatch(cert, given, e)),
    };
    if let Some((found, expected)) = scenario.and_then(|g| cert.scenario_mismatch(g)) {
        return differs(Mismatch::new("scenario.hash", found, expected));
    }
    let scenario = &carried;
    let mut used = vec![];
    for (i, s) in cert.skills.iter().enumerate() {
        let Some(k) = skills.iter().find(|k| k.name == s.name) else {
            let names: Vec<&str> = skills.iter().map(|k| k.name.as_str()).collect();
            return differs(Mismatch::new(
                format!("skills[{i}].name"),
                &s.name,
                format!("one of the skills given ({})", names.join(", ")),
            ));
        };
        if k.hash != s.hash {
            return differs(Mismatch::new(format!("skills[{i}].hash"), &s.hash, &k.hash));
        }
        if k.goal != s.goal {
            return differs(Mismatch::new(format!("skills[{i}].goal"), &s.goal, &k.goal));
        }
        used.push(k.clone());
    }
    let mut verifier = Verifier::new(scenario.clone(), used.clone())?;
    // The task: a scenario task's name must be that task's formula; a scenario initial set's
    // name must carry its bounds.
    if let Some(name) = &cert.task.name {
        match scenario.tasks().get(name) {
            Some(t) if t.formula == cert.task.formula => {}
            Some(t) => {
                return differs(Mismatch::new(
                    "task.formula",
                    &cert.task.formula,
                    format!("{:?} (the formula of scenario task {name:?})", t.formula),
                ))
            }
            None => {
                return differs(Mismatch::new(
                    "task.name",
                    name,
                    "null or the name of a task of the scenario",
                ))
            }
        }
    }
    let init = cert.task.initial_set();
    if let Some(known) = scenario.initial_sets().get(&init.name) {
        for (field, got, want) in [
            ("task.init_lower", init.lower, known.lower),
            ("task.init_upper", init.upper, known.upper),
        ] {
            if got != want {
                return differs(Mismatch::new(
                    field,
                    format!("{got:?}"),
                    format!("{want:?} (scenario initial set {:?})", init.name),
                ));
            }
        }
    }
    let options = cert.parameters.verify_options();
    let graph = verifier.graph(&cert.task.formula)?;
    // The strategy's structure, before any re-run.
    let violation = verifier.with_runner(&graph, &init, &options, progress, |runner| {
        first_violation(cert, &graph, &used, runner)
    })?;
    if let Some(m) = violation {
        return differs(m);
    }
    // The whole verification again, and the document it writes.
    let spec = TaskSpec {
        name: cert.task.name.clone(),
        formula: cert.task.formula.clone(),
        init: init.clone(),
    };
    let run = verifier.verify(&spec, &options, progress)?;
    let mut regenerated = Certificate::build(scenario, &used, &run);
    // An input, as recorded (a locator written by the Python layer).
    regenerated.skills_folder = cert.skills_folder.clone();
    let mut value = serde_json::to_value(&regenerated).expect("the document serialises");
    if cert.version < 3 {
        as_version_2(&mut value);
    }
    // Versions 3 and 4 have the same fields; the numbers are compared as they are.
    value["version"] = Value::from(cert.version);
    let bound = Some(regenerated.bound.clone());
    if let Some(m) = first_difference(doc, &value) {
        return Err(Stop::Differs(Box::new((m, bound))));
    }
    let reseeded = match (reseed, &run.result.strategy) {
        // Proven mode samples nothing: there is no other seed to re-run with.
        (Some(seed), Some(legs))
            if regenerated.verified && cert.parameters.mode != crate::reach::Mode::Proven =>
        {
            let c = verifier.with_runner(&graph, &init, &options, progress, |runner| {
                certify(runner, legs, seed)
            })?;
            Some(Reseeded {
                seed,
                verified: c.failure.is_none(),
                horizons: c.legs.iter().map(|l| l.horizon).collect(),
                failure: c.failure,
            })
        }
        _ => None,
    };
    let verified = regenerated.verified;
    Ok(CheckReport {
        checks: verified,
        mismatch: None,
        verified,
        message: if verified {
            format!(
                "certificate checks: every field regenerated from its recorded inputs (sets within \
                 {SET_TOLERANCE:e}); bound {} ({}): {}",
                regenerated
                    .bound
                    .value
                    .map_or_else(|| "none".into(), |v| format!("{v:.6}")),
                regenerated.bound.kind.as_str(),
                regenerated.bound.kind.meaning()
            )
        } else {
            "the document is a diagnosis (verified = false): it regenerates exactly, but certifies \
             nothing"
                .into()
        },
        horizons: regenerated.strategy.iter().map(|l| l.horizon).collect(),
        bound,
        set_tolerance: SET_TOLERANCE,
        ignored: IGNORED.iter().map(|s| s.to_string()).collect(),
        reseeded,
    })
}
