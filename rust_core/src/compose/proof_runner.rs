//! The [`LegRunner`] of `proven` mode: every leg a search asks about is proven on pieces of X0
//! by the proof engine ([`crate::proof::prove_leg`]) — for every start in X0 and every noise
//! sequence with `|ν_t| ≤ V` componentwise, under the exact dynamics, with labels read at the
//! discrete time steps — instead of being estimated from samples. A leg's start is the pieces
//! the previous leg ended with (never merged, their start and noise symbols kept); a leg ends at
//! the first step where the reach guard holds on every piece, so horizons come from the proof.
//! A leg the proof cannot establish (the piece budget exhausted after a stay guard failed, or
//! the reach guard not holding on every piece by H̄) is a failed verdict naming the leg and the
//! step, and the search goes on to its next candidate, as with a sampled runner.
//!
//! What a proven leg records ([`StepSummary`] per step): the convex hull of the union of its
//! pieces' interval boxes (`hull_vertices`, physical; a sound superset of every piece's set),
//! the position projection (the hull of the pieces' zonogons, padded by their largest disc),
//! the clearances of that projection, and the number of pieces. The results are memoised for
//! the session (`Verifier`) in a [`LegCache`] of their own, keyed by the start's derivation (X0,
//! the grid and the legs that led to it), the skill's hash, the guards, H̄, the proof
//! parameters, V, the robot and the layout.

use std::sync::Arc;
use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::cache::{key_u64, CacheKey, KeyBuilder, LegCache};
use super::graph::TaskGraph;
use super::labels::verification_layout;
use super::leg::{
    Estimate, GuardRef, GuardTest, LegKind, LegOutcome, LegRecord, LegRunner, LegSpec, LegVerdict,
    RunAnswer, SetStatus, Staged, StepSummary,
};
use super::proof_probe::{initial_probes, run_probes, ProbeOutcome};
use super::reach_runner::{leg_guards, LegGuards};
use super::verifier::ComposeSkill;
use super::ComposeError;
use crate::dynamics::{RobotParams, State};
use crate::geometry::relation::convex_hull;
use crate::geometry::Layout;
use crate::proof::{
    grid_pieces, prove_leg, Piece, ProofError, ProofLeg, ProofOptions, ProofVerdict, ProvableSkill,
    Unsupported,
};
use crate::reach::{
    check_answers, check_set, guard_on_set, project, BoxSet, Dnf, FailedCheck, Hull, Progress,
    Projection, ReachSet, Verdict,
};
use crate::scenario::{InitialSet, Scenario};

/// The proof engine's options in `proven` mode (V is the scenario's noise bound): recorded in
/// the certificate as `parameters.proof`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct ProofParams {
    /// The initial split of X0 per coordinate (x, y, θ).
    pub grid: [usize; 3],
    /// The most pieces alive at once in a leg (the bisection budget).
    pub max_pieces: usize,
    /// The most error generators a piece keeps (the smallest others are boxed).
    pub max_errors: usize,
}

impl Default for ProofParams {
    fn default() -> Self {
        let o = ProofOptions::default();
        Self {
            grid: o.grid,
            max_pieces: o.max_pieces,
            max_errors: o.max_errors,
        }
    }
}

impl ProofParams {
    /// The engine's options with noise bound `noise`.
    pub fn options(&self, noise: f64) -> ProofOptions {
        ProofOptions {
            noise,
            grid: self.grid,
            max_pieces: self.max_pieces,
            max_errors: self.max_errors,
            record: false,
        }
    }

    /// Checks the ranges ([`ProofError::Param`] naming the field).
    pub fn validate(&self) -> Result<(), ComposeError> {
        Ok(self.options(0.0).validate()?)
    }
}

/// The piece budget of `best`'s first try at a leg (see [`LegRunner::run_staged`] and
/// `docs/proven.md`): a leg proven within it is proven identically with the full budget (the
/// budget only caps the bisection), so only a leg that exhausts it needs the full run.
pub const STAGE_PIECES: usize = 200;

