//! Tokeniser for Spot's LTL syntax plus the paper's Unicode notation.
//!
//! Operators: `!` `¬`; `&` `&&` `/\` `∧`; `|` `||` `\/` `∨`; `->` `=>` `→`; `<->` `<=>` `↔`;
//! `X` `○` `◯`; `F` `<>` `◇`; `G` `[]` `□`; `U` `R` `W` `M`. Constants `true` `1`, `false` `0`.
//! Atomic propositions are identifiers `[A-Za-z_][A-Za-z0-9_]*` or double-quoted strings (with `\"`
//! and `\\` escapes). As in Spot, an identifier starting with `F`, `G` or `X` followed by more
//! characters is read as that operator applied to the rest (`GFa` is `G F a`, `Fl1` is `F l1`);
//! quote such a proposition (`"Fridge"`) to use it as a name.

use super::ast::Span;
use super::LtlError;

/// A token kind.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Tok {
    /// `true` / `1`.
    True,
    /// `false` / `0`.
    False,
    /// An atomic proposition (identifier or quoted string, unescaped).
    Ident(String),
    /// Negation.
    Not,
    /// Conjunction.
    And,
    /// Disjunction.
    Or,
    /// Implication.
    Implies,
    /// Equivalence.
    Equiv,
    /// Next.
    Next,
    /// Eventually.
    Finally,
    /// Always.
    Globally,
    /// Until.
    Until,
    /// Release.
    Release,
    /// Weak until.
    WeakUntil,
    /// Strong release.
    StrongRelease,
    /// `(`.
    LParen,
    /// `)`.
    RParen,
}

/// A token and where it is in the input.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Token {
    /// What was read.
    pub tok: Tok,
    /// Its byte range.
    pub span: Span,
}

/// Multi-character operator spellings, longest first so that `<->` wins over `<>`.
const SYMBOLS: &[(&str, Tok)] = &[
    ("<->", Tok::Equiv),
    ("<=>", Tok::Equiv),
    ("&&", Tok::And),
    ("/\\", Tok::And),
    ("||", Tok::Or),
    ("\\/", Tok::Or),
    ("->", Tok::Implies),
    ("=>", Tok::Implies),
    ("<>", Tok::Finally),
    ("[]", Tok::Globally),
    ("!", Tok::Not),
    ("¬", Tok::Not),
    ("&", Tok::And),
    ("∧", Tok::And),
    ("|", Tok::Or),
    ("∨", Tok::Or),
    ("→", Tok::Implies),
    ("↔", Tok::Equiv),
    ("○", Tok::Next),
    ("◯", Tok::Next),
    ("◇", Tok::Finally),
    ("□", Tok::Globally),
    ("(", Tok::LParen),
    (")", Tok::RParen),
];

fn ident_start(c: char) -> bool {
    c.is_ascii_alphabetic() || c == '_'
}

fn ident_char(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

/// Splits `text` into tokens, or reports the first character that cannot start a token.
pub fn tokenize(text: &str) -> Result<Vec<Token>, LtlError> {
    let mut out = Vec::new();
    let mut pos = 0;
    'outer: while pos < text.len() {
        let rest = &text[pos..];
        let c = rest.chars().next().expect("pos < len");
        if c.is_whitespace() {
            pos += c.len_utf8();
            continue;
        }
        for (sym, tok) in SYMBOLS {
            if rest.starts_with(sym) {
                out.push(Token {
                    tok: tok.clone(),
                    span: Span::new(pos, pos + sym.len()),
                });
                pos += sym.len();
                continue 'outer;
            }
        }
        if c == '"' {
            let (name, len) = quoted(rest).ok_or(LtlError::UnterminatedString {
                span: Span::new(pos, text.len()),
            })?;
            if name.is_empty() {
                return Err(LtlError::EmptyProposition {
                    span: Span::new(pos, pos + len),
                });
            }
            out.push(Token {
                tok: Tok::Ident(name),
                span: Span::new(pos, pos + len),
            });
            pos += len;
            continue;
        }
        if c == '0' || c == '1' {
            let tok = if c == '1' { Tok::True } else { Tok::False };
            out.push(Token {
                tok,
                span: Span::new(pos, pos + 1),
            });
            pos += 1;
            continue;
        }
        if ident_start(c) {
            let len = rest.find(|ch: char| !ident_char(ch)).unwrap_or(rest.len());
            let word = &rest[..len];
            let span = Span::new(pos, pos + len);
            let tok = match word {
                "true" => Tok::True,
                "false" => Tok::False,
                "X" => Tok::Next,
                "F" => Tok::Finally,
                "G" => Tok::Globally,
                "U" => Tok::Until,
                "R" => Tok::Release,
                "W" => Tok::WeakUntil,
                "M" => Tok::StrongRelease,
                _ if matches!(c, 'F' | 'G' | 'X') => {
                    // Spot-style run of prefix operators glued to an operand: emit one operator
                    // and lex the rest of the word again.
                    let tok = match c {
                        'F' => Tok::Finally,
                        'G' => Tok::Globally,
                        _ => Tok::Next,
                    };
                    out.push(Token {
                        tok,
                        span: Span::new(pos, pos + 1),
                    });
                    pos += 1;
                    continue;
                }
                _ => Tok::Ident(word.to_string()),
            };
            out.push(Token { tok, span });
            pos += len;
            continue;
        }
        return Err(LtlError::UnexpectedChar {
            ch: c,
            span: Span::new(pos, pos + c.len_utf8()),
        });
    }
    Ok(out)
}

