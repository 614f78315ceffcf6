//! The skill metadata schema (format version 1): the JSON document stored under the key
//! `skillweave` of the safetensors `__metadata__` map, its typed form, the field-precise reader and
//! the writer.
//!
//! ```json
//! {"format_version": 1, "activation": "relu", "layer_sizes": [6, 40, 40, 2],
//!  "observation": {"id": "goal_relative_v1", "dim": 6, "params": {"goal_x": 1.0, "goal_y": 2.0},
//!                  "normalize": {"mean": [...], "var": [...], "clip": 10.0, "epsilon": 1e-8}},
//!  "action": {"kind": "clip", "low": [-1, -1], "high": [1, 1]},
//!  "goal": "xi1", "scenario_hash": "ab12...",
//!  "training": {"algorithm": "PPO", "steps": 100000, "seed": 0, "success_rate": 0.97, ...}}
//! ```
//! Tensors: `layers.{i}.weight` (shape `[layer_sizes[i+1], layer_sizes[i]]`) and `layers.{i}.bias`
//! (`[layer_sizes[i+1]]`), `i = 0 .. layer_sizes.len() - 1`; the activation follows every layer but
//! the last.

use serde_json::{json, Map, Value};

use super::error::PolicyError;

/// The format version this code reads and writes.
pub const FORMAT_VERSION: u64 = 1;
/// The `__metadata__` key holding the JSON document.
pub const METADATA_KEY: &str = "skillweave";

/// The hidden-layer nonlinearity.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Activation {
    /// `max(0, x)`.
    Relu,
    /// `tanh(x)`.
    Tanh,
}

impl Activation {
    /// The metadata spelling.
    pub fn name(self) -> &'static str {
        match self {
            Activation::Relu => "relu",
            Activation::Tanh => "tanh",
        }
    }

    /// Parses the metadata spelling.
    pub fn parse(s: &str) -> Result<Self, PolicyError> {
        match s {
            "relu" => Ok(Activation::Relu),
            "tanh" => Ok(Activation::Tanh),
            other => Err(PolicyError::UnknownActivation {
                found: other.to_string(),
            }),
        }
    }
}

/// How the network output becomes an action in the action box, exactly as SB3's `predict`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ActionKind {
    /// PPO/A2C with a Gaussian policy: the mean, clipped to `[low, high]`.
    Clip,
    /// SAC/TD3-style squashed policy: `low + (tanh(z) + 1) / 2 * (high - low)`.
    TanhSquash,
}

impl ActionKind {
    /// The metadata spelling.
    pub fn name(self) -> &'static str {
        match self {
            ActionKind::Clip => "clip",
            ActionKind::TanhSquash => "tanh_squash",
        }
    }

    /// Parses the metadata spelling.
    pub fn parse(s: &str) -> Result<Self, PolicyError> {
        match s {
            "clip" => Ok(ActionKind::Clip),
            "tanh_squash" => Ok(ActionKind::TanhSquash),
            other => Err(PolicyError::UnknownActionKind {
                found: other.to_string(),
            }),
        }
    }
}

/// VecNormalize observation statistics: `clip((obs - mean) / sqrt(var + epsilon), -clip, clip)`.
#[derive(Clone, Debug, PartialEq)]
pub struct NormalizeSpec {
    /// Running mean, one per observation component.
    pub mean: Vec<f64>,
    /// Running variance, one per component (non-negative).
    pub var: Vec<f64>,
    /// Symmetric clip bound (positive).
    pub clip: f64,
    /// Added to the variance before the square root (positive).
    pub epsilon: f64,
}

/// The observation transform the skill was trained with.
#[derive(Clone, Debug, PartialEq)]
pub struct ObservationSpec {
    /// Transform id (`goal_relative_v1`).
    pub id: String,
    /// Observation size the network consumes.
    pub dim: usize,
    /// Goal point `(goal_x, goal_y)` of the transform.
    pub goal: [f64; 2],
    /// Optional VecNormalize statistics.
    pub normalize: Option<NormalizeSpec>,
}

