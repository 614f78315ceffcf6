//! Inference through the public API: the full `skill_action` pipeline against a naive oracle,
//! thread-count independence, the external-transform seam, and the state → input Lipschitz bound
//! checked by brute force.

mod policy_common;

use policy_common::{container, layers, meta, valid_bytes, GOAL};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use skillweave_core::observation::ObservationTransform;
use skillweave_core::policy::{
    goal_relative_v1, skill_from_bytes, skill_from_container, ObservationFn, PolicyError,
    PositionBox, Skill,
};

const U_MAX: [f64; 2] = [0.22, 0.15];

fn random_states(n: usize, seed: u64) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .flat_map(|_| {
            [
                rng.random_range(0.0..5.0),
                rng.random_range(0.0..5.0),
                rng.random_range(-4.0..4.0),
            ]
        })
        .collect()
}

/// Everything written out per sample, independent of the crate's code paths.
fn oracle(
    state: &[f64],
    sizes: &[usize],
    layers: &[(Vec<f64>, Vec<f64>)],
    tanh: bool,
    squash: bool,
    norm: Option<(&[f64], &[f64], f64, f64)>,
) -> [f64; 2] {
    let (x, y, th) = (state[0], state[1], state[2]);
    let (dx, dy) = (GOAL[0] - x, GOAL[1] - y);
    let mut h = vec![
        x,
        y,
        th.cos(),
        th.sin(),
        th.cos() * dx + th.sin() * dy,
        -th.sin() * dx + th.cos() * dy,
    ];
    if let Some((mean, var, clip, eps)) = norm {
        for i in 0..h.len() {
            h[i] = ((h[i] - mean[i]) / (var[i] + eps).sqrt()).clamp(-clip, clip);
        }
    }
    for (k, (w, b)) in layers.iter().enumerate() {
        let (rows, cols) = (sizes[k + 1], sizes[k]);
        let mut next: Vec<f64> = (0..rows)
            .map(|i| b[i] + (0..cols).map(|j| w[i * cols + j] * h[j]).sum::<f64>())
            .collect();
        if k + 1 < layers.len() {
            for v in &mut next {
                *v = if tanh { v.tanh() } else { v.max(0.0) };
            }
        }
        h = next;
    }
    let a = |z: f64| if squash { z.tanh() } else { z.clamp(-1.0, 1.0) };
    [a(h[0]) * U_MAX[0], a(h[1]) * U_MAX[1]]
}

#[test]
fn skill_action_matches_the_oracle() {
    let sizes = [6, 40, 40, 2];
    let mean = [2.5, 2.5, 0.0, 0.0, 0.0, 0.0];
    let var = [2.0, 2.0, 0.5, 0.5, 4.0, 4.0];
    for (act, kind, normalize) in [
        ("relu", "clip", true),
        ("tanh", "clip", false),
        ("relu", "tanh_squash", false),
        ("tanh", "tanh_squash", true),
    ] {
        let ls = layers(&sizes, 3, 3.0);
        let skill = skill_from_container(
            container(&sizes, &ls, &meta(&sizes, act, kind, normalize)),
            None,
        )
        .unwrap();
        let states = random_states(3000, 4);
        let u = skill.skill_action(&states, U_MAX).unwrap();
        let norm = normalize.then_some((&mean[..], &var[..], 5.0, 1e-8));
        let mut clipped = 0;
        for (s, got) in states.chunks_exact(3).zip(u.chunks_exact(2)) {
            let want = oracle(s, &sizes, &ls, act == "tanh", kind == "tanh_squash", norm);
            for k in 0..2 {
                assert!(
                    (got[k] - want[k]).abs() <= 1e-13,
                    "{act} {kind}: {got:?} vs {want:?}"
                );
                clipped += usize::from(got[k].abs() == U_MAX[k]);
            }
        }
        if kind == "clip" {
            assert!(clipped > 0, "{act}: the clip branch was not exercised");
        }
    }
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let skill = skill_from_bytes(&valid_bytes("tanh", "clip", true), None).unwrap();
    let states = random_states(20_000, 5);
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| skill.skill_action(&states, U_MAX).unwrap())
    };
    let one = run(1);
    assert_eq!(one, run(2));
    assert_eq!(one, run(3));
}

struct Shifted(ObservationTransform);

