//! The `f32` network path on the shipped skills: agreement with `f64` to single-precision
//! accuracy, independence of the batch and the thread count, the `f32` weights being the file's,
//! the law's missing Lipschitz bound in `f32`, and the precision travelling through the composer,
//! the certificate (old documents read as `f64`) and `check`, with step mode refusing `f32`.

use std::path::PathBuf;
use std::sync::Arc;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use skillweave_core::certificate::{check, Certificate};
use skillweave_core::compose::{ComposeError, ComposeSkill, SearchMode, Verifier, VerifyOptions};
use skillweave_core::policy::feedback::SkillLaw;
use skillweave_core::policy::{load_skill, NetworkPrecision, PositionBox, Skill};
use skillweave_core::reach::{FeedbackLaw, Mode};
use skillweave_core::scenario::Scenario;

const F32: NetworkPrecision = NetworkPrecision::F32;
const F64: NetworkPrecision = NetworkPrecision::F64;

fn skill_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../agents/skills/paper")
        .join(format!("{name}.safetensors"))
}

fn shipped(name: &str) -> Arc<Skill> {
    Arc::new(load_skill(skill_path(name), None).expect("the shipped skills are in the repository"))
}

/// States with positions in the workspace and any heading.
fn states(sc: &Scenario, n: usize, seed: u64) -> Vec<f64> {
    let [x0, x1, y0, y1] = sc.layout().workspace().bounds();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .flat_map(|_| {
            [
                rng.random_range(x0..x1),
                rng.random_range(y0..y1),
                rng.random_range(-4.0..4.0),
            ]
        })
        .collect()
}

/// The normalised observations the network sees for `x` (f64), through the skill's own
/// pipeline: the observation transform, then the normaliser (read back from the metadata).
fn network_inputs(skill: &Skill, x: &[f64]) -> Vec<f64> {
    let d = skill.obs_dim();
    let mut obs = vec![0.0; x.len() / 3 * d];
    for (s, o) in x.chunks_exact(3).zip(obs.chunks_exact_mut(d)) {
        skill.observation().observe([s[0], s[1], s[2]], o);
    }
    if let Some(n) = &skill.metadata().observation.normalize {
        for row in obs.chunks_exact_mut(d) {
            for (k, v) in row.iter_mut().enumerate() {
                *v = ((*v - n.mean[k]) / (n.var[k] + n.epsilon).sqrt()).clamp(-n.clip, n.clip);
            }
        }
    }
    obs
}

#[test]
fn f32_agrees_with_f64_on_the_shipped_skills() {
    let sc = Scenario::builtin("paper").unwrap();
    let u_max = [sc.robot().u1_max, sc.robot().u2_max];
    for name in ["l1", "l2", "l3"] {
        let skill = shipped(name);
        let x = states(&sc, 20_000, 1);
        // The raw network outputs, before the clip: relative to their scale.
        let obs = network_inputs(&skill, &x);
        let y64 = skill.mlp().forward(&obs).unwrap();
        let obs32: Vec<f32> = obs.iter().map(|&v| v as f32).collect();
        let y32 = skill.mlp().forward_f32(&obs32).unwrap();
        let scale = y64.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let worst = y64
            .iter()
            .zip(&y32)
            .fold(0.0f64, |m, (a, b)| m.max((a - f64::from(*b)).abs()));
        assert!(
            worst <= 1e-5 * scale,
            "{name}: network outputs differ by {worst} (scale {scale})"
        );
        assert!(
            worst > 0.0,
            "{name}: the f32 path is really single precision"
        );
        // The physical inputs through the whole pipeline (clip and scaling in f64).
        let u64 = skill.skill_action_in(&x, u_max, F64).unwrap();
        let u32 = skill.skill_action_in(&x, u_max, F32).unwrap();
        assert_eq!(
            u64,
            skill.skill_action(&x, u_max).unwrap(),
            "f64 is the default"
        );
        for (i, (a, b)) in u64.iter().zip(&u32).enumerate() {
            let bound = u_max[i % 2] * 1e-5;
            assert!((a - b).abs() <= bound, "{name} input {i}: {a} vs {b}");
        }
        // And the pipeline's f32 network is the network's f32 pass (same rounding of inputs).
        let a32 = skill.evaluate_in(&obs_raw(&skill, &x), F32).unwrap();
        for (i, (a, y)) in a32.iter().zip(&y32).enumerate() {
            assert_eq!(*a, f64::from(*y).clamp(-1.0, 1.0), "{name} action {i}");
        }
    }
}

/// Raw (unnormalised) observations of `x`.
fn obs_raw(skill: &Skill, x: &[f64]) -> Vec<f64> {
    let d = skill.obs_dim();
    let mut obs = vec![0.0; x.len() / 3 * d];
    for (s, o) in x.chunks_exact(3).zip(obs.chunks_exact_mut(d)) {
        skill.observation().observe([s[0], s[1], s[2]], o);
    }
    obs
}

#[test]
fn f32_weights_are_the_file_values_and_results_do_not_depend_on_batch_or_threads() {
    let sc = Scenario::builtin("paper").unwrap();
    let skill = shipped("l3");
    for l in skill.mlp().layers() {
        let widened: Vec<f64> = l.weight_f32().iter().map(|&v| f64::from(v)).collect();
        assert_eq!(widened, l.weight(), "the file's F32 values, exactly");
        let widened: Vec<f64> = l.bias_f32().iter().map(|&v| f64::from(v)).collect();
        assert_eq!(widened, l.bias());
    }
    let u_max = [sc.robot().u1_max, sc.robot().u2_max];
    let x = states(&sc, 5_000, 2);
    let all = skill.skill_action_in(&x, u_max, F32).unwrap();
    // A tail on its own (other block and tile positions) gives the same bits.
    let off = 1_237;
    let tail = skill.skill_action_in(&x[off * 3..], u_max, F32).unwrap();
    assert_eq!(&all[off * 2..], &tail[..]);
    let single = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(|| skill.skill_action_in(&x, u_max, F32).unwrap());
    assert_eq!(all, single, "thread count");
}

