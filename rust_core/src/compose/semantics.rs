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
//! * An edge leg `q → q'` requires `R̄_t ⊆ X_{q→q}` for `1 ≤ t < H` and `R̄_H ⊆ X_{q→q'}`. Its
//!   start set `S_k` (the previous leg's `R̄_H`, whose label already fired the previous
//!   transition) is not checked again. Without a self-loop at `q`, `H = 1`.
//! * A prefix leg (the completeness extension) at `q` requires `R̄_t ⊆ X_{q→q}` for
//!   `1 ≤ t ≤ H`; the DFA stays in `q`.
//!
//! Hence along any trajectory whose states lie in the certified sets, after reading
//! `L(x_0..x_t)` the DFA is in the state [`expected_states`] gives: the leg's source state during
//! its steps `1..H-1` and its target exactly at its last step.

use super::leg::LegKind;
use super::outcome::ChosenLeg;
use crate::dfa::Dfa;

/// The DFA state after reading `L(x_0) … L(x_t)`, for `t = 0..=F`, along a strategy started in
/// `q0` (see the module docs).
pub fn expected_states(q0: usize, legs: &[ChosenLeg]) -> Vec<usize> {
    let mut out = vec![q0];
    for leg in legs {
        match leg.kind {
            LegKind::Jump { .. } => {
                *out.last_mut().expect("never empty") = leg.to_state;
            }
            LegKind::Edge { .. } | LegKind::Prefix { .. } => {
                for _ in 1..leg.horizon {
                    out.push(leg.from_state);
                }
                out.push(leg.to_state);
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
    /// The certified state after reading `L(x_t)`.
    pub expected: usize,
    /// The state reached (`None`: fell off a pruned automaton).
    pub found: Option<usize>,
}

/// Runs `dfa` on `word` (letters over the DFA's propositions, one per time step) and compares with
/// [`expected_states`]; `Ok` iff they agree at every step of `word`.
pub fn check_run(dfa: &Dfa, expected: &[usize], word: &[u64]) -> Result<(), Departure> {
    let mut q = Some(dfa.initial());
    for (t, &letter) in word.iter().enumerate() {
        q = q.and_then(|s| dfa.step(s, letter).ok().flatten());
        let want = expected.get(t).copied().unwrap_or(usize::MAX);
        if q != Some(want) {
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

    #[test]
    fn expected_states_follow_the_legs() {
        let legs = [
            leg(LegKind::Edge { edge: 0 }, 3, 0, 1),
            leg(LegKind::Prefix { state: 1, steps: 2 }, 2, 1, 1),
            leg(LegKind::Edge { edge: 1 }, 1, 1, 2),
        ];
        assert_eq!(expected_states(0, &legs), vec![0, 0, 0, 1, 1, 1, 2]);
        let jump = [
            leg(LegKind::Jump { edge: 0 }, 0, 0, 1),
            leg(LegKind::Edge { edge: 1 }, 2, 1, 2),
        ];
        assert_eq!(expected_states(0, &jump), vec![1, 1, 2]);
    }

    #[test]
    fn check_run_on_an_until() {
        // !o U g: q0 -g-> accept.
        let dfa = Dfa::parse("!o U g").unwrap();
        let g = dfa.letter(["g"]);
        let acc = dfa.accepting_states()[0];
        let q0 = dfa.initial();
        let legs = [leg(LegKind::Edge { edge: 0 }, 2, q0, acc)];
        let exp = expected_states(q0, &legs);
        assert_eq!(check_run(&dfa, &exp, &[0, 0, g]), Ok(()));
        // Reaching g one step early departs at t = 1.
        let d = check_run(&dfa, &exp, &[0, g, g]).unwrap_err();
        assert_eq!((d.step, d.expected, d.found), (1, q0, Some(acc)));
    }
}
