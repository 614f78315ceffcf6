//! The network kernel's SIMD paths (scalar, AVX2, AVX-512), each forced through
//! `Mlp::forward_on` / `forward_f32_on`: bit-identical to each other on random networks and
//! inputs (tile and output remainders, both activations, both precisions) wherever the CPU has
//! the path, and a typed error naming the path where it lacks it.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use skillweave_core::policy::mlp::{Layer, Mlp};
use skillweave_core::policy::{Activation, PolicyError, SimdPath, SIMD_ENV};

fn random_mlp(sizes: &[usize], act: Activation, rng: &mut ChaCha8Rng) -> Mlp {
    let layers = sizes
        .windows(2)
        .enumerate()
        .map(|(i, w)| {
            let weight = (0..w[0] * w[1])
                .map(|_| rng.random_range(-1.0..1.0))
                .collect();
            let bias = (0..w[1]).map(|_| rng.random_range(-0.5..0.5)).collect();
            Layer::new(i, weight, [w[1], w[0]], bias).unwrap()
        })
        .collect();
    Mlp::new(layers, act).unwrap()
}

/// `path`'s outputs as bits, in `f64` and `f32`, over a few random networks and batch sizes;
/// `None` where the CPU lacks the path (after checking the error names it).
fn outputs(path: SimdPath) -> Option<Vec<u64>> {
    let mut rng = ChaCha8Rng::seed_from_u64(20);
    let mut bits = Vec::new();
    for (sizes, act) in [
        (&[6, 40, 40, 2][..], Activation::Relu),
        (&[6, 9, 17, 3][..], Activation::Tanh),
        (&[5, 2][..], Activation::Relu),
    ] {
        let mlp = random_mlp(sizes, act, &mut rng);
        for m in [1usize, 7, 23, 49, 1030] {
            let x: Vec<f64> = (0..m * sizes[0])
                .map(|_| rng.random_range(-3.0..3.0))
                .collect();
            let x32: Vec<f32> = x.iter().map(|&v| v as f32).collect();
            match (mlp.forward_on(path, &x), mlp.forward_f32_on(path, &x32)) {
                (Ok(y), Ok(y32)) => {
                    assert_eq!(y.len(), m * mlp.output_dim());
                    bits.extend(y.iter().map(|v| v.to_bits()));
                    bits.extend(y32.iter().map(|v| u64::from(v.to_bits())));
                }
                (Err(e), Err(e32)) => {
                    assert!(!path.is_supported(), "{path}: {e}");
                    assert_eq!(e, e32);
                    match &e {
                        PolicyError::UnsupportedSimd { path: p, .. } => {
                            assert_eq!(p, path.as_str())
                        }
                        other => panic!("{other:?}"),
                    }
                    assert!(e.to_string().contains(path.features()), "{e}");
                    return None;
                }
                (a, b) => panic!("{path}: f64 {a:?} but f32 {b:?}"),
            }
        }
    }
    assert!(path.is_supported());
    Some(bits)
}

#[test]
fn scalar_path_runs_everywhere() {
    assert!(outputs(SimdPath::Scalar).is_some());
}

#[test]
fn avx2_path_is_bit_identical_to_scalar_or_reported_missing() {
    let scalar = outputs(SimdPath::Scalar).unwrap();
    match outputs(SimdPath::Avx2) {
        Some(b) => assert!(b == scalar, "AVX2 differs from scalar"),
        None => eprintln!("AVX2 + FMA: not run, this CPU lacks it"),
    }
    #[cfg(target_arch = "x86_64")]
    assert_eq!(
        SimdPath::Avx2.is_supported(),
        std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
    );
}

#[test]
fn avx512_path_is_bit_identical_to_scalar_or_reported_missing() {
    let scalar = outputs(SimdPath::Scalar).unwrap();
    match outputs(SimdPath::Avx512) {
        Some(b) => assert!(b == scalar, "AVX-512 differs from scalar"),
        None => eprintln!("AVX-512F: not run, this CPU lacks it"),
    }
    #[cfg(target_arch = "x86_64")]
    assert_eq!(
        SimdPath::Avx512.is_supported(),
        std::arch::is_x86_feature_detected!("avx512f")
    );
}

/// The default path is the one `SKILLWEAVE_SIMD` names, else the widest supported one, and
/// gives the same bits as forcing it (where the setting names a path the CPU lacks, the
/// typed error instead).
#[test]
fn default_path_is_the_setting_or_the_widest_and_matches_forcing_it() {
    let w = match std::env::var(SIMD_ENV) {
        Ok(v) if !v.is_empty() => SimdPath::parse(&v, SIMD_ENV).unwrap(),
        _ => SimdPath::widest(),
    };
    if !w.is_supported() {
        // A forced path the CPU lacks: every evaluation reports it.
        let e = SimdPath::active().unwrap_err();
        assert!(matches!(e, PolicyError::UnsupportedSimd { ref path, .. } if path == w.as_str()));
        return;
    }
    assert_eq!(SimdPath::active().unwrap(), w);
    assert!(SimdPath::supported().contains(&w));
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mlp = random_mlp(&[6, 40, 40, 2], Activation::Relu, &mut rng);
    let x: Vec<f64> = (0..60).map(|_| rng.random_range(-3.0..3.0)).collect();
    assert_eq!(mlp.forward(&x).unwrap(), mlp.forward_on(w, &x).unwrap());
}
