//! `best`'s lazy expansion ([`skillweave_core::compose::leg::Estimate`]) against its eager form,
//! on table-driven runners whose legs cost only F (as in `proven` mode: risk 0): a runner that
//! answers lower bounds on horizons returns a strategy of the same cost `(F, legs)` as the eager
//! search and the brute-force optimum (the very same strategy when that optimum is unique),
//! never runs a leg whose bound puts it above the optimum, and runs fewer legs; a runner whose
//! first tries defer legs ([`skillweave_core::compose::leg::Staged`]) runs a deferred leg in full
//! only when no strategy is found without it.

use std::collections::HashMap;
use std::sync::Arc;

use skillweave_core::compose::leg::{
    Estimate, GuardRef, GuardTest, LegOutcome, LegRecord, LegVerdict, RunAnswer, Staged,
};
use skillweave_core::compose::outcome::{total_horizon, ChosenLeg};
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

/// The table: each leg's verdict, end and a lower bound on its horizon are pseudo-random
/// functions of (seed, start, leg).
#[derive(Default)]
struct Table {
    seed: u64,
    lazy: bool,
    /// Percent of legs the first try defers (0: no stage).
    defer: u64,
    /// Legs run in full, with the F at their start plus their bound.
    runs: Vec<(u64, LegSpec, usize)>,
    /// Legs deferred by a first try.
    deferred: Vec<(u64, LegSpec)>,
    /// F at every start met (starts are tokens: F of the legs that led there).
    f_at: HashMap<u64, usize>,
}

impl Table {
    fn new(seed: u64, lazy: bool) -> Self {
        let mut t = Self {
            seed,
            lazy,
            ..Self::default()
        };
        t.f_at.insert(7, 0);
        t
    }

    /// (verdict, end token, lower bound on the horizon).
    fn decide(&self, start: u64, spec: &LegSpec) -> (LegVerdict, Option<u64>, usize) {
        let h = match spec.kind {
            LegKind::Edge { edge } => {
                mix(self.seed ^ mix(start ^ mix(edge as u64 * 31 + spec.skill as u64)))
            }
            LegKind::Prefix { state, steps } => mix(self.seed
                ^ mix(
                    start ^ mix(1000 + state as u64 * 7 + spec.skill as u64 + 100 * steps as u64)
                )),
            LegKind::Jump { .. } => unreachable!("jumps are never run"),
        };
        let (horizon, verified) = match spec.kind {
            LegKind::Prefix { steps, .. } => (steps, h % 100 < 70),
            _ => (1 + (h >> 8) as usize % 12, h % 100 < 45),
        };
        // A bound at most the horizon (for a failing leg: any value).
        let bound = 1 + (h >> 20) as usize % horizon;
        if verified {
            (LegVerdict::Verified { horizon }, Some(mix(h ^ 0x55)), bound)
        } else {
            let v = LegVerdict::Failed {
                step: 1,
                condition: "table".into(),
                regions: vec![],
                leaves_workspace: false,
                reason: "table".into(),
            };
            (v, None, bound)
        }
    }

    fn outcome(&mut self, start: u64, spec: &LegSpec) -> Arc<LegOutcome<u64>> {
        let (verdict, end, _) = self.decide(start, spec);
        if let (Some(h), Some(e)) = (verdict.horizon(), end) {
            let f = self.f_at.get(&start).copied().unwrap_or(0) + h;
            self.f_at.insert(e, f);
        }
        let record = LegRecord {
            spec: *spec,
            seed: 0,
            risk: 0.0,
            sets: verdict.horizon().unwrap_or(0),
            verdict,
            probability: serde_json::Value::Null,
            steps: vec![],
            timings: serde_json::Value::Null,
        };
        Arc::new(LegOutcome { record, end })
    }
}

impl LegRunner for Table {
    type Start = u64;
    fn initial(&self) -> u64 {
        7
    }
    fn start_in(&mut self, _start: &u64, guard: GuardRef) -> Result<GuardTest, ComposeError> {
        Ok(GuardTest {
            holds: matches!(guard, GuardRef::Stay { .. }),
            reason: "table".into(),
        })
    }
    fn run(&mut self, start: &u64, spec: &LegSpec) -> RunAnswer<u64> {
        let (_, _, bound) = self.decide(*start, spec);
        let f = self.f_at.get(start).copied().unwrap_or(0);
        self.runs.push((*start, *spec, f + bound));
        Ok((self.outcome(*start, spec), false))
    }
    fn horizon_bound(&self) -> usize {
        20
    }
    fn estimate(&mut self, start: &u64, spec: &LegSpec) -> Result<Estimate<u64>, ComposeError> {
        if self.lazy {
            Ok(Estimate::AtLeast(self.decide(*start, spec).2))
        } else {
            let (out, cached) = self.run(start, spec)?;
            Ok(Estimate::Decided(out, cached))
        }
    }
    fn run_staged(&mut self, start: &u64, spec: &LegSpec) -> Result<Staged<u64>, ComposeError> {
        let h = mix(self.seed ^ 0xdef ^ mix(*start));
        if h % 100 < self.defer {
            self.deferred.push((*start, *spec));
            let mut out = self.outcome(*start, spec).as_ref().clone();
            out.record.verdict = LegVerdict::Failed {
                step: 1,
                condition: "stage".into(),
                regions: vec![],
                leaves_workspace: false,
                reason: "deferred".into(),
            };
            out.end = None;
            return Ok(Staged::Deferred(Arc::new(out), false));
        }
        let (out, cached) = self.run(start, spec)?;
        Ok(Staged::Decided(out, cached))
    }
}

