//! The [`LegRunner`] over the ε-RandUP engine: a leg becomes one [`reach::run`] with the leg's
//! guards translated to region-index DNFs, a seed derived from the leg's cache key, and the
//! result summarised into a [`LegRecord`] (verdict, risk, per-step projections, probability
//! report, timings). Results are memoised in the session's [`LegCache`]. The skills' laws are taken
//! in the runner's [`NetworkPrecision`].

use std::sync::Arc;

use super::bound::{Motion, SetBound};
use super::cache::{key_u64, CacheKey, KeyBuilder, LegCache};
use super::graph::TaskGraph;
use super::labels::verification_layout;
use super::leg::{
    GuardRef, GuardTest, LegKind, LegOutcome, LegRecord, LegRunner, LegSpec, LegVerdict, RunAnswer,
    SetStatus, StepSummary,
};
use super::semantics::{checked_guards, edge_guards};
use super::verifier::ComposeSkill;
use super::ComposeError;
use crate::dfa::Guard;
use crate::dynamics::RobotParams;
use crate::geometry::Layout;
use crate::policy::NetworkPrecision;
use crate::reach::{
    self, check_set, guard_on_set, project, Dnf, FailedCheck, LipschitzOptions, LipschitzSource,
    Mode, ProbabilityReport, Progress, ReachParams, ReachSet, Start, System, Transition, Verdict,
};
use crate::scenario::Scenario;

/// A start set shared between legs and the cache.
pub type SharedStart = Arc<Start>;

/// A DFA guard as a DNF over the layout's region indices.
pub fn to_dnf(guard: &Guard, layout: &Layout) -> Result<Dnf, ComposeError> {
    let n = layout.regions().len();
    let index = |name: &String| {
        layout
            .region_index(name)
            .map_err(|_| ComposeError::UnknownProposition {
                task: guard.to_string(),
                name: name.clone(),
                regions: layout.region_names().join(", "),
            })
    };
    let mut terms = vec![];
    for (pos, neg) in guard.named_cubes() {
        let p = pos.iter().map(index).collect::<Result<Vec<_>, _>>()?;
        let q = neg.iter().map(index).collect::<Result<Vec<_>, _>>()?;
        terms.push((p, q));
    }
    Dnf::new(terms, n).map_err(|e| ComposeError::Param {
        field: "guard",
        value: format!("{guard} ({e})"),
        requirement: "over the scenario's regions",
    })
}

/// The checked guards of every leg of a task graph, as DNFs over a layout's regions: per edge
/// the stay guard (`None` without self-loop) and the reach guard of `semantics::checked_guards`
/// with their texts (for cache keys), and per DFA state its self-loop guard (for prefixes).
pub struct LegGuards {
    /// Per edge: the guard of the sets before `H`.
    pub stay: Vec<Option<Dnf>>,
    /// Per edge: the guard of the set at `H`.
    pub reach: Vec<Dnf>,
    /// Per state: `X_{q→q}`.
    pub loops: Vec<Option<Dnf>>,
    /// Per edge: the stay and reach guards as text.
    pub texts: Vec<(String, String)>,
}

/// The [`LegGuards`] of `graph` over `layout`.
pub fn leg_guards(graph: &TaskGraph, layout: &Layout) -> Result<LegGuards, ComposeError> {
    let mut stay = vec![];
    let mut reach = vec![];
    let mut texts = vec![];
    let loops: Vec<Option<Dnf>> = (0..graph.dfa.num_states())
        .map(|q| graph.stay_guard(q).map(|g| to_dnf(g, layout)).transpose())
        .collect::<Result<_, _>>()?;
    // The guards each edge's sets are checked against (`semantics::checked_guards`): under
    // the settling rule, (X_{q→q} ∨ X_{q→q'}) ∧ X_{q'→q'} before H and X_{q→q'} ∧ X_{q'→q'}
    // at H; under the strict rule the DFA's guards themselves.
    for i in 0..graph.edges.len() {
        let g = edge_guards(graph, i);
        let s = g.stay.map(|g| to_dnf(g, layout)).transpose()?;
        let r = to_dnf(g.reach, layout)?;
        match g.after.map(|a| to_dnf(a, layout)).transpose()? {
            Some(after) => {
                stay.push(s.map(|s| s.or(&r).and(&after)));
                reach.push(r.and(&after));
            }
            None => {
                stay.push(s);
                reach.push(r);
            }
        }
        let (_, stay_text, reach_text) = checked_guards(graph, i);
        texts.push((stay_text.unwrap_or_else(|| "none".into()), reach_text));
    }
    Ok(LegGuards {
        stay,
        reach,
        loops,
        texts,
    })
}

