//! The certificate document (format `skillweave-certificate`, version [`VERSION`]), its JSON
//! round trip and its construction from a [`VerifyRun`].
//!
//! Reading a document ([`Certificate::from_json`]) distinguishes *malformed* input (not JSON,
//! another format or version, a field of the wrong type or missing, named by its path:
//! [`CertificateError::Json`], [`CertificateError::Malformed`]) from a well-formed document that
//! [`fn@super::check`] then compares with its regeneration. Version 2 (issue 14) records both seeds
//! of every leg (`search_seed`, `certify_seed`: the certifying re-run of [`crate::compose::certify`])
//! and the bound's kind as a typed enum ([`BoundKind`]). Version 3 (issue 16) carries its world:
//! `scenario.toml` is the scenario's canonical TOML without its `[skills]` table
//! ([`Scenario::to_toml`]: the text [`Certificate::scenario`] loads and whose hash must be
//! `scenario.hash`), `skills_folder` the folder the skills were loaded from (a locator written
//! by the Python layer, the default place to look for them; the skills themselves are matched by
//! hash). Version 2 documents still read ([`READABLE`]): they name a scenario (built in, or given
//! by the caller) and have neither field.

use serde::{Deserialize, Serialize};

use super::hints::{hints, Hint};
use super::world::carried_toml;
use super::CertificateError;
use crate::compose::leg::{LegKind, LegVerdict, StepSummary};
use crate::compose::outcome::{total_horizon, Attempt, FailedLeg};
use crate::compose::semantics::{checked_guards, EdgeRule};
use crate::compose::{ComposeSkill, VerifyRun};
use crate::policy::NetworkPrecision;
use crate::reach::{Mode, Scaling};
use crate::scenario::Scenario;

/// The `format` field.
pub const FORMAT: &str = "skillweave-certificate";
/// The schema version written: 4, the fields of version 3 computed with this crate's own
/// `sin`/`cos` ([`crate::math::sin_cos`]), so the same on every platform.
pub const VERSION: u32 = 4;
/// The schema versions read (version 2: no `scenario.toml`, no `skills_folder`; version 3: the
/// fields of version 4, computed with the platform libm's `sin`/`cos`, see [`NUMERICS_SINCE`]).
pub const READABLE: [u32; 3] = [2, 3, 4];
/// The first version computed with this crate's own `sin`/`cos`. Earlier documents were computed
/// with the platform libm's, which differ from it in the last bits: `check` regenerates them as
/// before, and where they differ it says so (a later leg's seed is a digest of its start set's
/// bits, so one bit changes the leg's samples).
pub const NUMERICS_SINCE: u32 = 4;

/// The time semantics, as stored in every certificate (see [`crate::compose::semantics`]).
pub const SEMANTICS: &str = "w = L(x_0) L(x_1) ... L(x_F); the DFA starts in q0 and reads L(x_0) first. \
Leg k runs skill mu(k) for H_k steps from S_k (S_0 = X0). Leg 0 requires X0 in X_{q0->q0} (or X0 inside one \
edge guard out of q0: a jump, H = 0). An edge leg q->q' into a state with a self-loop (rule settling) requires R_t in \
(X_{q->q} | X_{q->q'}) & X_{q'->q'} for 1 <= t < H_k and R_{H_k} in X_{q->q'} & X_{q'->q'}: the edge may fire \
at any step up to H_k and q' is kept afterwards; into a state without self-loop (rule strict) it requires R_t \
in X_{q->q} for 1 <= t < H_k and R_{H_k} in X_{q->q'}. Its start set (the previous leg's R_H) is not checked again. A prefix leg requires R_t in \
X_{q->q} for 1 <= t <= H_k. Labels by kind: a target holds when the robot disc lies in it, an obstacle when \
the disc touches it.";

/// Software that wrote the document.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Software {
    /// `skillweave`.
    pub name: String,
    /// The crate version.
    pub version: String,
}

/// The scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScenarioDoc {
    /// Its name.
    pub name: String,
    /// Its content hash ([`Scenario::hash`]).
    pub hash: String,
    /// Its canonical TOML without the `[skills]` table ([`Scenario::to_toml`]; version 3): the
    /// certificate's own copy of the world, which `check` and `validate` load when no scenario
    /// file is given ([`Certificate::scenario`]). `None` only in version-2 documents.
    pub toml: Option<String>,
}

