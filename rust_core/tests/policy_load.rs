//! Loader validation through the public API: every malformed-skill error, and no panic on
//! arbitrary bytes (property test).

mod policy_common;

use policy_common::{container, layers, meta, valid_bytes};
use proptest::prelude::*;
use skillweave_core::policy::container::{self as ct, Dtype, RawTensor};
use skillweave_core::policy::{skill_from_bytes, skill_from_container, PolicyError};

const SIZES: [usize; 4] = [6, 40, 40, 2];

fn load_with(f: impl FnOnce(&mut ct::Container)) -> Result<(), PolicyError> {
    let mut c = container(
        &SIZES,
        &layers(&SIZES, 1, 1.0),
        &meta(&SIZES, "relu", "clip", true),
    );
    f(&mut c);
    skill_from_container(c, Some("feedbeef")).map(|_| ())
}

#[test]
fn valid_skill_round_trips_through_bytes() {
    let bytes = valid_bytes("tanh", "tanh_squash", true);
    let s = skill_from_bytes(&bytes, Some("feedbeef")).unwrap();
    let again = skill_from_bytes(&s.to_bytes(), None).unwrap();
    assert_eq!(again.metadata(), s.metadata());
    assert_eq!(again.mlp(), s.mlp());
}

#[test]
fn unknown_activation() {
    let err = load_with(|c| {
        let mut m = meta(&SIZES, "relu", "clip", true);
        m["activation"] = "swish".into();
        c.metadata.insert("skillweave".into(), m.to_string());
    });
    assert_eq!(
        err,
        Err(PolicyError::UnknownActivation {
            found: "swish".into()
        })
    );
}

#[test]
fn consecutive_layer_mismatch_names_both_tensors() {
    let err = load_with(|c| {
        c.tensors.insert(
            "layers.2.weight".into(),
            RawTensor {
                dtype: Dtype::F32,
                shape: vec![2, 39],
                values: vec![0.0; 78],
            },
        );
    })
    .unwrap_err();
    assert_eq!(
        err,
        PolicyError::LayerMismatch {
            previous: "layers.1.weight".into(),
            previous_shape: vec![40, 40],
            next: "layers.2.weight".into(),
            next_shape: vec![2, 39],
        }
    );
    let msg = err.to_string();
    assert!(
        msg.contains("`layers.1.weight`") && msg.contains("`layers.2.weight`"),
        "{msg}"
    );
}

#[test]
fn missing_tensor() {
    let err = load_with(|c| {
        c.tensors.remove("layers.1.bias");
    });
    assert_eq!(
        err,
        Err(PolicyError::MissingTensor {
            tensor: "layers.1.bias".into(),
            layers: 3
        })
    );
}

#[test]
fn observation_dim_mismatch() {
    let err = load_with(|c| {
        let mut m = meta(&SIZES, "relu", "clip", false);
        m["observation"]["dim"] = 7.into();
        c.metadata.insert("skillweave".into(), m.to_string());
    });
    assert!(
        matches!(&err, Err(PolicyError::ObservationDim { field, expected: 6, found: 7, .. }) if field == "observation.dim"),
        "{err:?}"
    );
}

#[test]
fn non_finite_weight_names_tensor_and_index() {
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let err = load_with(|c| {
            c.tensors.get_mut("layers.1.weight").unwrap().values[3 * 40 + 17] = bad;
        })
        .unwrap_err();
        match err {
            PolicyError::NonFinite {
                tensor,
                index,
                value,
            } => {
                assert_eq!((tensor.as_str(), index), ("layers.1.weight", vec![3, 17]));
                assert!(value.is_nan() == bad.is_nan() && (value.is_nan() || value == bad));
            }
            other => panic!("{other:?}"),
        }
    }
}

#[test]
fn other_scenario() {
    let bytes = valid_bytes("relu", "clip", false);
    assert_eq!(
        skill_from_bytes(&bytes, Some("0000")).err(),
        Some(PolicyError::ScenarioMismatch {
            expected: "0000".into(),
            found: "feedbeef".into()
        })
    );
    assert!(skill_from_bytes(&bytes, None).is_ok());
}

#[test]
fn bad_and_missing_metadata_fields() {
    let err = load_with(|c| {
        let mut m = meta(&SIZES, "relu", "clip", true);
        m["observation"]["params"]
            .as_object_mut()
            .unwrap()
            .remove("goal_x");
        c.metadata.insert("skillweave".into(), m.to_string());
    });
    assert_eq!(
        err,
        Err(PolicyError::MissingField {
            field: "observation.params.goal_x".into()
        })
    );
    let err = load_with(|c| {
        let mut m = meta(&SIZES, "relu", "clip", true);
        m["observation"]["normalize"]["epsilon"] = (-1.0).into();
        c.metadata.insert("skillweave".into(), m.to_string());
    });
    assert!(
        matches!(&err, Err(PolicyError::BadField { field, value, .. }) if field == "observation.normalize.epsilon" && value == "-1.0"),
        "{err:?}"
    );
    let err = load_with(|c| {
        let mut m = meta(&SIZES, "relu", "clip", true);
        m["action"]["low"] = serde_json::json!([-1.0, -1.0, -1.0]);
        m["action"]["high"] = serde_json::json!([1.0, 1.0, 1.0]);
        c.metadata.insert("skillweave".into(), m.to_string());
    });
    assert!(
        matches!(
            err,
            Err(PolicyError::ActionDim {
                expected: 2,
                found: 3,
                ..
            })
        ),
        "{err:?}"
    );
}

#[test]
fn truncated_file_at_every_length() {
    let bytes = valid_bytes("relu", "clip", true);
    for cut in 0..bytes.len() {
        match skill_from_bytes(&bytes[..cut], None) {
            Err(PolicyError::Truncated { .. }) | Err(PolicyError::BadHeader { .. }) => {}
            other => panic!("cut {cut}: {other:?}"),
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    /// Arbitrary bytes: an error, never a panic.
    #[test]
    fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..512)) {
        prop_assert!(skill_from_bytes(&bytes, None).is_err());
    }

    /// Corrupting one byte of a valid file: loads or fails with a typed error, never panics.
    #[test]
    fn flipped_byte_never_panics(pos in 0usize..20_000, val in any::<u8>()) {
        let mut bytes = valid_bytes("relu", "clip", true);
        let p = pos % bytes.len();
        bytes[p] = val;
        let _ = skill_from_bytes(&bytes, None);
    }
}
