//! The reach-avoid decomposition of paper Sec. III-B: for each state q and each successor
//! q' ≠ q from which acceptance is still reachable (not the sink, nor a state that pruning cut
//! off from acceptance), the self-loop guard X_{q→q} (the labels that keep the automaton
//! in q), the edge guard X_{q→q'}, the candidate skills Ξ_{q→q'} (the regions occurring positively
//! in the edge guard's DNF) and whether q has a self-loop at all (if not, the edge must be taken
//! in one step, H = 1).

use std::collections::BTreeSet;

use super::{Dfa, Guard};

/// One reach-avoid sub-task `q → q'`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ReachAvoid {
    /// The source state q.
    pub source: usize,
    /// The target state q' (≠ q, not the sink).
    pub target: usize,
    /// X_{q→q}: the guard of q's self-loop (`None` when q has none).
    pub stay: Option<Guard>,
    /// X_{q→q'}: the guard of the edge.
    pub reach: Guard,
    /// Ξ_{q→q'}: regions occurring positively in `reach`, sorted.
    pub candidates: BTreeSet<String>,
}

impl ReachAvoid {
    /// Whether the source state has a self-loop.
    pub fn has_self_loop(&self) -> bool {
        self.stay.is_some()
    }
}

impl Dfa {
    /// Every reach-avoid edge, by source state then edge order. Accepting states (absorbing) and
    /// dead states (see [`Dfa::is_live`]) contribute none, and no edge leads into a dead state.
    pub fn decompose(&self) -> Vec<ReachAvoid> {
        let mut out = Vec::new();
        for q in 0..self.num_states() {
            if self.accepting[q] || !self.live[q] {
                continue;
            }
            let stay = self.edges[q]
                .iter()
                .find(|e| e.target == q)
                .map(|e| e.guard.clone());
            for e in &self.edges[q] {
                if e.target == q || !self.live[e.target] {
                    continue;
                }
                out.push(ReachAvoid {
                    source: q,
                    target: e.target,
                    stay: stay.clone(),
                    reach: e.guard.clone(),
                    candidates: e.guard.positive_props(),
                });
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reach_avoid_of_until() {
        // !o U g: stay outside o until g.
        let d = Dfa::parse("!o U g").unwrap();
        let ra = d.decompose();
        assert_eq!(ra.len(), 1);
        let e = &ra[0];
        assert_eq!(e.source, d.initial());
        assert!(d.is_accepting(e.target));
        assert_eq!(e.reach.to_string(), "g");
        assert_eq!(e.stay.as_ref().unwrap().to_string(), "!g & !o");
        assert_eq!(e.candidates, ["g".to_string()].into());
        // X g: no self-loop at q0.
        let d = Dfa::parse("X g").unwrap();
        let ra = d.decompose();
        assert!(!ra[0].has_self_loop());
        assert!(ra[0].candidates.is_empty());
    }
}
