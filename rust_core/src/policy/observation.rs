//! The seam between skills and the observation transform: the [`ObservationFn`] trait (state to
//! observation, plus a Lipschitz bound of that map over a position box) and its implementation for
//! the shared transform of [`crate::observation`].
//!
//! `goal_relative_v1` maps the unicycle state `(x, y, θ)` to
//! `[x, y, cos θ, sin θ, gx_b, gy_b]` with `(gx_b, gy_b) = R(−θ) (g − p)`, the goal point `g`
//! relative to the position `p = (x, y)` in the robot frame.

use super::error::PolicyError;
use super::format::ObservationSpec;

/// Axis-aligned box of positions `[xmin, xmax] × [ymin, ymax]` (heading unrestricted): the state
/// domain over which Lipschitz bounds of state-dependent maps are taken.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PositionBox {
    /// Smallest x.
    pub xmin: f64,
    /// Largest x.
    pub xmax: f64,
    /// Smallest y.
    pub ymin: f64,
    /// Largest y.
    pub ymax: f64,
}

impl PositionBox {
    /// A box from `(xmin, xmax, ymin, ymax)`; the bounds must be finite and ordered.
    pub fn new(xmin: f64, xmax: f64, ymin: f64, ymax: f64) -> Result<Self, PolicyError> {
        let ok =
            [xmin, xmax, ymin, ymax].iter().all(|v| v.is_finite()) && xmin <= xmax && ymin <= ymax;
        if !ok {
            return Err(PolicyError::BadArgument {
                argument: "position box".into(),
                value: format!("({xmin}, {xmax}, {ymin}, {ymax})"),
                expected: "finite bounds with xmin <= xmax and ymin <= ymax".into(),
            });
        }
        Ok(PositionBox {
            xmin,
            xmax,
            ymin,
            ymax,
        })
    }

    /// The largest Euclidean distance from `point` to the box (attained at a corner, since the
    /// distance is convex).
    pub fn max_distance_from(&self, point: [f64; 2]) -> f64 {
        let dx = (point[0] - self.xmin)
            .abs()
            .max((point[0] - self.xmax).abs());
        let dy = (point[1] - self.ymin)
            .abs()
            .max((point[1] - self.ymax).abs());
        dx.hypot(dy)
    }
}

/// A state-to-observation map as the skills consume it. Implementations must be deterministic and
/// thread-safe; inference calls [`ObservationFn::observe`] from several threads.
pub trait ObservationFn: Send + Sync {
    /// The transform's id, as stored in skill metadata (`observation.id`).
    fn id(&self) -> &str;
    /// Observation size.
    fn dim(&self) -> usize;
    /// Writes the observation of `state = (x, y, θ)` into `out` (length [`ObservationFn::dim`]).
    fn observe(&self, state: [f64; 3], out: &mut [f64]);
    /// Writes the observations of `states` feature-major: feature `k` of `states[r]` into
    /// `out[k * stride + r]` (`stride >= states.len()`); the same values as
    /// [`ObservationFn::observe`].
    fn observe_columns(&self, states: &[[f64; 3]], out: &mut [f64], stride: usize) {
        let mut row = vec![0.0; self.dim()];
        for (r, s) in states.iter().enumerate() {
            self.observe(*s, &mut row);
            for (k, v) in row.iter().enumerate() {
                out[k * stride + r] = *v;
            }
        }
    }
    /// An upper bound on the Lipschitz constant (Euclidean norms) of `state ↦ observation` over
    /// states whose position lies in `domain` (any heading).
    fn lipschitz_bound(&self, domain: &PositionBox) -> f64;
}

use crate::math::sin_cos_slice;
use crate::observation::ObservationTransform;
pub use crate::observation::GOAL_RELATIVE_V1;

/// States per block of `observe_columns`' SIMD `sin_cos` (the headings, on the stack).
const BLOCK: usize = 64;

/// The shared transform of [`crate::observation`] is the one skills consume: training, inference
/// and verification all evaluate the same code.
impl ObservationFn for ObservationTransform {
    fn id(&self) -> &str {
        &self.id
    }

    fn dim(&self) -> usize {
        ObservationTransform::dim(self)
    }

