//! Co-safe LTL: the syntax tree ([`Formula`]), Spot-compatible parser and printer, negation
//! normal form with the syntactic co-safety check ([`CoSafe`]), and a direct finite-trace
//! evaluator used as a test oracle ([`eval`]). Translation to automata lives in [`crate::dfa`].

pub mod ast;
pub mod cosafe;
pub mod eval;
pub mod lexer;
pub mod parser;
pub mod printer;

pub use ast::{Binary, Formula, FormulaKind, Span, Unary};
pub use cosafe::{CoSafe, Nnf, NnfArena, NodeId};
pub use parser::{parse, parse_with_propositions, MAX_DEPTH, MAX_HEIGHT};

use thiserror::Error;

/// Everything that can be wrong with a formula. Every variant carries the byte span of the
/// offending text (see [`LtlError::span`]).
#[derive(Clone, Debug, PartialEq, Eq, Error)]
pub enum LtlError {
    /// A character that cannot start a token.
    #[error("unexpected character '{ch}' at {}", span.start)]
    UnexpectedChar {
        /// The character.
        ch: char,
        /// Where it is.
        span: Span,
    },
    /// A double-quoted proposition without its closing quote.
    #[error("unterminated quoted proposition starting at {}", span.start)]
    UnterminatedString {
        /// From the opening quote to the end of the input.
        span: Span,
    },
    /// `""`.
    #[error("empty quoted proposition at {}", span.start)]
    EmptyProposition {
        /// The two quotes.
        span: Span,
    },
    /// An operand is missing.
    #[error("expected a formula after {after} at {}, found {found}", span.start)]
    ExpectedFormula {
        /// The token before the gap (quoted) or "the start of the input".
        after: String,
        /// What was found instead (quoted token or "end of input").
        found: String,
        /// Where the operand should start.
        span: Span,
    },
    /// A `(` without its `)`.
    #[error("expected ')' to close the '(' at {}, found {found} at {}", open.start, span.start)]
    UnclosedParen {
        /// The opening parenthesis.
        open: Span,
        /// What was found instead.
        found: String,
        /// Where the `)` was expected.
        span: Span,
    },
    /// Text after a complete formula.
    #[error("unexpected {found} at {} after a complete formula", span.start)]
    TrailingInput {
        /// The first extra token (quoted).
        found: String,
        /// Its span.
        span: Span,
    },
    /// Nesting deeper than [`MAX_DEPTH`].
    #[error("formula nests deeper than {limit} levels at {}", span.start)]
    TooDeep {
        /// The limit.
        limit: usize,
        /// The node that went over it.
        span: Span,
    },
    /// A tree taller than [`parser::MAX_HEIGHT`] (a chain of that many operators).
    #[error("formula tree is taller than {limit} levels at {} (a chain of more than {limit} operators)", span.start)]
    TooTall {
        /// The limit.
        limit: usize,
        /// The node that went over it.
        span: Span,
    },
    /// A proposition that is not one of the known ones (the scenario's regions).
    #[error("unknown proposition '{name}' at {span}: not a region of the scenario (known: {})", known.join(", "))]
    UnknownProposition {
        /// The unknown name.
        name: String,
        /// Its occurrence.
        span: Span,
        /// The known names.
        known: Vec<String>,
    },
    /// The formula is not syntactically co-safe.
    #[error("'{subformula}' at {span} is not co-safe: {reason}; a co-safe task must be satisfied by a finite prefix")]
    NotCoSafe {
        /// The offending subformula (source text, reprinted).
        subformula: String,
        /// Its span.
        span: Span,
        /// Why it is not a guarantee.
        reason: String,
    },
}

impl LtlError {
    /// The byte span of the offending input.
    pub fn span(&self) -> Option<Span> {
        Some(match self {
            LtlError::UnexpectedChar { span, .. }
            | LtlError::UnterminatedString { span }
            | LtlError::EmptyProposition { span }
            | LtlError::ExpectedFormula { span, .. }
            | LtlError::UnclosedParen { span, .. }
            | LtlError::TrailingInput { span, .. }
            | LtlError::TooDeep { span, .. }
            | LtlError::TooTall { span, .. }
            | LtlError::UnknownProposition { span, .. }
            | LtlError::NotCoSafe { span, .. } => *span,
        })
    }
}

impl Formula {
    /// Parses Spot/paper syntax; see [`parser`].
    pub fn parse(text: &str) -> Result<Formula, LtlError> {
        parse(text)
    }

    /// Checks syntactic co-safety and converts to NNF; see [`cosafe`].
    pub fn cosafe(&self) -> Result<CoSafe, LtlError> {
        CoSafe::new(self)
    }

    /// Whether the formula is syntactically co-safe.
    pub fn is_cosafe(&self) -> bool {
        CoSafe::new(self).is_ok()
    }
}