/// The task.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TaskDoc {
    /// The scenario task's name, if given by name.
    pub name: Option<String>,
    /// The formula.
    pub formula: String,
    /// The initial set's name.
    pub init: String,
    /// Its lower corner.
    pub init_lower: [f64; 3],
    /// Its upper corner.
    pub init_upper: [f64; 3],
}

/// A reach-avoid edge of the DFA.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EdgeDoc {
    /// Index (legs refer to it).
    pub index: usize,
    /// q.
    pub source: usize,
    /// q'.
    pub target: usize,
    /// X_{q→q} as text (`None` without self-loop).
    pub stay: Option<String>,
    /// X_{q→q'} as text.
    pub reach: String,
    /// Ξ_{q→q'} by skill name.
    pub candidates: Vec<String>,
    /// How the edge's sets were checked (`settling` or `strict`, see the semantics).
    pub rule: EdgeRule,
    /// The guard every set before `H` was checked against (`None` without self-loop).
    pub checked_stay: Option<String>,
    /// The guard the set at `H` was checked against.
    pub checked_reach: String,
}

/// The automaton.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DfaDoc {
    /// The propositions.
    pub props: Vec<String>,
    /// Number of states.
    pub states: usize,
    /// q0.
    pub initial: usize,
    /// Accepting states.
    pub accepting: Vec<usize>,
    /// Every edge `(q, q', guard)` including self-loops.
    pub transitions: Vec<(usize, usize, String)>,
    /// The reach-avoid edges.
    pub edges: Vec<EdgeDoc>,
    /// DOT text of the automaton.
    pub dot: String,
}

/// A skill.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SkillDoc {
    /// Its name.
    pub name: String,
    /// Its goal region.
    pub goal: String,
    /// SHA-256 of its file (or of a hand-written law's description).
    pub hash: String,
}

/// All parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ParamsDoc {
    /// M.
    pub samples: usize,
    /// ε (scaled coordinates).
    pub epsilon: f64,
    /// H̄.
    pub horizon_bound: usize,
    /// Propagation mode.
    pub mode: Mode,
    /// Search.
    pub search: crate::compose::SearchMode,
    /// Session seed.
    pub seed: u64,
    /// The state scaling.
    pub scaling: Scaling,
    /// Per-set confidence of the paper's convention.
    pub confidence: f64,
    /// Noise bound V (from the scenario).
    pub noise_bound: f64,
    /// Robot radius (from the scenario).
    pub robot_radius: f64,
    /// Prefix lengths tried.
    pub prefix_lengths: Vec<usize>,
    /// Run budget.
    pub max_runs: usize,
    /// Whether hull vertices were recorded.
    pub record_hulls: bool,
    /// The arithmetic the skills' networks were evaluated in: `f64`, or `f32` (the certificate
    /// then covers the closed loop with the networks in single precision, as torch evaluates
    /// them; see `docs/reachability.md`). Always `f64` in step mode. Documents written before
    /// the field existed read as `f64`.
    #[serde(default)]
    pub precision: NetworkPrecision,
    /// `proven` mode: the proof engine's options (piece grid, piece budget, error generators);
    /// absent in the sampled modes (`docs/certificate-schema.md`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub proof: Option<crate::compose::proof_runner::ProofParams>,
    /// `step` mode with local constants: the Lipschitz constant of Theorem 2 (`source`:
    /// `local`, a bound over each sampled set; `grid`: the local bound's covering). Absent with
    /// the global constant (the skills' bound over the workspace; documents written before the
    /// option existed) and in the other modes.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lipschitz: Option<crate::reach::LipschitzOptions>,
}

/// One leg of the strategy.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LegDoc {
    /// What the leg does.
    pub kind: LegKind,
    /// DFA state during the leg.
    pub from_state: usize,
    /// DFA state at its last step.
    pub to_state: usize,
    /// The skill's name (`None` for a jump).
    pub skill: Option<String>,
    /// Its hash.
    pub skill_hash: Option<String>,
    /// H_k.
    pub horizon: usize,
    /// The seed of the search's run of this leg (`None` for a jump).
    pub search_seed: Option<u64>,
    /// The horizon the search's run found (the certified `horizon` is the re-run's).
    pub search_horizon: Option<usize>,
    /// The seed of the certifying re-run whose sets and bound the certificate records (`None`
    /// for a jump).
    pub certify_seed: Option<u64>,
    /// Sets computed.
    pub sets: usize,
    /// The leg's additive risk.
    pub risk: Option<f64>,
    /// The verdict.
    pub verdict: Option<LegVerdict>,
    /// The engine's probability report.
    pub probability: serde_json::Value,
    /// Seconds per stage.
    pub timings: serde_json::Value,
    /// Per-step set summaries (t = 1..H_k).
    pub steps: Vec<StepSummary>,
}

