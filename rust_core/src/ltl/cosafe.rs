//! Negation normal form and the syntactic co-safety (guarantee) check.
//!
//! [`CoSafe::new`] pushes negations to the literals (`!G a` = `F !a`, `!(a W b)` = `!a M !b`,
//! `!(a R b)` = `!a U !b`, ...), folds constants, and accepts the formula iff the result uses only
//! literals, `&`, `|`, `X`, `F`, `U` and `M`: Spot's syntactic guarantee class (Manna and
//! Pnueli's guarantee formulas), whose models all have a finite good prefix. A remaining `G`, `R`
//! or `W` is reported with the source span of the subformula it came from.
//!
//! Nodes are hash-consed in an arena ([`NnfArena`]): equal subformulas share one id, and every
//! child id is smaller than its parent's, so a pass over ids in increasing order is bottom-up.

use std::collections::HashMap;

use super::ast::{Binary, Formula, FormulaKind, Span, Unary};
use super::LtlError;

/// Index of a node in an [`NnfArena`].
pub type NodeId = u32;

/// A node of a formula in negation normal form.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Nnf {
    /// `true`.
    True,
    /// `false`.
    False,
    /// Proposition `prop` (index into [`NnfArena::props`]) if `positive`, else its negation.
    Lit {
        /// Proposition index.
        prop: u32,
        /// `false` for a negated literal.
        positive: bool,
    },
    /// Conjunction.
    And(NodeId, NodeId),
    /// Disjunction.
    Or(NodeId, NodeId),
    /// Next.
    Next(NodeId),
    /// Eventually.
    Finally(NodeId),
    /// Always (never in a co-safe formula).
    Globally(NodeId),
    /// Until.
    Until(NodeId, NodeId),
    /// Release (never in a co-safe formula).
    Release(NodeId, NodeId),
    /// Weak until (never in a co-safe formula).
    WeakUntil(NodeId, NodeId),
    /// Strong release.
    StrongRelease(NodeId, NodeId),
}

/// Hash-consed NNF nodes over a fixed, sorted list of propositions.
#[derive(Clone, Debug)]
pub struct NnfArena {
    nodes: Vec<Nnf>,
    index: HashMap<Nnf, NodeId>,
    props: Vec<String>,
    /// For safety-only nodes (G, R, W): the source subformula text and span they came from.
    origin: HashMap<NodeId, (String, Span)>,
}

impl NnfArena {
    /// An empty arena over `props` (indices follow this order).
    pub fn new(props: Vec<String>) -> Self {
        NnfArena {
            nodes: Vec::new(),
            index: HashMap::new(),
            props,
            origin: HashMap::new(),
        }
    }

    /// The propositions, indexed by [`Nnf::Lit::prop`].
    pub fn props(&self) -> &[String] {
        &self.props
    }

