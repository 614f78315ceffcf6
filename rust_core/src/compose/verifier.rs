//! The session object: a scenario, its skills and the leg cache shared by every search and task of
//! the session. [`Verifier::verify`] resolves a task (a scenario task name or LTL text), builds its
//! task graph (DFA pruned to the scenario's realisable labels), and runs the chosen search with a
//! [`ReachRunner`], then re-runs the chosen strategy with fresh seeds ([`super::certify`]: the
//! certificate's sets and bound are the re-run's). [`VerifyOptions::precision`] picks the arithmetic of the skills' networks
//! (each [`ComposeSkill`] built from a file carries its law in both precisions).

use std::collections::BTreeSet;
use std::sync::Arc;
use std::time::Instant;

use sha2::{Digest, Sha256};

use super::cache::LegCache;
use super::certify::{certify, Certified};
use super::graph::TaskGraph;
use super::outcome::SearchResult;
use super::proof_runner::{ProofParams, ProofRunner, SharedProven};
use super::reach_runner::{ReachRunner, SharedStart};
use super::search::search;
use super::{ComposeError, SearchParams};
use crate::dfa::Dfa;
use crate::geometry::realisable::realisable_labels;
use crate::policy::feedback::SkillLaw;
use crate::policy::{NetworkPrecision, PositionBox, Skill};
use crate::reach::{
    BoxSet, FeedbackLaw, GoToPoint, LipschitzOptions, LipschitzSource, Mode, Progress, ReachParams,
    ReachSet, Start,
};
use crate::scenario::{InitialSet, Scenario};

/// A skill as the composer uses it: a name, the region it drives to, a content hash and the
/// closed-loop law (in both network precisions when it has a network).
#[derive(Clone)]
pub struct ComposeSkill {
    /// Its name (unique in a session).
    pub name: String,
    /// The goal region.
    pub goal: String,
    /// SHA-256 (hex) of the skill file, or of a hand-written law's description.
    pub hash: String,
    /// The feedback law, its network (if any) evaluated in `f64`.
    pub law: Arc<dyn FeedbackLaw + Send + Sync>,
    /// The same law with its network evaluated in `f32`; `None` for a hand-written law, which
    /// has no network (it is evaluated in `f64` whatever the precision asked).
    pub law_f32: Option<Arc<dyn FeedbackLaw + Send + Sync>>,
    /// The trained skill itself (`None` for a hand-written law): what `proven` mode relaxes
    /// ([`crate::proof::ProvableSkill`]).
    pub network: Option<Arc<Skill>>,
}

impl std::fmt::Debug for ComposeSkill {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ComposeSkill")
            .field("name", &self.name)
            .field("goal", &self.goal)
            .field("hash", &self.hash)
            .finish()
    }
}

/// SHA-256 of bytes, lower-case hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

fn position_box(scenario: &Scenario) -> Result<PositionBox, ComposeError> {
    let [x0, x1, y0, y1] = scenario.layout().workspace().bounds();
    PositionBox::new(x0, x1, y0, y1).map_err(|e| ComposeError::Skill {
        skill: "workspace".into(),
        reason: e.to_string(),
    })
}

impl ComposeSkill {
    /// A trained skill: its law through the built-in observation transform; `file_bytes` are
    /// the skill file's bytes (for the hash). The goal must be a region of the scenario.
    pub fn from_skill(
        name: &str,
        skill: Arc<Skill>,
        file_bytes: &[u8],
        scenario: &Scenario,
    ) -> Result<Self, ComposeError> {
        let goal = skill.metadata().goal.clone();
        check_region(scenario, name, &goal)?;
        let r = scenario.robot();
        let law = SkillLaw::new(
            name,
            skill.clone(),
            [r.u1_max, r.u2_max],
            &position_box(scenario)?,
        )
        .map_err(|e| ComposeError::Skill {
            skill: name.into(),
            reason: e.to_string(),
        })?;
        Ok(Self {
            name: name.into(),
            goal,
            hash: sha256_hex(file_bytes),
            law_f32: Some(Arc::new(law.clone().with_precision(NetworkPrecision::F32))),
            law: Arc::new(law),
            network: Some(skill),
        })
    }

    /// The law with its network evaluated in `precision` (a hand-written law is the same in
    /// both).
    pub fn law_in(&self, precision: NetworkPrecision) -> &Arc<dyn FeedbackLaw + Send + Sync> {
        match (precision, &self.law_f32) {
            (NetworkPrecision::F32, Some(l)) => l,
            _ => &self.law,
        }
    }