/// What kind of statement a bound is. New kinds are new variants (the document's `bound.kind`
/// is this enum's snake_case name; an unknown name is a malformed document).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BoundKind {
    /// Segment/trajectory modes: the paper's convention `p^F`, not a theorem, estimated from
    /// i.i.d. noise samples.
    PaperConvention,
    /// Step mode: ε-RandUP Theorem 2 per set with a union bound, conditional on `∂Y ⊆ f(∂X)`.
    FiniteSample,
    /// Step mode with some `δ_t ≥ 1`: no guarantee.
    Vacuous,
    /// No statement (step mode without a Lipschitz bound): no guarantee.
    None,
    /// Proven mode: every set encloses every trajectory from X0 under every noise sequence with
    /// `|ν_t| ≤ V` componentwise (probability 1 under the model).
    Proven,
}

impl BoundKind {
    /// The name in the document.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::PaperConvention => "paper_convention",
            Self::FiniteSample => "finite_sample",
            Self::Vacuous => "vacuous",
            Self::None => "none",
            Self::Proven => "proven",
        }
    }

    /// What a bound of this kind is, in the words every report uses.
    pub fn meaning(self) -> &'static str {
        match self {
            Self::PaperConvention => PAPER_CONVENTION_MEANING,
            Self::FiniteSample => FINITE_SAMPLE_MEANING,
            Self::Proven => PROVEN_MEANING,
            Self::Vacuous | Self::None => "no guarantee",
        }
    }
}

/// What a `paper_convention` bound is (segment and trajectory modes).
pub const PAPER_CONVENTION_MEANING: &str = "the paper's convention p^F, not a theorem, estimated from i.i.d. noise samples; worst-case noise within the bound can leave the sets (`skillweave validate --noise adversarial` shows by how much)";

/// What a `finite_sample` bound is (step mode).
pub const FINITE_SAMPLE_MEANING: &str = "ε-RandUP Theorem 2 (Lew et al., L4DC 2022) per set with a union bound, conditional on ∂Y ⊆ f(∂X) for every step map, which is not checked; the sets are those of the certifying re-run with fresh seeds, so the search's selection does not bias them";

/// What a `proven` bound is (proven mode).
pub const PROVEN_MEANING: &str = "probability 1 under the model: every start in X0 and every noise sequence with |ν_t| ≤ V componentwise satisfy the task, for the exact-discretised unicycle with the skills' networks in real arithmetic (outward rounding by documented margins) and labels read at the discrete time steps; a theorem about that model, not about the robot: noise beyond V, unmodelled dynamics, the f32 network (about 1e-7) and the motion between steps are not covered";

/// The probability statement for the whole strategy.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BoundDoc {
    /// The kind of statement ([`BoundKind`]).
    pub kind: BoundKind,
    /// The bound (probability that every set over-approximates the true reachable set), when
    /// not vacuous.
    pub value: Option<f64>,
    /// F = Σ H_k.
    pub total_horizon: usize,
    /// Number of sets the bound covers.
    pub sets: usize,
    /// `paper_convention`: the per-set confidence p.
    pub per_set: Option<f64>,
    /// `finite_sample`: Σ δ_t.
    pub sum_delta: Option<f64>,
    /// `finite_sample`: Π (1 − δ_t) (assumes independence; for comparison).
    pub product: Option<f64>,
    /// A sentence saying what the number means.
    pub note: String,
}

/// Timings of the verification.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TimingDoc {
    /// Wall-clock seconds of the search.
    pub total_seconds: f64,
    /// Leg runs requested.
    pub runs: usize,
    /// Of which answered by the cache.
    pub cache_hits: usize,
    /// Of which computed.
    pub cache_misses: usize,
}

