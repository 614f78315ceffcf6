//! The LTL syntax tree: [`Formula`] nodes carrying the byte [`Span`] of the text they were parsed
//! from. Equality ignores spans, so a printed-and-reparsed formula compares equal to the original.

use std::collections::BTreeSet;
use std::fmt;

/// A half-open byte range `start..end` into the parsed text.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Span {
    /// First byte of the range.
    pub start: usize,
    /// One past the last byte of the range.
    pub end: usize,
}

impl Span {
    /// The range `start..end`.
    pub fn new(start: usize, end: usize) -> Self {
        Span { start, end }
    }

    /// The smallest range covering both `self` and `other`.
    pub fn join(self, other: Span) -> Span {
        Span::new(self.start.min(other.start), self.end.max(other.end))
    }
}

impl fmt::Display for Span {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}..{}", self.start, self.end)
    }
}

/// Prefix operators.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Unary {
    /// `!`, negation.
    Not,
    /// `X`, next.
    Next,
    /// `F`, eventually.
    Finally,
    /// `G`, always.
    Globally,
}

/// Binary operators.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Binary {
    /// `&`, conjunction.
    And,
    /// `|`, disjunction.
    Or,
    /// `->`, implication.
    Implies,
    /// `<->`, equivalence.
    Equiv,
    /// `U`, (strong) until.
    Until,
    /// `R`, (weak) release.
    Release,
    /// `W`, weak until.
    WeakUntil,
    /// `M`, strong release.
    StrongRelease,
}

impl Unary {
    /// The operator's canonical (Spot) spelling.
    pub fn symbol(self) -> &'static str {
        match self {
            Unary::Not => "!",
            Unary::Next => "X",
            Unary::Finally => "F",
            Unary::Globally => "G",
        }
    }
}

impl Binary {
    /// The operator's canonical (Spot) spelling.
    pub fn symbol(self) -> &'static str {
        match self {
            Binary::And => "&",
            Binary::Or => "|",
            Binary::Implies => "->",
            Binary::Equiv => "<->",
            Binary::Until => "U",
            Binary::Release => "R",
            Binary::WeakUntil => "W",
            Binary::StrongRelease => "M",
        }
    }

    /// Binding strength: larger binds tighter (`->`/`<->` 1, `|` 2, `&` 3, `U R W M` 4).
    pub fn precedence(self) -> u8 {
        match self {
            Binary::Implies | Binary::Equiv => 1,
            Binary::Or => 2,
            Binary::And => 3,
            Binary::Until | Binary::Release | Binary::WeakUntil | Binary::StrongRelease => 4,
        }
    }

    /// Whether chains of this operator group to the right (`a U b U c` = `a U (b U c)`).
    pub fn right_assoc(self) -> bool {
        !matches!(self, Binary::And | Binary::Or)
    }
}

/// The shape of a formula node.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub enum FormulaKind {
    /// `true` / `1`.
    True,
    /// `false` / `0`.
    False,
    /// An atomic proposition (a region name).
    Prop(String),
    /// A prefix operator applied to a subformula.
    Unary(Unary, Box<Formula>),
    /// A binary operator applied to two subformulas.
    Binary(Binary, Box<Formula>, Box<Formula>),
}

/// An LTL formula with the source span of every node.
#[derive(Clone, Debug)]
pub struct Formula {
    /// The node's operator and children.
    pub kind: FormulaKind,
    /// Where the node was parsed from (zero for constructed formulas).
    pub span: Span,
}

impl PartialEq for Formula {
    fn eq(&self, other: &Self) -> bool {
        self.kind == other.kind
    }
}

impl Eq for Formula {}

impl std::hash::Hash for Formula {
    fn hash<H: std::hash::Hasher>(&self, state: &mut H) {
        self.kind.hash(state);
    }
}

impl Formula {
    /// A node with the given kind and span.
    pub fn new(kind: FormulaKind, span: Span) -> Self {
        Formula { kind, span }
    }

    /// The constant `true`.
    pub fn tt() -> Self {
        Formula::new(FormulaKind::True, Span::default())
    }

    /// The constant `false`.
    pub fn ff() -> Self {
        Formula::new(FormulaKind::False, Span::default())
    }

    /// The atomic proposition `name`.
    pub fn prop(name: impl Into<String>) -> Self {
        Formula::new(FormulaKind::Prop(name.into()), Span::default())
    }

    /// `op f`.
    pub fn unary(op: Unary, f: Formula) -> Self {
        Formula::new(FormulaKind::Unary(op, Box::new(f)), Span::default())
    }

    /// `a op b`.
    pub fn binary(op: Binary, a: Formula, b: Formula) -> Self {
        Formula::new(
            FormulaKind::Binary(op, Box::new(a), Box::new(b)),
            Span::default(),
        )
    }

    /// Height of the tree (a leaf has height 1).
    pub fn height(&self) -> usize {
        match &self.kind {
            FormulaKind::True | FormulaKind::False | FormulaKind::Prop(_) => 1,
            FormulaKind::Unary(_, a) => 1 + a.height(),
            FormulaKind::Binary(_, a, b) => 1 + a.height().max(b.height()),
        }
    }

    /// Number of nodes.
    pub fn size(&self) -> usize {
        match &self.kind {
            FormulaKind::True | FormulaKind::False | FormulaKind::Prop(_) => 1,
            FormulaKind::Unary(_, a) => 1 + a.size(),
            FormulaKind::Binary(_, a, b) => 1 + a.size() + b.size(),
        }
    }

    /// The atomic propositions occurring in the formula, sorted.
    pub fn propositions(&self) -> BTreeSet<String> {
        let mut out = BTreeSet::new();
        self.visit_props(&mut |name, _| {
            out.insert(name.to_string());
        });
        out
    }

    /// Calls `f(name, span)` for every occurrence of an atomic proposition, left to right.
    pub fn visit_props(&self, f: &mut impl FnMut(&str, Span)) {
        match &self.kind {
            FormulaKind::True | FormulaKind::False => {}
            FormulaKind::Prop(p) => f(p, self.span),
            FormulaKind::Unary(_, a) => a.visit_props(f),
            FormulaKind::Binary(_, a, b) => {
                a.visit_props(f);
                b.visit_props(f);
            }
        }
    }
}