    /// The node with id `id`.
    pub fn node(&self, id: NodeId) -> Nnf {
        self.nodes[id as usize]
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Whether the arena has no nodes.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    fn intern(&mut self, n: Nnf) -> NodeId {
        if let Some(&id) = self.index.get(&n) {
            return id;
        }
        let id = self.nodes.len() as NodeId;
        self.nodes.push(n);
        self.index.insert(n, id);
        id
    }

    /// Interns `n` after constant folding (`a & true` = `a`, `F false` = `false`, `a U true` =
    /// `true`, `true R b` = `b`, ...). Equal operands of `&`/`|` collapse.
    pub fn mk(&mut self, n: Nnf) -> NodeId {
        use Nnf::*;
        let t = self.intern(True);
        let f = self.intern(False);
        let folded = match n {
            And(a, b) if a == f || b == f => False,
            And(a, b) if a == t => return b,
            And(a, b) if b == t || a == b => return a,
            Or(a, b) if a == t || b == t => True,
            Or(a, b) if a == f => return b,
            Or(a, b) if b == f || a == b => return a,
            Next(a) | Finally(a) | Globally(a) if a == t || a == f => return a,
            Until(_, b) | WeakUntil(_, b) | Release(_, b) if b == t || b == f => return b,
            Until(a, b) if a == f => return b,
            Until(a, b) if a == t => return self.mk(Finally(b)),
            WeakUntil(a, b) if a == f => return b,
            WeakUntil(a, _) if a == t => True,
            Release(a, b) if a == t => return b,
            Release(a, b) if a == f => return self.mk(Globally(b)),
            StrongRelease(a, b) if a == f || b == f => False,
            StrongRelease(a, b) if a == t => return b,
            StrongRelease(a, b) if b == t => return self.mk(Finally(a)),
            other => other,
        };
        // Keep `And`/`Or` operands in id order so that `a & b` and `b & a` share a node.
        let folded = match folded {
            And(a, b) if a > b => And(b, a),
            Or(a, b) if a > b => Or(b, a),
            other => other,
        };
        self.intern(folded)
    }

    /// Converts `f` (negated when `positive` is false) to NNF; propositions must be in
    /// [`Self::props`].
    pub fn from_formula(&mut self, f: &Formula, positive: bool) -> NodeId {
        use Nnf::*;
        let node = match &f.kind {
            FormulaKind::True => {
                if positive {
                    True
                } else {
                    False
                }
            }
            FormulaKind::False => {
                if positive {
                    False
                } else {
                    True
                }
            }
            FormulaKind::Prop(p) => {
                let prop = self
                    .props
                    .iter()
                    .position(|q| q == p)
                    .expect("arena built over the formula's propositions")
                    as u32;
                Lit { prop, positive }
            }
            FormulaKind::Unary(op, a) => match (op, positive) {
                (Unary::Not, _) => {
                    let id = self.from_formula(a, !positive);
                    self.note_origin(id, f);
                    return id;
                }
                (Unary::Next, _) => Next(self.from_formula(a, positive)),
                (Unary::Finally, true) | (Unary::Globally, false) => {
                    Finally(self.from_formula(a, positive))
                }
                (Unary::Globally, true) | (Unary::Finally, false) => {
                    Globally(self.from_formula(a, positive))
                }
            },
            FormulaKind::Binary(op, a, b) => {
                let (op, la, lb) = match (op, positive) {
                    (Binary::And, true) | (Binary::Or, false) => (Binary::And, positive, positive),
                    (Binary::Or, true) | (Binary::And, false) => (Binary::Or, positive, positive),
                    (Binary::Implies, true) => (Binary::Or, false, true),
                    (Binary::Implies, false) => (Binary::And, true, false),
                    (Binary::Equiv, _) => {
                        // a <-> b = (a & b) | (!a & !b);  !(a <-> b) = (a & !b) | (!a & b).
                        let pa = self.from_formula(a, true);
                        let na = self.from_formula(a, false);
                        let pb = self.from_formula(b, positive);
                        let nb = self.from_formula(b, !positive);
                        let l = self.mk(And(pa, pb));
                        let r = self.mk(And(na, nb));
                        return self.mk(Or(l, r));
                    }
                    (Binary::Until, true) | (Binary::Release, false) => {
                        (Binary::Until, positive, positive)
                    }
                    (Binary::Release, true) | (Binary::Until, false) => {
                        (Binary::Release, positive, positive)
                    }
                    (Binary::WeakUntil, true) | (Binary::StrongRelease, false) => {
                        (Binary::WeakUntil, positive, positive)
                    }
                    (Binary::StrongRelease, true) | (Binary::WeakUntil, false) => {
                        (Binary::StrongRelease, positive, positive)
                    }
                };
                let x = self.from_formula(a, la);
                let y = self.from_formula(b, lb);
                match op {
                    Binary::And => And(x, y),
                    Binary::Or => Or(x, y),
                    Binary::Until => Until(x, y),
                    Binary::Release => Release(x, y),
                    Binary::WeakUntil => WeakUntil(x, y),
                    Binary::StrongRelease => StrongRelease(x, y),
                    Binary::Implies | Binary::Equiv => unreachable!("rewritten above"),
                }
            }
        };
        let id = self.mk(node);
        self.note_origin(id, f);
        id
    }

    /// Remembers `f` as the source of safety node `id`, preferring the outermost enclosing text.
    fn note_origin(&mut self, id: NodeId, f: &Formula) {
        if !matches!(
            self.node(id),
            Nnf::Globally(_) | Nnf::Release(..) | Nnf::WeakUntil(..)
        ) {
            return;
        }
        let replace = match self.origin.get(&id) {
            None => true,
            Some((_, old)) => f.span.start <= old.start && old.end <= f.span.end && *old != f.span,
        };
        if replace {
            self.origin.insert(id, (f.to_string(), f.span));
        }
    }

    /// The first G/R/W node reachable from `root` (pre-order), if any.
    pub fn first_safety_node(&self, root: NodeId) -> Option<NodeId> {
        use Nnf::*;
        match self.node(root) {
            True | False | Lit { .. } => None,
            Globally(_) | Release(..) | WeakUntil(..) => Some(root),
            Next(a) | Finally(a) => self.first_safety_node(a),
            And(a, b) | Or(a, b) | Until(a, b) | StrongRelease(a, b) => self
                .first_safety_node(a)
                .or_else(|| self.first_safety_node(b)),
        }
    }

    /// Writes node `id` in Spot syntax (used for NNF printing and error messages).
    pub fn to_formula(&self, id: NodeId) -> Formula {
        use Nnf::*;
        let u = |op, a| Formula::unary(op, self.to_formula(a));
        let b = |op, x, y| Formula::binary(op, self.to_formula(x), self.to_formula(y));
        match self.node(id) {
            True => Formula::tt(),
            False => Formula::ff(),
            Lit { prop, positive } => {
                let p = Formula::prop(self.props[prop as usize].clone());
                if positive {
                    p
                } else {
                    Formula::unary(Unary::Not, p)
                }
            }
            And(x, y) => b(Binary::And, x, y),
            Or(x, y) => b(Binary::Or, x, y),
            Next(a) => u(Unary::Next, a),
            Finally(a) => u(Unary::Finally, a),
            Globally(a) => u(Unary::Globally, a),
            Until(x, y) => b(Binary::Until, x, y),
            Release(x, y) => b(Binary::Release, x, y),
            WeakUntil(x, y) => b(Binary::WeakUntil, x, y),
            StrongRelease(x, y) => b(Binary::StrongRelease, x, y),
        }
    }
}

/// A syntactically co-safe formula in negation normal form, ready for translation.
#[derive(Clone, Debug)]
pub struct CoSafe {
    arena: NnfArena,
    root: NodeId,
}

impl CoSafe {
    /// Converts `f` to NNF and checks that it is syntactically co-safe.
    pub fn new(f: &Formula) -> Result<CoSafe, LtlError> {
        let props: Vec<String> = f.propositions().into_iter().collect();
        let mut arena = NnfArena::new(props);
        let root = arena.from_formula(f, true);
        if let Some(bad) = arena.first_safety_node(root) {
            let (text, span) = arena
                .origin
                .get(&bad)
                .cloned()
                .unwrap_or_else(|| (arena.to_formula(bad).to_string(), f.span));
            let nnf = arena.to_formula(bad).to_string();
            let reason = match arena.node(bad) {
                Nnf::Globally(_) => "it requires something to hold forever (G)",
                Nnf::Release(..) => "'R' may require its right operand to hold forever",
                _ => "'W' is also satisfied by a run that never reaches its right operand",
            };
            let reason = if nnf == text {
                reason.to_string()
            } else {
                format!("it means '{nnf}' once negations are pushed inward, and {reason}")
            };
            return Err(LtlError::NotCoSafe {
                subformula: text,
                span,
                reason,
            });
        }
        Ok(CoSafe { arena, root })
    }

