//! `best`: uniform-cost (best-first) search over the space of [`super::search_complete`]: a
//! partial strategy is a D' node, its start set and its legs; its cost is `(Σ risk, F, legs)`
//! compared lexicographically (risk: the additive `−ln` of the probability bound, see
//! [`super::leg::LegRecord::risk`], compared to 12 significant digits so that sums of equal
//! per-set risks tie; F = Σ H_k breaks ties, and orders strategies whose bounds are all vacuous;
//! then fewer legs). Costs only grow along a strategy, so the first accepting strategy popped
//! has the highest bound in the space, and in particular a bound no worse than what `paper` or
//! `complete` return with the same runner (their strategies lie in this space).
//!
//! The order is A*'s: each entry's cost adds the runner's lower bound on the sets still needed
//! ([`LegRunner::remaining_sets`], an admissible heuristic, see [`super::bound`]) times the
//! per-set risk, to the risk, and the bound itself to F; entries from which acceptance is
//! unreachable are dropped.
//!
//! Self-loop prefixes are expanded lazily: a verified prefix of length `k` is a heap entry of
//! its own, and only when it is popped are the edges from its end set tried and the next length
//! computed, so prefixes costlier than the optimum are never run.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use super::leg::{LegKind, LegRunner, LegSpec, LegVerdict};
use super::outcome::ChosenLeg;
use super::search::Ctx;
use super::ComposeError;

/// A prefix an entry ends with: its skill, the index of its length in the prefix lengths, and
/// the legs and start set before it.
struct Prefix<S> {
    skill: usize,
    length: usize,
    legs: Vec<ChosenLeg>,
    start: S,
}

struct Entry<S> {
    risk: f64,
    horizon: usize,
    order: usize,
    node: usize,
    start: S,
    legs: Vec<ChosenLeg>,
    prefix: Option<std::rc::Rc<Prefix<S>>>,
}

/// `risk` to 12 significant digits (sums of equal per-set risks in another order tie).
fn rounded(risk: f64) -> f64 {
    if risk.is_finite() && risk != 0.0 {
        let scale = 10f64.powi(11 - risk.abs().log10().floor() as i32);
        (risk * scale).round() / scale
    } else {
        risk
    }
}

impl<S> Entry<S> {
    fn key(&self) -> (f64, usize, usize, usize) {
        (
            rounded(self.risk),
            self.horizon,
            self.legs.len(),
            self.order,
        )
    }
}