/// Reads a double-quoted string at the start of `s`; returns the unescaped text and the byte
/// length consumed (quotes included), or `None` when the closing quote is missing.
fn quoted(s: &str) -> Option<(String, usize)> {
    let mut name = String::new();
    let mut chars = s.char_indices().skip(1);
    while let Some((i, c)) = chars.next() {
        match c {
            '"' => return Some((name, i + 1)),
            '\\' => match chars.next() {
                Some((_, e)) => name.push(e),
                None => return None,
            },
            _ => name.push(c),
        }
    }
    None
}

/// Whether `name` can be printed without quotes and read back as the same single proposition.
pub fn is_bare_ident(name: &str) -> bool {
    let mut chars = name.chars();
    let Some(first) = chars.next() else {
        return false;
    };
    ident_start(first)
        && chars.all(ident_char)
        && !matches!(first, 'F' | 'G' | 'X')
        && !matches!(name, "true" | "false" | "U" | "R" | "W" | "M")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn toks(s: &str) -> Vec<Tok> {
        tokenize(s).unwrap().into_iter().map(|t| t.tok).collect()
    }

    #[test]
    fn spellings_agree() {
        assert_eq!(toks("a && b"), toks("a /\\ b"));
        assert_eq!(toks("a ∧ b"), toks("a & b"));
        assert_eq!(toks("<> a"), toks("F a"));
        assert_eq!(toks("◇ a"), toks("F a"));
        assert_eq!(toks("[]a"), toks("G a"));
        assert_eq!(toks("a <=> b"), toks("a <-> b"));
        assert_eq!(toks("a → b"), toks("a -> b"));
        assert_eq!(
            toks("¬○a"),
            vec![Tok::Not, Tok::Next, Tok::Ident("a".into())]
        );
    }

    #[test]
    fn glued_prefix_operators_split() {
        assert_eq!(
            toks("GFa"),
            vec![Tok::Globally, Tok::Finally, Tok::Ident("a".into())]
        );
        assert_eq!(toks("Fl1"), vec![Tok::Finally, Tok::Ident("l1".into())]);
        assert_eq!(toks("\"Fridge\""), vec![Tok::Ident("Fridge".into())]);
        assert_eq!(toks("aUb"), vec![Tok::Ident("aUb".into())]);
    }

    #[test]
    fn quoted_escapes_and_spans() {
        let t = tokenize("x & \"a \\\"b\\\\\"").unwrap();
        assert_eq!(t[2].tok, Tok::Ident("a \"b\\".into()));
        assert_eq!(t[2].span, Span::new(4, 13));
        assert!(
            matches!(tokenize("a & \"open"), Err(LtlError::UnterminatedString { span }) if span == Span::new(4, 9))
        );
        assert!(
            matches!(tokenize("a $ b"), Err(LtlError::UnexpectedChar { ch: '$', span }) if span == Span::new(2, 3))
        );
    }

    #[test]
    fn bare_idents() {
        assert!(is_bare_ident("l1"));
        assert!(is_bare_ident("goal_a"));
        assert!(!is_bare_ident("Fridge"));
        assert!(!is_bare_ident("true"));
        assert!(!is_bare_ident("U"));
        assert!(!is_bare_ident("a b"));
        assert!(!is_bare_ident("1a"));
    }
}