/// A digest of a start set's content.
pub fn fingerprint(start: &Start) -> CacheKey {
    match start {
        Start::Set(ReachSet::Box(b)) => KeyBuilder::default()
            .floats("box", b.lower().into_iter().chain(b.upper()))
            .finish(),
        Start::Set(ReachSet::Padded(p)) => KeyBuilder::default()
            .floats("hull", p.hull().vertices().iter().flatten().copied())
            .floats(
                "pad",
                [
                    p.epsilon(),
                    p.radius(),
                    p.scaling().position,
                    p.scaling().heading,
                ],
            )
            .finish(),
        Start::Particles(x) => KeyBuilder::default()
            .floats("particles", x.iter().flatten().copied())
            .finish(),
    }
}

/// The runner of one search.
pub struct ReachRunner<'a> {
    /// The scenario.
    pub scenario: &'a Scenario,
    /// The skills, by index.
    pub skills: &'a [ComposeSkill],
    /// The task graph.
    pub graph: &'a TaskGraph,
    /// Reachability parameters (`seed` is the session seed; `horizon` is H̄).
    pub params: ReachParams,
    /// X0.
    pub initial: SharedStart,
    /// The session cache.
    pub cache: &'a mut LegCache<SharedStart>,
    /// Whether to keep hull vertices in the step summaries.
    pub record_hulls: bool,
    /// Called before every step of every computed leg with a description of the leg; returning
    /// `false` cancels.
    pub progress: &'a mut dyn FnMut(&str, Progress) -> bool,
    /// The arithmetic of the skills' networks (`F64` unless set after [`ReachRunner::new`]; the
    /// caller checks that it fits the mode, see `VerifyOptions::validate`).
    pub precision: NetworkPrecision,
    /// Step mode's Lipschitz constant (global unless set after [`ReachRunner::new`]; other
    /// modes ignore it).
    pub lipschitz: LipschitzOptions,
    layout: Layout,
    robot: RobotParams,
    stay: Vec<Option<Dnf>>,
    reach: Vec<Dnf>,
    loops: Vec<Option<Dnf>>,
    texts: Vec<(String, String)>,
    bound: SetBound,
}