impl<S> PartialEq for Entry<S> {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}
impl<S> Eq for Entry<S> {}
impl<S> PartialOrd for Entry<S> {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl<S> Ord for Entry<S> {
    /// Reversed, so the max-heap pops the cheapest.
    fn cmp(&self, other: &Self) -> Ordering {
        let (a, b) = (self.key(), other.key());
        b.0.total_cmp(&a.0)
            .then(b.1.cmp(&a.1))
            .then(b.2.cmp(&a.2))
            .then(b.3.cmp(&a.3))
    }
}

/// The A* cost of `legs` ending in DFA state `q` with end set `start`; `None` when acceptance is
/// unreachable from there.
fn cost<R: LegRunner>(
    ctx: &Ctx<'_, R>,
    q: usize,
    start: &R::Start,
    legs: &[ChosenLeg],
) -> Option<(f64, usize)> {
    let h = ctx.runner.remaining_sets(q, start);
    if h == usize::MAX {
        return None;
    }
    let risk = super::outcome::total_risk(legs) + ctx.runner.per_set_risk() * h as f64;
    Some((risk, super::outcome::total_horizon(legs) + h))
}

/// Runs the prefix `(skill, lengths[length])` at `node` from `before.1` and, when it verifies,
/// pushes it as an entry. `Ok(false)`: the run budget is spent.
#[allow(clippy::too_many_arguments)]
fn push_prefix<R: LegRunner>(
    ctx: &mut Ctx<'_, R>,
    heap: &mut BinaryHeap<Entry<R::Start>>,
    order: &mut usize,
    node: usize,
    skill: usize,
    length: usize,
    lengths: &[usize],
    before: (&[ChosenLeg], &R::Start),
) -> Result<bool, ComposeError> {
    let Some(&steps) = lengths.get(length) else {
        return Ok(true);
    };
    let q = ctx.graph.state(node);
    let spec = LegSpec {
        kind: LegKind::Prefix { state: q, steps },
        skill,
    };
    let Some(out) = ctx.run(node, before.1, spec)? else {
        return Ok(false);
    };
    // A prefix that fails rules out every longer one of the same skill.
    if matches!(out.record.verdict, LegVerdict::Verified { .. }) {
        let mut legs = before.0.to_vec();
        legs.push(ctx.chosen(spec, &out));
        let end = out.end.clone().expect("a verified prefix has an end set");
        let Some((risk, horizon)) = cost(ctx, q, &end, &legs) else {
            return Ok(true);
        };
        *order += 1;
        heap.push(Entry {
            risk,
            horizon,
            order: *order,
            node,
            start: end,
            legs,
            prefix: Some(std::rc::Rc::new(Prefix {
                skill,
                length,
                legs: before.0.to_vec(),
                start: before.1.clone(),
            })),
        });
    }
    Ok(true)
}

/// The search from `root` with start `start`.
pub fn run<R: LegRunner>(
    ctx: &mut Ctx<'_, R>,
    root: usize,
    start: &R::Start,
) -> Result<Option<Vec<ChosenLeg>>, ComposeError> {
    let mut heap = BinaryHeap::new();
    let mut order = 0;
    heap.push(Entry {
        risk: 0.0,
        horizon: 0,
        order,
        node: root,
        start: start.clone(),
        legs: vec![],
        prefix: None,
    });
    let lengths = ctx.prefix_lengths();
    while let Some(e) = heap.pop() {
        let q = ctx.graph.state(e.node);
        if ctx.graph.is_accepting(q) {
            return Ok(Some(e.legs));
        }
        // Prefixes: the first length of every loop skill from a node reached by an edge; the
        // next length of the same skill from a node reached by a prefix.
        let more = match &e.prefix {
            None => {
                let mut ok = true;
                for skill in ctx.graph.loop_skills(q) {
                    let before = (e.legs.as_slice(), &e.start);
                    ok = push_prefix(
                        ctx, &mut heap, &mut order, e.node, skill, 0, &lengths, before,
                    )?;
                    if !ok {
                        break;
                    }
                }
                ok
            }
            Some(p) => {
                let before = (p.legs.as_slice(), &p.start);
                push_prefix(
                    ctx,
                    &mut heap,
                    &mut order,
                    e.node,
                    p.skill,
                    p.length + 1,
                    &lengths,
                    before,
                )?
            }
        };
        if !more {
            return Ok(None);
        }
        for (child, edge) in ctx.graph.children(e.node) {
            for skill in ctx.candidates(edge) {
                let spec = LegSpec {
                    kind: LegKind::Edge { edge },
                    skill,
                };
                let Some(out) = ctx.run(e.node, &e.start, spec)? else {
                    return Ok(None);
                };
                if out.record.verdict.horizon().is_none() {
                    continue;
                }
                let mut legs = e.legs.clone();
                legs.push(ctx.chosen(spec, &out));
                let end = out.end.clone().expect("a verified leg has an end set");
                let Some((risk, horizon)) = cost(ctx, ctx.graph.state(child), &end, &legs) else {
                    continue;
                };
                order += 1;
                heap.push(Entry {
                    risk,
                    horizon,
                    order,
                    node: child,
                    start: end,
                    legs,
                    prefix: None,
                });
            }
        }
        if ctx.exhausted() {
            return Ok(None);
        }
    }
    Ok(None)
}
