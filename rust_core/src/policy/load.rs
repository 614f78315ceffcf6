//! Loading a skill file: the container, the metadata document, and the cross-checks between them
//! (layer chaining, observation and action sizes, finiteness, scenario binding), each failure a
//! typed [`PolicyError`] naming the tensor or field. Never panics, whatever the bytes.

use std::path::Path;

use super::container::{self, Container};
use super::error::PolicyError;
use super::format::{SkillMetadata, METADATA_KEY};
use super::mlp::{Layer, Mlp};
use super::observation::transform_for;
use super::skill::Skill;

/// Action size of every skill (unicycle inputs `(u1, u2)`).
pub const ACTION_DIM: usize = 2;

/// Reads and validates a skill file. With `expected_scenario_hash`, a skill trained for another
/// scenario is rejected ([`PolicyError::ScenarioMismatch`]).
pub fn load_skill(
    path: impl AsRef<Path>,
    expected_scenario_hash: Option<&str>,
) -> Result<Skill, PolicyError> {
    let path = path.as_ref();
    let bytes = crate::limits::read_regular(path, "skill file", crate::limits::MAX_SKILL_BYTES)
        .map_err(|e| PolicyError::Io {
            path: path.display().to_string(),
            reason: e.to_string(),
        })?;
    skill_from_bytes(&bytes, expected_scenario_hash)
}

/// Validates a skill held in memory (the bytes of a `.safetensors` file).
pub fn skill_from_bytes(
    bytes: &[u8],
    expected_scenario_hash: Option<&str>,
) -> Result<Skill, PolicyError> {
    skill_from_container(container::parse(bytes)?, expected_scenario_hash)
}

/// Validates a parsed container.
pub fn skill_from_container(
    mut c: Container,
    expected_scenario_hash: Option<&str>,
) -> Result<Skill, PolicyError> {
    let text = c
        .metadata
        .get(METADATA_KEY)
        .ok_or_else(|| PolicyError::MissingField {
            field: format!("__metadata__.{METADATA_KEY}"),
        })?;
    let meta = SkillMetadata::from_json_str(text)?;

    if let Some(expected) = expected_scenario_hash {
        meta.check_scenario_hash(expected)?;
    }

    let observation = transform_for(&meta.observation, &meta.goal)?;
    let tid = meta.observation.id.clone();
    let obs_dim = observation.dim();
    for (field, found) in [
        ("observation.dim", meta.observation.dim),
        ("layer_sizes[0]", meta.layer_sizes[0]),
    ] {
        if found != obs_dim {
            return Err(PolicyError::ObservationDim {
                transform: tid,
                field: field.into(),
                expected: obs_dim,
                found,
            });
        }
    }
    let n_layers = meta.layer_sizes.len() - 1;
    for (field, found) in [
        ("action.low length", meta.action.low.len()),
        (
            &*format!("layer_sizes[{n_layers}]"),
            meta.layer_sizes[n_layers],
        ),
    ] {
        if found != ACTION_DIM {
            return Err(PolicyError::ActionDim {
                field: field.to_string(),
                expected: ACTION_DIM,
                found,
            });
        }
    }

    let mut layers = Vec::with_capacity(n_layers);
    let mut prev_shape: Option<Vec<usize>> = None;
    for i in 0..n_layers {
        let wname = SkillMetadata::weight_name(i);
        let bname = SkillMetadata::bias_name(i);
        let w = c
            .tensors
            .remove(&wname)
            .ok_or_else(|| PolicyError::MissingTensor {
                tensor: wname.clone(),
                layers: n_layers,
            })?;
        let b = c
            .tensors
            .remove(&bname)
            .ok_or_else(|| PolicyError::MissingTensor {
                tensor: bname.clone(),
                layers: n_layers,
            })?;
        let expected = vec![meta.layer_sizes[i + 1], meta.layer_sizes[i]];
        if w.shape.len() != 2 {
            return Err(PolicyError::TensorShape {
                tensor: wname,
                expected,
                found: w.shape,
                reason: "a weight is a 2-D (out, in) matrix".into(),
            });
        }
        match &prev_shape {
            None if w.shape[1] != obs_dim => {
                return Err(PolicyError::ObservationDim {
                    transform: tid,
                    field: wname,
                    expected: obs_dim,
                    found: w.shape[1],
                })
            }
            Some(p) if p[0] != w.shape[1] => {
                return Err(PolicyError::LayerMismatch {
                    previous: SkillMetadata::weight_name(i - 1),
                    previous_shape: p.clone(),
                    next: wname,
                    next_shape: w.shape,
                })
            }
            _ => {}
        }
        if w.shape != expected {
            return Err(PolicyError::TensorShape {
                tensor: wname,
                expected,
                found: w.shape,
                reason: format!("layer_sizes[{i}..={}]", i + 1),
            });
        }
        if b.shape != [expected[0]] {
            return Err(PolicyError::TensorShape {
                tensor: bname,
                expected: vec![expected[0]],
                found: b.shape,
                reason: format!("one bias per row of `{wname}`"),
            });
        }
        prev_shape = Some(w.shape.clone());
        layers.push(Layer::new(
            i,
            w.values,
            [expected[0], expected[1]],
            b.values,
        )?);
    }
    if let Some(extra) = c.tensors.keys().next() {
        return Err(PolicyError::UnexpectedTensor {
            tensor: extra.clone(),
            layers: n_layers,
        });
    }
    let mlp = Mlp::new(layers, meta.activation)?;
    Ok(Skill::new(meta, mlp, observation))
}

