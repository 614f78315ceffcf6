//! The time semantics of a strategy (the lead's decision; also in `docs/semantics.md` and in every
//! certificate).
//!
//! The word of a trajectory is `w = L(x_0) L(x_1) … L(x_F)`; the DFA starts in `q0` and reads
//! `L(x_0)` first. Leg `k` runs skill `μ(k)` for `H_k` steps from the set `S_k` (`S_0 = X0`), and
//! the sets `R̄_1 … R̄_{H_k}` are estimated from `S_k`.
//!
//! * Leg 0 requires `X0 ⊆ X_{q0→q0}` (the letter `L(x_0)` is read from `q0` and keeps it there).
//!   When that fails (or `q0` has no self-loop) but `X0` lies inside the guard of one edge
//!   `q0 → q'`, reading `L(x_0)` takes that edge: a *jump* with `H = 0`, and the next leg starts
//!   in `q'` from `X0`, which is then not checked again. Otherwise the task is not verified.
//! * An edge leg `q → q'` is checked by one of two rules ([`settles`] picks):
//!   - *settling* (when `q'` has a self-loop, in particular when it accepts): for `1 ≤ t < H`,
//!     `R̄_t ⊆ (X_{q→q} ∪ X_{q→q'}) ∩ X_{q'→q'}`, and `R̄_H ⊆ X_{q→q'} ∩ X_{q'→q'}`. A trajectory
//!     may take the edge at any step `t ≤ H`; afterwards it reads labels of `X_{q'→q'}` and stays
//!     in `q'`, and at `H` it is in `q'` whether it fired earlier or exactly then;
//!   - *strict* (when `q'` has no self-loop): `R̄_t ⊆ X_{q→q}` for `1 ≤ t < H` and
//!     `R̄_H ⊆ X_{q→q'}` (paper eqs. 5-6); the edge fires exactly at `H`.
//!
//!   Its start set `S_k` (the previous leg's `R̄_H`, whose label already fired the previous
//!   transition) is not checked again. Without a self-loop at `q`, `H = 1`.
//! * A prefix leg (the completeness extension) at `q` requires `R̄_t ⊆ X_{q→q}` for
//!   `1 ≤ t ≤ H`; the DFA stays in `q`.
//!
//! Hence along any trajectory whose states lie in the certified sets, after reading
//! `L(x_0..x_t)` the DFA is in a state [`expected_states`] admits: during the steps `1..H-1` of
//! an edge leg the source state (or, for a settling leg, already the target), and exactly the
//! target at its last step.

use serde::{Deserialize, Serialize};

use super::graph::TaskGraph;
use super::leg::LegKind;
use super::outcome::ChosenLeg;
use crate::dfa::{Dfa, Guard};

/// How an edge leg's sets are checked (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EdgeRule {
    /// The target has a self-loop: the edge may fire at any step up to `H`.
    Settling,
    /// The target has no self-loop: the edge fires exactly at `H` (paper eqs. 5-6).
    Strict,
}

impl EdgeRule {
    /// The rule of an edge into `target`.
    pub fn of(dfa: &Dfa, target: usize) -> Self {
        if settles(dfa, target) {
            Self::Settling
        } else {
            Self::Strict
        }
    }
}

/// The DFA guards an edge leg's sets are checked against, by its rule: before `H`,
/// `(stay ∨ reach) ∧ after` (settling) or `stay` (strict); at `H`, `reach ∧ after` or `reach`.
#[derive(Debug, Clone, Copy)]
pub struct EdgeGuards<'a> {
    /// The rule.
    pub rule: EdgeRule,
    /// `X_{q→q}` (`None` when the source has no self-loop, so `H = 1`).
    pub stay: Option<&'a Guard>,
    /// `X_{q→q'}`.
    pub reach: &'a Guard,
    /// `X_{q'→q'}` under [`EdgeRule::Settling`], `None` under [`EdgeRule::Strict`].
    pub after: Option<&'a Guard>,
}

