//! The arithmetic a skill's network is evaluated in: [`NetworkPrecision`]. The observation
//! transform, the normalisation and the action post-processing are always `f64`; only the MLP
//! changes. In `f32` the normalised observation is rounded to `f32`, the network runs on the
//! file's `f32` weights in `f32` arithmetic (as stable-baselines3 / torch evaluate it), and its
//! outputs are widened exactly to `f64` (see `docs/reachability.md`, "Network precision").

use serde::{Deserialize, Serialize};

use super::error::PolicyError;

/// The precision of the network evaluation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum NetworkPrecision {
    /// Double precision (the weights widened exactly): the default; the only one with a sound
    /// Lipschitz bound, so the only one step mode accepts.
    #[default]
    F64,
    /// Single precision, as torch evaluates the network: faster (twice the SIMD lanes).
    F32,
}

impl NetworkPrecision {
    /// Parses `"f64"` or `"f32"`.
    pub fn parse(name: &str) -> Result<Self, PolicyError> {
        match name {
            "f64" => Ok(Self::F64),
            "f32" => Ok(Self::F32),
            _ => Err(PolicyError::BadArgument {
                argument: "precision".into(),
                value: format!("{name:?}"),
                expected: "must be one of \"f64\", \"f32\"".into(),
            }),
        }
    }

    /// The name (`"f64"` or `"f32"`).
    pub fn as_str(self) -> &'static str {
        match self {
            Self::F64 => "f64",
            Self::F32 => "f32",
        }
    }
}

impl std::fmt::Display for NetworkPrecision {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_its_names_and_rejects_others() {
        for p in [NetworkPrecision::F64, NetworkPrecision::F32] {
            assert_eq!(NetworkPrecision::parse(p.as_str()).unwrap(), p);
            let json = serde_json::to_string(&p).unwrap();
            assert_eq!(json, format!("\"{p}\""));
            assert_eq!(serde_json::from_str::<NetworkPrecision>(&json).unwrap(), p);
        }
        assert_eq!(NetworkPrecision::default(), NetworkPrecision::F64);
        let e = NetworkPrecision::parse("f16").unwrap_err().to_string();
        assert!(e.contains("\"f16\"") && e.contains("f32"), "{e}");
    }
}
