//! `complete`: removes both sources of incompleteness of Remark 1 within bounds. Depth-first over
//! D' in edge order; for every successor every skill of Ξ_{q→q'} that verifies is explored
//! (b.ii); when no direct leg leads to acceptance, the robot may first follow q's self-loop with
//! any skill for `k` steps (`k` in [`super::SearchParams::prefix_lengths`], `k ≤ H̄`), every set
//! inside X_{q→q}, and attempt each edge from the set reached (b.i). At most one prefix per
//! DFA state visit, so the space is finite; [`super::SearchParams::max_runs`] bounds the work.
//! A prefix that fails at step `t` rules out every longer prefix of the same skill (the runner
//! uses one random stream per prefix skill and start, so longer prefixes extend shorter ones).

use super::leg::{LegKind, LegOutcome, LegRunner, LegSpec, LegVerdict, Staged};
use super::outcome::ChosenLeg;
use super::search::Ctx;
use super::ComposeError;

/// The search from `root` with start `start`.
pub fn run<R: LegRunner>(
    ctx: &mut Ctx<'_, R>,
    root: usize,
    start: &R::Start,
) -> Result<Option<Vec<ChosenLeg>>, ComposeError> {
    dfs(ctx, root, start)
}

/// Tries every direct leg from `node` (with `head` legs before it) and recurses. Each skill of
/// an edge is first decided by the runner's cheaper try ([`Ctx::run_staged`]; `proven` mode: a
/// smaller piece budget) and explored at once when that decides it; the ones it leaves
/// undecided get the full run after the edge's other skills, in order.
fn direct<R: LegRunner>(
    ctx: &mut Ctx<'_, R>,
    node: usize,
    start: &R::Start,
    head: &[ChosenLeg],
) -> Result<Option<Vec<ChosenLeg>>, ComposeError> {
    for (child, edge) in ctx.graph.children(node) {
        let mut deferred = Vec::new();
        for skill in ctx.candidates(edge) {
            let spec = LegSpec {
                kind: LegKind::Edge { edge },
                skill,
            };
            match ctx.run_staged(node, start, spec)? {
                None => return Ok(None),
                Some(Staged::Deferred(..)) => deferred.push(spec),
                Some(Staged::Decided(out, _)) => {
                    if let Some(found) = explore(ctx, child, spec, &out, head)? {
                        return Ok(found);
                    }
                }
            }
        }
        for spec in deferred {
            let Some(out) = ctx.run(node, start, spec)? else {
                return Ok(None);
            };
            if let Some(found) = explore(ctx, child, spec, &out, head)? {
                return Ok(found);
            }
        }
    }
    Ok(None)
}

/// The search below a decided leg `spec` into `child`: `Some(answer)` when the search ends here
/// (a strategy, or `None` when the run budget is spent), `None` to go on with the next skill.
#[allow(clippy::type_complexity)]
fn explore<R: LegRunner>(
    ctx: &mut Ctx<'_, R>,
    child: usize,
    spec: LegSpec,
    out: &LegOutcome<R::Start>,
    head: &[ChosenLeg],
) -> Result<Option<Option<Vec<ChosenLeg>>>, ComposeError> {
    if out.record.verdict.horizon().is_none() {
        return Ok(None);
    }
    let leg = ctx.chosen(spec, out);
    let end = out.end.clone().expect("a verified leg has an end set");
    if let Some(rest) = dfs(ctx, child, &end)? {
        let mut all = head.to_vec();
        all.push(leg);
        all.extend(rest);
        return Ok(Some(Some(all)));
    }
    if ctx.exhausted() {
        return Ok(Some(None));
    }
    Ok(None)
}

fn dfs<R: LegRunner>(
    ctx: &mut Ctx<'_, R>,
    node: usize,
    start: &R::Start,
) -> Result<Option<Vec<ChosenLeg>>, ComposeError> {
    let q = ctx.graph.state(node);
    if ctx.graph.is_accepting(q) {
        return Ok(Some(vec![]));
    }
    if let Some(found) = direct(ctx, node, start, &[])? {
        return Ok(Some(found));
    }
    if ctx.exhausted() {
        return Ok(None);
    }
    let lengths = ctx.prefix_lengths();
    for skill in ctx.graph.loop_skills(q) {
        for &steps in &lengths {
            let spec = LegSpec {
                kind: LegKind::Prefix { state: q, steps },
                skill,
            };
            let Some(out) = ctx.run(node, start, spec)? else {
                return Ok(None);
            };
            if !matches!(out.record.verdict, LegVerdict::Verified { .. }) {
                break;
            }
            let leg = ctx.chosen(spec, &out);
            let end = out.end.clone().expect("a verified prefix has an end set");
            if let Some(found) = direct(ctx, node, &end, &[leg])? {
                return Ok(Some(found));
            }
            if ctx.exhausted() {
                return Ok(None);
            }
        }
    }
    Ok(None)
}
