//! Property tests: the parser never panics and its errors carry valid spans (>= 100,000 inputs),
//! printing round-trips, and the automaton agrees with the direct finite-trace evaluator
//! (`ltl::eval`) on random co-safe formulas and words; the automata are deterministic, complete,
//! minimal and absorbing.

use proptest::prelude::*;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use skillweave_core::dfa::Dfa;
use skillweave_core::ltl::eval::{good_within, holds_finite};
use skillweave_core::ltl::{parse, Binary, CoSafe, Formula, LtlError, Unary};

const TOKENS: &[&str] = &[
    "a", "b", "l1", "goal_a", "(", ")", "!", "&", "|", "->", "<->", "U", "R", "W", "M", "X", "F",
    "G", "true", "false", "0", "1", "\"q r\"", "\"", "\\", " ", "  ", "¬", "∧", "∨", "→", "↔", "◇",
    "□", "○", "<>", "[]", "&&", "||", "/\\", "\\/", "=>", "<=>", "$", "é", "Fa", "GFb", "2", "-",
    "<", "\"\"",
];

fn check_parse(text: &str) {
    match parse(text) {
        Ok(f) => {
            let printed = f.to_string();
            let back =
                parse(&printed).unwrap_or_else(|e| panic!("{text:?} printed as {printed:?}: {e}"));
            assert_eq!(back, f, "{text:?} printed as {printed:?}");
            // Classification never panics either.
            let _ = f.is_cosafe();
        }
        Err(e) => {
            let span = e.span().expect("every error has a span");
            assert!(
                span.start <= span.end && span.end <= text.len(),
                "{e:?} in {text:?}"
            );
            assert!(text.is_char_boundary(span.start) && text.is_char_boundary(span.end));
            assert!(!e.to_string().is_empty());
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 40_000, ..ProptestConfig::default() })]

    #[test]
    fn parser_total_on_token_soup(toks in prop::collection::vec(prop::sample::select(TOKENS), 0..24)) {
        check_parse(&toks.join(""));
        check_parse(&toks.join(" "));
    }

    #[test]
    fn parser_total_on_arbitrary_text(s in any::<String>()) {
        check_parse(&s);
    }

    #[test]
    fn parser_total_on_arbitrary_bytes(b in prop::collection::vec(any::<u8>(), 0..64)) {
        check_parse(&String::from_utf8_lossy(&b));
    }
}

/// A random formula of the given polarity: a guarantee (`pos`) or a safety formula, so that
/// guarantees built from `!safety`, `safety -> guarantee` etc. exercise the NNF rules.
fn gen(rng: &mut ChaCha8Rng, props: &[&str], depth: u32, guarantee: bool) -> Formula {
    let leaf = depth == 0 || rng.random_bool(0.25);
    if leaf {
        return match rng.random_range(0..10) {
            0 => Formula::tt(),
            1 => Formula::ff(),
            2 | 3 => Formula::unary(
                Unary::Not,
                Formula::prop(props[rng.random_range(0..props.len())]),
            ),
            _ => Formula::prop(props[rng.random_range(0..props.len())]),
        };
    }
    let d = depth - 1;
    let g = |rng: &mut ChaCha8Rng, pol| gen(rng, props, d, pol);
    let k = rng.random_range(0..9);
    if guarantee {
        match k {
            0 => Formula::binary(Binary::And, g(rng, true), g(rng, true)),
            1 => Formula::binary(Binary::Or, g(rng, true), g(rng, true)),
            2 => Formula::unary(Unary::Next, g(rng, true)),
            3 => Formula::unary(Unary::Finally, g(rng, true)),
            4 => Formula::binary(Binary::Until, g(rng, true), g(rng, true)),
            5 => Formula::binary(Binary::StrongRelease, g(rng, true), g(rng, true)),
            6 => Formula::unary(Unary::Not, g(rng, false)),
            7 => Formula::binary(Binary::Implies, g(rng, false), g(rng, true)),
            _ => Formula::binary(Binary::Until, g(rng, true), g(rng, true)),
        }
    } else {
        match k {
            0 => Formula::binary(Binary::And, g(rng, false), g(rng, false)),
            1 => Formula::binary(Binary::Or, g(rng, false), g(rng, false)),
            2 => Formula::unary(Unary::Next, g(rng, false)),
            3 => Formula::unary(Unary::Globally, g(rng, false)),
            4 => Formula::binary(Binary::Release, g(rng, false), g(rng, false)),
            5 => Formula::binary(Binary::WeakUntil, g(rng, false), g(rng, false)),
            6 => Formula::unary(Unary::Not, g(rng, true)),
            7 => Formula::binary(Binary::Implies, g(rng, true), g(rng, false)),
            _ => Formula::binary(Binary::WeakUntil, g(rng, false), g(rng, false)),
        }
    }
}

/// Pairs of distinguishable states found by product BFS (for minimality).
fn distinguishable(d: &Dfa, p: usize, q: usize) -> bool {
    let letters = 1u64 << d.props().len();
    let mut seen = std::collections::HashSet::new();
    let mut stack = vec![(p, q)];
    while let Some((a, b)) = stack.pop() {
        if !seen.insert((a, b)) {
            continue;
        }
        if d.is_accepting(a) != d.is_accepting(b) {
            return true;
        }
        for l in 0..letters {
            let x = d.step(a, l).unwrap().unwrap();
            let y = d.step(b, l).unwrap().unwrap();
            stack.push((x, y));
        }
    }
    false
}