/// The action box and post-processing.
#[derive(Clone, Debug, PartialEq)]
pub struct ActionSpec {
    /// Post-processing kind.
    pub kind: ActionKind,
    /// Lower bounds of the action box.
    pub low: Vec<f64>,
    /// Upper bounds of the action box.
    pub high: Vec<f64>,
}

/// The training summary; `extra` keeps any further keys verbatim.
#[derive(Clone, Debug, PartialEq)]
pub struct TrainingSummary {
    /// Algorithm name (`PPO`, `SAC`).
    pub algorithm: String,
    /// Environment steps trained.
    pub steps: u64,
    /// Training seed.
    pub seed: u64,
    /// Measured success rate in `[0, 1]`, when evaluated.
    pub success_rate: Option<f64>,
    /// Further keys, kept as JSON.
    pub extra: Map<String, Value>,
}

/// The whole metadata document, typed.
#[derive(Clone, Debug, PartialEq)]
pub struct SkillMetadata {
    /// Format version ([`FORMAT_VERSION`]).
    pub format_version: u64,
    /// Hidden-layer activation.
    pub activation: Activation,
    /// `[input, hidden..., output]`.
    pub layer_sizes: Vec<usize>,
    /// Observation transform.
    pub observation: ObservationSpec,
    /// Action post-processing.
    pub action: ActionSpec,
    /// Name of the region the skill reaches.
    pub goal: String,
    /// Hash of the scenario the skill was trained in.
    pub scenario_hash: String,
    /// Training summary.
    pub training: TrainingSummary,
}

/// Field-path-aware accessors over a JSON object.
struct Fields<'a> {
    path: String,
    map: &'a Map<String, Value>,
}

fn json_short(v: &Value) -> String {
    let s = v.to_string();
    if s.chars().count() > 80 {
        let mut t: String = s.chars().take(80).collect();
        t.push_str("...");
        t
    } else {
        s
    }
}

fn bad(field: &str, v: &Value, expected: &str) -> PolicyError {
    PolicyError::BadField {
        field: field.to_string(),
        value: json_short(v),
        expected: expected.to_string(),
    }
}

impl<'a> Fields<'a> {
    fn root(v: &'a Value) -> Result<Self, PolicyError> {
        match v {
            Value::Object(map) => Ok(Fields {
                path: String::new(),
                map,
            }),
            other => Err(bad("(document)", other, "a JSON object")),
        }
    }

    fn full(&self, key: &str) -> String {
        if self.path.is_empty() {
            key.to_string()
        } else {
            format!("{}.{key}", self.path)
        }
    }

    fn opt(&self, key: &str) -> Option<&'a Value> {
        self.map.get(key).filter(|v| !v.is_null())
    }

    fn get(&self, key: &str) -> Result<&'a Value, PolicyError> {
        self.opt(key).ok_or_else(|| PolicyError::MissingField {
            field: self.full(key),
        })
    }

    fn object(&self, key: &str) -> Result<Fields<'a>, PolicyError> {
        match self.get(key)? {
            Value::Object(map) => Ok(Fields {
                path: self.full(key),
                map,
            }),
            other => Err(bad(&self.full(key), other, "an object")),
        }
    }

    fn string(&self, key: &str) -> Result<String, PolicyError> {
        match self.get(key)? {
            Value::String(s) => Ok(s.clone()),
            other => Err(bad(&self.full(key), other, "a string")),
        }
    }

    fn uint(&self, key: &str) -> Result<u64, PolicyError> {
        let v = self.get(key)?;
        v.as_u64()
            .ok_or_else(|| bad(&self.full(key), v, "a non-negative integer"))
    }

    fn finite(&self, key: &str) -> Result<f64, PolicyError> {
        let v = self.get(key)?;
        v.as_f64()
            .filter(|x| x.is_finite())
            .ok_or_else(|| bad(&self.full(key), v, "a finite number"))
    }

    fn positive(&self, key: &str) -> Result<f64, PolicyError> {
        let x = self.finite(key)?;
        if x > 0.0 {
            Ok(x)
        } else {
            Err(bad(&self.full(key), self.get(key)?, "a positive number"))
        }
    }

    fn numbers(&self, key: &str) -> Result<Vec<f64>, PolicyError> {
        let v = self.get(key)?;
        let Value::Array(items) = v else {
            return Err(bad(&self.full(key), v, "an array of finite numbers"));
        };
        items
            .iter()
            .enumerate()
            .map(|(i, x)| {
                x.as_f64()
                    .filter(|f| f.is_finite())
                    .ok_or_else(|| bad(&format!("{}[{i}]", self.full(key)), x, "a finite number"))
            })
            .collect()
    }
}

