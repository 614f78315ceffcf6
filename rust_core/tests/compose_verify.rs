//! The composer end to end on a hand-made scenario (`tests/data/corridor.toml`) with go-to-point
//! laws: Remark 1 b.i (paper fails, complete succeeds with a self-loop prefix), `best` no worse
//! than the others, a task no skill can do, certificate round trip and check, tampering named,
//! and the time semantics checked against Monte-Carlo rollouts of the certified strategy.

use skillweave_core::certificate::{check, Certificate, CertificateError};
use skillweave_core::compose::leg::LegVerdict;
use skillweave_core::compose::rollout::{rollout, RolloutConfig};
use skillweave_core::compose::semantics::expected_states;
use skillweave_core::compose::{ComposeSkill, SearchMode, Verifier, VerifyOptions};
use skillweave_core::scenario::Scenario;

fn setup() -> (Scenario, Vec<ComposeSkill>, Verifier) {
    let text = include_str!("data/corridor.toml");
    let sc = Scenario::from_toml(text, "corridor.toml").unwrap();
    let skills: Vec<ComposeSkill> = ["a", "b"]
        .iter()
        .map(|r| ComposeSkill::go_to(&sc, r).unwrap())
        .collect();
    let v = Verifier::new(sc.clone(), skills.clone()).unwrap();
    (sc, skills, v)
}

fn options(mode: SearchMode) -> VerifyOptions {
    let mut o = VerifyOptions::default();
    o.reach.num_samples = 3000;
    o.reach.epsilon = 0.01;
    o.reach.horizon = 30;
    o.search.mode = mode;
    o
}

fn verify(v: &mut Verifier, task: &str, mode: SearchMode) -> Certificate {
    let spec = v.resolve(task, None).unwrap();
    let run = v.verify(&spec, &options(mode), &mut |_, _| true).unwrap();
    Certificate::build(v.scenario(), v.skills(), &run)
}

#[test]
fn complete_succeeds_where_paper_fails_and_best_is_no_worse() {
    let (_, _, mut v) = setup();
    let paper = verify(&mut v, "detour", SearchMode::Paper);
    assert!(!paper.verified, "the direct leg to b meets o");
    assert!(
        paper
            .attempts
            .iter()
            .any(|a| matches!(&a.verdict, LegVerdict::Failed { regions, .. } if regions.contains(&"o".to_string()))),
        "{:?}",
        paper.attempts
    );
    let complete = verify(&mut v, "detour", SearchMode::Complete);
    assert!(complete.verified);
    assert!(
        complete
            .strategy
            .iter()
            .any(|l| matches!(l.kind, skillweave_core::compose::LegKind::Prefix { .. })),
        "the completeness extension (a self-loop prefix) is what made it verify"
    );
    let hits_before = complete.timings.cache_hits;
    assert!(
        hits_before > 0,
        "complete reuses paper's legs through the session cache"
    );
    let best = verify(&mut v, "detour", SearchMode::Best);
    assert!(best.verified);
    let (b, c) = (best.bound.value.unwrap(), complete.bound.value.unwrap());
    assert!(b >= c, "best {b} < complete {c}");
    assert!(best.bound.total_horizon <= complete.bound.total_horizon);
    // The paper convention: p^F over the computed sets.
    let f = best.bound.sets as i32;
    assert!((b - 0.9996f64.powi(f)).abs() < 1e-12);
}

#[test]
fn a_region_no_skill_targets_is_diagnosed() {
    let (_, _, mut v) = setup();
    let t = std::time::Instant::now();
    for mode in [SearchMode::Paper, SearchMode::Complete, SearchMode::Best] {
        let d = verify(&mut v, "unreachable", mode);
        assert!(!d.verified);
        assert!(d.strategy.is_empty());
        assert_eq!(d.no_candidates.len(), 1, "{:?}", d.no_candidates);
        assert!(d.no_candidates[0].contains("far"));
    }
    assert!(t.elapsed().as_secs() < 30);
}