/// The [`EdgeGuards`] of edge `edge` of `graph`.
pub fn edge_guards(graph: &TaskGraph, edge: usize) -> EdgeGuards<'_> {
    let e = &graph.edges[edge];
    let rule = EdgeRule::of(&graph.dfa, e.target);
    EdgeGuards {
        rule,
        stay: e.stay.as_ref(),
        reach: &e.reach,
        after: graph
            .stay_guard(e.target)
            .filter(|_| rule == EdgeRule::Settling),
    }
}

/// The guards of [`edge_guards`] as text: the rule, the guard for the steps `1 ≤ t < H` and the
/// guard at `H`. Under [`EdgeRule::Strict`] these are the DFA's `X_{q→q}` and `X_{q→q'}`.
pub fn checked_guards(graph: &TaskGraph, edge: usize) -> (EdgeRule, Option<String>, String) {
    let g = edge_guards(graph, edge);
    let reach = g.reach.to_string();
    let stay = g.stay.map(|s| s.to_string());
    match g.after {
        Some(after) => (
            g.rule,
            stay.map(|s| format!("(({s}) | ({reach})) & ({after})")),
            format!("({reach}) & ({after})"),
        ),
        None => (g.rule, stay, reach),
    }
}

/// Whether an edge leg into `target` is checked by the settling rule (see the module docs):
/// `target` has a self-loop in `dfa` (accepting states always do).
pub fn settles(dfa: &Dfa, target: usize) -> bool {
    dfa.guard(target, target).ok().flatten().is_some()
}

/// The DFA states the certificate admits after reading `L(x_0) … L(x_t)` at one step `t`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Admitted {
    /// The leg's state at this step: its source before the last step, its target at the last.
    pub state: usize,
    /// During a settling leg's steps `1..H-1`: its target, which a trajectory may enter early.
    pub early: Option<usize>,
}

impl Admitted {
    /// Whether the DFA state `q` is admitted.
    pub fn admits(&self, q: usize) -> bool {
        q == self.state || self.early == Some(q)
    }
}

/// The admitted DFA states after reading `L(x_0) … L(x_t)`, for `t = 0..=F`, along a strategy
/// started in the initial state of `dfa` (see the module docs).
pub fn expected_states(dfa: &Dfa, legs: &[ChosenLeg]) -> Vec<Admitted> {
    admitted_along(dfa.initial(), legs, |q| settles(dfa, q))
}

/// [`expected_states`] from the initial state `initial`, with `settles(q)` telling whether edge
/// legs into `q` follow the settling rule (a certificate records it per edge, so a document can
/// be read without rebuilding its DFA).
pub fn admitted_along(
    initial: usize,
    legs: &[ChosenLeg],
    settles: impl Fn(usize) -> bool,
) -> Vec<Admitted> {
    let exactly = |state| Admitted { state, early: None };
    let mut out = vec![exactly(initial)];
    for leg in legs {
        match leg.kind {
            LegKind::Jump { .. } => {
                *out.last_mut().expect("never empty") = exactly(leg.to_state);
            }
            LegKind::Edge { .. } | LegKind::Prefix { .. } => {
                let early = (matches!(leg.kind, LegKind::Edge { .. }) && settles(leg.to_state))
                    .then_some(leg.to_state);
                for _ in 1..leg.horizon {
                    out.push(Admitted {
                        state: leg.from_state,
                        early,
                    });
                }
                out.push(exactly(leg.to_state));
            }
        }
    }
    out
}

/// Where a word's DFA run departs from the certified one.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Departure {
    /// The time step `t`.
    pub step: usize,
    /// The certified states after reading `L(x_t)`.
    pub expected: Admitted,
    /// The state reached (`None`: fell off a pruned automaton).
    pub found: Option<usize>,
}