impl SkillMetadata {
    /// Whether the skill was trained for the scenario with hash `expected`
    /// ([`PolicyError::ScenarioMismatch`] otherwise).
    pub fn check_scenario_hash(&self, expected: &str) -> Result<(), PolicyError> {
        if expected == self.scenario_hash {
            Ok(())
        } else {
            Err(PolicyError::ScenarioMismatch {
                expected: expected.to_string(),
                found: self.scenario_hash.clone(),
            })
        }
    }

    /// Reads the document from JSON text, naming the first missing or invalid field.
    pub fn from_json_str(text: &str) -> Result<Self, PolicyError> {
        let v: Value = serde_json::from_str(text).map_err(|e| PolicyError::MetadataJson {
            reason: e.to_string(),
        })?;
        Self::from_json(&v)
    }

    /// Reads the document from a parsed JSON value, naming the first missing or invalid field.
    pub fn from_json(v: &Value) -> Result<Self, PolicyError> {
        let root = Fields::root(v)?;
        let format_version = root.uint("format_version")?;
        if format_version != FORMAT_VERSION {
            return Err(PolicyError::UnsupportedVersion {
                found: format_version,
                supported: FORMAT_VERSION,
            });
        }
        let activation = Activation::parse(&root.string("activation")?)?;

        let sizes_v = root.get("layer_sizes")?;
        let layer_sizes: Vec<usize> = match sizes_v {
            Value::Array(items) if items.len() >= 2 => items
                .iter()
                .enumerate()
                .map(|(i, x)| {
                    x.as_u64()
                        .and_then(|n| usize::try_from(n).ok())
                        .filter(|&n| n > 0)
                        .ok_or_else(|| bad(&format!("layer_sizes[{i}]"), x, "a positive integer"))
                })
                .collect::<Result<_, _>>()?,
            other => {
                return Err(bad(
                    "layer_sizes",
                    other,
                    "an array of at least 2 positive integers",
                ))
            }
        };

        let obs = root.object("observation")?;
        let id = obs.string("id")?;
        let dim = usize::try_from(obs.uint("dim")?).map_err(|_| {
            bad(
                "observation.dim",
                obs.get("dim").unwrap_or(&Value::Null),
                "a size",
            )
        })?;
        let params = obs.object("params")?;
        let goal_xy = [params.finite("goal_x")?, params.finite("goal_y")?];
        let normalize = match obs.opt("normalize") {
            None => None,
            Some(Value::Object(_)) => {
                let n = obs.object("normalize")?;
                let mean = n.numbers("mean")?;
                let var = n.numbers("var")?;
                for (name, len) in [("mean", mean.len()), ("var", var.len())] {
                    if len != dim {
                        return Err(PolicyError::ObservationDim {
                            transform: id.clone(),
                            field: format!("observation.normalize.{name} length"),
                            expected: dim,
                            found: len,
                        });
                    }
                }
                if let Some(i) = var.iter().position(|&x| x < 0.0) {
                    let item = n.get("var")?.get(i).cloned().unwrap_or(json!(var[i]));
                    return Err(bad(
                        &format!("observation.normalize.var[{i}]"),
                        &item,
                        "a non-negative variance",
                    ));
                }
                Some(NormalizeSpec {
                    mean,
                    var,
                    clip: n.positive("clip")?,
                    epsilon: n.positive("epsilon")?,
                })
            }
            Some(other) => return Err(bad("observation.normalize", other, "an object")),
        };

        let act = root.object("action")?;
        let kind = ActionKind::parse(&act.string("kind")?)?;
        let low = act.numbers("low")?;
        let high = act.numbers("high")?;
        if low.len() != high.len() {
            return Err(PolicyError::ActionDim {
                field: "action.high length".into(),
                expected: low.len(),
                found: high.len(),
            });
        }
        if let Some(i) = (0..low.len()).find(|&i| low[i] >= high[i]) {
            return Err(bad(
                &format!("action.high[{i}]"),
                act.get("high")?.get(i).unwrap_or(&Value::Null),
                &format!("a bound above action.low[{i}] = {}", low[i]),
            ));
        }

        let goal = root.string("goal")?;
        let scenario_hash = root.string("scenario_hash")?;

        let tr = root.object("training")?;
        let success_rate = match tr.opt("success_rate") {
            None => None,
            Some(v) => match v.as_f64() {
                Some(x) if (0.0..=1.0).contains(&x) => Some(x),
                _ => return Err(bad("training.success_rate", v, "a number in [0, 1]")),
            },
        };
        let mut extra = tr.map.clone();
        for k in ["algorithm", "steps", "seed", "success_rate"] {
            extra.remove(k);
        }
        let training = TrainingSummary {
            algorithm: tr.string("algorithm")?,
            steps: tr.uint("steps")?,
            seed: tr.uint("seed")?,
            success_rate,
            extra,
        };

        Ok(SkillMetadata {
            format_version,
            activation,
            layer_sizes,
            observation: ObservationSpec {
                id,
                dim,
                goal: goal_xy,
                normalize,
            },
            action: ActionSpec { kind, low, high },
            goal,
            scenario_hash,
            training,
        })
    }