#[test]
fn certificates_round_trip_check_and_reject_tampering() {
    let (sc, skills, mut v) = setup();
    let cert = verify(&mut v, "a_then_b", SearchMode::Complete);
    // The admitted DFA states read from the document (each edge's recorded rule) are those of
    // the run's DFA and strategy.
    let spec = v.resolve("a_then_b", None).unwrap();
    let run = v
        .verify(&spec, &options(SearchMode::Complete), &mut |_, _| true)
        .unwrap();
    let legs = run.result.strategy.as_deref().unwrap();
    let from_run = expected_states(&run.graph.dfa, legs);
    assert_eq!(cert.admitted_states(), from_run);
    assert!(from_run.iter().any(|a| a.early.is_some()), "a settling leg");
    let text = cert.to_json();
    let back = Certificate::from_json(&text).unwrap();
    assert_eq!(back, cert);
    let rep = check(&back, &sc, &skills, None, &mut |_, _| true).unwrap();
    assert!(rep.same_seed && rep.identical);
    assert_eq!(rep.bound, cert.bound_recomputed());
    // Tampering: the message names the field.
    let expect_field =
        |c: &Certificate, field: &str| match check(c, &sc, &skills, None, &mut |_, _| true) {
            Err(CertificateError::Field { field: f, .. }) => assert_eq!(f, field),
            other => panic!("{field}: {other:?}"),
        };
    let last = cert.strategy.len() - 1;
    let mut t = cert.clone();
    t.strategy[last].horizon += 1;
    expect_field(&t, &format!("strategy[{last}].horizon"));
    let mut t = cert.clone();
    t.strategy[last].skill = Some("go_to_a".into());
    expect_field(&t, &format!("strategy[{last}].skill"));
    let mut t = cert.clone();
    t.strategy[0].skill_hash = Some("0".repeat(64));
    expect_field(&t, "strategy[0].skill_hash");
    let mut t = cert.clone();
    t.scenario.hash = "x".into();
    expect_field(&t, "scenario.hash");
    let mut t = cert.clone();
    t.skills[1].hash = "y".into();
    expect_field(&t, "skills[1].hash");
    // Not JSON / wrong version.
    assert!(matches!(
        Certificate::from_json("{"),
        Err(CertificateError::Json { .. })
    ));
    let bumped = text.replacen("\"version\": 1", "\"version\": 99", 1);
    assert!(
        matches!(Certificate::from_json(&bumped), Err(CertificateError::Field { field, .. }) if field == "version")
    );
}

#[test]
fn rollouts_follow_the_certified_dfa_run() {
    let (sc, skills, mut v) = setup();
    let cert = verify(&mut v, "a_then_b", SearchMode::Best);
    let plan = cert.rollout_plan(&skills).unwrap();
    let graph = v.graph(&cert.task.formula).unwrap();
    let init = sc.initial_set("start").unwrap().clone();
    let cfg = RolloutConfig {
        robots: 3000,
        seed: 11,
        noise: true,
        keep: 3,
    };
    let stats = rollout(&sc, &skills, &graph.dfa, &plan, &init, &cfg).unwrap();
    assert_eq!(stats.steps, cert.bound.total_horizon);
    assert_eq!(stats.violations, 0, "{stats:?}");
    assert_eq!(stats.departures, 0, "{:?}", stats.first_departure);
    assert_eq!(stats.accepted, 3000);
    assert_eq!(stats.outside_sets, 0);
    assert_eq!(stats.trajectories.len(), 3);
    assert_eq!(stats.trajectories[0].len(), stats.steps + 1);
    // The oracle can fail: a strategy cut one step short does not accept, and its DFA run
    // departs at the shortened leg's last step.
    let mut short = plan.clone();
    let last = short.len() - 1;
    short[last].leg.horizon -= 1;
    short[last].sets.pop();
    let s = rollout(&sc, &skills, &graph.dfa, &short, &init, &cfg).unwrap();
    assert_eq!(s.accepted, 0);
    assert_eq!(s.departures, 3000);
    assert_eq!(s.first_departure.unwrap().step, stats.steps - 1);
}