/// The padding (scaled coordinates) of a proven set when it is rebuilt from its recorded hull
/// vertices (`Certificate::rollout_plan`): the hull of the recorded vertices is the set, and the
/// padding only has to cover the floating-point rounding of the membership test and of the
/// simulated rollouts (of order `10⁻¹⁵` per step, `sin`/`cos` within 1 ulp: see
/// `crate::proof`'s docs).
pub const PROVEN_PADDING: f64 = 1e-9;

/// A start of `proven` mode: pieces, the global steps behind them, and how many moving legs.
#[derive(Debug, Clone)]
pub struct ProvenStart {
    /// The pieces (for X0: its grid).
    pub pieces: Vec<Piece>,
    /// X0 itself, for the initial start (its guard tests are those of the sampled runner).
    pub initial: Option<BoxSet>,
    /// The global steps so far (the next leg's noise symbols start after them).
    pub offset: u32,
    /// Moving legs so far (the next leg's index in its chain).
    pub depth: usize,
    /// The digest of the start's derivation (X0 and the legs that led to it).
    pub key: CacheKey,
    /// Sampled real trajectories' states here ([`super::proof_probe`]): they refute a leg
    /// before its proof is run.
    pub probes: Vec<State>,
}

/// A start shared between legs and the cache.
pub type SharedProven = Arc<ProvenStart>;

/// The runner of one `proven` search (see the module docs).
pub struct ProofRunner<'a> {
    /// The scenario.
    pub scenario: &'a Scenario,
    /// The skills, by index.
    pub skills: &'a [ComposeSkill],
    /// The task graph.
    pub graph: &'a TaskGraph,
    /// The proof options.
    pub params: ProofParams,
    /// H̄.
    pub horizon: usize,
    /// Whether to record each step's hull vertices.
    pub record_hulls: bool,
    /// The cache.
    pub cache: &'a mut LegCache<SharedProven>,
    /// Called after every step of every computed leg; returning `false` cancels.
    pub progress: &'a mut dyn FnMut(&str, Progress) -> bool,
    provable: Vec<ProvableSkill>,
    layout: Layout,
    robot: RobotParams,
    guards: LegGuards,
    initial: SharedProven,
}

/// The skill prepared for the proof engine, or why it cannot be.
fn provable(skill: &ComposeSkill, robot: &RobotParams) -> Result<ProvableSkill, ComposeError> {
    match &skill.network {
        Some(s) => Ok(ProvableSkill::new(s, robot)?),
        None => Err(ProofError::NoRelaxation {
            skill: skill.name.clone(),
            what: Unsupported::Law,
            name: "hand-written (no network)".into(),
            supported: "trained skill files (MLP, relu or tanh, clip or tanh_squash)".into(),
        }
        .into()),
    }
}

