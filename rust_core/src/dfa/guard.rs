//! Edge guards: propositional formulas over the automaton's propositions, kept as a small
//! irredundant DNF of [`Cube`]s and printed in the parser's syntax (`l1 & !l4 | l2`).

use std::collections::BTreeSet;
use std::fmt;
use std::sync::Arc;

/// A conjunction of literals: the bits of `positive` must be set, those of `negative` clear.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Cube {
    /// Propositions required true (bit `i` = proposition `i`).
    pub positive: u64,
    /// Propositions required false.
    pub negative: u64,
}

impl Cube {
    /// Whether the letter (bitset of true propositions) satisfies the cube.
    pub fn holds(&self, letter: u64) -> bool {
        letter & self.positive == self.positive && letter & self.negative == 0
    }
}

/// A guard: the disjunction of its cubes over named propositions (no cubes: `false`; one empty
/// cube: `true`).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Guard {
    props: Arc<[String]>,
    cubes: Vec<Cube>,
}

impl Guard {
    /// The guard `cubes` over `props`.
    pub fn new(props: Arc<[String]>, cubes: Vec<Cube>) -> Self {
        Guard { props, cubes }
    }

    /// The propositions that bit positions refer to.
    pub fn props(&self) -> &[String] {
        &self.props
    }

    /// The cubes of the DNF.
    pub fn cubes(&self) -> &[Cube] {
        &self.cubes
    }

    /// Whether the letter (bitset over [`Self::props`]) satisfies the guard.
    pub fn holds(&self, letter: u64) -> bool {
        self.cubes.iter().any(|c| c.holds(letter))
    }

    /// Whether the label (the set of regions the robot is in) satisfies the guard; names that
    /// are not propositions of the guard are ignored.
    pub fn holds_label<S: AsRef<str> + Ord>(&self, label: &BTreeSet<S>) -> bool {
        self.holds(letter_of(&self.props, label.iter().map(|s| s.as_ref())))
    }

    /// Whether the guard is the constant `true`.
    pub fn is_true(&self) -> bool {
        self.cubes
            .iter()
            .any(|c| c.positive == 0 && c.negative == 0)
    }

    /// Whether the guard is the constant `false`.
    pub fn is_false(&self) -> bool {
        self.cubes.is_empty()
    }

    /// The propositions occurring positively in some cube (the candidate regions to reach).
    pub fn positive_props(&self) -> BTreeSet<String> {
        let mask = self.cubes.iter().fold(0, |m, c| m | c.positive);
        self.names(mask)
    }

    /// The cubes as (positive names, negative names).
    pub fn named_cubes(&self) -> Vec<(BTreeSet<String>, BTreeSet<String>)> {
        self.cubes
            .iter()
            .map(|c| (self.names(c.positive), self.names(c.negative)))
            .collect()
    }

    fn names(&self, mask: u64) -> BTreeSet<String> {
        (0..self.props.len())
            .filter(|i| (mask >> i) & 1 == 1)
            .map(|i| self.props[i].clone())
            .collect()
    }
}

/// The letter (bitset over `props`) of a set of names; unknown names are ignored.
pub fn letter_of<'a>(props: &[String], names: impl IntoIterator<Item = &'a str>) -> u64 {
    names
        .into_iter()
        .filter_map(|n| props.iter().position(|p| p == n))
        .fold(0, |l, i| l | (1u64 << i))
}

impl fmt::Display for Guard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.cubes.is_empty() {
            return f.write_str("false");
        }
        for (k, c) in self.cubes.iter().enumerate() {
            if k > 0 {
                f.write_str(" | ")?;
            }
            let mut first = true;
            for i in 0..self.props.len() {
                let bit = 1u64 << i;
                if (c.positive | c.negative) & bit == 0 {
                    continue;
                }
                if !first {
                    f.write_str(" & ")?;
                }
                first = false;
                if c.negative & bit != 0 {
                    f.write_str("!")?;
                }
                crate::ltl::printer::write_prop(f, &self.props[i])?;
            }
            if first {
                f.write_str("true")?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prints_and_evaluates() {
        let props: Arc<[String]> =
            vec!["l1".to_string(), "l4".to_string(), "x y".to_string()].into();
        let g = Guard::new(
            props.clone(),
            vec![
                Cube {
                    positive: 0b001,
                    negative: 0b010,
                },
                Cube {
                    positive: 0b100,
                    negative: 0,
                },
            ],
        );
        assert_eq!(g.to_string(), "l1 & !l4 | \"x y\"");
        assert!(g.holds(0b001) && !g.holds(0b011) && g.holds(0b110) && !g.holds(0));
        let label: BTreeSet<&str> = ["l1", "other"].into_iter().collect();
        assert!(g.holds_label(&label));
        assert_eq!(
            g.positive_props(),
            ["l1".to_string(), "x y".to_string()].into_iter().collect()
        );
        assert_eq!(Guard::new(props.clone(), vec![]).to_string(), "false");
        assert_eq!(Guard::new(props, vec![Cube::default()]).to_string(), "true");
    }
}
