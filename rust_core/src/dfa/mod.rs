//! Deterministic finite automata for co-safe LTL: translation by formula progression
//! ([`translate`]), good-prefix closure and Moore minimisation ([`minimise`]), propositional edge
//! guards ([`guard`], built with the BDD manager in [`bdd`]), workspace-aware pruning
//! ([`prune`]), the reach-avoid decomposition of paper Sec. III-B ([`decompose`]), the unrolled
//! graph D' of Sec. III-D ([`unroll`]), DOT/Graphviz export ([`dot`]) and HOA v1 text, written and
//! read ([`hoa`]).
//!
//! A [`Dfa`] built from a formula reads letters σ ⊆ AP (bitsets over [`Dfa::props`], the formula's
//! propositions sorted by name) and accepts exactly the *good prefixes* of the formula's
//! ω-language: the finite words all of whose infinite continuations satisfy it. It is complete
//! (out-guards of each state partition the alphabet), its accepting state is absorbing, it is
//! minimal, and it has at most one rejecting sink (a state that cannot reach acceptance).

pub mod bdd;
pub mod decompose;
pub mod dot;
pub mod guard;
pub mod hoa;
pub mod minimise;
pub mod prune;
pub mod translate;
pub mod unroll;

use std::collections::BTreeSet;
use std::sync::Arc;

use thiserror::Error;

pub use decompose::ReachAvoid;
pub use guard::{letter_of, Cube, Guard};
pub use unroll::{Unrolled, UnrolledNode};

use crate::ltl::{CoSafe, Formula, LtlError};

/// Largest number of propositions (letters are `u64` bitsets).
pub const MAX_PROPS: usize = 64;