#[cfg(test)]
mod tests {
    use super::super::container::{Dtype, RawTensor};
    use super::super::format::tests::sample_json;
    use super::*;

    fn tensor(shape: &[usize], fill: f64) -> RawTensor {
        RawTensor {
            dtype: Dtype::F32,
            shape: shape.to_vec(),
            values: vec![fill; shape.iter().product()],
        }
    }

    /// A valid container for the sample document (6 -> 4 -> 2).
    fn valid() -> Container {
        let mut c = Container::default();
        c.metadata
            .insert(METADATA_KEY.into(), sample_json().to_string());
        c.tensors
            .insert("layers.0.weight".into(), tensor(&[4, 6], 0.1));
        c.tensors.insert("layers.0.bias".into(), tensor(&[4], 0.0));
        c.tensors
            .insert("layers.1.weight".into(), tensor(&[2, 4], -0.2));
        c.tensors.insert("layers.1.bias".into(), tensor(&[2], 0.3));
        c
    }

    fn load(c: Container) -> Result<Skill, PolicyError> {
        skill_from_bytes(&container::write(&c), None)
    }

    #[test]
    fn valid_file_loads() {
        let s = load(valid()).unwrap();
        assert_eq!(s.mlp().layer_sizes(), vec![6, 4, 2]);
        assert_eq!(s.metadata().goal, "xi1");
    }

    #[test]
    fn missing_metadata_and_tensors() {
        let mut c = valid();
        c.metadata.clear();
        assert_eq!(
            load(c).err(),
            Some(PolicyError::MissingField {
                field: "__metadata__.skillweave".into()
            })
        );
        for name in ["layers.1.weight", "layers.0.bias"] {
            let mut c = valid();
            c.tensors.remove(name);
            assert_eq!(
                load(c).err(),
                Some(PolicyError::MissingTensor {
                    tensor: name.into(),
                    layers: 2
                })
            );
        }
        let mut c = valid();
        c.tensors
            .insert("layers.2.weight".into(), tensor(&[2, 2], 0.0));
        assert!(
            matches!(load(c), Err(PolicyError::UnexpectedTensor { tensor, .. }) if tensor == "layers.2.weight")
        );
    }

    #[test]
    fn shape_errors_name_the_tensors() {
        let mut c = valid();
        c.tensors
            .insert("layers.1.weight".into(), tensor(&[2, 5], 0.0));
        match load(c) {
            Err(PolicyError::LayerMismatch { previous, next, .. }) => {
                assert_eq!(
                    (previous.as_str(), next.as_str()),
                    ("layers.0.weight", "layers.1.weight")
                )
            }
            other => panic!("{other:?}"),
        }
        let mut c = valid();
        c.tensors
            .insert("layers.0.weight".into(), tensor(&[4, 5], 0.0));
        assert!(
            matches!(load(c), Err(PolicyError::ObservationDim { field, found: 5, .. }) if field == "layers.0.weight")
        );
        let mut c = valid();
        c.tensors.insert("layers.1.bias".into(), tensor(&[3], 0.0));
        assert!(
            matches!(load(c), Err(PolicyError::TensorShape { tensor, .. }) if tensor == "layers.1.bias")
        );
    }

    #[test]
    fn non_finite_weight_names_tensor_and_index() {
        let mut c = valid();
        c.tensors.get_mut("layers.0.weight").unwrap().values[6 + 2] = f64::NAN;
        match load(c) {
            Err(PolicyError::NonFinite {
                tensor,
                index,
                value,
            }) => {
                assert_eq!((tensor.as_str(), index), ("layers.0.weight", vec![1, 2]));
                assert!(value.is_nan());
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn scenario_binding() {
        let bytes = container::write(&valid());
        assert!(skill_from_bytes(&bytes, Some("abc123")).is_ok());
        assert_eq!(
            skill_from_bytes(&bytes, Some("ffff")).err(),
            Some(PolicyError::ScenarioMismatch {
                expected: "ffff".into(),
                found: "abc123".into()
            })
        );
    }

    #[test]
    fn observation_dim_must_match_the_transform() {
        let mut c = valid();
        let mut v = sample_json();
        v["observation"]["dim"] = 5.into();
        v["observation"]["normalize"]["mean"] = serde_json::json!([0, 0, 0, 0, 0]);
        v["observation"]["normalize"]["var"] = serde_json::json!([1, 1, 1, 1, 1]);
        c.metadata.insert(METADATA_KEY.into(), v.to_string());
        assert_eq!(
            load(c).err(),
            Some(PolicyError::ObservationDim {
                transform: "goal_relative_v1".into(),
                field: "observation.dim".into(),
                expected: 6,
                found: 5
            })
        );
    }

    #[test]
    fn io_error_names_the_path() {
        let err = load_skill("/nonexistent/skill.safetensors", None).unwrap_err();
        assert!(
            err.to_string().contains("/nonexistent/skill.safetensors"),
            "{err}"
        );
    }
}