#[test]
fn random_formulas_structure_and_eval_agreement() {
    let mut rng = ChaCha8Rng::seed_from_u64(20_261_213);
    let props = ["a", "b"];
    let (mut formulas, mut words, mut accepted) = (0, 0, 0);
    while formulas < 1500 {
        let f = gen(&mut rng, &props, 4, true);
        let text = f.to_string();
        let cs = CoSafe::new(&parse(&text).unwrap()).unwrap_or_else(|e| panic!("{text}: {e}"));
        let d = Dfa::from_cosafe(&cs).unwrap();
        formulas += 1;
        let n = d.props().len();
        let letters = 1u64 << n;
        // Deterministic and complete: every letter takes exactly one edge.
        for q in 0..d.num_states() {
            for l in 0..letters {
                let hits = d
                    .edges(q)
                    .unwrap()
                    .iter()
                    .filter(|e| e.guard.holds(l))
                    .count();
                assert_eq!(hits, 1, "{text}: state {q} letter {l}");
            }
            if d.is_accepting(q) {
                assert_eq!(
                    d.successors(q).unwrap(),
                    vec![q],
                    "{text}: accepting not absorbing"
                );
            }
        }
        assert!(d.accepting_states().len() <= 1, "{text}");
        // Minimal: every pair of states is distinguishable.
        for p in 0..d.num_states() {
            for q in p + 1..d.num_states() {
                assert!(
                    distinguishable(&d, p, q),
                    "{text}: states {p} and {q} equivalent"
                );
            }
        }
        // Words: accepts(w) iff every 4-letter continuation satisfies the strong finite-trace
        // semantics (soundness of the right-to-left direction is unconditional).
        for _ in 0..8 {
            let len = rng.random_range(0..6);
            let w: Vec<u64> = (0..len).map(|_| rng.random_range(0..letters)).collect();
            let ours = d.accepts(&w);
            if holds_finite(&cs, &w) {
                assert!(ours, "{text}: informative prefix {w:?} rejected");
            }
            let oracle = good_within(&cs, &w, 4);
            assert_eq!(ours, oracle, "{text}: word {w:?}");
            words += 1;
            accepted += usize::from(ours);
        }
    }
    // The sample must exercise both outcomes.
    assert!(
        accepted > words / 10 && accepted < words * 9 / 10,
        "{accepted}/{words}"
    );
}

#[test]
fn three_props_all_short_words() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let props = ["a", "b", "c"];
    for _ in 0..200 {
        let f = gen(&mut rng, &props, 3, true);
        let cs = CoSafe::new(&f).unwrap();
        let d = Dfa::from_cosafe(&cs).unwrap();
        let letters = 1u64 << cs.props().len();
        for len in 0..3usize {
            for code in 0..letters.pow(len as u32) {
                let w: Vec<u64> = (0..len)
                    .map(|i| (code / letters.pow(i as u32)) % letters)
                    .collect();
                assert_eq!(d.accepts(&w), good_within(&cs, &w, 3), "{f}: {w:?}");
            }
        }
    }
}

#[test]
fn not_cosafe_errors_name_the_subformula() {
    let text = "F l1 & (l2 R l3)";
    match Formula::parse(text).unwrap().cosafe() {
        Err(LtlError::NotCoSafe {
            subformula, span, ..
        }) => {
            assert_eq!(subformula, "l2 R l3");
            assert_eq!(&text[span.start..span.end], "(l2 R l3)");
        }
        other => panic!("{other:?}"),
    }
}

/// Random proposition names, including ones that need quoting.
const NAMES: &[&str] = &[
    "a",
    "l1",
    "goal_a",
    "Fridge",
    "x y",
    "true",
    "U",
    "q\"t",
    "back\\slash",
    "é",
];

fn gen_any(rng: &mut ChaCha8Rng, depth: u32) -> Formula {
    if depth == 0 || rng.random_bool(0.2) {
        return match rng.random_range(0..8) {
            0 => Formula::tt(),
            1 => Formula::ff(),
            _ => Formula::prop(NAMES[rng.random_range(0..NAMES.len())]),
        };
    }
    let unary = [Unary::Not, Unary::Next, Unary::Finally, Unary::Globally];
    let binary = [
        Binary::And,
        Binary::Or,
        Binary::Implies,
        Binary::Equiv,
        Binary::Until,
        Binary::Release,
        Binary::WeakUntil,
        Binary::StrongRelease,
    ];
    if rng.random_bool(0.35) {
        let op = unary[rng.random_range(0..unary.len())];
        Formula::unary(op, gen_any(rng, depth - 1))
    } else {
        let op = binary[rng.random_range(0..binary.len())];
        Formula::binary(op, gen_any(rng, depth - 1), gen_any(rng, depth - 1))
    }
}

#[test]
fn printing_round_trips_on_random_trees() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for _ in 0..20_000 {
        let f = gen_any(&mut rng, 6);
        let text = f.to_string();
        let back = parse(&text).unwrap_or_else(|e| panic!("{text}: {e}"));
        assert_eq!(back, f, "{text}");
    }
}

#[test]
fn printed_guards_parse_back_to_the_same_function() {
    let mut rng = ChaCha8Rng::seed_from_u64(99);
    let props = ["a", "b", "c"];
    for _ in 0..300 {
        let f = gen(&mut rng, &props, 3, true);
        let d = Dfa::from_formula(&f).unwrap();
        for (_, _, g) in d.transitions() {
            let gf = CoSafe::new(&parse(&g.to_string()).unwrap()).unwrap();
            for l in 0..1u64 << d.props().len() {
                // Re-index the letter onto the guard formula's own proposition order.
                let names: Vec<&str> = (0..d.props().len())
                    .filter(|i| (l >> i) & 1 == 1)
                    .map(|i| d.props()[i].as_str())
                    .collect();
                let m = skillweave_core::dfa::letter_of(gf.props(), names.iter().copied());
                assert_eq!(holds_finite(&gf, &[m]), g.holds(l), "{f}: guard {g}");
            }
        }
    }
}
