//! The unrolled graph D' of paper Sec. III-D: every node reachable from q0 along several
//! self-loop-free paths is replicated so that each replica has exactly one path from q0.
//!
//! Co-safe automata can have cycles through non-accepting states (e.g. `F(a & X b)`), on which
//! the paper's "one copy per incoming edge" construction does not terminate. We therefore unroll
//! along *simple paths*: D' is the tree of all paths from q0 that repeat no automaton state,
//! over the reach-avoid edges of [`Dfa::decompose`] (self-loops and edges into dead states left
//! out).
//! On an acyclic automaton this is exactly the paper's D'. Edges that would revisit a state on the
//! current path are dropped: a path that returns to a state can be shortened to a simple one
//! that reaches the same states.

use super::{Dfa, DfaError};

/// A node of D': a replica of an automaton state with its unique path from the root.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct UnrolledNode {
    /// The automaton state this node replicates.
    pub state: usize,
    /// The parent node (`None` for the root, a replica of q0).
    pub parent: Option<usize>,
    /// Index into [`Dfa::decompose`] of the edge from the parent.
    pub edge: Option<usize>,
    /// Child nodes, in edge order.
    pub children: Vec<usize>,
}

/// The tree D'; node 0 is the root.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Unrolled {
    /// The nodes, parents before children (depth-first order).
    pub nodes: Vec<UnrolledNode>,
}

impl Unrolled {
    /// The automaton states along the path from the root to `node`.
    pub fn path(&self, node: usize) -> Vec<usize> {
        let mut p = Vec::new();
        let mut cur = Some(node);
        while let Some(n) = cur {
            p.push(self.nodes[n].state);
            cur = self.nodes[n].parent;
        }
        p.reverse();
        p
    }
}

/// Default node limit for [`Dfa::unroll`].
pub const DEFAULT_UNROLL_LIMIT: usize = 100_000;

impl Dfa {
    /// D' with at most `limit` nodes (else [`DfaError::UnrollTooLarge`]).
    pub fn unroll(&self, limit: usize) -> Result<Unrolled, DfaError> {
        let edges = self.decompose();
        let mut nodes = vec![UnrolledNode {
            state: self.initial,
            parent: None,
            edge: None,
            children: vec![],
        }];
        let mut on_path = vec![false; self.num_states()];
        fn grow(
            d: &[super::ReachAvoid],
            nodes: &mut Vec<UnrolledNode>,
            on_path: &mut [bool],
            at: usize,
            limit: usize,
        ) -> Result<(), DfaError> {
            let q = nodes[at].state;
            on_path[q] = true;
            for (i, e) in d.iter().enumerate().filter(|(_, e)| e.source == q) {
                if on_path[e.target] {
                    continue;
                }
                if nodes.len() >= limit {
                    return Err(DfaError::UnrollTooLarge { limit });
                }
                let id = nodes.len();
                nodes.push(UnrolledNode {
                    state: e.target,
                    parent: Some(at),
                    edge: Some(i),
                    children: vec![],
                });
                nodes[at].children.push(id);
                grow(d, nodes, on_path, id, limit)?;
            }
            on_path[q] = false;
            Ok(())
        }
        grow(&edges, &mut nodes, &mut on_path, 0, limit)?;
        Ok(Unrolled { nodes })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn diamond_is_split_and_cycles_are_cut() {
        // F a & F b: q0 -> {qa, qb, qF}, qa -> qF, qb -> qF. D' has qF three times.
        let d = Dfa::parse("F a & F b").unwrap();
        let u = d.unroll(DEFAULT_UNROLL_LIMIT).unwrap();
        assert_eq!(u.nodes.len(), 6);
        let acc = d.accepting_states()[0];
        let leaves: Vec<_> = (0..u.nodes.len())
            .filter(|&n| u.nodes[n].state == acc)
            .collect();
        assert_eq!(leaves.len(), 3);
        let mut paths: Vec<Vec<usize>> = leaves.iter().map(|&l| u.path(l)).collect();
        paths.sort();
        paths.dedup();
        assert_eq!(paths.len(), 3, "each replica has its own path");
        // F(a & X b) has the cycle q0 -> q1 -> q0; the simple-path tree is q0 -> q1 -> qF.
        let c = Dfa::parse("F (a & X b)").unwrap();
        let u = c.unroll(DEFAULT_UNROLL_LIMIT).unwrap();
        assert_eq!(u.nodes.len(), 3);
        assert!(matches!(
            d.unroll(2),
            Err(DfaError::UnrollTooLarge { limit: 2 })
        ));
    }
}
