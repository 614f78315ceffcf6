//! Builders of skill files for the policy integration tests.

#![allow(dead_code)]

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::{json, Value};
use skillweave_core::policy::container::{self, Container, Dtype, RawTensor};
use skillweave_core::policy::METADATA_KEY;

/// The goal point of the test skills.
pub const GOAL: [f64; 2] = [1.5, 2.5];

/// A valid metadata document for `sizes` (goal_relative_v1, action box [-1, 1]^2).
pub fn meta(sizes: &[usize], activation: &str, kind: &str, normalize: bool) -> Value {
    let mut v = json!({
        "format_version": 1, "activation": activation, "layer_sizes": sizes,
        "observation": {"id": "goal_relative_v1", "dim": sizes[0],
                        "params": {"goal_x": GOAL[0], "goal_y": GOAL[1]}},
        "action": {"kind": kind, "low": [-1.0, -1.0], "high": [1.0, 1.0]},
        "goal": "xi2", "scenario_hash": "feedbeef",
        "training": {"algorithm": "SAC", "steps": 10, "seed": 1}
    });
    if normalize {
        v["observation"]["normalize"] = json!({
            "mean": [2.5, 2.5, 0.0, 0.0, 0.0, 0.0], "var": [2.0, 2.0, 0.5, 0.5, 4.0, 4.0],
            "clip": 5.0, "epsilon": 1e-8});
    }
    v
}

/// Random f32-representable layers for `sizes` (weights uniform in ±`scale / sqrt(in)`).
pub fn layers(sizes: &[usize], seed: u64, scale: f64) -> Vec<(Vec<f64>, Vec<f64>)> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    sizes
        .windows(2)
        .map(|w| {
            let s = scale / (w[0] as f64).sqrt();
            let weight = (0..w[0] * w[1])
                .map(|_| f64::from(rng.random_range(-s..s) as f32))
                .collect();
            let bias = (0..w[1])
                .map(|_| f64::from(rng.random_range(-0.1..0.1f64) as f32))
                .collect();
            (weight, bias)
        })
        .collect()
}

/// A container holding `layers` (F32) and the metadata document.
pub fn container(sizes: &[usize], layers: &[(Vec<f64>, Vec<f64>)], meta: &Value) -> Container {
    let mut c = Container::default();
    c.metadata.insert(METADATA_KEY.into(), meta.to_string());
    for (i, (w, b)) in layers.iter().enumerate() {
        c.tensors.insert(
            format!("layers.{i}.weight"),
            RawTensor {
                dtype: Dtype::F32,
                shape: vec![sizes[i + 1], sizes[i]],
                values: w.clone(),
            },
        );
        c.tensors.insert(
            format!("layers.{i}.bias"),
            RawTensor {
                dtype: Dtype::F32,
                shape: vec![sizes[i + 1]],
                values: b.clone(),
            },
        );
    }
    c
}

/// The bytes of a valid 6-40-40-2 skill.
pub fn valid_bytes(activation: &str, kind: &str, normalize: bool) -> Vec<u8> {
    let sizes = [6, 40, 40, 2];
    container::write(&container(
        &sizes,
        &layers(&sizes, 7, 2.0),
        &meta(&sizes, activation, kind, normalize),
    ))
}
