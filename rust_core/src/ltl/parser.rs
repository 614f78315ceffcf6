//! Recursive-descent parser with Spot's precedence. From loosest to tightest: `->` and `<->`
//! (right-associative), `|`, `&` (left-associative), the binary temporal operators `U R W M`
//! (right-associative), then the prefix operators `! X F G`.
//!
//! Nesting depth (parentheses, prefix operators, right-associative chains: the parser's own
//! recursion) is capped at [`MAX_DEPTH`], and the tree height (which a flat left-associative chain
//! such as `a & a & …` grows without nesting) at [`MAX_HEIGHT`], so that no input can exhaust the
//! stack, here or in the recursive passes that follow.

use super::ast::{Binary, Formula, FormulaKind, Span, Unary};
use super::lexer::{tokenize, Tok, Token};
use super::LtlError;

/// Largest accepted nesting depth.
pub const MAX_DEPTH: usize = 256;
/// Largest accepted tree height (a flat chain of `&` or `|` of this many terms parses).
pub const MAX_HEIGHT: usize = 2048;

/// Parses `text` into a formula.
pub fn parse(text: &str) -> Result<Formula, LtlError> {
    let tokens = tokenize(text)?;
    let mut p = Parser {
        text,
        tokens,
        pos: 0,
    };
    let (f, _) = p.level0(0)?;
    if let Some(t) = p.peek() {
        return Err(LtlError::TrailingInput {
            found: p.describe(t),
            span: t.span,
        });
    }
    Ok(f)
}

/// Parses `text` and checks that every proposition is one of `known` (e.g. the scenario's
/// region names); the first unknown one is reported with its span.
pub fn parse_with_propositions(text: &str, known: &[String]) -> Result<Formula, LtlError> {
    let f = parse(text)?;
    let mut err = None;
    f.visit_props(&mut |name, span| {
        if err.is_none() && !known.iter().any(|k| k == name) {
            err = Some(LtlError::UnknownProposition {
                name: name.to_string(),
                span,
                known: known.to_vec(),
            });
        }
    });
    match err {
        Some(e) => Err(e),
        None => Ok(f),
    }
}

struct Parser<'a> {
    text: &'a str,
    tokens: Vec<Token>,
    pos: usize,
}

type Parsed = (Formula, usize);