impl<'a> ProofRunner<'a> {
    /// Prepares every skill for the proof engine (a skill without a relaxation is a
    /// [`ComposeError::Proof`] naming it) and the guards of `graph`.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        scenario: &'a Scenario,
        skills: &'a [ComposeSkill],
        graph: &'a TaskGraph,
        params: ProofParams,
        horizon: usize,
        init: &InitialSet,
        record_hulls: bool,
        cache: &'a mut LegCache<SharedProven>,
        progress: &'a mut dyn FnMut(&str, Progress) -> bool,
    ) -> Result<Self, ComposeError> {
        params.validate()?;
        let robot = *scenario.robot();
        let provable = skills
            .iter()
            .map(|s| provable(s, &robot))
            .collect::<Result<Vec<_>, _>>()?;
        let (layout, vrobot) = verification_layout(scenario)?;
        let guards = leg_guards(graph, &layout)?;
        let x0 = BoxSet::new(init.lower, init.upper).map_err(|source| ComposeError::Reach {
            leg: format!("initial set {:?}", init.name),
            source,
        })?;
        let key = KeyBuilder::default()
            .part("proven.x0", b"")
            .floats("box", x0.lower().into_iter().chain(x0.upper()))
            .part("grid", format!("{:?}", params.grid).as_bytes())
            .finish();
        let initial = Arc::new(ProvenStart {
            pieces: grid_pieces(&x0, params.grid),
            initial: Some(x0),
            offset: 0,
            depth: 0,
            key,
            probes: initial_probes(&x0, key_u64(&key)),
        });
        Ok(Self {
            scenario,
            skills,
            graph,
            params,
            horizon,
            record_hulls,
            cache,
            progress,
            provable,
            layout,
            robot: vrobot,
            guards,
            initial,
        })
    }

    fn key(&self, start: &ProvenStart, spec: &LegSpec) -> Result<CacheKey, ComposeError> {
        self.key_with(start, spec, &self.params)
    }

    /// The piece budget of `best`'s first try at a leg ([`LegRunner::run_staged`]):
    /// [`STAGE_PIECES`], at least twice the start's pieces; `None` when that is not below the
    /// full budget (no stage).
    fn stage_params(&self, start: &ProvenStart) -> Option<ProofParams> {
        let pieces = STAGE_PIECES.max(2 * start.pieces.len());
        (pieces < self.params.max_pieces).then_some(ProofParams {
            max_pieces: pieces,
            ..self.params
        })
    }

    fn key_with(
        &self,
        start: &ProvenStart,
        spec: &LegSpec,
        params: &ProofParams,
    ) -> Result<CacheKey, ComposeError> {
        let skill = self.skill(spec.skill)?;
        let what = match spec.kind {
            LegKind::Edge { edge } => {
                let (stay, reach) =
                    self.guards
                        .texts
                        .get(edge)
                        .ok_or(ComposeError::OutOfRange {
                            what: "edge",
                            index: edge,
                            count: self.guards.texts.len(),
                        })?;
                format!("edge {stay} | {reach} | {}", self.horizon)
            }
            LegKind::Prefix { state, steps } => {
                let stay = self
                    .graph
                    .stay_guard(state)
                    .map_or("none".into(), |g| g.to_string());
                format!("prefix {stay} | {steps}")
            }
            LegKind::Jump { .. } => {
                return Err(ComposeError::param("leg", "an edge or a prefix", "a jump"))
            }
        };
        Ok(KeyBuilder::default()
            .part("start", &start.key)
            .part("skill", skill.hash.as_bytes())
            .part("leg", what.as_bytes())
            .part("proof", format!("{params:?}").as_bytes())
            .floats("noise", [self.scenario.robot().noise_bound])
            .part("robot", format!("{:?}", self.scenario.robot()).as_bytes())
            .part("layout", self.scenario.hash().as_bytes())
            .finish())
    }

    fn skill(&self, i: usize) -> Result<&ComposeSkill, ComposeError> {
        self.skills.get(i).ok_or(ComposeError::OutOfRange {
            what: "skill",
            index: i,
            count: self.skills.len(),
        })
    }
}

/// The summary of one step's pieces (see the module docs) over the point-robot `layout` with
/// robot radius `radius`; hull vertices when `record_hulls`.
fn summary(
    layout: &Layout,
    radius: f64,
    record_hulls: bool,
    step: usize,
    pieces: &[&Piece],
    all_reach: bool,
) -> StepSummary {
    let mut pts = vec![];
    let mut padding = 0.0f64;
    let mut corners = vec![];
    for p in pieces {
        let pr = p.project();
        pts.extend(pr.polygon);
        padding = padding.max(pr.padding);
        if record_hulls {
            let (l, u) = p.hull();
            for c in 0..8 {
                corners.push([0, 1, 2].map(|i| if c >> i & 1 == 1 { u[i] } else { l[i] }));
            }
        }
    }
    let projection = Projection {
        polygon: convex_hull(&pts),
        padding,
    };
    let checks = check_answers(layout, radius, &projection);
    let hull_vertices = if corners.is_empty() {
        vec![]
    } else {
        // A box corner set always spans a solid (θ widths are positive); a degenerate
        // cloud keeps every corner, which is still a superset.
        Hull::of_points(&corners).map_or(corners, |h| h.vertices().to_vec())
    };
    StepSummary {
        step,
        status: if all_reach {
            SetStatus::Inside
        } else {
            SetStatus::Outside
        },
        polygon: projection.polygon,
        padding: projection.padding,
        clearance: layout
            .region_names()
            .into_iter()
            .zip(checks.clearances.iter().copied())
            .collect(),
        hull_vertices,
        pieces: Some(pieces.len()),
    }
}

