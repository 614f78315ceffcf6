//! The three searches against table-driven runners, compared with brute-force enumeration of the
//! search space: `complete` finds a strategy iff one exists in the space, `best` returns the
//! minimum risk, `paper` finds nothing `complete` would not, and every returned strategy is
//! valid leg by leg.

use std::collections::HashMap;
use std::sync::Arc;

use skillweave_core::compose::leg::{
    GuardRef, GuardTest, LegOutcome, LegRecord, LegVerdict, RunAnswer,
};
use skillweave_core::compose::outcome::{total_risk, ChosenLeg};
use skillweave_core::compose::search::search;
use skillweave_core::compose::{
    ComposeError, LegKind, LegRunner, LegSpec, SearchMode, SearchParams, TaskGraph,
};
use skillweave_core::dfa::Dfa;

fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// Outcomes are pseudo-random functions of (table seed, start, leg).
struct Table {
    seed: u64,
    /// Percent of edge legs that verify.
    p_edge: u64,
    horizon_bound: usize,
    calls: HashMap<(u64, LegSpec), usize>,
    x0_in_stay: bool,
}

impl Table {
    fn new(seed: u64, p_edge: u64) -> Self {
        Self {
            seed,
            p_edge,
            horizon_bound: 20,
            calls: HashMap::new(),
            x0_in_stay: true,
        }
    }

    fn decide(&self, start: u64, spec: &LegSpec) -> (LegVerdict, Option<u64>) {
        match spec.kind {
            LegKind::Edge { edge } => {
                let h = mix(self.seed ^ mix(start ^ mix(edge as u64 * 31 + spec.skill as u64)));
                if h % 100 < self.p_edge {
                    let horizon = 1 + (h >> 8) as usize % 12;
                    (LegVerdict::Verified { horizon }, Some(h >> 16))
                } else {
                    (
                        LegVerdict::NotReached {
                            horizon_bound: self.horizon_bound,
                        },
                        None,
                    )
                }
            }
            LegKind::Prefix { state, steps } => {
                // The prefix of one skill from one start fails at a fixed step (or never).
                let h =
                    mix(self.seed ^ mix(start ^ mix(1000 + state as u64 * 7 + spec.skill as u64)));
                let fail_at = 1 + h as usize % 24;
                if steps < fail_at {
                    (
                        LegVerdict::Verified { horizon: steps },
                        Some(mix(h ^ steps as u64)),
                    )
                } else {
                    (
                        LegVerdict::Failed {
                            step: fail_at,
                            condition: "stay".into(),
                            regions: vec![],
                            leaves_workspace: false,
                            reason: "table".into(),
                        },
                        None,
                    )
                }
            }
            LegKind::Jump { .. } => unreachable!("jumps are never run"),
        }
    }
}

fn risk_of(verdict: &LegVerdict) -> f64 {
    verdict.horizon().map_or(0.0, |h| h as f64)
}

impl LegRunner for Table {
    type Start = u64;
    fn initial(&self) -> u64 {
        7
    }
    fn start_in(&mut self, _start: &u64, guard: GuardRef) -> Result<GuardTest, ComposeError> {
        Ok(GuardTest {
            holds: matches!(guard, GuardRef::Stay { .. }) && self.x0_in_stay,
            reason: "table".into(),
        })
    }
    fn run(&mut self, start: &u64, spec: &LegSpec) -> RunAnswer<u64> {
        let n = self.calls.entry((*start, *spec)).or_insert(0);
        *n += 1;
        let cached = *n > 1;
        let (verdict, end) = self.decide(*start, spec);
        let record = LegRecord {
            spec: *spec,
            seed: 0,
            risk: risk_of(&verdict),
            sets: verdict.horizon().unwrap_or(0),
            verdict,
            probability: serde_json::Value::Null,
            steps: vec![],
            timings: serde_json::Value::Null,
        };
        Ok((Arc::new(LegOutcome { record, end }), cached))
    }
    fn horizon_bound(&self) -> usize {
        self.horizon_bound
    }
}

/// Minimum risk over the complete space from (node, start), by enumeration.
fn brute(g: &TaskGraph, t: &Table, lengths: &[usize], node: usize, start: u64) -> Option<f64> {
    let q = g.state(node);
    if g.is_accepting(q) {
        return Some(0.0);
    }
    let direct = |from: u64, base: f64| -> Option<f64> {
        let mut best: Option<f64> = None;
        for (child, edge) in g.children(node) {
            for &skill in &g.candidates[edge] {
                let spec = LegSpec {
                    kind: LegKind::Edge { edge },
                    skill,
                };
                if let (v @ LegVerdict::Verified { .. }, Some(end)) = t.decide(from, &spec) {
                    if let Some(rest) = brute(g, t, lengths, child, end) {
                        let c = base + risk_of(&v) + rest;
                        best = Some(best.map_or(c, |b: f64| b.min(c)));
                    }
                }
            }
        }
        best
    };
    let mut best = direct(start, 0.0);
    for skill in g.loop_skills(q) {
        for &steps in lengths {
            let spec = LegSpec {
                kind: LegKind::Prefix { state: q, steps },
                skill,
            };
            if let (v @ LegVerdict::Verified { .. }, Some(end)) = t.decide(start, &spec) {
                if let Some(c) = direct(end, risk_of(&v)) {
                    best = Some(best.map_or(c, |b: f64| b.min(c)));
                }
            }
        }
    }
    best
}