#[test]
fn an_f32_law_reports_no_lipschitz_bound() {
    let sc = Scenario::builtin("paper").unwrap();
    let [x0, x1, y0, y1] = sc.layout().workspace().bounds();
    let r = sc.robot();
    let law = SkillLaw::new(
        "l3",
        shipped("l3"),
        [r.u1_max, r.u2_max],
        &PositionBox::new(x0, x1, y0, y1).unwrap(),
    )
    .unwrap();
    assert_eq!(law.precision(), F64);
    let l = law.lipschitz_bound().expect("f64 has the spectral bound");
    assert!(l.is_finite() && l > 0.0);
    let law32 = law.with_precision(F32);
    assert_eq!(law32.precision(), F32);
    assert_eq!(law32.lipschitz_bound(), None);
    let x = states(&sc, 100, 3);
    let pts: Vec<[f64; 3]> = x.chunks_exact(3).map(|s| [s[0], s[1], s[2]]).collect();
    let mut u = vec![[0.0; 2]; pts.len()];
    law32.inputs(&pts, &mut u);
    let want = law32
        .skill()
        .skill_action_in(&x, [r.u1_max, r.u2_max], F32)
        .unwrap();
    assert_eq!(u.iter().flatten().copied().collect::<Vec<_>>(), want);
}

fn paper_session() -> (Scenario, Vec<ComposeSkill>, Verifier) {
    let sc = Scenario::builtin("paper").unwrap();
    let skills: Vec<ComposeSkill> = ["l1", "l3"]
        .iter()
        .map(|n| {
            let bytes = std::fs::read(skill_path(n)).unwrap();
            ComposeSkill::from_skill(n, shipped(n), &bytes, &sc).unwrap()
        })
        .collect();
    let v = Verifier::new(sc.clone(), skills.clone()).unwrap();
    (sc, skills, v)
}

fn options(precision: NetworkPrecision) -> VerifyOptions {
    let mut o = VerifyOptions {
        precision,
        ..VerifyOptions::default()
    };
    o.reach.num_samples = 2_000;
    o.search.mode = SearchMode::Paper;
    o
}

fn certify(v: &mut Verifier, o: &VerifyOptions) -> Result<Certificate, ComposeError> {
    let spec = v.resolve("sec5", None)?;
    let run = v.verify(&spec, o, &mut |_, _| true)?;
    Ok(Certificate::build(v.scenario(), v.skills(), &run))
}

#[test]
fn the_precision_travels_through_verify_certificate_and_check() {
    let (sc, skills, mut v) = paper_session();
    let c32 = certify(&mut v, &options(F32)).unwrap();
    assert!(c32.verified, "{:?}", c32.attempts);
    assert_eq!(c32.parameters.precision, F32);
    let text = c32.to_json();
    assert!(text.contains("\"precision\": \"f32\""));
    let back = Certificate::from_json(&text).unwrap();
    assert_eq!(back, c32);
    let doc = |c: &Certificate| serde_json::to_value(c).unwrap();
    let rep = check(&doc(&back), Some(&sc), &skills, None, &mut |_, _| true).unwrap();
    assert!(rep.checks, "check re-runs in f32: {rep:?}");

    // The f64 certificate: a different cache key and seed per leg, and different sets.
    let c64 = certify(&mut v, &options(F64)).unwrap();
    assert!(c64.verified);
    assert_eq!(c64.parameters.precision, F64);
    assert_ne!(c64.strategy[0].search_seed, c32.strategy[0].search_seed);
    // Relabelling the f32 document as f64 is caught by the re-run (seed or sets differ).
    let mut t = c32.clone();
    t.parameters.precision = F64;
    let r = check(&doc(&t), Some(&sc), &skills, None, &mut |_, _| true).unwrap();
    assert!(!r.checks);
    let field = r.mismatch.unwrap().field;
    assert!(
        field.starts_with("strategy[") || field.starts_with("attempts["),
        "{field}"
    );

    // A document without the field (written before it existed) reads as f64, but a check
    // compares every field: the regenerated document has it.
    let mut old = doc(&c64);
    old["parameters"]
        .as_object_mut()
        .unwrap()
        .remove("precision")
        .expect("the field is written");
    let parsed = Certificate::from_value(&old).unwrap();
    assert_eq!(parsed.parameters.precision, F64);
    let r = check(&old, Some(&sc), &skills, None, &mut |_, _| true).unwrap();
    assert_eq!(r.mismatch.unwrap().field, "parameters.precision");
}

#[test]
fn step_mode_refuses_f32() {
    let (_, _, mut v) = paper_session();
    let mut o = options(F32);
    o.reach.mode = Mode::Step;
    match certify(&mut v, &o) {
        Err(ComposeError::Param { field, value, .. }) => {
            assert_eq!((field, value.as_str()), ("precision", "f32"))
        }
        other => panic!("{:?}", other.map(|c| c.verified)),
    }
    assert!(o.validate().is_err());
    o.precision = F64;
    assert!(o.validate().is_ok());
}