/// Errors of translation, queries and rendering.
#[derive(Debug, Error)]
pub enum DfaError {
    /// The formula does not parse or is not co-safe.
    #[error(transparent)]
    Formula(#[from] LtlError),
    /// A construction over its work budget (refused before the work is done).
    #[error("{0}")]
    Limit(#[from] crate::limits::LimitError),
    /// Stopped by an interrupt (Ctrl-C).
    #[error("{0}")]
    Interrupted(#[from] crate::limits::Interrupted),
    /// Too many propositions for the letter representation.
    #[error("{count} propositions {what}; at most {limit} are supported")]
    TooManyPropositions {
        /// How many there are.
        count: usize,
        /// The limit.
        limit: usize,
        /// What was counted.
        what: &'static str,
    },
    /// The automaton grew past [`translate::MAX_STATES`] states.
    #[error("the automaton has more than {limit} states")]
    TooManyStates {
        /// The limit.
        limit: usize,
    },
    /// A state index that does not exist.
    #[error("state {state} does not exist (the automaton has {count} states)")]
    StateOutOfRange {
        /// The index asked for.
        state: usize,
        /// Number of states.
        count: usize,
    },
    /// The unrolled graph D' would exceed the node limit.
    #[error("unrolling along simple paths needs more than {limit} nodes")]
    UnrollTooLarge {
        /// The limit.
        limit: usize,
    },
    /// The Graphviz `dot` program is not installed.
    #[error("cannot render '{path}': Graphviz 'dot' was not found on PATH ({source})")]
    GraphvizMissing {
        /// The requested output file.
        path: String,
        /// The spawn error.
        source: std::io::Error,
    },
    /// The output format is not one Graphviz renders here.
    #[error("cannot render '{path}': unsupported extension (use .png, .svg, .pdf or .dot)")]
    UnsupportedFormat {
        /// The requested output file.
        path: String,
    },
    /// HOA text that does not parse or is not a deterministic reachability automaton.
    #[error("HOA line {line}: {message}")]
    Hoa {
        /// The 1-based line of the offending item (0: not tied to a line).
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// `dot` failed or the file could not be written.
    #[error("rendering '{path}' failed: {message}")]
    Render {
        /// The requested output file.
        path: String,
        /// What went wrong.
        message: String,
    },
}

/// An out-edge: the target state and the guard under which it is taken.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Edge {
    /// Target state.
    pub target: usize,
    /// The letters taking this edge.
    pub guard: Guard,
}

/// A deterministic automaton over 2^AP with guarded edges (see the module docs).
#[derive(Clone, Debug)]
pub struct Dfa {
    props: Arc<[String]>,
    initial: usize,
    accepting: Vec<bool>,
    sink: Option<usize>,
    live: Vec<bool>,
    edges: Vec<Vec<Edge>>,
    pruned: bool,
}

impl Dfa {
    /// Translates a co-safe formula (checked here) into its minimal good-prefix DFA.
    pub fn from_formula(f: &Formula) -> Result<Dfa, DfaError> {
        Dfa::from_cosafe(&CoSafe::new(f)?)
    }

    /// Parses and translates `text`.
    pub fn parse(text: &str) -> Result<Dfa, DfaError> {
        Dfa::from_formula(&Formula::parse(text)?)
    }

    /// Translates an already checked co-safe formula.
    pub fn from_cosafe(f: &CoSafe) -> Result<Dfa, DfaError> {
        if f.props().len() > MAX_PROPS {
            return Err(DfaError::TooManyPropositions {
                count: f.props().len(),
                limit: MAX_PROPS,
                what: "in the formula",
            });
        }
        let mut raw = translate::progression(f)?;
        translate::close_good_prefixes(&mut raw);
        Ok(minimise::minimise(raw, f.props().to_vec().into()))
    }

    /// Builds a DFA from parts, finding the sink (a non-accepting state that cannot reach an
    /// accepting one; the lowest-numbered if several).
    pub(crate) fn assemble(
        props: Arc<[String]>,
        initial: usize,
        accepting: Vec<bool>,
        edges: Vec<Vec<Edge>>,
        pruned: bool,
    ) -> Dfa {
        let n = accepting.len();
        let mut live = accepting.clone();
        loop {
            let mut changed = false;
            for s in 0..n {
                if !live[s] && edges[s].iter().any(|e| live[e.target]) {
                    live[s] = true;
                    changed = true;
                }
            }
            if !changed {
                break;
            }
        }
        let sink = (0..n).find(|&s| !live[s]);
        Dfa {
            props,
            initial,
            accepting,
            sink,
            live,
            edges,
            pruned,
        }
    }

    /// The propositions; letter bit `i` is `props()[i]`.
    pub fn props(&self) -> &[String] {
        &self.props
    }

    /// Number of states (states are `0..num_states()`).
    pub fn num_states(&self) -> usize {
        self.accepting.len()
    }

    /// The initial state (always 0).
    pub fn initial(&self) -> usize {
        self.initial
    }

    /// Whether state `q` accepts (out of range: false).
    pub fn is_accepting(&self, q: usize) -> bool {
        self.accepting.get(q).copied().unwrap_or(false)
    }

    /// The accepting states (one, or none when the formula is unsatisfiable).
    pub fn accepting_states(&self) -> Vec<usize> {
        (0..self.num_states())
            .filter(|&q| self.accepting[q])
            .collect()
    }

    /// The rejecting sink, if the automaton has one.
    pub fn sink(&self) -> Option<usize> {
        self.sink
    }

    /// Whether an accepting state is reachable from `q` (out of range: false). In a minimal
    /// automaton only the sink is dead; pruning can leave further dead states.
    pub fn is_live(&self, q: usize) -> bool {
        self.live.get(q).copied().unwrap_or(false)
    }

    /// Whether [`Dfa::prune`] produced this automaton (then some letters have no edge).
    pub fn is_pruned(&self) -> bool {
        self.pruned
    }

    fn check(&self, q: usize) -> Result<(), DfaError> {
        if q < self.num_states() {
            Ok(())
        } else {
            Err(DfaError::StateOutOfRange {
                state: q,
                count: self.num_states(),
            })
        }
    }

    /// The out-edges of `q`, ordered by the smallest letter of their guard.
    pub fn edges(&self, q: usize) -> Result<&[Edge], DfaError> {
        self.check(q)?;
        Ok(&self.edges[q])
    }

    /// Every edge as (source, target, guard), sources ascending.
    pub fn transitions(&self) -> Vec<(usize, usize, &Guard)> {
        self.edges
            .iter()
            .enumerate()
            .flat_map(|(s, es)| es.iter().map(move |e| (s, e.target, &e.guard)))
            .collect()
    }

    /// The guard of the edge `q → target`, if there is one.
    pub fn guard(&self, q: usize, target: usize) -> Result<Option<&Guard>, DfaError> {
        Ok(self
            .edges(q)?
            .iter()
            .find(|e| e.target == target)
            .map(|e| &e.guard))
    }

    /// The letter (bitset over [`Self::props`]) of a label; names that are not propositions of
    /// this automaton are ignored (a label may list every region of the scenario).
    pub fn letter<S: AsRef<str>>(&self, label: impl IntoIterator<Item = S>) -> u64 {
        let names: Vec<S> = label.into_iter().collect();
        letter_of(&self.props, names.iter().map(|s| s.as_ref()))
    }

    /// The successor of `q` under `letter`; `None` only in a pruned automaton whose letter was
    /// pruned away.
    pub fn step(&self, q: usize, letter: u64) -> Result<Option<usize>, DfaError> {
        Ok(self
            .edges(q)?
            .iter()
            .find(|e| e.guard.holds(letter))
            .map(|e| e.target))
    }

    /// The state after reading `word` from the initial state (`None`: fell off a pruned edge).
    pub fn run(&self, word: &[u64]) -> Option<usize> {
        let mut q = self.initial;
        for &l in word {
            q = self.edges[q].iter().find(|e| e.guard.holds(l))?.target;
        }
        Some(q)
    }

    /// Whether `word` (letters as bitsets) is accepted, i.e. is a good prefix.
    pub fn accepts(&self, word: &[u64]) -> bool {
        self.run(word).is_some_and(|q| self.accepting[q])
    }

    /// [`Self::accepts`] for a word of labels (sets of region names).
    pub fn accepts_labels<S: AsRef<str> + Ord>(&self, word: &[BTreeSet<S>]) -> bool {
        let letters: Vec<u64> = word
            .iter()
            .map(|l| self.letter(l.iter().map(|s| s.as_ref())))
            .collect();
        self.accepts(&letters)
    }

    /// States reachable from `q` in one step (the paper's R_q), ascending.
    pub fn successors(&self, q: usize) -> Result<Vec<usize>, DfaError> {
        let mut s: Vec<usize> = self.edges(q)?.iter().map(|e| e.target).collect();
        s.sort_unstable();
        s.dedup();
        Ok(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn simple_shapes() {
        let d = Dfa::parse("F a").unwrap();
        assert_eq!(d.num_states(), 2);
        assert_eq!(d.sink(), None);
        assert!(!d.accepts(&[]) && !d.accepts(&[0, 0]) && d.accepts(&[0, 1, 0]));
        let d = Dfa::parse("a U b").unwrap(); // a = bit 0, b = bit 1
        assert_eq!(d.num_states(), 3);
        assert!(d.sink().is_some());
        assert!(d.accepts(&[1, 1, 2]) && !d.accepts(&[1, 0, 2]));
        // Good prefixes exactly: not just informative ones.
        let d = Dfa::parse("F a | F !a").unwrap();
        assert_eq!(d.num_states(), 1);
        assert!(d.accepts(&[]));
        // `X a | X !a` holds on every infinite word, so even the empty word is a good prefix
        // (although no word shorter than two letters is informative).
        let d = Dfa::parse("X a | X !a").unwrap();
        assert_eq!(d.num_states(), 1);
        assert!(d.accepts(&[]));
        // `a & X (b | !b)` is settled by its first letter.
        let d = Dfa::parse("a & X (b | !b)").unwrap();
        assert!(!d.accepts(&[]) && d.accepts(&[1]) && !d.accepts(&[2]));
        let d = Dfa::parse("false").unwrap();
        assert_eq!((d.num_states(), d.sink()), (1, Some(0)));
        assert!(d.accepting_states().is_empty());
        let d = Dfa::parse("true").unwrap();
        assert!(d.accepts(&[]));
    }

    #[test]
    fn cycles_in_cosafe_automata() {
        // F(a & X b): after a, a non-b letter goes back to waiting unless it is itself an a.
        let d = Dfa::parse("F (a & X b)").unwrap();
        assert_eq!(d.num_states(), 3);
        assert!(d.accepts(&[1, 2]) && d.accepts(&[1, 0, 1, 3]) && !d.accepts(&[1, 0, 2]));
    }

    #[test]
    fn out_of_range_is_an_error() {
        let d = Dfa::parse("F a").unwrap();
        assert!(matches!(
            d.step(7, 0),
            Err(DfaError::StateOutOfRange { state: 7, count: 2 })
        ));
        assert!(Dfa::parse("G a").is_err());
    }
}
