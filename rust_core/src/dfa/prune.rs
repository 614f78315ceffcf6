//! Workspace-aware pruning: drop the edges whose guard no realisable label satisfies, then the
//! states no longer reachable. This generalises the paper's pruning of transitions "that require
//! the robot to be present in more than one region simultaneously" (Sec. V; Kantaros et al.,
//! STyLuS*, 2020): with disjoint regions the realisable labels are ∅ and the singletons, with
//! overlapping regions also the sets of regions that intersect.

use std::collections::BTreeSet;

use super::{Dfa, Edge};

impl Dfa {
    /// The automaton restricted to `realisable` labels (each a set of region names; names that
    /// are not propositions of the automaton are ignored). State numbering is kept in order with
    /// the unreachable states removed; the result is deterministic but no longer complete.
    pub fn prune<S: AsRef<str> + Ord>(&self, realisable: &[BTreeSet<S>]) -> Dfa {
        let letters: BTreeSet<u64> = realisable
            .iter()
            .map(|l| self.letter(l.iter().map(|s| s.as_ref())))
            .collect();
        self.prune_letters(&letters)
    }

    /// [`Dfa::prune`] with the realisable letters given as bitsets over [`Dfa::props`].
    pub fn prune_letters(&self, letters: &BTreeSet<u64>) -> Dfa {
        let n = self.num_states();
        let kept: Vec<Vec<Edge>> = (0..n)
            .map(|q| {
                self.edges[q]
                    .iter()
                    .filter(|e| letters.iter().any(|&l| e.guard.holds(l)))
                    .cloned()
                    .collect()
            })
            .collect();
        let mut reach = vec![false; n];
        let mut stack = vec![self.initial];
        reach[self.initial] = true;
        while let Some(q) = stack.pop() {
            for e in &kept[q] {
                if !reach[e.target] {
                    reach[e.target] = true;
                    stack.push(e.target);
                }
            }
        }
        let mut number = vec![usize::MAX; n];
        let mut next = 0;
        for q in 0..n {
            if reach[q] {
                number[q] = next;
                next += 1;
            }
        }
        let mut accepting = Vec::new();
        let mut edges = Vec::new();
        for q in (0..n).filter(|&q| reach[q]) {
            accepting.push(self.accepting[q]);
            edges.push(
                kept[q]
                    .iter()
                    .map(|e| Edge {
                        target: number[e.target],
                        guard: e.guard.clone(),
                    })
                    .collect(),
            );
        }
        Dfa::assemble(
            self.props.clone(),
            number[self.initial],
            accepting,
            edges,
            true,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn disjoint_regions_drop_simultaneous_visits() {
        let d = Dfa::parse("F a & F b").unwrap();
        assert_eq!(d.num_states(), 4);
        assert!(
            d.guard(0, 3).unwrap().is_some(),
            "a & b jumps straight to acceptance"
        );
        let disjoint: Vec<BTreeSet<&str>> =
            vec![BTreeSet::new(), ["a"].into(), ["b"].into(), ["c"].into()];
        let p = d.prune(&disjoint);
        assert!(p.is_pruned());
        assert_eq!(p.num_states(), 4);
        assert!(p.guard(0, 3).unwrap().is_none());
        assert_eq!(p.transitions().len(), d.transitions().len() - 1);
        // Same language on realisable words.
        for w in [[1u64, 2], [2, 1], [0, 1]] {
            assert_eq!(p.accepts(&w), d.accepts(&w));
        }
        // Only the empty label: nothing but the initial self-loop survives.
        let p = d.prune(&[BTreeSet::<&str>::new()]);
        assert_eq!(p.num_states(), 1);
        assert_eq!(p.transitions().len(), 1);
        assert_eq!(p.sink(), Some(0));
        assert!(p.decompose().is_empty());
    }

    #[test]
    fn states_cut_off_by_pruning_are_dead() {
        // a U (b & X c): after "a & b" the automaton waits for c (state w). If c is never
        // realisable, w is dead although it is not the sink, and q0 -> w is no task.
        let d = Dfa::parse("a U (b & X c)").unwrap();
        let w = d.step(0, d.letter(["b"])).unwrap().unwrap();
        assert!(d.is_live(w));
        assert!(d.decompose().iter().any(|e| e.target == w));
        let labels: Vec<BTreeSet<&str>> = vec![BTreeSet::new(), ["a"].into(), ["b"].into()];
        let p = d.prune(&labels);
        let pw = p.step(0, p.letter(["b"])).unwrap().unwrap();
        assert!(!p.is_live(pw));
        assert!(p.decompose().is_empty());
        assert!(p.unroll(10).unwrap().nodes.len() == 1);
    }
}