    /// The document as JSON (the inverse of [`SkillMetadata::from_json`]).
    pub fn to_json(&self) -> Value {
        let mut observation = json!({
            "id": self.observation.id,
            "dim": self.observation.dim,
            "params": {"goal_x": self.observation.goal[0], "goal_y": self.observation.goal[1]},
        });
        if let Some(n) = &self.observation.normalize {
            observation["normalize"] = json!({
                "mean": n.mean, "var": n.var, "clip": n.clip, "epsilon": n.epsilon,
            });
        }
        let mut training = self.training.extra.clone();
        training.insert("algorithm".into(), json!(self.training.algorithm));
        training.insert("steps".into(), json!(self.training.steps));
        training.insert("seed".into(), json!(self.training.seed));
        if let Some(s) = self.training.success_rate {
            training.insert("success_rate".into(), json!(s));
        }
        json!({
            "format_version": self.format_version,
            "activation": self.activation.name(),
            "layer_sizes": self.layer_sizes,
            "observation": observation,
            "action": {"kind": self.action.kind.name(), "low": self.action.low, "high": self.action.high},
            "goal": self.goal,
            "scenario_hash": self.scenario_hash,
            "training": Value::Object(training),
        })
    }

    /// Name of the weight tensor of layer `i`.
    pub fn weight_name(i: usize) -> String {
        format!("layers.{i}.weight")
    }

