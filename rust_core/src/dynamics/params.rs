//! Robot parameters: input bounds, sampling time τ, noise bound V and robot radius, with validation.

use serde::{Deserialize, Serialize};

use super::DynamicsError;

/// Unicycle parameters. Defaults are the paper's (Sec. V-A): `u1 ∈ [−0.22, 0.22]`,
/// `u2 ∈ [−0.15, 0.15]`, `τ = 1`, `V = 0.002`, radius 0 (a point robot).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotParams {
    /// Bound on the linear velocity `|u1|`.
    pub u1_max: f64,
    /// Bound on the angular velocity `|u2|`.
    pub u2_max: f64,
    /// Sampling time τ (> 0).
    pub tau: f64,
    /// Noise bound V: every noise component is uniform in `[−V, V]`.
    pub noise_bound: f64,
    /// Robot radius r: regions to reach are shrunk and regions to avoid inflated by it.
    pub radius: f64,
}

impl Default for RobotParams {
    fn default() -> Self {
        Self {
            u1_max: 0.22,
            u2_max: 0.15,
            tau: 1.0,
            noise_bound: 0.002,
            radius: 0.0,
        }
    }
}

impl RobotParams {
    /// Checks that every parameter is finite, the bounds and radius are non-negative and τ is
    /// positive. Returns the first offending field.
    pub fn validate(&self) -> Result<(), DynamicsError> {
        let checks: [(&'static str, f64, bool, &'static str); 5] = [
            ("u1_max", self.u1_max, self.u1_max >= 0.0, "finite and >= 0"),
            ("u2_max", self.u2_max, self.u2_max >= 0.0, "finite and >= 0"),
            ("tau", self.tau, self.tau > 0.0, "finite and > 0"),
            (
                "noise_bound",
                self.noise_bound,
                self.noise_bound >= 0.0,
                "finite and >= 0",
            ),
            ("radius", self.radius, self.radius >= 0.0, "finite and >= 0"),
        ];
        for (field, value, ok, requirement) in checks {
            if !value.is_finite() || !ok {
                return Err(DynamicsError::InvalidParam {
                    field,
                    requirement,
                    value,
                });
            }
        }
        Ok(())
    }

    /// The maximal distance travelled in one step, `u1_max · τ` (attained with `u2 = 0`).
    pub fn max_step_length(&self) -> f64 {
        self.u1_max * self.tau
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_papers_and_valid() {
        let p = RobotParams::default();
        assert_eq!(
            (p.u1_max, p.u2_max, p.tau, p.noise_bound),
            (0.22, 0.15, 1.0, 0.002)
        );
        p.validate().unwrap();
    }

    #[test]
    fn each_bad_field_is_named() {
        type Mutation = fn(&mut RobotParams);
        let cases: [(&str, Mutation); 6] = [
            ("u1_max", |p| p.u1_max = -0.1),
            ("u2_max", |p| p.u2_max = f64::NAN),
            ("tau", |p| p.tau = 0.0),
            ("noise_bound", |p| p.noise_bound = -1e-3),
            ("radius", |p| p.radius = -0.5),
            ("radius", |p| p.radius = f64::INFINITY),
        ];
        for (name, f) in cases {
            let mut p = RobotParams::default();
            f(&mut p);
            match p.validate() {
                Err(DynamicsError::InvalidParam { field, .. }) => assert_eq!(field, name),
                other => panic!("expected InvalidParam for {name}, got {other:?}"),
            }
        }
    }
}