/// Replays a strategy against the table: every leg verified with the recorded horizon, edges
/// chaining along D' from the root to an accepting state.
fn valid(g: &TaskGraph, t: &Table, legs: &[ChosenLeg]) -> bool {
    let mut node = 0;
    let mut start = 7;
    for leg in legs {
        let spec = LegSpec {
            kind: leg.kind,
            skill: leg.skill.unwrap(),
        };
        let (v, end) = t.decide(start, &spec);
        if v.horizon() != Some(leg.horizon) {
            return false;
        }
        if let LegKind::Edge { edge } = leg.kind {
            match g.children(node).iter().find(|(_, e)| *e == edge) {
                Some((c, _)) => node = *c,
                None => return false,
            }
            if !g.candidates[edge].contains(&spec.skill) {
                return false;
            }
        }
        start = end.unwrap();
    }
    g.is_accepting(g.state(node))
}

const FORMULAS: [&str; 4] = [
    "F a & F b",
    "(F a) & (F c) & (!(o | p) U a) & (!(o | p) U c)",
    "F a & F b & F c & (!b U c) & (!a U b) & (!o U a)",
    "F (a & F (b & F c))",
];

#[test]
fn searches_agree_with_brute_force() {
    let lengths = vec![2, 5, 9];
    let mut found = [0usize; 3];
    let mut cases = 0;
    for formula in FORMULAS {
        let dfa = Dfa::parse(formula).unwrap();
        let skills = vec!["a".into(), "b".into(), "c".into(), "a".into()];
        let g = TaskGraph::new(dfa, skills).unwrap();
        for seed in 0..150u64 {
            for p_edge in [15, 40] {
                cases += 1;
                let mut table = Table::new(seed, p_edge);
                let want = brute(&g, &table, &lengths, 0, 7);
                let mut results = vec![];
                for (i, mode) in [SearchMode::Paper, SearchMode::Complete, SearchMode::Best]
                    .into_iter()
                    .enumerate()
                {
                    let params = SearchParams {
                        mode,
                        seed,
                        prefix_lengths: lengths.clone(),
                        max_runs: 1_000_000,
                    };
                    let r = search(&g, &mut table, &params).unwrap();
                    assert!(!r.budget_exhausted);
                    if let Some(s) = &r.strategy {
                        assert!(
                            valid(&g, &table, s),
                            "{formula} seed {seed} {mode:?}: {s:?}"
                        );
                        found[i] += 1;
                    }
                    results.push(r.strategy.as_ref().map(|s| total_risk(s)));
                }
                let (paper, complete, best) = (results[0], results[1], results[2]);
                assert_eq!(complete.is_some(), want.is_some(), "{formula} seed {seed}");
                assert_eq!(best, want, "{formula} seed {seed}: best is the optimum");
                if let Some(p) = paper {
                    assert!(best.unwrap() <= p);
                }
                if let Some(c) = complete {
                    assert!(best.unwrap() <= c);
                }
                assert!(paper.is_none() || complete.is_some());
            }
        }
    }
    // The tables exercise every outcome: paper finds fewer than complete, both some.
    assert!(found[0] > 0 && found[0] < found[1], "{found:?} of {cases}");
    assert_eq!(found[1], found[2]);
}

#[test]
fn paper_search_is_reproducible_and_seed_dependent() {
    let dfa = Dfa::parse("F a & F b & F c").unwrap();
    let g = TaskGraph::new(dfa, vec!["a".into(), "b".into(), "c".into()]).unwrap();
    let mut orders = std::collections::BTreeSet::new();
    for seed in 0..20 {
        let params = SearchParams {
            mode: SearchMode::Paper,
            seed,
            ..SearchParams::default()
        };
        let mut t = Table::new(1, 100);
        let a = search(&g, &mut t, &params).unwrap();
        let b = search(&g, &mut t, &params).unwrap();
        let skills = |r: &skillweave_core::compose::SearchResult| -> Vec<Option<usize>> {
            r.strategy
                .as_ref()
                .unwrap()
                .iter()
                .map(|l| l.skill)
                .collect()
        };
        assert_eq!(skills(&a), skills(&b));
        orders.insert(skills(&a));
    }
    // Every edge verifies, so the random successor decides the visiting order: several appear.
    assert!(orders.len() >= 3, "{orders:?}");
}

#[test]
fn budget_and_initial_failures_are_reported() {
    let dfa = Dfa::parse("F a & F b & F c").unwrap();
    let g = TaskGraph::new(dfa, vec!["a".into(), "b".into(), "c".into()]).unwrap();
    let mut t = Table::new(3, 0);
    let params = SearchParams {
        mode: SearchMode::Complete,
        max_runs: 5,
        ..SearchParams::default()
    };
    let r = search(&g, &mut t, &params).unwrap();
    assert!(r.strategy.is_none() && r.budget_exhausted);
    assert_eq!(r.runs, 5);
    assert_eq!(r.attempts.len(), 5);
    // X0 outside the self-loop guard and no edge guard: nothing is run.
    let mut t = Table::new(3, 100);
    t.x0_in_stay = false;
    let r = search(&g, &mut t, &SearchParams::default()).unwrap();
    assert!(r.strategy.is_none() && r.attempts.is_empty());
    assert!(r.initial_failure.unwrap().contains("X0 is not inside"));
}