    /// The NNF node arena.
    pub fn arena(&self) -> &NnfArena {
        &self.arena
    }

    /// The root node.
    pub fn root(&self) -> NodeId {
        self.root
    }

    /// The propositions, sorted; letter bit `i` stands for `props()[i]`.
    pub fn props(&self) -> &[String] {
        self.arena.props()
    }

    /// The NNF as a formula (spans zero).
    pub fn to_formula(&self) -> Formula {
        self.arena.to_formula(self.root)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ltl::parse;

    fn nnf(s: &str) -> String {
        CoSafe::new(&parse(s).unwrap())
            .unwrap()
            .to_formula()
            .to_string()
    }

    fn rejects(s: &str) -> (String, Span, String) {
        match CoSafe::new(&parse(s).unwrap()) {
            Err(LtlError::NotCoSafe {
                subformula,
                span,
                reason,
            }) => (subformula, span, reason),
            other => panic!("{s}: expected NotCoSafe, got {other:?}"),
        }
    }

    #[test]
    fn negations_are_pushed_to_literals() {
        assert_eq!(nnf("!G a"), "F !a");
        assert_eq!(nnf("!(a W b)"), "!a M !b");
        assert_eq!(nnf("!(a R b)"), "!a U !b");
        assert_eq!(nnf("G a -> F b"), "F !a | F b");
        assert_eq!(nnf("!X !a"), "X a");
        assert_eq!(nnf("true U a"), "F a");
        assert_eq!(nnf("a & true"), "a");
        assert_eq!(nnf("F a & F a"), "F a");
        assert_eq!(nnf("G true & F a"), "F a");
    }

    #[test]
    fn safety_operators_are_rejected_with_their_source() {
        let (sub, span, reason) = rejects("F a & G b");
        assert_eq!(sub, "G b");
        assert_eq!(span, Span::new(6, 9));
        assert!(reason.contains("forever"), "{reason}");
        let (sub, span, reason) = rejects("F a | !(F b)");
        assert_eq!(sub, "!F b");
        assert_eq!(span, Span::new(6, 12));
        assert!(reason.contains("G !b"), "{reason}");
        let (sub, _, _) = rejects("a W b");
        assert_eq!(sub, "a W b");
        let (sub, _, _) = rejects("X (a R b)");
        assert_eq!(sub, "a R b");
        let (sub, _, _) = rejects("!(a U b)");
        assert_eq!(sub, "!(a U b)");
        let e = CoSafe::new(&parse("G a").unwrap()).unwrap_err();
        assert!(e.to_string().contains("finite prefix"), "{e}");
    }

    #[test]
    fn guarantee_forms_are_accepted() {
        for s in [
            "F a",
            "a U b",
            "a M b",
            "X a",
            "!G a",
            "!(a W b)",
            "!(a R b)",
            "G a -> F b",
            "(a <-> b) U c",
            "true",
            "false",
            "F (a & X F b)",
        ] {
            assert!(CoSafe::new(&parse(s).unwrap()).is_ok(), "{s}");
        }
    }
}