/// What a leg asks of the proof: the stay and reach guards, the step range and a description.
struct LegShape {
    stay: Dnf,
    reach: Dnf,
    max_steps: usize,
    min_steps: usize,
    what: String,
}

impl ProofRunner<'_> {
    fn shape(&self, spec: &LegSpec, skill: &ComposeSkill) -> Result<LegShape, ComposeError> {
        Ok(match spec.kind {
            LegKind::Edge { edge } => {
                let e = &self.graph.edges[edge];
                let stay = self.guards.stay[edge].clone();
                // Without a self-loop only H = 1 can verify (the time semantics).
                let max = if stay.is_some() { self.horizon } else { 1 };
                LegShape {
                    stay: stay.unwrap_or_default(),
                    reach: self.guards.reach[edge].clone(),
                    max_steps: max,
                    min_steps: 1,
                    what: format!("q{} -> q{} with {}", e.source, e.target, skill.name),
                }
            }
            LegKind::Prefix { state, steps } => {
                let g = self
                    .guards
                    .loops
                    .get(state)
                    .cloned()
                    .flatten()
                    .unwrap_or_default();
                LegShape {
                    stay: g.clone(),
                    reach: g,
                    max_steps: steps,
                    min_steps: steps,
                    what: format!(
                        "self-loop of q{state} with {} for {steps} steps",
                        skill.name
                    ),
                }
            }
            LegKind::Jump { .. } => {
                return Err(ComposeError::param("leg", "an edge or a prefix", "a jump"))
            }
        })
    }

    /// The probes of `spec` from `start` ([`super::proof_probe`]).
    fn probe(&self, start: &ProvenStart, spec: &LegSpec) -> Result<ProbeOutcome, ComposeError> {
        let skill = self.skill(spec.skill)?;
        let shape = self.shape(spec, skill)?;
        let net = skill.network.as_ref().ok_or_else(|| ComposeError::Skill {
            skill: skill.name.clone(),
            reason: "proven mode needs a skill file".into(),
        })?;
        run_probes(
            &self.layout,
            &skill.name,
            net,
            self.scenario.robot(),
            &start.probes,
            &shape.stay,
            &shape.reach,
            shape.min_steps,
            shape.max_steps,
            key_u64(&self.key(start, spec)?),
        )
    }

    fn compute(
        &mut self,
        start: &ProvenStart,
        spec: &LegSpec,
        params: &ProofParams,
    ) -> Result<LegOutcome<SharedProven>, ComposeError> {
        let skill = self.skill(spec.skill)?.clone();
        let LegShape {
            stay,
            reach,
            max_steps,
            min_steps,
            what,
        } = self.shape(spec, &skill)?;
        let probe_states = match self.probe(start, spec)? {
            ProbeOutcome::Passed { states, .. } => states,
            ProbeOutcome::Refuted { step, reason } => return Ok(refuted(spec, step, reason)),
        };
        let leg = ProofLeg {
            skill: spec.skill,
            stay,
            reach,
            max_steps,
        };
        let opts = params.options(self.scenario.robot().noise_bound);
        let t0 = Instant::now();
        let mut steps = vec![];
        let mut interrupted = None;
        let proof = {
            let progress = &mut *self.progress;
            let (layout, radius, record) = (&self.layout, self.robot.radius, self.record_hulls);
            let mut on_step = |t: usize, pieces: &[&Piece], reached: usize| {
                let all = reached == pieces.len() && t >= min_steps;
                steps.push(summary(layout, radius, record, t, pieces, all));
                if let Err(e) = crate::limits::check_interrupt() {
                    interrupted = Some(e);
                    return false;
                }
                progress(
                    &what,
                    Progress {
                        step: t,
                        horizon: max_steps,
                        elapsed: t0.elapsed().as_secs_f64(),
                    },
                )
            };
            prove_leg(
                &self.layout,
                &self.provable[spec.skill],
                start.pieces.clone(),
                &leg,
                start.depth,
                &opts,
                start.offset,
                min_steps,
                &mut on_step,
            )
        };
        if let Some(e) = interrupted {
            return Err(e.into());
        }
        let verdict = match &proof.failure {
            None => LegVerdict::Verified {
                horizon: proof.report.horizon.unwrap_or(max_steps),
            },
            Some(ProofVerdict::Failed { step, reason, .. }) => LegVerdict::Failed {
                step: *step,
                condition: if reason.contains("budget") {
                    "proof_budget"
                } else if reason.contains("cancelled") {
                    "cancelled"
                } else {
                    "proof_reach"
                }
                .into(),
                regions: vec![],
                leaves_workspace: false,
                reason: format!("not proven: {reason}"),
            },
            Some(ProofVerdict::Proven) => unreachable!("a failure is never Proven"),
        };
        let r = &proof.report;
        let probability = serde_json::json!({
            "kind": "proven",
            "splits": r.splits,
            "pieces": steps.last().and_then(|s: &StepSummary| s.pieces).unwrap_or(0),
            "straddling": r.steps.iter().map(|s| s.straddling).collect::<Vec<_>>(),
        });
        let timings = serde_json::json!({
            "total": r.seconds,
            "observation": r.times.observation,
            "network": r.times.network,
            "dynamics": r.times.dynamics,
            "piece": r.times.piece,
            "guards": r.times.guards,
        });
        let end = verdict.horizon().map(|h| {
            Arc::new(ProvenStart {
                pieces: proof.end.clone(),
                initial: None,
                offset: start.offset + h as u32,
                depth: start.depth + 1,
                key: KeyBuilder::default()
                    .part("after", &start.key)
                    .part("leg", &self.key(start, spec).unwrap_or_default())
                    .finish(),
                probes: probe_states
                    .get(h.saturating_sub(1))
                    .cloned()
                    .unwrap_or_else(|| start.probes.clone()),
            })
        });
        let record = LegRecord {
            spec: *spec,
            seed: 0,
            sets: steps.len(),
            verdict,
            risk: 0.0,
            probability,
            steps,
            timings,
        };
        Ok(LegOutcome { record, end })
    }
}