/// Every strategy of the space from (node, start) as (F, legs, the legs' specs), by
/// enumeration (the space of `complete`: direct legs, or one prefix then a direct leg, per
/// state visit).
fn all(
    g: &TaskGraph,
    t: &Table,
    lengths: &[usize],
    node: usize,
    start: u64,
) -> Vec<(usize, Vec<LegSpec>)> {
    let q = g.state(node);
    if g.is_accepting(q) {
        return vec![(0, vec![])];
    }
    let direct = |from: u64, base: (usize, Vec<LegSpec>)| -> Vec<(usize, Vec<LegSpec>)> {
        let mut out = vec![];
        for (child, edge) in g.children(node) {
            for &skill in &g.candidates[edge] {
                let spec = LegSpec {
                    kind: LegKind::Edge { edge },
                    skill,
                };
                if let (LegVerdict::Verified { horizon }, Some(end), _) = t.decide(from, &spec) {
                    for (f, rest) in all(g, t, lengths, child, end) {
                        let mut legs = base.1.clone();
                        legs.push(spec);
                        legs.extend(rest);
                        out.push((base.0 + horizon + f, legs));
                    }
                }
            }
        }
        out
    };
    let mut out = direct(start, (0, vec![]));
    for skill in g.loop_skills(q) {
        for &steps in lengths {
            let spec = LegSpec {
                kind: LegKind::Prefix { state: q, steps },
                skill,
            };
            match t.decide(start, &spec) {
                (LegVerdict::Verified { .. }, Some(end), _) => {
                    out.extend(direct(end, (steps, vec![spec])));
                }
                // A failed prefix rules out the longer ones of the same skill.
                _ => break,
            }
        }
    }
    out
}

fn specs(legs: &[ChosenLeg]) -> Vec<LegSpec> {
    legs.iter()
        .map(|l| LegSpec {
            kind: l.kind,
            skill: l.skill.unwrap(),
        })
        .collect()
}

const FORMULAS: [&str; 3] = [
    "F a & F b",
    "(F a) & (F c) & (!(o | p) U a) & (!(o | p) U c)",
    "F (a & F (b & F c))",
];

fn params(lengths: &[usize]) -> SearchParams {
    SearchParams {
        mode: SearchMode::Best,
        seed: 0,
        prefix_lengths: lengths.to_vec(),
        max_runs: 1_000_000,
    }
}

#[test]
fn lazy_best_returns_the_eager_optimum_and_never_runs_a_leg_bounded_above_it() {
    let lengths = vec![2, 5];
    let (mut eager_runs, mut lazy_runs, mut unique, mut found) = (0, 0, 0, 0);
    for formula in FORMULAS {
        let dfa = Dfa::parse(formula).unwrap();
        let skills = vec!["a".into(), "b".into(), "c".into(), "a".into()];
        let g = TaskGraph::new(dfa, skills).unwrap();
        for seed in 0..120u64 {
            let mut eager = Table::new(seed, false);
            let mut lazy = Table::new(seed, true);
            let e = search(&g, &mut eager, &params(&lengths)).unwrap();
            let l = search(&g, &mut lazy, &params(&lengths)).unwrap();
            let space = all(&g, &eager, &lengths, 0, 7);
            let cost = |s: &[ChosenLeg]| (total_horizon(s), s.len());
            let best = space.iter().map(|(f, legs)| (*f, legs.len())).min();
            assert_eq!(
                e.strategy.as_deref().map(cost),
                best,
                "{formula} seed {seed} eager"
            );
            assert_eq!(
                l.strategy.as_deref().map(cost),
                best,
                "{formula} seed {seed} lazy"
            );
            eager_runs += eager.runs.len();
            lazy_runs += lazy.runs.len();
            let Some((f_star, n_star)) = best else {
                continue;
            };
            found += 1;
            // A leg run in full had a bound no higher than the optimum.
            for (start, spec, lower) in &lazy.runs {
                assert!(
                    *lower <= f_star,
                    "{formula} seed {seed}: {spec:?} from {start} ran with bound {lower} > {f_star}"
                );
            }
            let optima: Vec<_> = space
                .iter()
                .filter(|(f, legs)| (*f, legs.len()) == (f_star, n_star))
                .collect();
            if optima.len() == 1 {
                unique += 1;
                let want = &optima[0].1;
                assert_eq!(
                    &specs(e.strategy.as_ref().unwrap()),
                    want,
                    "{formula} {seed}"
                );
                assert_eq!(
                    &specs(l.strategy.as_ref().unwrap()),
                    want,
                    "{formula} {seed}"
                );
            }
        }
    }
    assert!(
        found > 50 && unique > 20,
        "{found} found, {unique} unique optima"
    );
    assert!(
        lazy_runs * 2 < eager_runs,
        "lazy {lazy_runs} runs against eager {eager_runs}"
    );
}

