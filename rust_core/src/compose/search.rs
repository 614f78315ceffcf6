//! The driver shared by the three searches: the `H = 0` handling of the initial set (see
//! [`super::semantics`]), the run budget and the attempt log, then dispatch to
//! [`super::search_paper`], [`super::search_complete`] or [`super::search_best`].

use std::sync::Arc;

use super::graph::TaskGraph;
use super::leg::{Estimate, GuardRef, LegKind, LegOutcome, LegRunner, LegSpec, Staged};
use super::outcome::{Attempt, ChosenLeg, FailedLeg, SearchResult};
use super::{ComposeError, SearchMode, SearchParams};

/// The state of a running search: graph, runner, budget and log.
pub struct Ctx<'a, R: LegRunner> {
    /// The task graph.
    pub graph: &'a TaskGraph,
    /// The runner.
    pub runner: &'a mut R,
    /// The parameters.
    pub params: &'a SearchParams,
    /// The log and counters being built.
    pub result: SearchResult,
}

impl<R: LegRunner> Ctx<'_, R> {
    /// Whether the run budget is spent (recorded in the result when it is).
    fn out_of_runs(&mut self) -> bool {
        let spent = self.result.runs >= self.params.max_runs;
        self.result.budget_exhausted |= spent;
        spent
    }

    /// Runs a leg from `node`, logging it; `None` once the budget is spent.
    pub fn run(
        &mut self,
        node: usize,
        start: &R::Start,
        spec: LegSpec,
    ) -> Result<Option<Arc<LegOutcome<R::Start>>>, ComposeError> {
        if self.out_of_runs() {
            return Ok(None);
        }
        self.result.runs += 1;
        let (out, cached) = self.runner.run(start, &spec)?;
        self.log(node, spec, &out, cached);
        Ok(Some(out))
    }

    /// Asks the runner for an [`Estimate`] of a leg from `node`; a decided leg is a run (logged
    /// and counted as by [`Ctx::run`]), a bound is neither. `None` once the budget is spent.
    pub fn estimate(
        &mut self,
        node: usize,
        start: &R::Start,
        spec: LegSpec,
    ) -> Result<Option<Estimate<R::Start>>, ComposeError> {
        if self.out_of_runs() {
            return Ok(None);
        }
        let e = self.runner.estimate(start, &spec)?;
        if let Estimate::Decided(out, cached) = &e {
            self.result.runs += 1;
            self.log(node, spec, out, *cached);
        } else {
            self.result.estimates += 1;
        }
        Ok(Some(e))
    }

    /// As [`Ctx::run`], with the runner's first, cheaper try ([`LegRunner::run_staged`]).
    pub fn run_staged(
        &mut self,
        node: usize,
        start: &R::Start,
        spec: LegSpec,
    ) -> Result<Option<Staged<R::Start>>, ComposeError> {
        if self.out_of_runs() {
            return Ok(None);
        }
        self.result.runs += 1;
        let s = self.runner.run_staged(start, &spec)?;
        let (Staged::Decided(out, cached) | Staged::Deferred(out, cached)) = &s;
        self.log(node, spec, out, *cached);
        Ok(Some(s))
    }

    /// The first of `specs` (legs from `node`, in order) that verifies, each first with the
    /// runner's cheaper try ([`Ctx::run_staged`]; `proven` mode: a smaller piece budget) and,
    /// only when none verifies there, the deferred ones with the full run, in order: a skill
    /// whose proof needs no more than the first try's budget is found without the full runs of
    /// the skills before it (each of which may exhaust the whole budget). Every try is logged;
    /// `Ok(None)` once the run budget is spent, `Ok(Some(None))` when none verifies.
    #[allow(clippy::type_complexity)]
    pub fn first_verified(
        &mut self,
        node: usize,
        start: &R::Start,
        specs: impl IntoIterator<Item = LegSpec>,
    ) -> Result<Option<Option<(LegSpec, Arc<LegOutcome<R::Start>>)>>, ComposeError> {
        let mut deferred = Vec::new();
        for spec in specs {
            match self.run_staged(node, start, spec)? {
                None => return Ok(None),
                Some(Staged::Deferred(..)) => deferred.push(spec),
                Some(Staged::Decided(out, _)) => {
                    if out.record.verdict.horizon().is_some() {
                        return Ok(Some(Some((spec, out))));
                    }
                }
            }
        }
        for spec in deferred {
            let Some(out) = self.run(node, start, spec)? else {
                return Ok(None);
            };
            if out.record.verdict.horizon().is_some() {
                return Ok(Some(Some((spec, out))));
            }
        }
        Ok(Some(None))
    }

    fn log(&mut self, node: usize, spec: LegSpec, out: &LegOutcome<R::Start>, cached: bool) {
        let (from_state, to_state) = self.states_of(spec.kind);
        self.result.attempts.push(Attempt {
            node,
            path: self.graph.tree.path(node),
            kind: spec.kind,
            skill: spec.skill,
            from_state,
            to_state,
            verdict: out.record.verdict.clone(),
            cached,
        });
        if out.record.verdict.horizon().is_none() {
            self.result.last_failure = Some(FailedLeg {
                attempt: self.result.attempts.len() - 1,
                steps: out.record.steps.clone(),
            });
        }
    }

    /// The candidate skills of `edge`, noting an edge without any.
    pub fn candidates(&mut self, edge: usize) -> Vec<usize> {
        let c = self.graph.candidates[edge].clone();
        if c.is_empty() && !self.result.no_candidates.contains(&edge) {
            self.result.no_candidates.push(edge);
        }
        c
    }

    /// Whether the budget is spent.
    pub fn exhausted(&self) -> bool {
        self.result.budget_exhausted
    }

    /// (state during the leg, state at its end).
    pub fn states_of(&self, kind: LegKind) -> (usize, usize) {
        match kind {
            LegKind::Edge { edge } | LegKind::Jump { edge } => {
                let e = &self.graph.edges[edge];
                (e.source, e.target)
            }
            LegKind::Prefix { state, .. } => (state, state),
        }
    }

    /// The [`ChosenLeg`] of a verified outcome.
    pub fn chosen(&self, spec: LegSpec, out: &LegOutcome<R::Start>) -> ChosenLeg {
        let (from_state, to_state) = self.states_of(spec.kind);
        ChosenLeg {
            kind: spec.kind,
            skill: Some(spec.skill),
            horizon: out.record.verdict.horizon().unwrap_or(0),
            from_state,
            to_state,
            record: Some(Arc::new(out.record.clone())),
        }
    }

    /// The prefix lengths to try at a state (each ≤ H̄, ascending, without duplicates).
    pub fn prefix_lengths(&self) -> Vec<usize> {
        let hb = self.runner.horizon_bound();
        let mut v: Vec<usize> = self
            .params
            .prefix_lengths
            .iter()
            .copied()
            .filter(|&k| k >= 1 && k <= hb)
            .collect();
        v.sort_unstable();
        v.dedup();
        v
    }
}