impl<'a> ReachRunner<'a> {
    /// Prepares the guards of `graph` over the scenario's regions.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        scenario: &'a Scenario,
        skills: &'a [ComposeSkill],
        graph: &'a TaskGraph,
        params: ReachParams,
        initial: SharedStart,
        cache: &'a mut LegCache<SharedStart>,
        record_hulls: bool,
        progress: &'a mut dyn FnMut(&str, Progress) -> bool,
    ) -> Result<Self, ComposeError> {
        let (vlayout, robot) = verification_layout(scenario)?;
        let layout = &vlayout;
        let LegGuards {
            stay,
            reach,
            loops,
            texts,
        } = leg_guards(graph, layout)?;
        // The regions every term of an edge's checked guard names positively.
        let need = reach
            .iter()
            .map(|d: &Dnf| {
                let mut common: Option<Vec<usize>> = None;
                for (pos, _) in d.terms() {
                    common = Some(match common {
                        None => pos.clone(),
                        Some(c) => c.into_iter().filter(|i| pos.contains(i)).collect(),
                    });
                }
                common.unwrap_or_default()
            })
            .collect();
        let polygons = layout
            .regions()
            .iter()
            .map(|r| r.polygon().vertices().to_vec())
            .collect();
        let jump = if params.mode == Mode::Step {
            [
                params.epsilon / params.scaling.position,
                params.epsilon / params.scaling.heading,
            ]
        } else {
            [0.0; 2]
        };
        let motion = Motion {
            step: robot.tau * robot.u1_max,
            turn: robot.tau * robot.u2_max,
            noise: robot.noise_bound,
            jump,
        };
        let bound = SetBound::new(
            graph.edges.iter().map(|e| (e.source, e.target)).collect(),
            need,
            polygons,
            (0..graph.dfa.num_states())
                .map(|q| graph.is_accepting(q))
                .collect(),
            motion,
        );
        Ok(Self {
            scenario,
            skills,
            graph,
            params,
            initial,
            cache,
            record_hulls,
            progress,
            precision: NetworkPrecision::F64,
            lipschitz: LipschitzOptions::default(),
            layout: vlayout.clone(),
            robot,
            stay,
            reach,
            loops,
            texts,
            bound,
        })
    }

    /// The cache key of a leg and the seed of its random streams. A prefix's seed leaves out its
    /// length, so a longer prefix of the same skill from the same start extends a shorter one.
    /// The precision is part of the key only when it is `f32`, so `f64` keys and seeds are those
    /// of certificates written before the precision existed. Step mode's local Lipschitz
    /// constant is part of the key but not of the seed: the same leg with the local and the
    /// global constant samples the same sets (only the δ_t differ).
    fn key(&self, start: &Start, spec: &LegSpec) -> Result<(CacheKey, u64), ComposeError> {
        let (k, seed) = self.seed_key(start, spec)?;
        let local =
            self.lipschitz.source == LipschitzSource::Local && self.params.mode == Mode::Step;
        if !local {
            return Ok((k, seed));
        }
        let g = self.lipschitz.grid;
        let k = KeyBuilder::default()
            .part("key", &k)
            .part("lipschitz", self.lipschitz.source.as_str().as_bytes())
            .part(
                "lipschitz.grid",
                &g.cells
                    .iter()
                    .chain([&g.refine])
                    .flat_map(|&c| (c as u64).to_le_bytes())
                    .collect::<Vec<u8>>(),
            )
            .finish();
        Ok((k, seed))
    }

    /// [`Self::key`] without step mode's Lipschitz options.
    fn seed_key(&self, start: &Start, spec: &LegSpec) -> Result<(CacheKey, u64), ComposeError> {
        let skill = self.skill(spec.skill)?;
        let p = &self.params;
        let base = KeyBuilder::default()
            .part("start", &fingerprint(start))
            .part("skill", skill.hash.as_bytes())
            .part("mode", p.mode.as_str().as_bytes())
            .part("samples", &(p.num_samples as u64).to_le_bytes())
            .floats(
                "reals",
                [
                    p.epsilon,
                    p.scaling.position,
                    p.scaling.heading,
                    p.confidence,
                ],
            )
            .part("seed", &p.seed.to_le_bytes())
            .part("robot", format!("{:?}", self.scenario.robot()).as_bytes())
            .part("layout", self.scenario.hash().as_bytes());
        let base = match self.precision {
            NetworkPrecision::F64 => base,
            p => base.part("precision", p.as_str().as_bytes()),
        };
        Ok(match spec.kind {
            LegKind::Edge { edge } => {
                let (stay, reach) = self.texts.get(edge).ok_or(ComposeError::OutOfRange {
                    what: "edge",
                    index: edge,
                    count: self.texts.len(),
                })?;
                let k = base
                    .part("edge.stay", stay.as_bytes())
                    .part("edge.reach", reach.as_bytes())
                    .part("horizon", &(p.horizon as u64).to_le_bytes())
                    .finish();
                (k, key_u64(&k))
            }
            LegKind::Prefix { state, steps } => {
                let stay = self
                    .graph
                    .stay_guard(state)
                    .map_or("none".into(), |g| g.to_string());
                let seed_key = base.part("prefix.stay", stay.as_bytes());
                let seed = key_u64(&seed_key.finish());
                let k = KeyBuilder::default()
                    .part("prefix", &seed.to_le_bytes())
                    .part("steps", &(steps as u64).to_le_bytes())
                    .finish();
                (k, seed)
            }
            LegKind::Jump { .. } => {
                return Err(ComposeError::param("leg", "an edge or a prefix", "a jump"))
            }
        })
    }

    fn skill(&self, i: usize) -> Result<&ComposeSkill, ComposeError> {
        self.skills.get(i).ok_or(ComposeError::OutOfRange {
            what: "skill",
            index: i,
            count: self.skills.len(),
        })
    }

    /// Decides `spec` from `start` with the given `seed`, bypassing the cache (the certifying
    /// re-run of [`super::certify`]). A jump is refused.
    pub fn run_fresh(
        &mut self,
        start: &Start,
        spec: &LegSpec,
        seed: u64,
    ) -> Result<LegOutcome<SharedStart>, ComposeError> {
        if matches!(spec.kind, LegKind::Jump { .. }) {
            return Err(ComposeError::param("leg", "an edge or a prefix", "a jump"));
        }
        if let LegKind::Edge { edge } = spec.kind {
            if edge >= self.graph.edges.len() {
                return Err(ComposeError::OutOfRange {
                    what: "edge",
                    index: edge,
                    count: self.graph.edges.len(),
                });
            }
        }
        self.compute(start, spec, seed)
    }

    fn compute(
        &mut self,
        start: &Start,
        spec: &LegSpec,
        seed: u64,
    ) -> Result<LegOutcome<SharedStart>, ComposeError> {
        let skill = self.skill(spec.skill)?.clone();
        let never = Dnf::default();
        let (stay, reach, horizon, what) = match spec.kind {
            LegKind::Edge { edge } => {
                let e = &self.graph.edges[edge];
                (
                    self.stay[edge].as_ref(),
                    &self.reach[edge],
                    self.params.horizon,
                    format!("q{} -> q{} with {}", e.source, e.target, skill.name),
                )
            }
            LegKind::Prefix { state, steps } => (
                self.loops.get(state).and_then(|g| g.as_ref()),
                &never,
                steps,
                format!(
                    "self-loop of q{state} with {} for {steps} steps",
                    skill.name
                ),
            ),
            LegKind::Jump { .. } => unreachable!("rejected by key()"),
        };
        let params = ReachParams {
            seed,
            horizon,
            check_initial: false,
            ..self.params
        };
        let system = System {
            robot: &self.robot,
            law: skill.law_in(self.precision).as_ref(),
            layout: &self.layout,
        };
        let transition = Transition {
            stay: stay.map(|g| g as &dyn reach::Guard),
            reach,
        };
        let progress = &mut *self.progress;
        let mut cb = |p: Progress| progress(&what, p);
        let res = reach::run_with(system, start, transition, &params, &self.lipschitz, &mut cb)
            .map_err(|source| ComposeError::Reach {
                leg: what.clone(),
                source,
            })?;
        let names = self.layout.region_names();
        let verdict = match (&res.verdict, spec.kind) {
            (Verdict::Verified { horizon }, _) => LegVerdict::Verified { horizon: *horizon },
            (Verdict::NotReached { horizon_bound }, LegKind::Prefix { .. }) => {
                LegVerdict::Verified {
                    horizon: *horizon_bound,
                }
            }
            (Verdict::NotReached { horizon_bound }, _) => LegVerdict::NotReached {
                horizon_bound: *horizon_bound,
            },
            (
                Verdict::Failed {
                    step,
                    check,
                    regions,
                    leaves_workspace,
                    reason,
                },
                _,
            ) => LegVerdict::Failed {
                step: *step,
                condition: match check {
                    FailedCheck::Initial => "initial",
                    FailedCheck::Stay => "stay",
                    FailedCheck::NoSelfLoop => "no_self_loop",
                }
                .into(),
                regions: regions
                    .iter()
                    .map(|&i| names.get(i).cloned().unwrap_or_else(|| format!("#{i}")))
                    .collect(),
                leaves_workspace: *leaves_workspace,
                reason: reason.clone(),
            },
        };
        let risk = match &res.probability {
            ProbabilityReport::PaperConvention(pc) => -(pc.sets as f64) * pc.per_set.ln(),
            ProbabilityReport::Theorem { combined, .. } => {
                combined.sum_delta.unwrap_or(f64::INFINITY)
            }
            ProbabilityReport::NoLipschitzBound => f64::INFINITY,
        };
        let steps = res
            .steps
            .iter()
            .map(|r| {
                let status = match (&r.reach, &r.stay) {
                    (Some(g), _) if g.holds() => SetStatus::Inside,
                    (_, Some(s)) if s.holds() => SetStatus::Outside,
                    _ => SetStatus::Violates,
                };
                StepSummary {
                    step: r.step,
                    status,
                    polygon: r.projection.polygon.clone(),
                    padding: r.projection.padding,
                    clearance: names
                        .iter()
                        .cloned()
                        .zip(r.checks.clearances.iter().copied())
                        .collect(),
                    hull_vertices: if self.record_hulls {
                        r.set.outline_points()
                    } else {
                        vec![]
                    },
                    pieces: None,
                }
            })
            .collect::<Vec<_>>();
        let end = verdict
            .horizon()
            .map(|_| match (&res.particles, params.mode) {
                (Some(p), Mode::Trajectory) => Arc::new(Start::Particles(p.clone())),
                _ => Arc::new(Start::Set(
                    res.final_set
                        .clone()
                        .expect("a verified run has a final set"),
                )),
            });
        let record = LegRecord {
            spec: *spec,
            seed,
            sets: steps.len(),
            verdict,
            risk,
            probability: serde_json::to_value(&res.probability).unwrap_or_default(),
            steps,
            timings: serde_json::to_value(res.timings).unwrap_or_default(),
        };
        Ok(LegOutcome { record, end })
    }
}