/// The document.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Certificate {
    /// [`FORMAT`].
    pub format: String,
    /// [`VERSION`].
    pub version: u32,
    /// Whether a strategy was verified (a diagnosis otherwise).
    pub verified: bool,
    /// The software.
    pub software: Software,
    /// The scenario.
    pub scenario: ScenarioDoc,
    /// The task.
    pub task: TaskDoc,
    /// The time semantics ([`SEMANTICS`]).
    pub semantics: String,
    /// The automaton.
    pub dfa: DfaDoc,
    /// The skills available.
    pub skills: Vec<SkillDoc>,
    /// The parameters.
    pub parameters: ParamsDoc,
    /// The strategy (empty when not verified).
    pub strategy: Vec<LegDoc>,
    /// The bound.
    pub bound: BoundDoc,
    /// Every leg tried (the diagnosis when not verified).
    pub attempts: Vec<Attempt>,
    /// Edges met that no skill targets, as `q -> q' [guard]`.
    pub no_candidates: Vec<String>,
    /// Why X0 fits no guard out of q0, if so.
    pub initial_failure: Option<String>,
    /// Why the certifying re-run of the chosen strategy did not verify, if so (then nothing is
    /// certified).
    pub certify_failure: Option<String>,
    /// Whether the run budget stopped the search.
    pub budget_exhausted: bool,
    /// The folder the skills were loaded from, when they came from one (version 3; written by
    /// the Python layer). An input like the parameters: `check` takes it as recorded, the
    /// skills found there (or given instead) are matched by name, goal and hash.
    pub skills_folder: Option<String>,
    /// A diagnosis' last leg that did not verify, with its sets (absent in a certificate).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub failed_leg: Option<FailedLeg>,
    /// What a diagnosis suggests trying, from its failure data (absent in a certificate).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub hints: Vec<Hint>,
    /// Timings.
    pub timings: TimingDoc,
}

impl Certificate {
    /// Parses a document: JSON, then `format` and `version`, then every field by the schema;
    /// a failure names the field by its path ([`CertificateError::Malformed`]).
    pub fn from_json(text: &str) -> Result<Self, CertificateError> {
        Self::from_value(&Self::json_value(text)?)
    }

    /// The JSON value of `text` (a [`CertificateError::Json`] when it is not JSON).
    pub fn json_value(text: &str) -> Result<serde_json::Value, CertificateError> {
        serde_json::from_str(text).map_err(|e| CertificateError::Json {
            reason: e.to_string(),
        })
    }

    /// [`Certificate::from_json`] from a parsed JSON value.
    pub fn from_value(value: &serde_json::Value) -> Result<Self, CertificateError> {
        let malformed = |field: &str, reason: String| CertificateError::Malformed {
            field: field.into(),
            reason,
        };
        let Some(obj) = value.as_object() else {
            return Err(malformed("(document)", "not a JSON object".into()));
        };
        match obj.get("format").and_then(|f| f.as_str()) {
            Some(FORMAT) => {}
            other => {
                return Err(malformed(
                    "format",
                    format!("found {other:?}, expected {FORMAT:?}"),
                ))
            }
        }
        match obj.get("version").and_then(|v| v.as_u64()) {
            Some(v) if READABLE.iter().any(|&r| u64::from(r) == v) => {}
            other => {
                return Err(malformed(
                    "version",
                    format!(
                        "found {}, this software reads versions {READABLE:?} (re-verify to get a \
                         current certificate)",
                        other
                            .map_or_else(|| format!("{:?}", obj.get("version")), |v| v.to_string())
                    ),
                ))
            }
        }
        serde_path_to_error::deserialize(value).map_err(|e| {
            let path = e.path().to_string();
            malformed(
                if path == "." { "(document)" } else { &path },
                e.into_inner().to_string(),
            )
        })
    }

