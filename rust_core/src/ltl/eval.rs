//! Direct finite-trace evaluation of co-safe formulas, independent of the automaton.
//!
//! [`holds_finite`] is the strong (informative) finite-trace semantics of an NNF guarantee
//! formula: `X a` needs a next letter, `F a` and `a U b` need their witness inside the word, as in
//! LTLf with strong next. A word satisfying it is a good prefix, and it stays satisfied under
//! extension. [`good_within`] decides "every extension by `k` more letters satisfies the formula",
//! which for large enough `k` is exactly the good-prefix property (Kupferman and Vardi, "Model
//! checking of safety properties", 2001: every model of a syntactically co-safe formula has an
//! informative prefix; by König's lemma a good prefix has a uniform bound on the extension length).

use super::cosafe::{CoSafe, Nnf};

/// Whether the finite word `word` (letters as bitsets over [`CoSafe::props`]) satisfies the
/// formula at position 0 under the strong finite-trace semantics. The empty word satisfies only
/// formulas that are `true` without reading a letter.
pub fn holds_finite(f: &CoSafe, word: &[u64]) -> bool {
    let arena = f.arena();
    let n = word.len();
    // table[id][i] for i in 0..=n; position n is "past the end".
    let mut table = vec![vec![false; n + 1]; arena.len()];
    for id in 0..arena.len() {
        for i in (0..=n).rev() {
            let at = |t: &Vec<Vec<bool>>, c: u32, j: usize| t[c as usize][j];
            let v = match arena.node(id as u32) {
                Nnf::True => true,
                Nnf::False => false,
                Nnf::Lit { prop, positive } => i < n && ((word[i] >> prop) & 1 == 1) == positive,
                Nnf::And(a, b) => at(&table, a, i) && at(&table, b, i),
                Nnf::Or(a, b) => at(&table, a, i) || at(&table, b, i),
                Nnf::Next(a) => i < n && at(&table, a, i + 1),
                Nnf::Finally(a) => i < n && (at(&table, a, i) || table[id][i + 1]),
                Nnf::Until(a, b) => {
                    i < n && (at(&table, b, i) || (at(&table, a, i) && table[id][i + 1]))
                }
                Nnf::StrongRelease(a, b) => {
                    i < n && at(&table, b, i) && (at(&table, a, i) || table[id][i + 1])
                }
                Nnf::Globally(_) | Nnf::Release(..) | Nnf::WeakUntil(..) => {
                    unreachable!("CoSafe has no safety operators")
                }
            };
            table[id][i] = v;
        }
    }
    table[f.root() as usize][0]
}

/// Whether every extension of `word` by exactly `k` letters satisfies [`holds_finite`]
/// (exhaustive over the 2^(props * k) extensions; meant for tests with few propositions).
pub fn good_within(f: &CoSafe, word: &[u64], k: usize) -> bool {
    let letters = 1u64 << f.props().len();
    let mut w = word.to_vec();
    w.resize(word.len() + k, 0);
    fn rec(f: &CoSafe, w: &mut Vec<u64>, pos: usize, letters: u64) -> bool {
        if pos == w.len() {
            return holds_finite(f, w);
        }
        (0..letters).all(|l| {
            w[pos] = l;
            rec(f, w, pos + 1, letters)
        })
    }
    rec(f, &mut w, word.len(), letters)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ltl::parse;

    fn cs(s: &str) -> CoSafe {
        CoSafe::new(&parse(s).unwrap()).unwrap()
    }

    #[test]
    fn strong_semantics_by_hand() {
        let f = cs("a U b"); // props [a, b]: a = bit 0, b = bit 1
        assert!(!holds_finite(&f, &[]));
        assert!(holds_finite(&f, &[0b10]));
        assert!(holds_finite(&f, &[0b01, 0b01, 0b10]));
        assert!(!holds_finite(&f, &[0b01, 0b00, 0b10]));
        assert!(!holds_finite(&f, &[0b01, 0b01]));
        let x = cs("X a");
        assert!(!holds_finite(&x, &[1]));
        assert!(holds_finite(&x, &[0, 1]));
        let m = cs("a M b");
        assert!(holds_finite(&m, &[0b11]));
        assert!(!holds_finite(&m, &[0b10]));
        assert!(holds_finite(&m, &[0b10, 0b11]));
        assert!(!holds_finite(&m, &[0b10, 0b01]));
        assert!(holds_finite(&cs("true"), &[]));
    }

    #[test]
    fn good_prefixes_that_are_not_informative() {
        // Every continuation settles `X a | X !a` after one more letter.
        let f = cs("X a | X !a");
        assert!(!holds_finite(&f, &[0]));
        assert!(good_within(&f, &[0], 1));
        assert!(!good_within(&f, &[], 1));
        assert!(good_within(&f, &[], 2));
        let g = cs("F a | F !a");
        assert!(good_within(&g, &[], 1));
        assert!(!good_within(&cs("F a"), &[0], 3));
    }
}
