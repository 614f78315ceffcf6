//! Fuzz targets kept in the test suite (issue: hostile input): the formula parser, the scenario
//! loader, the skill loader and the certificate loader are fed mutations of a seed corpus
//! (`tests/data/fuzz/`, the shipped scenario and skills) and arbitrary text. Every input must end
//! in a value or a typed error: a panic fails the target (proptest shrinks it to a minimal case).
//!
//! The number of cases per target is `SKILLWEAVE_FUZZ_CASES` (default 64, a few seconds in
//! `cargo test`); longer runs are described in `docs/fuzzing.md`.

use proptest::prelude::*;
use skillweave_core::certificate::Certificate;
use skillweave_core::ltl::Formula;
use skillweave_core::policy::skill_from_bytes;
use skillweave_core::scenario::Scenario;

const FORMULAS: &str = include_str!("data/fuzz/formulas.txt");
const CERTIFICATE: &str = include_str!("data/fuzz/certificate.json");
const SCENARIOS: [&str; 2] = [
    include_str!("../scenarios/paper.toml"),
    include_str!("../scenarios/corridor.toml"),
];
const SKILL: &[u8] = include_bytes!("../../agents/skills/paper/l1.safetensors");

fn cases() -> u32 {
    std::env::var("SKILLWEAVE_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(64)
}

/// One edit of a byte string.
#[derive(Debug, Clone)]
enum Edit {
    Flip(usize, u8),
    Insert(usize, u8),
    Delete(usize),
    Truncate(usize),
    Duplicate(usize, usize),
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Edit::Flip(i, b)),
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Edit::Insert(i, b)),
        any::<usize>().prop_map(Edit::Delete),
        any::<usize>().prop_map(Edit::Truncate),
        (any::<usize>(), 1usize..64).prop_map(|(i, n)| Edit::Duplicate(i, n)),
    ]
}

fn apply(seed: &[u8], edits: &[Edit]) -> Vec<u8> {
    let mut v = seed.to_vec();
    for e in edits {
        let n = v.len().max(1);
        match *e {
            Edit::Flip(i, b) if !v.is_empty() => v[i % n] ^= b | 1,
            Edit::Insert(i, b) => v.insert(i % (v.len() + 1), b),
            Edit::Delete(i) if !v.is_empty() => {
                v.remove(i % n);
            }
            Edit::Truncate(i) => v.truncate(i % (v.len() + 1)),
            Edit::Duplicate(i, len) if !v.is_empty() => {
                let a = i % n;
                let b = (a + len).min(v.len());
                let chunk = v[a..b].to_vec();
                v.splice(a..a, chunk);
            }
            _ => {}
        }
    }
    v
}

fn seeds_of_formulas() -> Vec<&'static str> {
    FORMULAS.lines().filter(|l| !l.trim().is_empty()).collect()
}

/// A parsed formula prints to text that parses back to the same tree.
fn check_formula(text: &str) {
    if let Ok(f) = Formula::parse(text) {
        let printed = f.to_string();
        let again = Formula::parse(&printed)
            .unwrap_or_else(|e| panic!("{text:?} printed as {printed:?}, which fails: {e}"));
        assert_eq!(f, again, "{text:?} printed as {printed:?}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(cases()))]

    #[test]
    fn formula_parser_mutated_seeds(k in 0usize..64, edits in prop::collection::vec(edit(), 1..6)) {
        let seeds = seeds_of_formulas();
        let bytes = apply(seeds[k % seeds.len()].as_bytes(), &edits);
        check_formula(&String::from_utf8_lossy(&bytes));
    }

    #[test]
    fn formula_parser_arbitrary_text(text in "[a-z0-9 ()!&|FGXUMRW<>\\-\"\u{25c7}\u{2227}]{0,80}") {
        check_formula(&text);
    }

    #[test]
    fn scenario_loader_mutated_seeds(k in 0usize..2, edits in prop::collection::vec(edit(), 1..8)) {
        let bytes = apply(SCENARIOS[k].as_bytes(), &edits);
        if let Ok(text) = std::str::from_utf8(&bytes) {
            let _ = Scenario::from_toml(text, "<fuzz>");
        }
    }

    #[test]
    fn skill_loader_mutated_seed(edits in prop::collection::vec(edit(), 1..8)) {
        let bytes = apply(SKILL, &edits);
        let _ = skill_from_bytes(&bytes, None);
    }

    #[test]
    fn certificate_loader_mutated_seed(edits in prop::collection::vec(edit(), 1..8)) {
        let bytes = apply(CERTIFICATE.as_bytes(), &edits);
        let _ = Certificate::from_json(&String::from_utf8_lossy(&bytes));
    }
}

#[test]
fn seed_corpus_is_valid() {
    for f in seeds_of_formulas() {
        Formula::parse(f).unwrap_or_else(|e| panic!("seed {f:?}: {e}"));
    }
    for s in SCENARIOS {
        Scenario::from_toml(s, "<seed>").unwrap();
    }
    skill_from_bytes(SKILL, None).unwrap();
    Certificate::from_json(CERTIFICATE).unwrap();
}