    /// Pretty JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("the document serialises")
    }

    /// The document of a verification run.
    pub fn build(scenario: &Scenario, skills: &[ComposeSkill], run: &VerifyRun) -> Self {
        let g = &run.graph;
        let o = &run.options;
        let name = |i: usize| skills.get(i).map(|s| s.name.clone());
        let edges = g
            .edges
            .iter()
            .enumerate()
            .map(|(index, e)| {
                let (rule, checked_stay, checked_reach) = checked_guards(g, index);
                EdgeDoc {
                    index,
                    source: e.source,
                    target: e.target,
                    stay: e.stay.as_ref().map(|s| s.to_string()),
                    reach: e.reach.to_string(),
                    candidates: g.candidates[index]
                        .iter()
                        .filter_map(|&s| name(s))
                        .collect(),
                    rule,
                    checked_stay,
                    checked_reach,
                }
            })
            .collect();
        let dfa = DfaDoc {
            props: g.dfa.props().to_vec(),
            states: g.dfa.num_states(),
            initial: g.dfa.initial(),
            accepting: g.dfa.accepting_states(),
            transitions: g
                .dfa
                .transitions()
                .into_iter()
                .map(|(a, b, guard)| (a, b, guard.to_string()))
                .collect(),
            edges,
            dot: g.dfa.to_dot(),
        };
        let certify_failure = run.certified.as_ref().and_then(|c| c.failure.clone());
        let verified = run.result.verified() && certify_failure.is_none();
        let searched: &[crate::compose::ChosenLeg] = run.result.strategy.as_deref().unwrap_or(&[]);
        let chosen: &[crate::compose::ChosenLeg] = match &run.certified {
            Some(c) if verified => &c.legs,
            _ => &[],
        };
        let proven = o.reach.mode == Mode::Proven;
        let strategy: Vec<LegDoc> = chosen
            .iter()
            .zip(searched)
            .map(|(l, s)| {
                let rec = l.record.as_deref();
                let search = s.record.as_deref();
                LegDoc {
                    kind: l.kind,
                    from_state: l.from_state,
                    to_state: l.to_state,
                    skill: l.skill.and_then(name),
                    skill_hash: l.skill.and_then(|s| skills.get(s).map(|k| k.hash.clone())),
                    horizon: l.horizon,
                    // A proven leg has no seed: the proof is deterministic.
                    search_seed: search.map(|r| r.seed).filter(|_| !proven),
                    search_horizon: search.map(|_| s.horizon),
                    certify_seed: rec.map(|r| r.seed).filter(|_| !proven),
                    sets: rec.map_or(0, |r| r.sets),
                    risk: rec.map(|r| r.risk).filter(|r| r.is_finite()),
                    verdict: rec.map(|r| r.verdict.clone()),
                    probability: rec.map_or(serde_json::Value::Null, |r| r.probability.clone()),
                    timings: rec.map_or(serde_json::Value::Null, |r| r.timings.clone()),
                    steps: rec.map_or(vec![], |r| r.steps.clone()),
                }
            })
            .collect();
        let bound = bound_of(&strategy, o.reach.mode, o.reach.confidence);
        let r = scenario.robot();
        let mut doc = Self {
            format: FORMAT.into(),
            version: VERSION,
            verified,
            software: Software {
                name: "skillweave".into(),
                version: env!("CARGO_PKG_VERSION").into(),
            },
            scenario: ScenarioDoc {
                name: scenario.name().into(),
                hash: scenario.hash(),
                toml: Some(carried_toml(scenario)),
            },
            task: TaskDoc {
                name: run.task.name.clone(),
                formula: run.task.formula.clone(),
                init: run.task.init.name.clone(),
                init_lower: run.task.init.lower,
                init_upper: run.task.init.upper,
            },
            semantics: SEMANTICS.into(),
            dfa,
            skills: skills
                .iter()
                .map(|s| SkillDoc {
                    name: s.name.clone(),
                    goal: s.goal.clone(),
                    hash: s.hash.clone(),
                })
                .collect(),
            parameters: ParamsDoc {
                samples: o.reach.num_samples,
                epsilon: o.reach.epsilon,
                horizon_bound: o.reach.horizon,
                mode: o.reach.mode,
                search: o.search.mode,
                seed: o.reach.seed,
                scaling: o.reach.scaling,
                confidence: o.reach.confidence,
                noise_bound: r.noise_bound,
                robot_radius: r.radius,
                prefix_lengths: o.search.prefix_lengths.clone(),
                max_runs: o.search.max_runs,
                record_hulls: o.record_hulls,
                precision: o.precision,
                proof: (o.reach.mode == Mode::Proven).then_some(o.proof),
                lipschitz: (o.reach.mode == Mode::Step
                    && o.lipschitz.source != crate::reach::LipschitzSource::Global)
                    .then_some(o.lipschitz),
            },
            bound: BoundDoc {
                total_horizon: total_horizon(chosen),
                ..bound
            },
            strategy,
            attempts: run.result.attempts.clone(),
            no_candidates: run
                .result
                .no_candidates
                .iter()
                .map(|&i| {
                    let e = &g.edges[i];
                    format!(
                        "q{} -> q{} [{}]: no skill targets a region of this guard",
                        e.source, e.target, e.reach
                    )
                })
                .collect(),
            initial_failure: run.result.initial_failure.clone(),
            certify_failure,
            budget_exhausted: run.result.budget_exhausted,
            skills_folder: None,
            failed_leg: None,
            hints: vec![],
            timings: TimingDoc {
                total_seconds: run.seconds,
                runs: run.result.runs,
                cache_hits: run.cache.0,
                cache_misses: run.cache.1,
            },
        };
        if !verified {
            doc.failed_leg = run.result.last_failure.clone();
            doc.hints = hints(
                false,
                &doc.parameters,
                &doc.attempts,
                doc.failed_leg.as_ref(),
                doc.budget_exhausted,
            );
        }
        doc
    }

    /// The skill names of the strategy's moving legs, in order.
    pub fn skill_sequence(&self) -> Vec<String> {
        self.strategy
            .iter()
            .filter_map(|l| l.skill.clone())
            .collect()
    }
}