    /// This skill with [`ComposeSkill::law`] replaced by the law in `precision` (for code that
    /// uses `law` directly, such as rollouts).
    pub fn at_precision(&self, precision: NetworkPrecision) -> Self {
        Self {
            law: self.law_in(precision).clone(),
            ..self.clone()
        }
    }

    /// A hand-written go-to-point law toward the centroid of `region` (a stand-in for a trained
    /// skill, for tests and demos): [`GoToPoint::new`] with the scenario's input bounds and the
    /// workspace diagonal as radial clip.
    pub fn go_to(scenario: &Scenario, region: &str) -> Result<Self, ComposeError> {
        check_region(scenario, region, region)?;
        let c = scenario
            .layout()
            .region(region)
            .expect("checked")
            .centroid();
        let [x0, x1, y0, y1] = scenario.layout().workspace().bounds();
        let mut law = GoToPoint::new(c, (x1 - x0).hypot(y1 - y0));
        law.c_lin = scenario.robot().u1_max;
        law.c_ang = scenario.robot().u2_max;
        let hash = sha256_hex(format!("go_to_point {law:?}").as_bytes());
        Ok(Self {
            name: format!("go_to_{region}"),
            goal: region.into(),
            hash,
            law: Arc::new(law),
            law_f32: None,
            network: None,
        })
    }
}

fn check_region(scenario: &Scenario, skill: &str, region: &str) -> Result<(), ComposeError> {
    if scenario.layout().region_index(region).is_err() {
        return Err(ComposeError::Skill {
            skill: skill.into(),
            reason: format!(
                "goal {region:?} is not a region of scenario {:?} (regions: {})",
                scenario.name(),
                scenario.layout().region_names().join(", ")
            ),
        });
    }
    if let Ok(r) = scenario.layout().region(region) {
        if r.kind() == Some(crate::geometry::RegionKind::Obstacle) {
            return Err(ComposeError::Skill {
                skill: skill.into(),
                reason: format!(
                    "goal {region:?} is an obstacle of scenario {:?}; a skill's goal must be a \
                     target region",
                    scenario.name()
                ),
            });
        }
    }
    Ok(())
}

/// Everything a verification needs besides the scenario and skills.
#[derive(Debug, Clone, PartialEq)]
pub struct VerifyOptions {
    /// Reachability parameters (`seed` is the session seed, `horizon` is H̄).
    pub reach: ReachParams,
    /// The search.
    pub search: SearchParams,
    /// Keep hull vertices per step (for plots and rollout containment checks).
    pub record_hulls: bool,
    /// The arithmetic of the skills' networks. `F32` is refused in step mode, whose
    /// finite-sample theorem needs the Lipschitz bound of the exact (`f64`) map, and in
    /// `proven` mode.
    pub precision: NetworkPrecision,
    /// The proof engine's options, used in `proven` mode (`reach.mode == Mode::Proven`; M, ε
    /// and the confidence are then not used).
    pub proof: ProofParams,
    /// Step mode's Lipschitz constant for Theorem 2: the skills' global bound (the default) or
    /// a local bound over each sampled set (`docs/lipschitz.md`, "Local constants"). The local
    /// constant is refused in the other modes, which have no Lipschitz statement.
    pub lipschitz: LipschitzOptions,
}

impl Default for VerifyOptions {
    fn default() -> Self {
        Self {
            reach: ReachParams::default(),
            search: SearchParams::default(),
            record_hulls: true,
            precision: NetworkPrecision::F64,
            proof: ProofParams::default(),
            lipschitz: LipschitzOptions::default(),
        }
    }
}

impl VerifyOptions {
    /// Checks the reachability parameters and that the precision fits the mode.
    pub fn validate(&self) -> Result<(), ComposeError> {
        self.reach
            .validate()
            .map_err(|source| ComposeError::Reach {
                leg: "parameters".into(),
                source,
            })?;
        if self.reach.mode == Mode::Step && self.precision != NetworkPrecision::F64 {
            return Err(ComposeError::param(
                "precision",
                "f64 in step mode (its finite-sample theorem needs the Lipschitz bound of the \
                 exact map; use f32 with segment or trajectory mode)",
                self.precision,
            ));
        }
        self.lipschitz
            .validate()
            .map_err(|source| ComposeError::Reach {
                leg: "parameters".into(),
                source,
            })?;
        if self.lipschitz.source == LipschitzSource::Local && self.reach.mode != Mode::Step {
            return Err(ComposeError::param(
                "lipschitz",
                "\"global\" outside step mode (only step mode's Theorem 2 uses a Lipschitz \
                 constant)",
                format!("\"local\" in {} mode", self.reach.mode.as_str()),
            ));
        }
        if self.reach.mode == Mode::Proven {
            if self.precision != NetworkPrecision::F64 {
                return Err(ComposeError::param(
                    "precision",
                    "f64 in proven mode (the proof encloses the network in real arithmetic \
                     from its f64 weights)",
                    self.precision,
                ));
            }
            self.proof.validate()?;
        }
        Ok(())
    }
}