impl LegRunner for ReachRunner<'_> {
    type Start = SharedStart;

    fn initial(&self) -> SharedStart {
        self.initial.clone()
    }

    fn start_in(
        &mut self,
        start: &SharedStart,
        guard: GuardRef,
    ) -> Result<GuardTest, ComposeError> {
        let set = match start.as_ref() {
            Start::Set(s) => s,
            Start::Particles(_) => {
                return Err(ComposeError::param("start", "a set", "particles"));
            }
        };
        let dnf = match guard {
            GuardRef::Stay { state } => self.loops.get(state).and_then(|g| g.as_ref()),
            GuardRef::Edge { edge } => self.reach.get(edge),
        };
        let Some(dnf) = dnf else {
            return Ok(GuardTest {
                holds: false,
                reason: "no such guard".into(),
            });
        };
        let layout = &self.layout;
        let checks = check_set(layout, self.robot.radius, &project(set));
        let outcome = guard_on_set(dnf, &checks);
        Ok(if outcome.holds() {
            GuardTest {
                holds: true,
                reason: String::new(),
            }
        } else {
            let reason =
                match Verdict::failed(0, FailedCheck::Initial, &outcome, &layout.region_names()) {
                    Verdict::Failed { reason, .. } => reason,
                    other => format!("{other:?}"),
                };
            GuardTest {
                holds: false,
                reason,
            }
        })
    }

    fn run(&mut self, start: &SharedStart, spec: &LegSpec) -> RunAnswer<SharedStart> {
        let (key, seed) = self.key(start, spec)?;
        if let Some(hit) = self.cache.get(&key) {
            return Ok((hit, true));
        }
        let out = Arc::new(self.compute(start, spec, seed)?);
        self.cache.insert(key, out.clone());
        Ok((out, false))
    }

    fn horizon_bound(&self) -> usize {
        self.params.horizon
    }

    fn remaining_sets(&self, q: usize, start: &SharedStart) -> usize {
        let (polygon, padding, heading) = match start.as_ref() {
            Start::Set(s) => {
                let p = project(s);
                (p.polygon, p.padding, s.heading_range())
            }
            Start::Particles(x) => (
                crate::geometry::relation::convex_hull(
                    &x.iter().map(|s| [s[0], s[1]]).collect::<Vec<_>>(),
                ),
                0.0,
                x.iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), s| {
                        (lo.min(s[2]), hi.max(s[2]))
                    }),
            ),
        };
        self.bound.remaining(q, &polygon, padding, heading)
    }

    fn per_set_risk(&self) -> f64 {
        match self.params.mode {
            Mode::Segment | Mode::Trajectory => -self.params.confidence.ln(),
            Mode::Step | Mode::Proven => 0.0,
        }
    }
}