/// The bound of a strategy's legs.
pub fn bound_of(legs: &[LegDoc], mode: Mode, confidence: f64) -> BoundDoc {
    let sets: usize = legs.iter().map(|l| l.sets).sum();
    let total_horizon = legs.iter().map(|l| l.horizon).sum();
    let empty = BoundDoc {
        kind: BoundKind::None,
        value: None,
        total_horizon,
        sets,
        per_set: None,
        sum_delta: None,
        product: None,
        note: String::new(),
    };
    match mode {
        Mode::Proven => BoundDoc {
            kind: BoundKind::Proven,
            value: Some(1.0),
            note: format!(
                "{PROVEN_MEANING}. Each of the {sets} sets was proven on pieces of X0 (the \
                 recorded set per step is the convex hull of the union of its pieces' boxes)"
            ),
            ..empty
        },
        Mode::Segment | Mode::Trajectory => BoundDoc {
            kind: BoundKind::PaperConvention,
            value: Some(confidence.powi(sets as i32)),
            per_set: Some(confidence),
            note: format!(
                "{PAPER_CONVENTION_MEANING}. Each of the {sets} sets is taken to over-approximate \
                 its true reachable set with probability p = {confidence} and p^F is reported; in \
                 {} mode the samples include the noise, so this is not a finite-sample theorem",
                mode.as_str()
            ),
            ..empty
        },
        Mode::Step => {
            let constant = step_constant_note(legs);
            let mut sum = 0.0;
            let mut log_prod = 0.0;
            for l in legs {
                let per = l
                    .probability
                    .get("per_step")
                    .and_then(|v| v.as_array())
                    .cloned()
                    .unwrap_or_default();
                if l.probability.get("kind").and_then(|k| k.as_str()) != Some("theorem") {
                    return BoundDoc {
                        note:
                            "no guarantee: step mode without a Lipschitz bound, no finite-sample \
                               statement"
                                .into(),
                        ..empty
                    };
                }
                for s in per {
                    match s.get("delta").and_then(|d| d.as_f64()) {
                        Some(d) => {
                            sum += d;
                            log_prod += (-d).ln_1p();
                        }
                        None => {
                            return BoundDoc {
                                kind: BoundKind::Vacuous,
                                note: format!(
                                    "no guarantee: some δ_t ≥ 1, the finite-sample bound is \
                                     vacuous for these M, ε, L{constant}"
                                ),
                                ..empty
                            }
                        }
                    }
                }
            }
            let finite = sum < 1.0;
            let boundary = legs.iter().all(|l| {
                l.probability
                    .get("boundary_condition")
                    .and_then(|b| b.as_bool())
                    == Some(true)
            });
            let test = if boundary {
                "the engine's sufficient test Lip(g − id) < 1 holds for every leg"
            } else {
                "the engine's sufficient test Lip(g − id) < 1 does not hold for these legs"
            };
            BoundDoc {
                kind: if finite {
                    BoundKind::FiniteSample
                } else {
                    BoundKind::Vacuous
                },
                value: finite.then_some(1.0 - sum),
                sum_delta: Some(sum),
                product: Some(log_prod.exp()),
                note: if finite {
                    format!(
                        "{FINITE_SAMPLE_MEANING} ({test}). The union bound 1 − Σδ_t covers the \
                         {sets} sets; the product Π(1 − δ_t) assumes independence and is given for \
                         comparison{constant}"
                    )
                } else {
                    format!("no guarantee: Σδ_t ≥ 1, the union bound is vacuous{constant}")
                },
                ..empty
            }
        }
    }
}