/// Runs `dfa` on `word` (letters over the DFA's propositions, one per time step) and compares with
/// [`expected_states`]; `Ok` iff they agree at every step of `word`.
pub fn check_run(dfa: &Dfa, expected: &[Admitted], word: &[u64]) -> Result<(), Departure> {
    let mut q = Some(dfa.initial());
    let beyond = Admitted {
        state: usize::MAX,
        early: None,
    };
    for (t, &letter) in word.iter().enumerate() {
        q = q.and_then(|s| dfa.step(s, letter).ok().flatten());
        let want = expected.get(t).copied().unwrap_or(beyond);
        if !q.is_some_and(|s| want.admits(s)) {
            return Err(Departure {
                step: t,
                expected: want,
                found: q,
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn leg(kind: LegKind, h: usize, from: usize, to: usize) -> ChosenLeg {
        ChosenLeg {
            kind,
            skill: Some(0),
            horizon: h,
            from_state: from,
            to_state: to,
            record: None,
        }
    }

    fn states(exp: &[Admitted]) -> Vec<(usize, Option<usize>)> {
        exp.iter().map(|a| (a.state, a.early)).collect()
    }

    #[test]
    fn expected_states_follow_the_legs() {
        // q0 -a-> q1 -b-> acc; q1 has a self-loop (!b), so the edge into it settles, and so
        // does the edge into the (absorbing) accepting state.
        let dfa = Dfa::parse("F a & F b & (!b U a)").unwrap();
        let q0 = dfa.initial();
        let q1 = dfa.step(q0, dfa.letter(["a"])).unwrap().unwrap();
        let acc = dfa.step(q1, dfa.letter(["b"])).unwrap().unwrap();
        assert!(dfa.is_accepting(acc) && settles(&dfa, q1) && settles(&dfa, acc));
        let legs = [
            leg(LegKind::Edge { edge: 0 }, 3, q0, q1),
            leg(
                LegKind::Prefix {
                    state: q1,
                    steps: 2,
                },
                2,
                q1,
                q1,
            ),
            leg(LegKind::Edge { edge: 1 }, 2, q1, acc),
        ];
        let (e1, e2) = (Some(q1), Some(acc));
        assert_eq!(
            states(&expected_states(&dfa, &legs)),
            vec![
                (q0, None),
                (q0, e1),
                (q0, e1),
                (q1, None),
                (q1, None),
                (q1, None),
                (q1, e2),
                (acc, None)
            ]
        );
        let jump = [
            leg(LegKind::Jump { edge: 0 }, 0, q0, q1),
            leg(LegKind::Edge { edge: 1 }, 1, q1, acc),
        ];
        assert_eq!(
            states(&expected_states(&dfa, &jump)),
            vec![(q1, None), (acc, None)]
        );
    }

    #[test]
    fn an_edge_into_a_state_without_self_loop_is_strict() {
        // !a U (a & X b): q0 -a-> q1, and q1 must read b at once (no self-loop).
        let dfa = Dfa::parse("!a U (a & X b)").unwrap();
        let q0 = dfa.initial();
        let q1 = dfa.step(q0, dfa.letter(["a"])).unwrap().unwrap();
        assert!(!settles(&dfa, q1));
        let exp = expected_states(&dfa, &[leg(LegKind::Edge { edge: 0 }, 3, q0, q1)]);
        assert_eq!(
            states(&exp),
            vec![(q0, None), (q0, None), (q0, None), (q1, None)]
        );
        // Firing early departs.
        let a = dfa.letter(["a"]);
        let d = check_run(&dfa, &exp, &[0, a]).unwrap_err();
        assert_eq!((d.step, d.expected.state, d.found), (1, q0, Some(q1)));
    }

    #[test]
    fn check_run_on_an_until() {
        // !o U g: q0 -g-> accept.
        let dfa = Dfa::parse("!o U g").unwrap();
        let g = dfa.letter(["g"]);
        let acc = dfa.accepting_states()[0];
        let q0 = dfa.initial();
        let legs = [leg(LegKind::Edge { edge: 0 }, 3, q0, acc)];
        let exp = expected_states(&dfa, &legs);
        assert_eq!(check_run(&dfa, &exp, &[0, 0, 0, g]), Ok(()));
        // The edge settles into the accepting state: reaching g early is admitted.
        assert_eq!(check_run(&dfa, &exp, &[0, g, g, g]), Ok(()));
        // Not reaching g by H departs at H, and so does leaving the stay guard.
        let o = dfa.letter(["o"]);
        let d = check_run(&dfa, &exp, &[0, 0, 0, 0]).unwrap_err();
        assert_eq!((d.step, d.expected.state, d.found), (3, acc, Some(q0)));
        let d = check_run(&dfa, &exp, &[0, o]).unwrap_err();
        assert_eq!(d.step, 1);
        assert_ne!(d.found, Some(q0));
    }
}