    fn observe(&self, state: [f64; 3], out: &mut [f64]) {
        out.copy_from_slice(&self.apply(state));
    }

    fn observe_columns(&self, states: &[[f64; 3]], out: &mut [f64], stride: usize) {
        let n = states.len();
        let (c0, rest) = out.split_at_mut(stride);
        let (c1, rest) = rest.split_at_mut(stride);
        let (c2, rest) = rest.split_at_mut(stride);
        let (c3, rest) = rest.split_at_mut(stride);
        let (c4, c5) = rest.split_at_mut(stride);
        let mut cols = c0[..n]
            .iter_mut()
            .zip(&mut c1[..n])
            .zip(&mut c2[..n])
            .zip(&mut c3[..n])
            .zip(&mut c4[..n])
            .zip(&mut c5[..n]);
        let (mut theta, mut sin, mut cos) = ([0.0; BLOCK], [0.0; BLOCK], [0.0; BLOCK]);
        for states in states.chunks(BLOCK) {
            let m = states.len();
            for (t, s) in theta.iter_mut().zip(states) {
                *t = s[2];
            }
            sin_cos_slice(&theta[..m], &mut sin[..m], &mut cos[..m]);
            let block = states.iter().zip(cols.by_ref()).enumerate();
            for (i, (s, (((((o0, o1), o2), o3), o4), o5))) in block {
                let [a, b, c, d, e, f] = self.apply_with(*s, (sin[i], cos[i]));
                (*o0, *o1, *o2, *o3, *o4, *o5) = (a, b, c, d, e, f);
            }
        }
    }

    /// `‖J(x)‖₂ = sqrt(2 + |g − p|²)` (see [`crate::observation`]); the domain is convex, so the
    /// Lipschitz constant is its supremum, at the corner farthest from the goal.
    fn lipschitz_bound(&self, domain: &PositionBox) -> f64 {
        ObservationTransform::lipschitz_bound(
            self,
            domain.max_distance_from([self.goal_x, self.goal_y]),
        )
    }
}

/// `goal_relative_v1` toward the goal point `goal` (the goal region's name left empty).
pub fn goal_relative_v1(goal: [f64; 2]) -> ObservationTransform {
    ObservationTransform {
        id: GOAL_RELATIVE_V1.to_string(),
        goal: String::new(),
        goal_x: goal[0],
        goal_y: goal[1],
    }
}