/// With local constants: a sentence (starting with ". ") saying that the step-mode legs' δ_t
/// use them, with the global constant's Σδ_t beside (each leg's `probability.local`,
/// [`crate::reach::LocalConstants`]); empty with the global constant, whose notes are worded as
/// before the option existed.
fn step_constant_note(legs: &[LegDoc]) -> String {
    let mut global_sum = Some(0.0);
    let mut local_legs = 0;
    for l in legs {
        let Some(local) = l.probability.get("local").filter(|v| !v.is_null()) else {
            continue;
        };
        local_legs += 1;
        let g = local
            .get("global_combined")
            .and_then(|c| c.get("sum_delta"))
            .and_then(|d| d.as_f64());
        global_sum = match (global_sum, g) {
            (Some(a), Some(b)) => Some(a + b),
            _ => None,
        };
    }
    if local_legs == 0 {
        return String::new(); // the global constant: the words of documents before the option
    }
    let global = match global_sum {
        Some(s) if s < 1.0 => format!("Σδ_t = {s:.3e}"),
        Some(s) => format!("Σδ_t = {s:.3e}, vacuous"),
        None => "some δ_t ≥ 1, vacuous".into(),
    };
    format!(
        ". δ_t uses the local Lipschitz constant of the closed-loop step over each sampled set \
         (docs/lipschitz.md, \"Local constants\"); with the skills' global constants on the \
         same sets: {global}"
    )
}

impl Certificate {
    /// Checks the inputs a rollout trusts against what is at hand: the scenario's hash, noise
    /// bound and robot radius, and the hash of every recorded skill given (by name). A full
    /// check of the document is [`fn@super::check`].
    pub fn inputs_match(
        &self,
        scenario: &Scenario,
        skills: &[ComposeSkill],
    ) -> Result<(), CertificateError> {
        if let Some((found, expected)) = self.scenario_mismatch(scenario) {
            return Err(CertificateError::field("scenario.hash", found, expected));
        }
        let r = scenario.robot();
        let p = &self.parameters;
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
        for (i, s) in self.skills.iter().enumerate() {
            if let Some(k) = skills.iter().find(|k| k.name == s.name) {
                if k.hash != s.hash {
                    return Err(CertificateError::field(
                        format!("skills[{i}].hash"),
                        &s.hash,
                        &k.hash,
                    ));
                }
            }
        }
        for (k, leg) in self.strategy.iter().enumerate() {
            let recorded = self
                .skills
                .iter()
                .find(|s| Some(&s.name) == leg.skill.as_ref());
            if let (Some(s), Some(h)) = (recorded, &leg.skill_hash) {
                if &s.hash != h {
                    return Err(CertificateError::field(
                        format!("strategy[{k}].skill_hash"),
                        h,
                        &s.hash,
                    ));
                }
            }
            if leg.steps.len() != leg.horizon {
                return Err(CertificateError::field(
                    format!("strategy[{k}].steps"),
                    format!("{} sets", leg.steps.len()),
                    format!("{} sets (horizon)", leg.horizon),
                ));
            }
        }
        Ok(())
    }

    /// The index in `skills` of leg `k`'s skill (by name; `None` for a jump).
    pub fn leg_skill(
        &self,
        k: usize,
        skills: &[ComposeSkill],
    ) -> Result<Option<usize>, CertificateError> {
        match &self.strategy[k].skill {
            None => Ok(None),
            Some(name) => skills
                .iter()
                .position(|s| &s.name == name)
                .map(Some)
                .ok_or_else(|| {
                    CertificateError::field(
                        format!("strategy[{k}].skill"),
                        name,
                        "a skill given to the rollout",
                    )
                }),
        }
    }

    /// The strategy as a rollout plan over `skills` (matched by name), with the certified sets
    /// rebuilt from their hull vertices (none when hulls were not recorded).
    pub fn rollout_plan(
        &self,
        skills: &[ComposeSkill],
    ) -> Result<Vec<crate::compose::rollout::PlanLeg>, CertificateError> {
        let mut plan = vec![];
        for (k, leg) in self.strategy.iter().enumerate() {
            plan.push(crate::compose::rollout::PlanLeg {
                leg: crate::compose::ChosenLeg {
                    kind: leg.kind,
                    skill: self.leg_skill(k, skills)?,
                    horizon: leg.horizon,
                    from_state: leg.from_state,
                    to_state: leg.to_state,
                    record: None,
                },
                sets: self.parameters.recorded_sets(k, &leg.steps)?,
            });
        }
        Ok(plan)
    }
}