impl Parser<'_> {
    fn peek(&self) -> Option<&Token> {
        self.tokens.get(self.pos)
    }

    fn describe(&self, t: &Token) -> String {
        format!("'{}'", &self.text[t.span.start..t.span.end])
    }

    fn end_span(&self) -> Span {
        Span::new(self.text.len(), self.text.len())
    }

    fn check_depth(&self, depth: usize, span: Span) -> Result<(), LtlError> {
        if depth > MAX_DEPTH {
            Err(LtlError::TooDeep {
                limit: MAX_DEPTH,
                span,
            })
        } else {
            Ok(())
        }
    }

    fn check_height(&self, height: usize, span: Span) -> Result<(), LtlError> {
        if height > MAX_HEIGHT {
            Err(LtlError::TooTall {
                limit: MAX_HEIGHT,
                span,
            })
        } else {
            Ok(())
        }
    }

    fn binary(&self, op: Binary, a: Parsed, b: Parsed) -> Result<Parsed, LtlError> {
        let span = a.0.span.join(b.0.span);
        let h = 1 + a.1.max(b.1);
        self.check_height(h, span)?;
        Ok((
            Formula::new(FormulaKind::Binary(op, Box::new(a.0), Box::new(b.0)), span),
            h,
        ))
    }

    /// Parses an operand after operator token `after` (or at the start when `None`).
    fn operand(
        &mut self,
        after: Option<&Token>,
        depth: usize,
        sub: fn(&mut Self, usize) -> Result<Parsed, LtlError>,
    ) -> Result<Parsed, LtlError> {
        if self.peek().is_none() || matches!(self.peek().map(|t| &t.tok), Some(Tok::RParen)) {
            let (found, span) = match self.peek() {
                Some(t) => (self.describe(t), t.span),
                None => ("end of input".to_string(), self.end_span()),
            };
            let after = match after {
                Some(t) => self.describe(t),
                None => "the start of the input".to_string(),
            };
            return Err(LtlError::ExpectedFormula { after, found, span });
        }
        sub(self, depth)
    }

    fn take_if(&mut self, pred: impl Fn(&Tok) -> Option<Binary>) -> Option<(Binary, Token)> {
        let t = self.peek()?;
        let op = pred(&t.tok)?;
        let t = t.clone();
        self.pos += 1;
        Some((op, t))
    }

    fn level0(&mut self, depth: usize) -> Result<Parsed, LtlError> {
        let lhs = self.operand(None, depth, Self::or)?;
        let op = self.take_if(|t| match t {
            Tok::Implies => Some(Binary::Implies),
            Tok::Equiv => Some(Binary::Equiv),
            _ => None,
        });
        match op {
            None => Ok(lhs),
            Some((op, t)) => {
                self.check_depth(depth + 1, t.span)?;
                let rhs = self.operand(Some(&t), depth + 1, Self::level0)?;
                self.binary(op, lhs, rhs)
            }
        }
    }

    fn or(&mut self, depth: usize) -> Result<Parsed, LtlError> {
        let mut lhs = self.and(depth)?;
        while let Some((op, t)) = self.take_if(|t| (*t == Tok::Or).then_some(Binary::Or)) {
            let rhs = self.operand(Some(&t), depth, Self::and)?;
            lhs = self.binary(op, lhs, rhs)?;
        }
        Ok(lhs)
    }

    fn and(&mut self, depth: usize) -> Result<Parsed, LtlError> {
        let mut lhs = self.temporal(depth)?;
        while let Some((op, t)) = self.take_if(|t| (*t == Tok::And).then_some(Binary::And)) {
            let rhs = self.operand(Some(&t), depth, Self::temporal)?;
            lhs = self.binary(op, lhs, rhs)?;
        }
        Ok(lhs)
    }

    fn temporal(&mut self, depth: usize) -> Result<Parsed, LtlError> {
        let lhs = self.unary(depth)?;
        let op = self.take_if(|t| match t {
            Tok::Until => Some(Binary::Until),
            Tok::Release => Some(Binary::Release),
            Tok::WeakUntil => Some(Binary::WeakUntil),
            Tok::StrongRelease => Some(Binary::StrongRelease),
            _ => None,
        });
        match op {
            None => Ok(lhs),
            Some((op, t)) => {
                self.check_depth(depth + 1, t.span)?;
                let rhs = self.operand(Some(&t), depth + 1, Self::temporal)?;
                self.binary(op, lhs, rhs)
            }
        }
    }

    fn unary(&mut self, depth: usize) -> Result<Parsed, LtlError> {
        let Some(t) = self.peek().cloned() else {
            // Callers check for an operand first; keep a typed error regardless.
            return Err(LtlError::ExpectedFormula {
                after: "an operator".into(),
                found: "end of input".into(),
                span: self.end_span(),
            });
        };
        let op = match t.tok {
            Tok::Not => Some(Unary::Not),
            Tok::Next => Some(Unary::Next),
            Tok::Finally => Some(Unary::Finally),
            Tok::Globally => Some(Unary::Globally),
            _ => None,
        };
        if let Some(op) = op {
            self.pos += 1;
            self.check_depth(depth + 1, t.span)?;
            let (a, h) = self.operand(Some(&t), depth + 1, Self::unary)?;
            let span = t.span.join(a.span);
            self.check_height(h + 1, span)?;
            return Ok((
                Formula::new(FormulaKind::Unary(op, Box::new(a)), span),
                h + 1,
            ));
        }
        self.primary(depth, t)
    }

    fn primary(&mut self, depth: usize, t: Token) -> Result<Parsed, LtlError> {
        self.pos += 1;
        let leaf = |k| Ok((Formula::new(k, t.span), 1));
        match &t.tok {
            Tok::True => leaf(FormulaKind::True),
            Tok::False => leaf(FormulaKind::False),
            Tok::Ident(name) => leaf(FormulaKind::Prop(name.clone())),
            Tok::LParen => {
                self.check_depth(depth + 1, t.span)?;
                let (mut inner, h) = self.operand(Some(&t), depth + 1, Self::level0)?;
                match self.peek().cloned() {
                    Some(Token {
                        tok: Tok::RParen,
                        span,
                    }) => {
                        self.pos += 1;
                        inner.span = t.span.join(span);
                        Ok((inner, h))
                    }
                    other => {
                        let (found, span) = match other {
                            Some(o) => (self.describe(&o), o.span),
                            None => ("end of input".to_string(), self.end_span()),
                        };
                        Err(LtlError::UnclosedParen {
                            open: t.span,
                            found,
                            span,
                        })
                    }
                }
            }
            _ => {
                // A binary operator or ')' where an operand was expected.
                let before = self
                    .pos
                    .checked_sub(2)
                    .and_then(|i| self.tokens.get(i).cloned());
                let after = match before {
                    Some(b) => self.describe(&b),
                    None => "the start of the input".to_string(),
                };
                Err(LtlError::ExpectedFormula {
                    after,
                    found: self.describe(&t),
                    span: t.span,
                })
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ltl::ast::Binary::*;
    use crate::ltl::ast::Unary::*;

    fn p(s: &str) -> Formula {
        Formula::prop(s)
    }

    #[test]
    fn precedence_matches_spot() {
        // a | b & c  ==  a | (b & c)
        assert_eq!(
            parse("a | b & c").unwrap(),
            Formula::binary(Or, p("a"), Formula::binary(And, p("b"), p("c")))
        );
        // !a U b & c  ==  ((!a) U b) & c
        assert_eq!(
            parse("!a U b & c").unwrap(),
            Formula::binary(
                And,
                Formula::binary(Until, Formula::unary(Not, p("a")), p("b")),
                p("c")
            )
        );
        // a U b U c == a U (b U c); a -> b -> c == a -> (b -> c)
        assert_eq!(
            parse("a U b R c").unwrap(),
            Formula::binary(Until, p("a"), Formula::binary(Release, p("b"), p("c")))
        );
        assert_eq!(
            parse("a -> b <-> c").unwrap(),
            Formula::binary(Implies, p("a"), Formula::binary(Equiv, p("b"), p("c")))
        );
        // a & b & c == (a & b) & c
        assert_eq!(
            parse("a & b & c").unwrap(),
            Formula::binary(And, Formula::binary(And, p("a"), p("b")), p("c"))
        );
        // F a U b == (F a) U b
        assert_eq!(
            parse("F a U b").unwrap(),
            Formula::binary(Until, Formula::unary(Finally, p("a")), p("b"))
        );
    }

    #[test]
    fn paper_unicode_equals_ascii() {
        let u = parse("(◇ l1) ∧ (¬ (l3 ∨ l4) U l1) ∧ □ ○ l2 → l5").unwrap();
        let a = parse("(F l1) & (!(l3 | l4) U l1) & G X l2 -> l5").unwrap();
        assert_eq!(u, a);
    }

    #[test]
    fn spans_point_at_the_text() {
        let f = parse("  F (a & b)").unwrap();
        assert_eq!(f.span, Span::new(2, 11));
        let FormulaKind::Unary(_, inner) = &f.kind else {
            panic!("not unary")
        };
        assert_eq!(inner.span, Span::new(4, 11));
    }

    #[test]
    fn errors_say_what_was_expected() {
        let e = parse("F a & G b &").unwrap_err();
        assert_eq!(
            e.to_string(),
            "expected a formula after '&' at 11, found end of input"
        );
        assert_eq!(e.span(), Some(Span::new(11, 11)));
        let e = parse("a & | b").unwrap_err();
        assert!(
            matches!(&e, LtlError::ExpectedFormula { span, .. } if *span == Span::new(4, 5)),
            "{e}"
        );
        let e = parse("(a & b").unwrap_err();
        assert!(
            matches!(&e, LtlError::UnclosedParen { open, .. } if *open == Span::new(0, 1)),
            "{e}"
        );
        let e = parse("a b").unwrap_err();
        assert!(
            matches!(&e, LtlError::TrailingInput { span, .. } if *span == Span::new(2, 3)),
            "{e}"
        );
        assert!(matches!(parse(""), Err(LtlError::ExpectedFormula { .. })));
        assert!(matches!(parse("()"), Err(LtlError::ExpectedFormula { .. })));
    }

    #[test]
    fn unknown_propositions_are_named() {
        let known = vec!["l1".to_string(), "l2".to_string()];
        assert!(parse_with_propositions("F l1 & F l2", &known).is_ok());
        let e = parse_with_propositions("F l1 & F goal", &known).unwrap_err();
        match &e {
            LtlError::UnknownProposition { name, span, .. } => {
                assert_eq!(name, "goal");
                assert_eq!(*span, Span::new(9, 13));
            }
            other => panic!("wrong error {other}"),
        }
        assert!(e.to_string().contains("'goal'"));
    }

    #[test]
    fn depth_is_capped() {
        let deep = format!("{}a{}", "(".repeat(10_000), ")".repeat(10_000));
        assert!(matches!(parse(&deep), Err(LtlError::TooDeep { .. })));
        let bangs = format!("{}a", "!".repeat(10_000));
        assert!(matches!(parse(&bangs), Err(LtlError::TooDeep { .. })));
        let chain = vec!["a"; 10_000].join(" & ");
        assert!(matches!(parse(&chain), Err(LtlError::TooTall { .. })));
        // A flat chain does not nest: only its height counts, up to MAX_HEIGHT terms.
        let flat = vec!["a"; 257].join(" & ");
        assert!(parse(&flat).is_ok());
        let tallest = vec!["F a"; MAX_HEIGHT - 1].join(" | ");
        let f = parse(&tallest).unwrap();
        assert_eq!(parse(&f.to_string()).unwrap(), f);
        let ok = vec!["a"; 200].join(" U ");
        assert!(parse(&ok).is_ok());
    }
}