/// Builds the transform a skill's metadata names (`goal` is the skill's goal region).
pub fn transform_for(
    spec: &ObservationSpec,
    goal: &str,
) -> Result<Box<dyn ObservationFn>, PolicyError> {
    match spec.id.as_str() {
        GOAL_RELATIVE_V1 => {
            let mut t = goal_relative_v1(spec.goal);
            t.goal = goal.to_string();
            Ok(Box::new(t))
        }
        other => Err(PolicyError::UnknownObservation {
            found: other.to_string(),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn goal_relative_matches_definition() {
        let t = goal_relative_v1([3.0, 1.0]);
        let mut o = [0.0; 6];
        // Facing +y at the origin: the goal (3, 1) is 1 ahead and 3 to the right (negative y_b).
        t.observe([0.0, 0.0, std::f64::consts::FRAC_PI_2], &mut o);
        let want = [0.0, 0.0, 0.0, 1.0, 1.0, -3.0];
        for (a, b) in o.iter().zip(want) {
            assert!((a - b).abs() < 1e-12, "{o:?}");
        }
    }

    /// Finite-difference Jacobian norm (power iteration on JᵀJ) equals sqrt(2 + d²).
    #[test]
    fn jacobian_norm_is_the_closed_form() {
        let t = goal_relative_v1([1.0, 2.0]);
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for _ in 0..20 {
            let s = [
                rng.random_range(-3.0..3.0),
                rng.random_range(-3.0..3.0),
                rng.random_range(-3.0..3.0),
            ];
            let h = 1e-6;
            let mut jac = [[0.0; 3]; 6];
            for k in 0..3 {
                let (mut sp, mut sm) = (s, s);
                sp[k] += h;
                sm[k] -= h;
                let (mut op, mut om) = ([0.0; 6], [0.0; 6]);
                t.observe(sp, &mut op);
                t.observe(sm, &mut om);
                for i in 0..6 {
                    jac[i][k] = (op[i] - om[i]) / (2.0 * h);
                }
            }
            let mut jtj = nalgebra::Matrix3::<f64>::zeros();
            for row in &jac {
                let r = nalgebra::Vector3::new(row[0], row[1], row[2]);
                jtj += r * r.transpose();
            }
            let top = jtj.symmetric_eigenvalues().max();
            let d = ((t.goal_x - s[0]).powi(2) + (t.goal_y - s[1]).powi(2)).sqrt();
            assert!(
                (top - (2.0 + d * d)).abs() < 1e-6 * (1.0 + d * d),
                "{top} vs {}",
                2.0 + d * d
            );
        }
    }

    #[test]
    fn bound_holds_on_random_pairs() {
        let t = goal_relative_v1([0.5, 0.5]);
        let domain = PositionBox::new(0.0, 4.0, -1.0, 2.0).unwrap();
        let l = ObservationFn::lipschitz_bound(&t, &domain);
        assert!((l - (2.0f64 + 3.5 * 3.5 + 1.5 * 1.5).sqrt()).abs() < 1e-12);
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let mut worst: f64 = 0.0;
        for _ in 0..20_000 {
            let a = [
                rng.random_range(0.0..4.0),
                rng.random_range(-1.0..2.0),
                rng.random_range(-4.0..4.0),
            ];
            let b = [
                (a[0] + rng.random_range(-0.01..0.01f64)).clamp(0.0, 4.0),
                (a[1] + rng.random_range(-0.01..0.01f64)).clamp(-1.0, 2.0),
                a[2] + rng.random_range(-0.01..0.01),
            ];
            let (mut oa, mut ob) = ([0.0; 6], [0.0; 6]);
            t.observe(a, &mut oa);
            t.observe(b, &mut ob);
            let num: f64 = oa
                .iter()
                .zip(&ob)
                .map(|(x, y)| (x - y).powi(2))
                .sum::<f64>()
                .sqrt();
            let den: f64 = a
                .iter()
                .zip(&b)
                .map(|(x, y)| (x - y).powi(2))
                .sum::<f64>()
                .sqrt();
            if den > 0.0 {
                worst = worst.max(num / den);
            }
        }
        assert!(worst <= l, "{worst} > {l}");
        // Tight: some pair near the far corner gets close.
        assert!(worst > 0.9 * l, "{worst} vs {l}");
    }

    #[test]
    fn unknown_id_is_typed() {
        let spec = ObservationSpec {
            id: "lidar_v9".into(),
            dim: 6,
            goal: [0.0, 0.0],
            normalize: None,
        };
        assert_eq!(
            transform_for(&spec, "g").err(),
            Some(PolicyError::UnknownObservation {
                found: "lidar_v9".into()
            })
        );
    }

    /// The feature-major tiles (SIMD `sin_cos` a block at a time) hold `observe`'s bits.
    #[test]
    fn columns_equal_rows_bit_for_bit() {
        let t = goal_relative_v1([1.5, -0.5]);
        let n = 2 * BLOCK + 9;
        let states: Vec<[f64; 3]> = (0..n)
            .map(|i| {
                let f = i as f64;
                [0.03 * f - 1.0, 2.0 - 0.02 * f, 0.77 * f - 40.0]
            })
            .collect();
        let stride = n + 3;
        let mut cols = vec![0.0; 6 * stride];
        t.observe_columns(&states, &mut cols, stride);
        let mut row = [0.0; 6];
        for (r, s) in states.iter().enumerate() {
            t.observe(*s, &mut row);
            for (k, v) in row.iter().enumerate() {
                assert_eq!(
                    cols[k * stride + r].to_bits(),
                    v.to_bits(),
                    "state {r} feature {k}"
                );
            }
        }
    }

    #[test]
    fn bad_box_is_rejected() {
        assert!(PositionBox::new(1.0, 0.0, 0.0, 1.0).is_err());
        assert!(PositionBox::new(0.0, f64::NAN, 0.0, 1.0).is_err());
    }
}
