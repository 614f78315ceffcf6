//! Printing formulas in Spot syntax, with the fewest parentheses that make the text parse back
//! to the same tree (see the round-trip tests).

use std::fmt;

use super::ast::{Binary, Formula, FormulaKind};
use super::lexer::is_bare_ident;

/// Writes a proposition name, quoting it when it is not a plain identifier.
pub fn write_prop(f: &mut fmt::Formatter<'_>, name: &str) -> fmt::Result {
    if is_bare_ident(name) {
        f.write_str(name)
    } else {
        f.write_str("\"")?;
        for c in name.chars() {
            if c == '"' || c == '\\' {
                f.write_str("\\")?;
            }
            write!(f, "{c}")?;
        }
        f.write_str("\"")
    }
}

/// Whether `child` must be parenthesised as operand of `parent` on the given side.
fn needs_parens(parent: Binary, child: &Formula, left: bool) -> bool {
    let FormulaKind::Binary(op, ..) = &child.kind else {
        return false;
    };
    let (pp, cp) = (parent.precedence(), op.precedence());
    if cp != pp {
        return cp < pp;
    }
    // Same level: only the same operator on its associativity side may go bare; mixed operators
    // of one level (`->` under `<->`, `U` under `R`) are always parenthesised, for readability.
    if *op != parent {
        return true;
    }
    if parent.right_assoc() {
        left
    } else {
        !left
    }
}

impl fmt::Display for Formula {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.kind {
            FormulaKind::True => f.write_str("true"),
            FormulaKind::False => f.write_str("false"),
            FormulaKind::Prop(p) => write_prop(f, p),
            FormulaKind::Unary(op, a) => {
                // "!a", "!(a & b)", "!F a" but "F a", "X (a U b)".
                f.write_str(op.symbol())?;
                if !matches!(op, super::ast::Unary::Not) {
                    f.write_str(" ")?;
                }
                if matches!(a.kind, FormulaKind::Binary(..)) {
                    write!(f, "({a})")
                } else {
                    write!(f, "{a}")
                }
            }
            FormulaKind::Binary(op, a, b) => {
                if needs_parens(*op, a, true) {
                    write!(f, "({a})")?;
                } else {
                    write!(f, "{a}")?;
                }
                write!(f, " {} ", op.symbol())?;
                if needs_parens(*op, b, false) {
                    write!(f, "({b})")
                } else {
                    write!(f, "{b}")
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::ltl::parse;

    #[test]
    fn prints_minimal_parentheses() {
        for (src, want) in [
            ("(a & b) & c", "a & b & c"),
            ("a & (b & c)", "a & (b & c)"),
            ("a U (b U c)", "a U b U c"),
            ("(a U b) U c", "(a U b) U c"),
            ("!(a | b) U l1", "!(a | b) U l1"),
            ("F(a & X b)", "F (a & X b)"),
            ("a -> (b -> c)", "a -> b -> c"),
            ("a | b & c", "a | b & c"),
            ("(a | b) & c", "(a | b) & c"),
            (
                "\"Fridge\" & \"x y\" & \"q\\\"\"",
                "\"Fridge\" & \"x y\" & \"q\\\"\"",
            ),
            ("1 & 0", "true & false"),
        ] {
            let f = parse(src).unwrap();
            assert_eq!(f.to_string(), want, "{src}");
            assert_eq!(parse(&f.to_string()).unwrap(), f, "{src}");
        }
    }
}
