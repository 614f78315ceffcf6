//! `best`: uniform-cost (best-first) search over the space of [`super::search_complete`]: a
//! partial strategy is a D' node, its start set and its legs; its cost is `(Σ risk, F)`
//! compared lexicographically (risk: the additive `−ln` of the probability bound, see
//! [`super::leg::LegRecord::risk`]; F = Σ H_k breaks ties, and orders strategies whose bounds
//! are all vacuous). Costs only grow along a strategy, so the first accepting strategy popped
//! has the highest bound in the space, and in particular a bound no worse than what `paper` or
//! `complete` return with the same runner (their strategies lie in this space).

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use super::leg::{LegKind, LegRunner, LegSpec, LegVerdict};
use super::outcome::ChosenLeg;
use super::search::Ctx;
use super::ComposeError;

struct Entry<S> {
    risk: f64,
    horizon: usize,
    order: usize,
    node: usize,
    start: S,
    legs: Vec<ChosenLeg>,
}

impl<S> Entry<S> {
    fn key(&self) -> (f64, usize, usize) {
        (self.risk, self.horizon, self.order)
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
        b.0.total_cmp(&a.0).then(b.1.cmp(&a.1)).then(b.2.cmp(&a.2))
    }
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
    });
    while let Some(e) = heap.pop() {
        let q = ctx.graph.state(e.node);
        if ctx.graph.is_accepting(q) {
            return Ok(Some(e.legs));
        }
        let mut firsts: Vec<(Vec<ChosenLeg>, R::Start)> = vec![(vec![], e.start.clone())];
        let lengths = ctx.prefix_lengths();
        'skills: for skill in ctx.graph.loop_skills(q) {
            for &steps in &lengths {
                let spec = LegSpec {
                    kind: LegKind::Prefix { state: q, steps },
                    skill,
                };
                let Some(out) = ctx.run(e.node, &e.start, spec)? else {
                    break 'skills;
                };
                if !matches!(out.record.verdict, LegVerdict::Verified { .. }) {
                    break;
                }
                let end = out.end.clone().expect("a verified prefix has an end set");
                firsts.push((vec![ctx.chosen(spec, &out)], end));
            }
        }
        for (head, from) in firsts {
            for (child, edge) in ctx.graph.children(e.node) {
                for skill in ctx.candidates(edge) {
                    let spec = LegSpec {
                        kind: LegKind::Edge { edge },
                        skill,
                    };
                    let Some(out) = ctx.run(e.node, &from, spec)? else {
                        return Ok(None);
                    };
                    if out.record.verdict.horizon().is_none() {
                        continue;
                    }
                    let mut legs = e.legs.clone();
                    legs.extend(head.iter().cloned());
                    legs.push(ctx.chosen(spec, &out));
                    order += 1;
                    heap.push(Entry {
                        risk: super::outcome::total_risk(&legs),
                        horizon: super::outcome::total_horizon(&legs),
                        order,
                        node: child,
                        start: out.end.clone().expect("a verified leg has an end set"),
                        legs,
                    });
                }
            }
        }
        if ctx.exhausted() {
            return Ok(None);
        }
    }
    Ok(None)
}