    /// Name of the bias tensor of layer `i`.
    pub fn bias_name(i: usize) -> String {
        format!("layers.{i}.bias")
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A valid document for tests (6 -> 4 -> 2 tanh, VecNormalize stats, clip).
    pub(crate) fn sample_json() -> Value {
        json!({
            "format_version": 1, "activation": "tanh", "layer_sizes": [6, 4, 2],
            "observation": {"id": "goal_relative_v1", "dim": 6,
                "params": {"goal_x": 1.5, "goal_y": -0.5},
                "normalize": {"mean": [0.0, 0.1, 0.2, 0.3, 0.4, 0.5],
                              "var": [1.0, 2.0, 0.5, 0.25, 4.0, 1.0], "clip": 5.0, "epsilon": 1e-8}},
            "action": {"kind": "clip", "low": [-1.0, -1.0], "high": [1.0, 1.0]},
            "goal": "xi1", "scenario_hash": "abc123",
            "training": {"algorithm": "PPO", "steps": 1000, "seed": 7, "success_rate": 0.5,
                         "net_arch": [4]}
        })
    }

    #[test]
    fn reads_and_writes_the_same_document() {
        let v = sample_json();
        let m = SkillMetadata::from_json(&v).unwrap();
        assert_eq!(m.activation, Activation::Tanh);
        assert_eq!(m.observation.goal, [1.5, -0.5]);
        assert_eq!(m.training.extra["net_arch"], json!([4]));
        assert_eq!(m.to_json(), v);
        assert_eq!(SkillMetadata::from_json(&m.to_json()).unwrap(), m);
    }

    fn with(path: &[&str], value: Option<Value>) -> Value {
        let mut v = sample_json();
        let mut cur = &mut v;
        for k in &path[..path.len() - 1] {
            cur = cur.get_mut(*k).unwrap();
        }
        let last = path[path.len() - 1];
        match value {
            Some(x) => cur[last] = x,
            None => {
                cur.as_object_mut().unwrap().remove(last);
            }
        }
        v
    }

    #[test]
    fn every_required_field_is_reported_by_path_when_missing() {
        for path in [
            &["format_version"][..],
            &["activation"],
            &["layer_sizes"],
            &["observation"],
            &["observation", "id"],
            &["observation", "dim"],
            &["observation", "params", "goal_x"],
            &["observation", "params", "goal_y"],
            &["observation", "normalize", "var"],
            &["observation", "normalize", "clip"],
            &["action", "kind"],
            &["action", "low"],
            &["goal"],
            &["scenario_hash"],
            &["training", "algorithm"],
            &["training", "seed"],
        ] {
            let err = SkillMetadata::from_json(&with(path, None)).unwrap_err();
            assert_eq!(
                err,
                PolicyError::MissingField {
                    field: path.join(".")
                },
                "{path:?}"
            );
        }
    }

    #[test]
    fn bad_values_name_field_and_value() {
        let cases: Vec<(&[&str], Value, &str)> = vec![
            (&["layer_sizes"], json!([6]), "layer_sizes"),
            (&["layer_sizes"], json!([6, 0, 2]), "layer_sizes[1]"),
            (
                &["observation", "params", "goal_x"],
                json!("a"),
                "observation.params.goal_x",
            ),
            (
                &["observation", "normalize", "clip"],
                json!(-1.0),
                "observation.normalize.clip",
            ),
            (
                &["observation", "normalize", "var"],
                json!([1, 1, -1, 1, 1, 1]),
                "observation.normalize.var[2]",
            ),
            (&["action", "high"], json!([1.0, -2.0]), "action.high[1]"),
            (
                &["training", "success_rate"],
                json!(1.5),
                "training.success_rate",
            ),
            (&["training", "steps"], json!(-3), "training.steps"),
        ];
        for (path, value, field) in cases {
            let shown = value.to_string();
            let err = SkillMetadata::from_json(&with(path, Some(value))).unwrap_err();
            match &err {
                PolicyError::BadField {
                    field: f, value: v, ..
                } => {
                    assert_eq!(f, field);
                    assert!(
                        shown.contains(v.as_str()) || v.contains(&shown),
                        "{v} vs {shown}"
                    );
                }
                other => panic!("{path:?}: {other:?}"),
            }
        }
    }

    #[test]
    fn unknown_names_are_typed() {
        let e = SkillMetadata::from_json(&with(&["activation"], Some(json!("gelu")))).unwrap_err();
        assert_eq!(
            e,
            PolicyError::UnknownActivation {
                found: "gelu".into()
            }
        );
        let e = SkillMetadata::from_json(&with(&["action", "kind"], Some(json!("squash"))))
            .unwrap_err();
        assert_eq!(
            e,
            PolicyError::UnknownActionKind {
                found: "squash".into()
            }
        );
        let e = SkillMetadata::from_json(&with(&["format_version"], Some(json!(2)))).unwrap_err();
        assert_eq!(
            e,
            PolicyError::UnsupportedVersion {
                found: 2,
                supported: 1
            }
        );
        let e = SkillMetadata::from_json_str("{not json").unwrap_err();
        assert!(matches!(e, PolicyError::MetadataJson { .. }));
    }

    #[test]
    fn normalize_length_must_match_dim() {
        let v = with(
            &["observation", "normalize", "mean"],
            Some(json!([0.0, 1.0])),
        );
        let e = SkillMetadata::from_json(&v).unwrap_err();
        assert_eq!(
            e,
            PolicyError::ObservationDim {
                transform: "goal_relative_v1".into(),
                field: "observation.normalize.mean length".into(),
                expected: 6,
                found: 2
            }
        );
    }
}