/// Runs the search `params.mode` over `graph` with `runner`.
pub fn search<R: LegRunner>(
    graph: &TaskGraph,
    runner: &mut R,
    params: &SearchParams,
) -> Result<SearchResult, ComposeError> {
    let q0 = graph.dfa.initial();
    let x0 = runner.initial();
    let mut ctx = Ctx {
        graph,
        runner,
        params,
        result: SearchResult::default(),
    };
    if graph.is_accepting(q0) {
        ctx.result.strategy = Some(vec![]);
        return Ok(ctx.result);
    }
    // Time semantics, leg 0: L(x_0) is read from q0. Either X0 ⊆ X_{q0→q0}, or X0 lies in one
    // edge guard and the automaton moves at t = 0 (a jump), or the task is not verifiable.
    let mut head: Vec<ChosenLeg> = vec![];
    let mut root = 0;
    let mut reasons = vec![];
    let stay_ok = if graph.has_self_loop(q0) {
        let t = ctx.runner.start_in(&x0, GuardRef::Stay { state: q0 })?;
        if !t.holds {
            reasons.push(format!("X0 is not inside X_(q{q0}->q{q0}): {}", t.reason));
        }
        t.holds
    } else {
        reasons.push(format!("q{q0} has no self-loop"));
        false
    };
    if !stay_ok {
        let mut jumped = false;
        for (child, edge) in graph.children(0) {
            let t = ctx.runner.start_in(&x0, GuardRef::Edge { edge })?;
            if t.holds {
                let e = &graph.edges[edge];
                head.push(ChosenLeg {
                    kind: LegKind::Jump { edge },
                    skill: None,
                    horizon: 0,
                    from_state: e.source,
                    to_state: e.target,
                    record: None,
                });
                root = child;
                jumped = true;
                break;
            }
            reasons.push(format!(
                "X0 is not inside the guard of q{}->q{}: {}",
                graph.edges[edge].source, graph.edges[edge].target, t.reason
            ));
        }
        if !jumped {
            ctx.result.initial_failure = Some(reasons.join("; "));
            return Ok(ctx.result);
        }
        if graph.is_accepting(graph.state(root)) {
            ctx.result.strategy = Some(head);
            return Ok(ctx.result);
        }
    }
    let found = match params.mode {
        SearchMode::Paper => super::search_paper::run(&mut ctx, root, &x0)?,
        SearchMode::Complete => super::search_complete::run(&mut ctx, root, &x0)?,
        SearchMode::Best => super::search_best::run(&mut ctx, root, &x0)?,
    };
    ctx.result.strategy = found.map(|tail| head.into_iter().chain(tail).collect());
    Ok(ctx.result)
}