/// The outcome of a leg the probes refuted: a failed attempt, `proof_refuted`.
fn refuted(spec: &LegSpec, step: usize, reason: String) -> LegOutcome<SharedProven> {
    let record = LegRecord {
        spec: *spec,
        seed: 0,
        sets: 0,
        verdict: LegVerdict::Failed {
            step,
            condition: "proof_refuted".into(),
            regions: vec![],
            leaves_workspace: false,
            reason: format!("not proven: {reason}"),
        },
        risk: 0.0,
        probability: serde_json::json!({"kind": "proven", "refuted": true}),
        steps: vec![],
        timings: serde_json::json!({"total": 0.0}),
    };
    LegOutcome { record, end: None }
}

impl LegRunner for ProofRunner<'_> {
    type Start = SharedProven;

    fn initial(&self) -> SharedProven {
        self.initial.clone()
    }

    fn start_in(
        &mut self,
        start: &SharedProven,
        guard: GuardRef,
    ) -> Result<GuardTest, ComposeError> {
        let dnf: Option<&Dnf> = match guard {
            GuardRef::Stay { state } => self.guards.loops.get(state).and_then(|g| g.as_ref()),
            GuardRef::Edge { edge } => self.guards.reach.get(edge),
        };
        let Some(dnf) = dnf else {
            return Ok(GuardTest {
                holds: false,
                reason: "no such guard".into(),
            });
        };
        let radius = self.robot.radius;
        let checks = match &start.initial {
            // X0 as the sampled runner tests it (the structure check uses that runner).
            Some(b) => vec![check_set(
                &self.layout,
                radius,
                &project(&ReachSet::Box(*b)),
            )],
            None => start
                .pieces
                .iter()
                .map(|p| check_answers(&self.layout, radius, &p.project()))
                .collect(),
        };
        for c in &checks {
            let outcome = guard_on_set(dnf, c);
            if !outcome.holds() {
                let names = self.layout.region_names();
                let reason = match Verdict::failed(0, FailedCheck::Initial, &outcome, &names) {
                    Verdict::Failed { reason, .. } => reason,
                    other => format!("{other:?}"),
                };
                return Ok(GuardTest {
                    holds: false,
                    reason,
                });
            }
        }
        Ok(GuardTest {
            holds: true,
            reason: String::new(),
        })
    }

    fn run(&mut self, start: &SharedProven, spec: &LegSpec) -> RunAnswer<SharedProven> {
        let key = self.key(start, spec)?;
        if let Some(hit) = self.cache.get(&key) {
            return Ok((hit, true));
        }
        let out = Arc::new(self.compute(start, spec, &self.params.clone())?);
        self.cache.insert(key, out.clone());
        Ok((out, false))
    }

    fn horizon_bound(&self) -> usize {
        self.horizon
    }

    /// The leg with the stage's budget ([`STAGE_PIECES`]) when the full one is larger: a leg
    /// that does not exhaust it is decided (the full run would repeat the same proof, and is
    /// cached as such); one that does is deferred (cached under the stage's key).
    fn run_staged(
        &mut self,
        start: &SharedProven,
        spec: &LegSpec,
    ) -> Result<Staged<SharedProven>, ComposeError> {
        let key = self.key(start, spec)?;
        let Some(stage) = self.stage_params(start) else {
            let (out, cached) = self.run(start, spec)?;
            return Ok(Staged::Decided(out, cached));
        };
        if self.cache.contains(&key) {
            let (out, cached) = self.run(start, spec)?;
            return Ok(Staged::Decided(out, cached));
        }
        let stage_key = self.key_with(start, spec, &stage)?;
        if let Some(hit) = self.cache.get(&stage_key) {
            return Ok(Staged::Deferred(hit, true));
        }
        let mut out = self.compute(start, spec, &stage)?;
        if let LegVerdict::Failed {
            condition, reason, ..
        } = &mut out.record.verdict
        {
            if condition == "proof_budget" {
                reason.push_str(&format!(
                    " — best's first try at this leg, with {} pieces; it is run with the full \
                     budget of {} only if no strategy is found with first tries",
                    stage.max_pieces, self.params.max_pieces
                ));
                let out = Arc::new(out);
                self.cache.insert(stage_key, out.clone());
                return Ok(Staged::Deferred(out, false));
            }
        }
        // Not exhausted: the full budget would run the same proof.
        let out = Arc::new(out);
        self.cache.insert(key, out.clone());
        Ok(Staged::Decided(out, false))
    }

    /// A cached leg, or one the probes refute, is decided; otherwise the probes' lower bound on
    /// the proven horizon ([`ProbeOutcome::Passed::horizon`]), and the proof waits until a
    /// search needs it.
    fn estimate(
        &mut self,
        start: &SharedProven,
        spec: &LegSpec,
    ) -> Result<Estimate<SharedProven>, ComposeError> {
        let key = self.key(start, spec)?;
        if self.cache.contains(&key) {
            let (out, cached) = self.run(start, spec)?;
            return Ok(Estimate::Decided(out, cached));
        }
        match self.probe(start, spec)? {
            ProbeOutcome::Passed { horizon, .. } => Ok(Estimate::AtLeast(horizon)),
            ProbeOutcome::Refuted { step, reason } => {
                let out = Arc::new(refuted(spec, step, reason));
                self.cache.insert(key, out.clone());
                Ok(Estimate::Decided(out, false))
            }
        }
    }
}