/// A resolved task.
#[derive(Debug, Clone, PartialEq)]
pub struct TaskSpec {
    /// The scenario task's name, when the task was given by name.
    pub name: Option<String>,
    /// The formula text.
    pub formula: String,
    /// The initial set.
    pub init: InitialSet,
}

/// The result of [`Verifier::verify`].
#[derive(Debug, Clone)]
pub struct VerifyRun {
    /// The task.
    pub task: TaskSpec,
    /// Its graph.
    pub graph: TaskGraph,
    /// The search result.
    pub result: SearchResult,
    /// The options used.
    pub options: VerifyOptions,
    /// Wall-clock seconds of the search.
    pub seconds: f64,
    /// Cache hits and misses during this search.
    pub cache: (usize, usize),
    /// The certifying re-run of the strategy the search chose (`None` when it chose none).
    pub certified: Option<Certified>,
}

/// A verification session (see the module docs).
pub struct Verifier {
    scenario: Scenario,
    skills: Vec<ComposeSkill>,
    cache: LegCache<SharedStart>,
    proof_cache: LegCache<SharedProven>,
}

impl Verifier {
    /// A session over `scenario` with `skills` (names must be unique).
    pub fn new(scenario: Scenario, skills: Vec<ComposeSkill>) -> Result<Self, ComposeError> {
        let mut seen = BTreeSet::new();
        for s in &skills {
            if !seen.insert(s.name.clone()) {
                return Err(ComposeError::Skill {
                    skill: s.name.clone(),
                    reason: "two skills share this name".into(),
                });
            }
            check_region(&scenario, &s.name, &s.goal)?;
        }
        Ok(Self {
            scenario,
            skills,
            cache: LegCache::default(),
            proof_cache: LegCache::default(),
        })
    }

    /// The scenario.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The skills.
    pub fn skills(&self) -> &[ComposeSkill] {
        &self.skills
    }

    /// Number of cached leg results (sampled and proven).
    pub fn cache_len(&self) -> usize {
        self.cache.len() + self.proof_cache.len()
    }

    /// Forgets the caches.
    pub fn clear_cache(&mut self) {
        self.cache.clear();
        self.proof_cache.clear();
    }

    /// Resolves `task` (a scenario task name, else LTL text) and the initial set (`init`, else the
    /// named task's, else the scenario's only one).
    pub fn resolve(&self, task: &str, init: Option<&str>) -> Result<TaskSpec, ComposeError> {
        let named = self.scenario.tasks().get(task);
        let formula = named.map_or_else(|| task.to_string(), |t| t.formula.clone());
        let init_name = match (init, named) {
            (Some(i), _) => i.to_string(),
            (None, Some(t)) => t.init.clone(),
            (None, None) if self.scenario.initial_sets().len() == 1 => self
                .scenario
                .initial_sets()
                .keys()
                .next()
                .expect("one")
                .clone(),
            (None, None) => {
                return Err(self.formula_first(
                    &formula,
                    ComposeError::Unknown {
                        what: "initial set (give one with --init)",
                        name: String::new(),
                        known: self.known_inits(),
                    },
                ))
            }
        };
        let Some(init) = self.scenario.initial_sets().get(&init_name).cloned() else {
            return Err(self.formula_first(
                &formula,
                ComposeError::Unknown {
                    what: "initial set",
                    name: init_name.clone(),
                    known: self.known_inits(),
                },
            ));
        };
        Ok(TaskSpec {
            name: named.map(|t| t.name.clone()),
            formula,
            init,
        })
    }

    /// The formula's own error when it has one (a syntax error, an unknown proposition), else
    /// `other`: a task that does not parse is reported before its initial set is looked up.
    fn formula_first(&self, formula: &str, other: ComposeError) -> ComposeError {
        self.graph(formula).err().unwrap_or(other)
    }

    fn known_inits(&self) -> String {
        let v: Vec<&str> = self
            .scenario
            .initial_sets()
            .keys()
            .map(|s| s.as_str())
            .collect();
        v.join(", ")
    }

