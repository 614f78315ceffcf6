//! Guards of a DFA transition as the engine sees them, and their evaluation on a set.
//!
//! A [`Guard`] is a Boolean function of the region labels (one `bool` per region, in the
//! layout's order). On a set the engine only knows, per region, whether the set is certainly
//! inside it, certainly disjoint from it, or undetermined ([`RegionAnswer`]). The guard *holds on
//! the set* iff it is true under every label assignment consistent with those answers: the
//! determined regions fixed, the undetermined ones free. [`evaluate`] enumerates the free ones;
//! beyond [`MAX_UNDETERMINED`] of them it answers "does not hold" and says so.

use super::error::ReachError;

/// A Boolean function of the region labels.
pub trait Guard: Sync {
    /// The guard's value when `label[j]` tells whether the robot is in region `j`.
    fn eval(&self, label: &[bool]) -> bool;
}

/// A guard in disjunctive normal form: true iff some term has all its positive regions true and
/// all its negative regions false. No terms: `false`; one empty term: `true`.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Dnf {
    terms: Vec<(Vec<usize>, Vec<usize>)>,
}

impl Dnf {
    /// A DNF over `num_regions` regions from `(positive, negative)` index lists; every index must
    /// be `< num_regions`.
    pub fn new(
        terms: Vec<(Vec<usize>, Vec<usize>)>,
        num_regions: usize,
    ) -> Result<Self, ReachError> {
        for (pos, neg) in &terms {
            if let Some(&index) = pos.iter().chain(neg).find(|&&i| i >= num_regions) {
                return Err(ReachError::RegionIndex {
                    index,
                    count: num_regions,
                });
            }
        }
        Ok(Self { terms })
    }

    /// The constant `true`.
    pub fn always() -> Self {
        Self {
            terms: vec![(vec![], vec![])],
        }
    }

    /// The terms.
    pub fn terms(&self) -> &[(Vec<usize>, Vec<usize>)] {
        &self.terms
    }

    /// The disjunction `self ∨ other` (the terms of both, duplicates dropped).
    pub fn or(&self, other: &Dnf) -> Dnf {
        let mut terms = self.terms.clone();
        for t in &other.terms {
            if !terms.contains(t) {
                terms.push(t.clone());
            }
        }
        Dnf { terms }
    }

    /// The conjunction `self ∧ other` as a DNF: every pair of terms merged, contradictory
    /// merges (a region both positive and negative) and duplicates dropped.
    ///
    /// ```
    /// use skillweave_core::reach::{Dnf, Guard};
    /// let a = Dnf::new(vec![(vec![0], vec![]), (vec![], vec![1])], 3).unwrap(); // l0 ∨ ¬l1
    /// let b = Dnf::new(vec![(vec![1], vec![2])], 3).unwrap(); // l1 ∧ ¬l2
    /// let c = a.and(&b);
    /// assert_eq!(c.terms(), &[(vec![0, 1], vec![2])]); // (¬l1 ∧ l1 ∧ ¬l2) is dropped
    /// assert!(c.eval(&[true, true, false]) && !c.eval(&[false, true, false]));
    /// ```
    pub fn and(&self, other: &Dnf) -> Dnf {
        let mut terms: Vec<(Vec<usize>, Vec<usize>)> = vec![];
        for (p1, n1) in &self.terms {
            for (p2, n2) in &other.terms {
                let mut pos: Vec<usize> = p1.iter().chain(p2).copied().collect();
                let mut neg: Vec<usize> = n1.iter().chain(n2).copied().collect();
                pos.sort_unstable();
                pos.dedup();
                neg.sort_unstable();
                neg.dedup();
                if pos.iter().any(|i| neg.binary_search(i).is_ok()) {
                    continue;
                }
                let t = (pos, neg);
                if !terms.contains(&t) {
                    terms.push(t);
                }
            }
        }
        Dnf { terms }
    }
}

impl Guard for Dnf {
    fn eval(&self, label: &[bool]) -> bool {
        self.terms.iter().any(|(pos, neg)| {
            pos.iter().all(|&i| label.get(i).copied().unwrap_or(false))
                && neg.iter().all(|&i| !label.get(i).copied().unwrap_or(false))
        })
    }
}

/// What is known about a set versus one region.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum RegionAnswer {
    /// The set lies inside the region (shrunk by the robot radius): the label is true everywhere.
    Inside,
    /// The set is disjoint from the region (inflated by the robot radius): false everywhere.
    Disjoint,
    /// Neither could be shown: the label may take either value.
    Undetermined,
}

/// The most undetermined regions [`evaluate`] enumerates (2^16 assignments).
pub const MAX_UNDETERMINED: usize = 16;

/// The outcome of evaluating a guard on a set.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum GuardOutcome {
    /// True under every consistent assignment.
    Holds,
    /// False under `assignment` (a consistent label assignment).
    Fails {
        /// The counterexample: one label per region.
        assignment: Vec<bool>,
    },
    /// More than [`MAX_UNDETERMINED`] regions undetermined: reported as not holding.
    TooManyUndetermined {
        /// How many were undetermined.
        count: usize,
    },
}