impl ParamsDoc {
    /// The padding (scaled coordinates) of a set rebuilt from its recorded hull vertices: ε in
    /// the sampled modes; in `proven` mode the hull is the proven set, padded only by
    /// [`crate::compose::proof_runner::PROVEN_PADDING`] against the membership test's rounding.
    pub fn set_padding(&self) -> f64 {
        if self.mode == Mode::Proven {
            crate::compose::proof_runner::PROVEN_PADDING
        } else {
            self.epsilon
        }
    }

    /// The sets of leg `k`'s step summaries `steps`, rebuilt from their hull vertices (physical)
    /// padded by ε in these parameters' scaling (in `proven` mode by
    /// [`crate::compose::proof_runner::PROVEN_PADDING`]: the hull is the proven set); none when
    /// hulls were not recorded. A vertex
    /// list that is not a hull is named by its path (`strategy[k].steps[t].hull_vertices`).
    pub fn recorded_sets(
        &self,
        k: usize,
        steps: &[StepSummary],
    ) -> Result<Vec<crate::reach::ReachSet>, CertificateError> {
        use crate::reach::{Hull, PaddedHull, ReachSet};
        let mut sets = vec![];
        for s in steps {
            if s.hull_vertices.is_empty() {
                return Ok(vec![]);
            }
            let z: Vec<[f64; 3]> = s
                .hull_vertices
                .iter()
                .map(|v| self.scaling.to_scaled(*v))
                .collect();
            let bad = |e: crate::reach::ReachError| {
                CertificateError::field(
                    format!("strategy[{k}].steps[{}].hull_vertices", s.step),
                    e,
                    "a hull",
                )
            };
            let hull = Hull::of_points(&z).map_err(bad)?;
            sets.push(ReachSet::Padded(
                PaddedHull::new(hull, self.set_padding(), self.scaling).map_err(bad)?,
            ));
        }
        Ok(sets)
    }

    /// The options of the verification these parameters record (what a re-run uses).
    pub fn verify_options(&self) -> crate::compose::VerifyOptions {
        use crate::compose::{SearchParams, VerifyOptions};
        use crate::reach::ReachParams;
        VerifyOptions {
            reach: ReachParams {
                num_samples: self.samples,
                epsilon: self.epsilon,
                horizon: self.horizon_bound,
                mode: self.mode,
                seed: self.seed,
                scaling: self.scaling,
                check_initial: false,
                confidence: self.confidence,
            },
            search: SearchParams {
                mode: self.search,
                seed: self.seed,
                prefix_lengths: self.prefix_lengths.clone(),
                max_runs: self.max_runs,
            },
            record_hulls: self.record_hulls,
            precision: self.precision,
            proof: self.proof.unwrap_or_default(),
            lipschitz: self.lipschitz.unwrap_or_default(),
        }
    }
}

impl TaskDoc {
    /// The initial set X0 the document records.
    pub fn initial_set(&self) -> crate::scenario::InitialSet {
        crate::scenario::InitialSet {
            name: self.init.clone(),
            lower: self.init_lower,
            upper: self.init_upper,
        }
    }
}

impl Certificate {
    /// The DFA states the certificate admits after reading `L(x_0) … L(x_t)`, `t = 0..=F`
    /// ([`crate::compose::semantics::expected_states`], with each edge's recorded rule).
    pub fn admitted_states(&self) -> Vec<crate::compose::semantics::Admitted> {
        use crate::compose::semantics::{admitted_along, EdgeRule};
        let legs: Vec<crate::compose::ChosenLeg> = self
            .strategy
            .iter()
            .map(|leg| crate::compose::ChosenLeg {
                kind: leg.kind,
                skill: None,
                horizon: leg.horizon,
                from_state: leg.from_state,
                to_state: leg.to_state,
                record: None,
            })
            .collect();
        let edges = &self.dfa.edges;
        admitted_along(self.dfa.initial, &legs, |q| {
            edges
                .iter()
                .any(|e| e.target == q && e.rule == EdgeRule::Settling)
        })
    }

    /// The bound recomputed from the strategy's legs (equal to [`Certificate::bound`] for an
    /// untampered document).
    pub fn bound_recomputed(&self) -> BoundDoc {
        bound_of(
            &self.strategy,
            self.parameters.mode,
            self.parameters.confidence,
        )
    }
}
