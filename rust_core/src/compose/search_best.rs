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
//! Legs are expanded lazily. A successor (an edge leg, or the next length of a self-loop
//! prefix) is first [estimated](LegRunner::estimate): a runner that decides it at once (the
//! sampled runners) gives its outcome, and a verified leg is pushed with its cost; a runner for
//! which deciding is costly (`proven` mode) may give only a lower bound `h` on its horizon, and
//! the leg is pushed *undecided*, costing the legs before it plus `h` in F (their risk; no
//! heuristic for what follows; one leg more). Only when an undecided entry is popped is the leg
//! run; verified, it is pushed again with its decided cost (never lower: `H ≥ h`, risks ≥ 0),
//! and failed, it is a failed attempt and dropped. Every key an entry is pushed with is a lower
//! bound on the key of every strategy through it, so the first decided accepting entry popped
//! is still the optimum of the space, and a leg whose bound exceeds that optimum is never run.
//! With a runner that always decides, the search runs exactly the legs, in exactly the order,
//! of an eager best-first search.

use std::cmp::Ordering;
use std::collections::BinaryHeap;
use std::rc::Rc;

use super::leg::{Estimate, LegKind, LegOutcome, LegRunner, LegSpec, Staged};
use super::outcome::{total_horizon, total_risk, ChosenLeg};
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

/// A leg pushed undecided: where it starts and what it is.
struct Pending<S> {
    from: usize,
    start: S,
    spec: LegSpec,
}

/// Where a leg leads: the D' node after it and, for a prefix, its skill and length index.
#[derive(Clone, Copy)]
struct Target {
    node: usize,
    prefix: Option<(usize, usize)>,
}

struct Entry<S> {
    risk: f64,
    horizon: usize,
    order: usize,
    node: usize,
    /// The end set of `legs` (for an undecided entry, the pending leg's start).
    start: S,
    /// The decided legs (an undecided entry's leg comes after them).
    legs: Vec<ChosenLeg>,
    prefix: Option<Rc<Prefix<S>>>,
    pending: Option<Pending<S>>,
    /// For an undecided prefix: its skill and length index.
    pending_prefix: Option<(usize, usize)>,
    /// An undecided leg the runner's first try left undecided: run with the full budget, only
    /// after every other entry.
    retry: bool,
}

/// `risk` to 12 significant digits (sums of equal per-set risks in another order tie; `−0`, the
/// empty sum, is `0`).
fn rounded(risk: f64) -> f64 {
    if risk == 0.0 {
        0.0
    } else if risk.is_finite() {
        let scale = 10f64.powi(11 - risk.abs().log10().floor() as i32);
        (risk * scale).round() / scale
    } else {
        risk
    }
}