    /// The task graph of `formula` (co-safe LTL text, or a deterministic HOA v1 automaton
    /// recognised by its `HOA:` header): parsed, checked to name only regions, pruned to the
    /// scenario's realisable labels.
    pub fn graph(&self, formula: &str) -> Result<TaskGraph, ComposeError> {
        let layout = self.scenario.layout();
        let names = layout.region_names();
        // HOA text is named by its kind in errors (its parser names the line).
        let shown = if formula.trim_start().starts_with("HOA:") {
            "HOA automaton".to_string()
        } else {
            formula.to_string()
        };
        let dfa =
            Dfa::from_task_text(formula, Some(&names)).map_err(|source| ComposeError::Task {
                task: shown.clone(),
                source,
            })?;
        if let Some(p) = dfa.props().iter().find(|p| !names.contains(p)) {
            return Err(ComposeError::UnknownProposition {
                task: shown,
                name: p.clone(),
                regions: names.join(", "),
            });
        }
        let labels: Vec<BTreeSet<String>> = realisable_labels(layout)
            .into_iter()
            .map(|l| layout.names_of(l).into_iter().collect())
            .collect();
        let pruned = dfa.prune(&labels);
        TaskGraph::new(pruned, self.skills.iter().map(|s| s.goal.clone()).collect()).map_err(
            |source| ComposeError::Task {
                task: shown,
                source,
            },
        )
    }

    /// X0 as a start set.
    pub fn initial_start(init: &InitialSet) -> Result<SharedStart, ComposeError> {
        let b = BoxSet::new(init.lower, init.upper).map_err(|source| ComposeError::Reach {
            leg: format!("initial set {:?}", init.name),
            source,
        })?;
        Ok(Arc::new(Start::Set(ReachSet::Box(b))))
    }

    /// A runner over this session's cache (used by the search and by certificate checks).
    pub fn with_runner<T>(
        &mut self,
        graph: &TaskGraph,
        init: &InitialSet,
        options: &VerifyOptions,
        progress: &mut dyn FnMut(&str, Progress) -> bool,
        body: impl FnOnce(&mut ReachRunner<'_>) -> Result<T, ComposeError>,
    ) -> Result<T, ComposeError> {
        options.validate()?;
        let initial = Self::initial_start(init)?;
        let mut runner = ReachRunner::new(
            &self.scenario,
            &self.skills,
            graph,
            options.reach,
            initial,
            &mut self.cache,
            options.record_hulls,
            progress,
        )?;
        runner.precision = options.precision;
        runner.lipschitz = options.lipschitz;
        body(&mut runner)
    }

    /// Verifies `task` (see [`Verifier::resolve`]) with `options`.
    pub fn verify(
        &mut self,
        task: &TaskSpec,
        options: &VerifyOptions,
        progress: &mut dyn FnMut(&str, Progress) -> bool,
    ) -> Result<VerifyRun, ComposeError> {
        if options.reach.mode == Mode::Proven {
            return self.verify_proven(task, options, progress);
        }
        let t0 = Instant::now();
        let graph = self.graph(&task.formula)?;
        let (h0, m0) = (self.cache.hits, self.cache.misses);
        let (result, certified) =
            self.with_runner(&graph, &task.init, options, progress, |runner| {
                let result = search(&graph, runner, &options.search)?;
                let certified = match &result.strategy {
                    Some(legs) => Some(certify(runner, legs, options.reach.seed)?),
                    None => None,
                };
                Ok((result, certified))
            })?;
        Ok(VerifyRun {
            task: task.clone(),
            cache: (self.cache.hits - h0, self.cache.misses - m0),
            certified,
            graph,
            result,
            options: options.clone(),
            seconds: t0.elapsed().as_secs_f64(),
        })
    }

    /// `proven` mode: the search over a [`ProofRunner`], every leg proven; the chosen strategy
    /// is certified as found (a proof is deterministic: a re-run would prove the same legs).
    fn verify_proven(
        &mut self,
        task: &TaskSpec,
        options: &VerifyOptions,
        progress: &mut dyn FnMut(&str, Progress) -> bool,
    ) -> Result<VerifyRun, ComposeError> {
        let t0 = Instant::now();
        options.validate()?;
        let graph = self.graph(&task.formula)?;
        let (h0, m0) = (self.proof_cache.hits, self.proof_cache.misses);
        let mut runner = ProofRunner::new(
            &self.scenario,
            &self.skills,
            &graph,
            options.proof,
            options.reach.horizon,
            &task.init,
            options.record_hulls,
            &mut self.proof_cache,
            progress,
        )?;
        let result = search(&graph, &mut runner, &options.search)?;
        let certified = result.strategy.as_ref().map(|legs| Certified {
            legs: legs.clone(),
            failure: None,
            failed_leg: None,
        });
        Ok(VerifyRun {
            task: task.clone(),
            cache: (self.proof_cache.hits - h0, self.proof_cache.misses - m0),
            certified,
            graph,
            result,
            options: options.clone(),
            seconds: t0.elapsed().as_secs_f64(),
        })
    }
}
