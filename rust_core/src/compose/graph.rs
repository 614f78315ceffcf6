//! The task graph the searches walk: the (pruned) DFA, its reach-avoid edges (paper Sec. III-B),
//! the unrolled tree D' (Sec. III-D) and, per edge, the candidate skills Ξ_{q→q'}: the skills
//! whose goal region occurs positively in the edge guard. A self-loop prefix may use any skill
//! (the self-loop guard rarely names a region positively; what makes a prefix admissible is that
//! every set it produces satisfies X_{q→q}, which the runner checks).

use crate::dfa::{Dfa, DfaError, Guard, ReachAvoid, Unrolled};

/// Default limit on the nodes of D'.
pub const UNROLL_LIMIT: usize = 20_000;

/// A task's automaton prepared for the searches.
#[derive(Debug, Clone)]
pub struct TaskGraph {
    /// The automaton (pruned to the scenario's realisable labels when built by the verifier).
    pub dfa: Dfa,
    /// Its reach-avoid edges ([`Dfa::decompose`]); legs refer to them by index.
    pub edges: Vec<ReachAvoid>,
    /// D' over those edges.
    pub tree: Unrolled,
    /// The goal region of each skill, by skill index.
    pub skill_goals: Vec<String>,
    /// Ξ_{q→q'} per edge: indices of the skills whose goal occurs positively in the guard.
    pub candidates: Vec<Vec<usize>>,
}

impl TaskGraph {
    /// Builds the graph of `dfa` for skills with the given goal regions.
    pub fn new(dfa: Dfa, skill_goals: Vec<String>) -> Result<Self, DfaError> {
        let edges = dfa.decompose();
        let tree = dfa.unroll(UNROLL_LIMIT)?;
        let candidates = edges
            .iter()
            .map(|e| {
                (0..skill_goals.len())
                    .filter(|&s| e.candidates.contains(&skill_goals[s]))
                    .collect()
            })
            .collect();
        Ok(Self {
            dfa,
            edges,
            tree,
            skill_goals,
            candidates,
        })
    }

    /// The self-loop guard X_{q→q}, if `q` has a self-loop.
    pub fn stay_guard(&self, q: usize) -> Option<&Guard> {
        self.dfa.guard(q, q).ok().flatten()
    }

    /// Whether `q` has a self-loop.
    pub fn has_self_loop(&self, q: usize) -> bool {
        self.stay_guard(q).is_some()
    }

    /// Whether `q` accepts.
    pub fn is_accepting(&self, q: usize) -> bool {
        self.dfa.is_accepting(q)
    }

    /// The skills a self-loop prefix at `q` may run (every skill when `q` has a self-loop).
    pub fn loop_skills(&self, q: usize) -> Vec<usize> {
        if self.has_self_loop(q) && !self.is_accepting(q) {
            (0..self.skill_goals.len()).collect()
        } else {
            vec![]
        }
    }

    /// The D' children of `node` with the edge index leading to each.
    pub fn children(&self, node: usize) -> Vec<(usize, usize)> {
        self.tree.nodes[node]
            .children
            .iter()
            .map(|&c| {
                (
                    c,
                    self.tree.nodes[c]
                        .edge
                        .expect("non-root nodes have an edge"),
                )
            })
            .collect()
    }

    /// The automaton state of a D' node.
    pub fn state(&self, node: usize) -> usize {
        self.tree.nodes[node].state
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn candidates_are_the_skills_named_positively() {
        let dfa = Dfa::parse("!o U (a & F b)").unwrap();
        let g = TaskGraph::new(dfa, vec!["b".into(), "a".into(), "o".into()]).unwrap();
        for (e, c) in g.edges.iter().zip(&g.candidates) {
            let want: Vec<usize> = (0..3)
                .filter(|&s| e.reach.positive_props().contains(&g.skill_goals[s]))
                .collect();
            assert_eq!(c, &want);
            // o occurs only negatively: never a candidate.
            assert!(!c.contains(&2));
        }
        let q0 = g.dfa.initial();
        assert!(g.has_self_loop(q0));
        assert_eq!(g.loop_skills(q0), vec![0, 1, 2]);
        // The root's children are the edges out of q0.
        for (child, edge) in g.children(0) {
            assert_eq!(g.edges[edge].source, q0);
            assert_eq!(g.state(child), g.edges[edge].target);
        }
    }
}