impl ObservationFn for Shifted {
    fn id(&self) -> &str {
        "goal_relative_v1"
    }
    fn dim(&self) -> usize {
        6
    }
    fn observe(&self, state: [f64; 3], out: &mut [f64]) {
        self.0.observe(state, out)
    }
    fn lipschitz_bound(&self, domain: &PositionBox) -> f64 {
        ObservationFn::lipschitz_bound(&self.0, domain)
    }
}

struct Other;

impl ObservationFn for Other {
    fn id(&self) -> &str {
        "lidar_v1"
    }
    fn dim(&self) -> usize {
        6
    }
    fn observe(&self, _: [f64; 3], out: &mut [f64]) {
        out.fill(0.0)
    }
    fn lipschitz_bound(&self, _: &PositionBox) -> f64 {
        0.0
    }
}

#[test]
fn external_transforms_plug_in_and_are_checked() {
    let skill = skill_from_bytes(&valid_bytes("relu", "clip", false), None).unwrap();
    let states = random_states(100, 6);
    let ext = Shifted(goal_relative_v1(GOAL));
    assert_eq!(
        skill.skill_action_with(&ext, &states, U_MAX).unwrap(),
        skill.skill_action(&states, U_MAX).unwrap()
    );
    assert!(matches!(
        skill.skill_action_with(&Other, &states, U_MAX),
        Err(PolicyError::BadArgument { .. })
    ));
    assert!(matches!(
        skill.skill_action(&states[..7], U_MAX),
        Err(PolicyError::InputShape { .. })
    ));
    let mut bad = states.clone();
    bad[3 * 4 + 2] = f64::NAN;
    assert!(matches!(
        skill.skill_action(&bad, U_MAX),
        Err(PolicyError::NonFiniteInput { row: 4, col: 2, .. })
    ));
}

fn max_ratio(skill: &Skill, domain: &PositionBox, seed: u64, step: f64) -> f64 {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let n = 20_000;
    let a = random_states(n, seed + 100);
    let b: Vec<f64> = a
        .chunks_exact(3)
        .flat_map(|s| {
            [
                (s[0] + rng.random_range(-step..step)).clamp(domain.xmin, domain.xmax),
                (s[1] + rng.random_range(-step..step)).clamp(domain.ymin, domain.ymax),
                s[2] + rng.random_range(-step..step),
            ]
        })
        .collect();
    let (ua, ub) = (
        skill.skill_action(&a, U_MAX).unwrap(),
        skill.skill_action(&b, U_MAX).unwrap(),
    );
    (0..n)
        .map(|i| {
            let du =
                ((ua[2 * i] - ub[2 * i]).powi(2) + (ua[2 * i + 1] - ub[2 * i + 1]).powi(2)).sqrt();
            let ds = (0..3)
                .map(|k| (a[3 * i + k] - b[3 * i + k]).powi(2))
                .sum::<f64>()
                .sqrt();
            if ds > 0.0 {
                du / ds
            } else {
                0.0
            }
        })
        .fold(0.0, f64::max)
}

#[test]
fn state_to_input_bound_holds_by_brute_force() {
    let domain = PositionBox::new(0.0, 5.0, 0.0, 5.0).unwrap();
    for (act, kind, normalize) in [("relu", "clip", true), ("tanh", "tanh_squash", false)] {
        let bytes = valid_bytes(act, kind, normalize);
        let skill = skill_from_bytes(&bytes, None).unwrap();
        let bound = skill.lipschitz_state_to_input(&domain, U_MAX).unwrap();
        let obs = ObservationFn::lipschitz_bound(&goal_relative_v1(GOAL), &domain);
        assert_eq!(bound.observation, obs);
        assert!((bound.total - obs * bound.network.product).abs() <= 1e-12 * bound.total);
        for (seed, step) in [(1, 1e-4), (2, 1e-2), (3, 0.5)] {
            let worst = max_ratio(&skill, &domain, seed, step);
            assert!(
                worst <= bound.total,
                "{act} {kind}: {worst} > {}",
                bound.total
            );
            assert!(worst > 0.0);
        }
        // The observation → action bound is the network factor without the input scaling.
        let oa = skill.lipschitz_observation_to_action();
        let ou = skill.lipschitz_observation_to_input(U_MAX).unwrap();
        assert!(ou.product <= oa.product * U_MAX[0].max(U_MAX[1]) * (1.0 + 1e-9));
    }
}