#[test]
fn a_leg_whose_bound_exceeds_the_optimum_is_never_run() {
    // F a with two skills for the edge: skill 0 verifies with H = 3; skill 1's bound is 9
    // (its true horizon 12). No prefixes.
    struct Two {
        runs: Vec<usize>,
    }
    impl LegRunner for Two {
        type Start = u64;
        fn initial(&self) -> u64 {
            0
        }
        fn start_in(&mut self, _s: &u64, g: GuardRef) -> Result<GuardTest, ComposeError> {
            Ok(GuardTest {
                holds: matches!(g, GuardRef::Stay { .. }),
                reason: String::new(),
            })
        }
        fn run(&mut self, _s: &u64, spec: &LegSpec) -> RunAnswer<u64> {
            self.runs.push(spec.skill);
            let horizon = if spec.skill == 0 { 3 } else { 12 };
            let verdict = LegVerdict::Verified { horizon };
            let record = LegRecord {
                spec: *spec,
                seed: 0,
                risk: 0.0,
                sets: horizon,
                verdict,
                probability: serde_json::Value::Null,
                steps: vec![],
                timings: serde_json::Value::Null,
            };
            Ok((
                Arc::new(LegOutcome {
                    record,
                    end: Some(1),
                }),
                false,
            ))
        }
        fn horizon_bound(&self) -> usize {
            20
        }
        fn estimate(&mut self, _s: &u64, spec: &LegSpec) -> Result<Estimate<u64>, ComposeError> {
            Ok(Estimate::AtLeast(if spec.skill == 0 { 2 } else { 9 }))
        }
    }
    let g = TaskGraph::new(Dfa::parse("F a").unwrap(), vec!["a".into(), "a".into()]).unwrap();
    let mut t = Two { runs: vec![] };
    let r = search(&g, &mut t, &params(&[])).unwrap();
    let s = r.strategy.unwrap();
    assert_eq!((s.len(), s[0].skill, s[0].horizon), (1, Some(0), 3));
    assert_eq!(
        t.runs,
        vec![0],
        "only the leg bounded below the optimum ran"
    );
    assert_eq!((r.runs, r.estimates), (1, 2));
}

#[test]
fn a_deferred_leg_is_run_in_full_only_when_nothing_is_found_without_it() {
    let lengths = vec![2, 5];
    let (mut with_deferred, mut retried) = (0, 0);
    for formula in FORMULAS {
        let dfa = Dfa::parse(formula).unwrap();
        let skills = vec!["a".into(), "b".into(), "c".into(), "a".into()];
        let g = TaskGraph::new(dfa, skills).unwrap();
        for seed in 0..120u64 {
            let mut t = Table::new(seed, true);
            t.defer = 30;
            let r = search(&g, &mut t, &params(&lengths)).unwrap();
            let full = search(&g, &mut Table::new(seed, true), &params(&lengths)).unwrap();
            // Found iff the search without stages finds one: deferral never loses a strategy.
            assert_eq!(
                r.strategy.is_some(),
                full.strategy.is_some(),
                "{formula} {seed}"
            );
            if t.deferred.is_empty() {
                continue;
            }
            with_deferred += 1;
            let ran_deferred = t
                .deferred
                .iter()
                .filter(|d| t.runs.iter().any(|(s, spec, _)| (*s, *spec) == **d))
                .count();
            if ran_deferred > 0 {
                retried += 1;
            }
            // A deferred leg runs in full only after every other entry: when the strategy
            // found uses none of them, none ran.
            let uses_deferred = {
                let mut start = 7;
                let mut used = false;
                for spec in specs(r.strategy.as_deref().unwrap_or(&[])) {
                    used |= t.deferred.contains(&(start, spec));
                    start = t.decide(start, &spec).1.unwrap_or(0);
                }
                used
            };
            if r.strategy.is_some() && !uses_deferred {
                assert_eq!(ran_deferred, 0, "{formula} seed {seed}");
            }
        }
    }
    assert!(
        with_deferred > 20 && retried > 0,
        "{with_deferred} {retried}"
    );
}