impl GuardOutcome {
    /// Whether the guard holds.
    pub fn holds(&self) -> bool {
        matches!(self, Self::Holds)
    }
}

/// Evaluates `guard` on a set with the given per-region answers (see the module docs).
pub fn evaluate(guard: &dyn Guard, answers: &[RegionAnswer]) -> GuardOutcome {
    let free: Vec<usize> = answers
        .iter()
        .enumerate()
        .filter(|(_, a)| **a == RegionAnswer::Undetermined)
        .map(|(i, _)| i)
        .collect();
    if free.len() > MAX_UNDETERMINED {
        return GuardOutcome::TooManyUndetermined { count: free.len() };
    }
    let mut label: Vec<bool> = answers.iter().map(|a| *a == RegionAnswer::Inside).collect();
    for bits in 0u32..(1u32 << free.len()) {
        for (k, &j) in free.iter().enumerate() {
            label[j] = bits >> k & 1 == 1;
        }
        if !guard.eval(&label) {
            return GuardOutcome::Fails { assignment: label };
        }
    }
    GuardOutcome::Holds
}

#[cfg(test)]
mod tests {
    use super::*;
    use RegionAnswer::*;

    #[test]
    fn and_or_agree_with_pointwise_evaluation() {
        // Every label over 4 regions, for a few guards.
        let g = [
            Dnf::new(vec![(vec![0], vec![1]), (vec![2], vec![])], 4).unwrap(),
            Dnf::new(vec![(vec![], vec![0, 3])], 4).unwrap(),
            Dnf::new(vec![(vec![1, 3], vec![]), (vec![], vec![2])], 4).unwrap(),
            Dnf::always(),
            Dnf::default(),
        ];
        for a in &g {
            for b in &g {
                let (and, or) = (a.and(b), a.or(b));
                for bits in 0..16u32 {
                    let l: Vec<bool> = (0..4).map(|j| bits >> j & 1 == 1).collect();
                    assert_eq!(
                        and.eval(&l),
                        a.eval(&l) && b.eval(&l),
                        "{a:?} & {b:?} at {l:?}"
                    );
                    assert_eq!(
                        or.eval(&l),
                        a.eval(&l) || b.eval(&l),
                        "{a:?} | {b:?} at {l:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn dnf_evaluates_and_validates() {
        // stay = ¬l0 ∧ ¬l3; reach = l2 ∧ ¬l0.
        let stay = Dnf::new(vec![(vec![], vec![0, 3])], 4).unwrap();
        let reach = Dnf::new(vec![(vec![2], vec![0])], 4).unwrap();
        assert!(stay.eval(&[false, true, true, false]));
        assert!(!stay.eval(&[false, false, false, true]));
        assert!(reach.eval(&[false, false, true, true]));
        assert!(Dnf::always().eval(&[]));
        assert!(!Dnf::default().eval(&[true]));
        assert_eq!(
            Dnf::new(vec![(vec![4], vec![])], 4),
            Err(ReachError::RegionIndex { index: 4, count: 4 })
        );
    }

    #[test]
    fn three_valued_evaluation_matches_brute_force_over_all_answers() {
        // Every answer vector over 4 regions, for a few guards: compare with the definition.
        let guards = [
            Dnf::new(vec![(vec![], vec![0, 3])], 4).unwrap(),
            Dnf::new(vec![(vec![2], vec![0, 1])], 4).unwrap(),
            Dnf::new(vec![(vec![1], vec![]), (vec![], vec![1])], 4).unwrap(), // tautology
            Dnf::new(vec![(vec![0], vec![]), (vec![3], vec![2])], 4).unwrap(),
        ];
        for g in &guards {
            for code in 0..81u32 {
                let answers: Vec<RegionAnswer> = (0..4)
                    .map(|i| [Inside, Disjoint, Undetermined][(code / 3u32.pow(i) % 3) as usize])
                    .collect();
                let mut all = true;
                for bits in 0..16u32 {
                    let label: Vec<bool> = (0..4).map(|i| bits >> i & 1 == 1).collect();
                    let consistent = (0..4).all(|i| match answers[i] {
                        Inside => label[i],
                        Disjoint => !label[i],
                        Undetermined => true,
                    });
                    if consistent && !g.eval(&label) {
                        all = false;
                    }
                }
                let out = evaluate(g, &answers);
                assert_eq!(out.holds(), all, "{answers:?}");
                if let GuardOutcome::Fails { assignment } = out {
                    assert!(!g.eval(&assignment));
                }
            }
        }
    }

    #[test]
    fn too_many_undetermined_is_reported() {
        let answers = vec![Undetermined; 17];
        assert_eq!(
            evaluate(&Dnf::always(), &answers),
            GuardOutcome::TooManyUndetermined { count: 17 }
        );
    }
}