impl<S> Entry<S> {
    fn key(&self) -> (bool, f64, usize, usize, usize) {
        (
            self.retry,
            rounded(self.risk),
            self.horizon,
            self.legs.len() + usize::from(self.pending.is_some()),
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
        b.0.cmp(&a.0)
            .then(b.1.total_cmp(&a.1))
            .then(b.2.cmp(&a.2))
            .then(b.3.cmp(&a.3))
            .then(b.4.cmp(&a.4))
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
    let risk = total_risk(legs) + ctx.runner.per_set_risk() * h as f64;
    Some((risk, total_horizon(legs) + h))
}

/// The heap and the push counter (ties go to the earlier push).
struct Frontier<S> {
    heap: BinaryHeap<Entry<S>>,
    order: usize,
}

impl<S: Clone> Frontier<S> {
    /// Pushes the decided leg `out` (`spec` after `before`) when it verified.
    fn push_decided<R: LegRunner<Start = S>>(
        &mut self,
        ctx: &Ctx<'_, R>,
        to: Target,
        before: (&[ChosenLeg], &S),
        spec: LegSpec,
        out: &LegOutcome<S>,
    ) {
        if out.record.verdict.horizon().is_none() {
            return;
        }
        let mut legs = before.0.to_vec();
        legs.push(ctx.chosen(spec, out));
        let end = out.end.clone().expect("a verified leg has an end set");
        let Some((risk, horizon)) = cost(ctx, ctx.graph.state(to.node), &end, &legs) else {
            return;
        };
        self.order += 1;
        self.heap.push(Entry {
            risk,
            horizon,
            order: self.order,
            node: to.node,
            start: end,
            legs,
            prefix: to.prefix.map(|(skill, length)| {
                Rc::new(Prefix {
                    skill,
                    length,
                    legs: before.0.to_vec(),
                    start: before.1.clone(),
                })
            }),
            pending: None,
            pending_prefix: None,
            retry: false,
        });
    }

    /// Estimates `spec` from `before.1` at node `from` and pushes it, decided or not (see the
    /// module docs). `Ok(false)`: the run budget is spent.
    fn offer<R: LegRunner<Start = S>>(
        &mut self,
        ctx: &mut Ctx<'_, R>,
        from: usize,
        to: Target,
        before: (&[ChosenLeg], &S),
        spec: LegSpec,
    ) -> Result<bool, ComposeError> {
        match ctx.estimate(from, before.1, spec)? {
            None => Ok(false),
            Some(Estimate::Decided(out, _)) => {
                self.push_decided(ctx, to, before, spec, &out);
                Ok(true)
            }
            Some(Estimate::AtLeast(h)) => {
                self.order += 1;
                self.heap.push(Entry {
                    risk: total_risk(before.0),
                    horizon: total_horizon(before.0) + h,
                    order: self.order,
                    node: to.node,
                    start: before.1.clone(),
                    legs: before.0.to_vec(),
                    prefix: None,
                    pending: Some(Pending {
                        from,
                        start: before.1.clone(),
                        spec,
                    }),
                    pending_prefix: to.prefix,
                    retry: false,
                });
                Ok(true)
            }
        }
    }

    /// Offers the prefix `(skill, lengths[length])` at `node` after `before` (nothing past the
    /// last length). `Ok(false)`: the run budget is spent.
    #[allow(clippy::too_many_arguments)]
    fn offer_prefix<R: LegRunner<Start = S>>(
        &mut self,
        ctx: &mut Ctx<'_, R>,
        node: usize,
        skill: usize,
        length: usize,
        lengths: &[usize],
        before: (&[ChosenLeg], &S),
    ) -> Result<bool, ComposeError> {
        let Some(&steps) = lengths.get(length) else {
            return Ok(true);
        };
        let spec = LegSpec {
            kind: LegKind::Prefix {
                state: ctx.graph.state(node),
                steps,
            },
            skill,
        };
        let to = Target {
            node,
            prefix: Some((skill, length)),
        };
        self.offer(ctx, node, to, before, spec)
    }
}

/// The search from `root` with start `start`.
pub fn run<R: LegRunner>(
    ctx: &mut Ctx<'_, R>,
    root: usize,
    start: &R::Start,
) -> Result<Option<Vec<ChosenLeg>>, ComposeError> {
    let mut f = Frontier {
        heap: BinaryHeap::new(),
        order: 0,
    };
    f.heap.push(Entry {
        risk: 0.0,
        horizon: 0,
        order: 0,
        node: root,
        start: start.clone(),
        legs: vec![],
        prefix: None,
        pending: None,
        pending_prefix: None,
        retry: false,
    });
    let lengths = ctx.prefix_lengths();
    while let Some(e) = f.heap.pop() {
        if let Some(p) = &e.pending {
            // An undecided leg is cheapest: decide it (a first try; when that leaves it
            // undecided, the full run after every other entry), and push it back with its cost.
            let to = Target {
                node: e.node,
                prefix: e.pending_prefix,
            };
            let out = if e.retry {
                ctx.run(p.from, &p.start, p.spec)?
            } else {
                match ctx.run_staged(p.from, &p.start, p.spec)? {
                    None => None,
                    Some(Staged::Decided(out, _)) => Some(out),
                    Some(Staged::Deferred(..)) => {
                        f.order += 1;
                        let order = f.order;
                        f.heap.push(Entry {
                            order,
                            retry: true,
                            ..e
                        });
                        continue;
                    }
                }
            };
            let Some(out) = out else {
                return Ok(None);
            };
            f.push_decided(ctx, to, (&e.legs, &p.start), p.spec, &out);
            continue;
        }
        let q = ctx.graph.state(e.node);
        if ctx.graph.is_accepting(q) {
            return Ok(Some(e.legs));
        }
        // Prefixes: the first length of every loop skill from a node reached by an edge; the
        // next length of the same skill from a node reached by a prefix (a prefix that fails
        // rules out every longer one of the same skill).
        let more = match &e.prefix {
            None => {
                let mut ok = true;
                for skill in ctx.graph.loop_skills(q) {
                    let before = (e.legs.as_slice(), &e.start);
                    ok = f.offer_prefix(ctx, e.node, skill, 0, &lengths, before)?;
                    if !ok {
                        break;
                    }
                }
                ok
            }
            Some(p) => {
                let before = (p.legs.as_slice(), &p.start);
                f.offer_prefix(ctx, e.node, p.skill, p.length + 1, &lengths, before)?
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
                let to = Target {
                    node: child,
                    prefix: None,
                };
                if !f.offer(ctx, e.node, to, (&e.legs, &e.start), spec)? {
                    return Ok(None);
                }
            }
        }
        if ctx.exhausted() {
            return Ok(None);
        }
    }
    Ok(None)
}
