//! The composer end to end on a hand-made scenario (`rust_core/scenarios/corridor.toml`, the built-in `corridor`) with go-to-point
//! laws: Remark 1 b.i (paper fails, complete succeeds with a self-loop prefix), `best` no worse
//! than the others, a task no skill can do, certificate round trip and check, tampering named,
//! and the time semantics checked against Monte-Carlo rollouts of the certified strategy.

use skillweave_core::certificate::{check, Certificate, CertificateError};
use skillweave_core::compose::leg::LegVerdict;
use skillweave_core::compose::rollout::{rollout, RolloutConfig};
use skillweave_core::compose::rollout_noise::NoiseKind;
use skillweave_core::compose::semantics::expected_states;
use skillweave_core::compose::{ComposeSkill, SearchMode, Verifier, VerifyOptions};
use skillweave_core::scenario::Scenario;

fn setup() -> (Scenario, Vec<ComposeSkill>, Verifier) {
    let text = include_str!("../scenarios/corridor.toml");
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
    let doc = |c: &Certificate| serde_json::to_value(c).unwrap();
    let rep = check(&doc(&back), Some(&sc), &skills, Some(5), &mut |_, _| true).unwrap();
    assert!(rep.checks && rep.verified, "{rep:?}");
    assert_eq!(rep.bound.as_ref(), Some(&cert.bound_recomputed()));
    assert_eq!(
        rep.horizons,
        cert.strategy.iter().map(|l| l.horizon).collect::<Vec<_>>()
    );
    let again = rep.reseeded.expect("asked for");
    assert_eq!(again.seed, 5);
    // Both seeds of every moving leg are recorded, and differ.
    for leg in cert.strategy.iter().filter(|l| l.skill.is_some()) {
        assert!(leg.search_seed.is_some() && leg.certify_seed.is_some());
        assert_ne!(leg.search_seed, leg.certify_seed);
    }
    // Tampering: the report names the first differing field.
    let expect_field = |c: &Certificate, field: &str| {
        let r = check(&doc(c), Some(&sc), &skills, None, &mut |_, _| true).unwrap();
        assert!(!r.checks, "{field}: {r:?}");
        assert_eq!(r.mismatch.expect("a mismatch").field, field);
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
    let mut t = cert.clone();
    t.bound.value = Some(0.999999);
    expect_field(&t, "bound.value");
    let mut t = cert.clone();
    t.strategy[0].certify_seed = t.strategy[0].certify_seed.map(|s| s ^ 1);
    expect_field(&t, "strategy[0].certify_seed");
    let mut t = cert.clone();
    for v in &mut t.strategy[last].steps[0].hull_vertices {
        v[0] *= 0.8;
    }
    expect_field(&t, &format!("strategy[{last}].steps[0].hull_vertices"));
    // Not JSON / wrong version / a field of the wrong type: malformed, the field named.
    assert!(matches!(
        Certificate::from_json("{"),
        Err(CertificateError::Json { .. })
    ));
    let bumped = text.replacen("\"version\": 4", "\"version\": 99", 1);
    assert_ne!(bumped, text);
    assert!(
        matches!(Certificate::from_json(&bumped), Err(CertificateError::Malformed { field, .. }) if field == "version")
    );
    let mut v = doc(&cert);
    v["strategy"][0]["horizon"] = serde_json::json!("seven");
    assert!(matches!(
        check(&v, Some(&sc), &skills, None, &mut |_, _| true),
        Err(CertificateError::Malformed { field, .. }) if field == "strategy[0].horizon"
    ));
}

#[test]
fn the_certificate_carries_its_scenario_and_old_versions_still_check() {
    let (sc, skills, mut v) = setup();
    let cert = verify(&mut v, "a_then_b", SearchMode::Complete);
    let doc = |c: &Certificate| serde_json::to_value(c).unwrap();
    let run = |d: &serde_json::Value, given: Option<&Scenario>| {
        check(d, given, &skills, None, &mut |_, _| true).unwrap()
    };
    // Version 3: the document's own scenario, no file needed; it is the given one, less its
    // skill table.
    let carried = cert.scenario().unwrap();
    assert_eq!(carried.hash(), sc.hash());
    assert_eq!(carried.tasks().len(), sc.tasks().len());
    assert!(carried.skills().is_empty());
    assert!(run(&doc(&cert), None).checks);
    // An edited region in the carried text: refused, naming the field and what changed.
    let moved = cert.scenario.toml.as_deref().unwrap().replace(
        "rect = [3.3, 3.7, 0.6, 1.7]",
        "rect = [3.35, 3.75, 0.6, 1.7]",
    );
    assert_ne!(Some(moved.as_str()), cert.scenario.toml.as_deref());
    let mut t = cert.clone();
    t.scenario.toml = Some(moved);
    let m = run(&doc(&t), Some(&sc)).mismatch.expect("refused");
    assert_eq!(m.field, "scenario.toml");
    assert!(m.found.contains("region `o` (regions[2]): `rect` changed from [3.35, 3.75, 0.6, 1.7] to [3.3, 3.7, 0.6, 1.7]"), "{m:?}");
    assert_eq!(run(&doc(&t), None).mismatch.unwrap().field, "scenario.toml");
    // Non-physical edits keep the hash: the certified task's formula is cross-checked with the
    // carried task of that name; text the certificate does not refer to (a description) is an
    // input that changes nothing certified, like the run budget.
    let mut t = cert.clone();
    t.scenario.toml = t.scenario.toml.map(|x| x.replace("!o U b", "!o U a"));
    assert_eq!(run(&doc(&t), None).mismatch.unwrap().field, "task.formula");
    let mut t = cert.clone();
    t.scenario.toml = t
        .scenario
        .toml
        .map(|x| x.replace("far has no skill", "far away"));
    assert_ne!(t, cert);
    assert!(run(&doc(&t), None).checks);
    // A text that is not the canonical one of its scenario is not the regenerated document.
    let mut t = cert.clone();
    t.scenario.toml = t.scenario.toml.map(|x| format!("# a comment\n{x}"));
    assert_eq!(run(&doc(&t), None).mismatch.unwrap().field, "scenario.toml");
    // Another scenario given: the first physical difference is named.
    let wider = Scenario::from_toml(
        &include_str!("../scenarios/corridor.toml").replace("xmax = 6.0", "xmax = 6.5"),
        "wider.toml",
    )
    .unwrap();
    let m = run(&doc(&cert), Some(&wider)).mismatch.unwrap();
    assert_eq!(m.field, "scenario.hash");
    assert!(
        m.expected
            .contains("`workspace.xmax` changed from 6.0 to 6.5"),
        "{m:?}"
    );
    // The skills folder is an input taken as recorded; the regeneration keeps it.
    let mut t = cert.clone();
    t.skills_folder = Some("/somewhere/skills".into());
    assert!(run(&doc(&t), None).checks);
    // Version 2 (no scenario.toml, no skills_folder) still reads and checks with its scenario;
    // `corridor` is built in, so without one it is the crate's; a name that is not built in is
    // named, and never opened as a path.
    let mut old = doc(&cert);
    old["version"] = 2.into();
    old["scenario"].as_object_mut().unwrap().remove("toml");
    old.as_object_mut().unwrap().remove("skills_folder");
    let parsed = Certificate::from_value(&old).unwrap();
    assert!(run(&old, Some(&sc)).checks, "{:?}", run(&old, Some(&sc)));
    assert_eq!(parsed.scenario().unwrap().hash(), sc.hash());
    assert!(run(&old, None).checks, "{:?}", run(&old, None));
    let mut other = old.clone();
    other["scenario"]["name"] = "corridor_copy".into();
    let parsed = Certificate::from_value(&other).unwrap();
    assert!(
        matches!(parsed.scenario(), Err(CertificateError::Field { field, .. }) if field == "scenario.name")
    );
    assert_eq!(run(&other, None).mismatch.unwrap().field, "scenario.name");
    // Version 3 (the fields of version 4, computed with the platform libm's sin/cos): read and
    // regenerated as before; where it differs, the mismatch says why an older document may.
    let mut v3 = doc(&cert);
    v3["version"] = 3.into();
    assert!(run(&v3, None).checks, "{:?}", run(&v3, None));
    let mut t = cert.clone();
    for v in &mut t.strategy[0].steps[0].hull_vertices {
        v[0] *= 0.8;
    }
    let current = run(&doc(&t), None).mismatch.expect("an edited set");
    assert!(!current.expected.contains("libm"), "{current:?}");
    let mut older = doc(&t);
    older["version"] = 3.into();
    let m = run(&older, None).mismatch.expect("an edited set");
    assert_eq!(m.field, current.field);
    assert!(
        m.expected
            .contains("a version-3 document, computed with the platform libm's sin/cos"),
        "{m:?}"
    );
    // A version-3 document without its scenario is not the regenerated one.
    let mut absent = doc(&cert);
    absent["scenario"].as_object_mut().unwrap().remove("toml");
    assert_eq!(
        run(&absent, Some(&sc)).mismatch.unwrap().field,
        "scenario.toml"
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
        noise: NoiseKind::Iid,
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
    // Per step: the departures and the counts add up, and the tube's steps are all there.
    assert_eq!(s.per_step.len(), s.steps);
    assert_eq!(
        s.per_step.iter().map(|c| c.task_departures).sum::<usize>(),
        s.departures
    );
    // A shrunk set is left by robots, counted at its step and leg, measured three ways.
    let mut shrunk = plan.clone();
    let k = shrunk.iter().position(|p| !p.sets.is_empty()).unwrap();
    let j = shrunk[k].sets.len() / 2;
    let hull = match &shrunk[k].sets[j] {
        skillweave_core::reach::ReachSet::Padded(p) => p.clone(),
        _ => unreachable!("legs carry padded hulls"),
    };
    let (lo, hi) = hull.hull().bounds();
    let mid: Vec<[f64; 3]> = (0..3)
        .map(|i| {
            let mut c = [
                (lo[0] + hi[0]) / 2.0,
                (lo[1] + hi[1]) / 2.0,
                (lo[2] + hi[2]) / 2.0,
            ];
            c[i] += 1e-4;
            c
        })
        .chain([[
            (lo[0] + hi[0]) / 2.0,
            (lo[1] + hi[1]) / 2.0,
            (lo[2] + hi[2]) / 2.0 + 2e-4,
        ]])
        .collect();
    let tiny = skillweave_core::reach::Hull::of_points(&mid).unwrap();
    shrunk[k].sets[j] = skillweave_core::reach::ReachSet::Padded(
        skillweave_core::reach::PaddedHull::new(tiny, 1e-4, hull.scaling()).unwrap(),
    );
    let s = rollout(&sc, &skills, &graph.dfa, &shrunk, &init, &cfg).unwrap();
    let t: usize = shrunk[..k].iter().map(|p| p.leg.horizon).sum::<usize>() + j + 1;
    let at = s.per_step[t - 1];
    assert_eq!((at.step, at.leg, at.leg_step), (t, k, j + 1));
    assert!(at.outside > 2900 && s.outside_sets == at.outside, "{at:?}");
    assert_eq!(s.per_leg_outside[k], at.outside);
    assert_eq!(s.set_departures.first_step, Some(t));
    assert!(s.set_departures.max_distance > 0.0 && s.position_departures.robots > 0);
    // Worst-case noise: every process stays within V; the adversary leaves at least as many
    // robots outside the sets as i.i.d. noise, and with no noise nobody collides.
    let run = |noise| {
        rollout(
            &sc,
            &skills,
            &graph.dfa,
            &plan,
            &init,
            &RolloutConfig { noise, ..cfg },
        )
        .unwrap()
    };
    let iid = run(NoiseKind::Iid);
    let adv = run(NoiseKind::Adversarial);
    assert!(adv.outside_sets >= iid.outside_sets);
    assert!(adv.set_departures.max_distance >= iid.set_departures.max_distance);
    for k in [NoiseKind::None, NoiseKind::Corners, NoiseKind::Switching] {
        assert_eq!(run(k).noise, k);
    }
}

#[test]
fn the_search_tube_is_the_search_own_legs_rerun_from_their_recorded_seeds() {
    use skillweave_core::certificate::{search_tube, Tube};
    use skillweave_core::reach::ReachSet;
    let (sc, skills, mut v) = setup();
    let spec = v.resolve("a_then_b", None).unwrap();
    let run = v
        .verify(&spec, &options(SearchMode::Best), &mut |_, _| true)
        .unwrap();
    let cert = Certificate::build(v.scenario(), v.skills(), &run);
    assert!(cert.verified);
    let searched = run.result.strategy.clone().unwrap();
    let bounds = |sets: &[ReachSet]| -> Vec<([f64; 3], [f64; 3])> {
        sets.iter()
            .map(|s| match s {
                ReachSet::Padded(p) => p.hull().bounds(),
                _ => unreachable!("legs carry padded hulls"),
            })
            .collect()
    };
    let tube = cert
        .validation_plan(Tube::Search, &sc, &skills, &mut |_, _| true)
        .unwrap();
    let certified = cert
        .validation_plan(Tube::Certified, &sc, &skills, &mut |_, _| true)
        .unwrap();
    assert_eq!(tube.len(), searched.len());
    let mut differs = false;
    for (k, (got, want)) in tube.iter().zip(&searched).enumerate() {
        assert_eq!(got.leg.horizon, want.horizon, "leg {k}");
        assert_eq!(got.leg.skill, want.skill, "leg {k}");
        let Some(rec) = want.record.as_deref() else {
            assert!(got.sets.is_empty());
            continue;
        };
        // The sets are the search's own (rebuilt from its hull vertices)...
        let own = cert.parameters.recorded_sets(k, &rec.steps).unwrap();
        assert_eq!(got.sets.len(), own.len(), "leg {k}");
        assert_eq!(bounds(&got.sets), bounds(&own), "leg {k}");
        // ...not the certified ones (other seeds, other samples).
        differs |= bounds(&got.sets) != bounds(&certified[k].sets);
    }
    assert!(differs, "the search's tube is the certifying re-run's");
    // A recorded search seed that is not the search's is named by its field.
    let k = cert
        .strategy
        .iter()
        .position(|l| l.search_seed.is_some())
        .unwrap();
    let mut forged = cert.clone();
    forged.strategy[k].search_seed = forged.strategy[k].search_seed.map(|s| s ^ 1);
    forged.strategy[k].search_horizon = Some(1);
    let err = search_tube(&forged, &sc, &skills, &mut |_, _| true).unwrap_err();
    let text = err.to_string();
    assert!(
        text.contains(&format!("strategy[{k}].search_seed"))
            || text.contains(&format!("strategy[{k}].search_horizon")),
        "{text}"
    );
    // An unknown tube names the allowed ones.
    let bad = Tube::parse("audit").unwrap_err().to_string();
    assert!(bad.contains("certified") && bad.contains("search") && bad.contains("audit"));
    assert_eq!(Tube::parse("search").unwrap(), Tube::Search);
}

#[test]
fn a_formulas_own_error_comes_before_the_initial_set_lookup() {
    let (_, _, v) = setup();
    for (task, init, needle) in [
        ("((", None, "(("),
        ("G a", None, "co-safe"),
        ("F l9", None, "l9"),
        ("F l9", Some("nowhere"), "l9"),
    ] {
        let msg = v.resolve(task, init).expect_err("refused").to_string();
        assert!(
            msg.contains(needle) && !msg.contains("initial set"),
            "{task}: {msg}"
        );
    }
    let msg = v.resolve("F a", None).expect_err("no init").to_string();
    assert!(msg.contains("initial set (give one with --init)"), "{msg}");
    let msg = v
        .resolve("F a", Some("nowhere"))
        .expect_err("unknown init")
        .to_string();
    assert!(msg.contains("nowhere"), "{msg}");
}
