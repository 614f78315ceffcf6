//! The skill observation transform, computed identically for training (the Gymnasium envs),
//! inference and verification (the reachability engine), with its Lipschitz constant.
//!
//! `goal_relative_v1` maps a state `x = (x1, x2, θ)` to
//! `o = [x1, x2, cos θ, sin θ, b1, b2]` with `b = R(−θ)·(g − p)`: the goal region's centroid `g`
//! minus the position `p`, rotated into the robot frame.
//!
//! # Lipschitz constant with respect to the state
//!
//! With `d = g − p`, `ρ = |d|` and `S` the rotation by +90°, the Jacobian is
//! `J = [[I₂, 0], [0, t(θ)], [−R(−θ), −R(−θ)·S·d]]` with `t(θ) = (−sin θ, cos θ)`. Hence
//! `JᵀJ = [[2·I₂, S·d], [(S·d)ᵀ, 1 + ρ²]]`. On the plane spanned by `(S·d/ρ, e₃)` this is
//! `[[2, ρ], [ρ, 1 + ρ²]]`, whose largest eigenvalue is
//! `((3 + ρ²) + √((ρ² − 1)² + 4ρ²))/2 = ρ² + 2`; the orthogonal direction has eigenvalue 2.
//! So `‖J(x)‖₂ = √(2 + ρ(x)²)` exactly, and on any convex set of states whose positions are within
//! `ρ_max` of the goal the transform is `√(2 + ρ_max²)`-Lipschitz (Euclidean norms)
//! ([`ObservationTransform::lipschitz_bound`]); over the whole workspace `ρ_max` is the distance
//! from `g` to the farthest workspace corner ([`ObservationTransform::lipschitz_on_workspace`]).
//!
//! `cos θ` and `sin θ` are [`crate::math::sin_cos`]'s (the simulator's and the engine's bits).

use std::collections::BTreeMap;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::dynamics::{State, PAR_THRESHOLD};
use crate::geometry::Workspace;
use crate::math::sin_cos;
use crate::scenario::{Scenario, ScenarioError};

/// Errors of the observation module.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ObservationError {
    /// The transform id is not known.
    #[error("unknown observation transform id {id:?}; known: {known:?}")]
    UnknownId {
        /// The id given.
        id: String,
        /// The ids known.
        known: Vec<&'static str>,
    },
    /// A parameter is missing or not finite.
    #[error("observation parameter `{name}` is missing or not finite (got {value:?})")]
    BadParam {
        /// Parameter name.
        name: &'static str,
        /// The value given, if any.
        value: Option<f64>,
    },
    /// The goal region is unknown.
    #[error(transparent)]
    Scenario(#[from] Box<ScenarioError>),
    /// The output buffer does not match the states.
    #[error("output has {got} values, expected {expected} ({rows} states x dim)")]
    BufferSize {
        /// Values required.
        expected: usize,
        /// Values given.
        got: usize,
        /// Number of states.
        rows: usize,
    },
}

/// The id of the only transform so far.
pub const GOAL_RELATIVE_V1: &str = "goal_relative_v1";

/// The known transform ids.
pub const KNOWN_IDS: &[&str] = &[GOAL_RELATIVE_V1];

/// An observation transform with its parameters (serialisable: skills store it).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObservationTransform {
    /// Transform id (`goal_relative_v1`).
    pub id: String,
    /// The goal region's name.
    pub goal: String,
    /// Goal centroid x.
    pub goal_x: f64,
    /// Goal centroid y.
    pub goal_y: f64,
}

impl ObservationTransform {
    /// Output dimension of `goal_relative_v1`.
    pub const DIM: usize = 6;

    /// The transform `id` toward the centroid of the scenario's region `goal`.
    pub fn new(scenario: &Scenario, goal: &str, id: &str) -> Result<Self, ObservationError> {
        if !KNOWN_IDS.contains(&id) {
            return Err(ObservationError::UnknownId {
                id: id.to_string(),
                known: KNOWN_IDS.to_vec(),
            });
        }
        let g = scenario.region(goal).map_err(Box::new)?.centroid();
        Ok(Self {
            id: id.to_string(),
            goal: goal.to_string(),
            goal_x: g[0],
            goal_y: g[1],
        })
    }

    /// Rebuilds a transform from its id, goal name and [`ObservationTransform::params`].
    pub fn from_params(
        id: &str,
        goal: &str,
        params: &BTreeMap<String, f64>,
    ) -> Result<Self, ObservationError> {
        if !KNOWN_IDS.contains(&id) {
            return Err(ObservationError::UnknownId {
                id: id.to_string(),
                known: KNOWN_IDS.to_vec(),
            });
        }
        let get = |name: &'static str| match params.get(name) {
            Some(v) if v.is_finite() => Ok(*v),
            other => Err(ObservationError::BadParam {
                name,
                value: other.copied(),
            }),
        };
        Ok(Self {
            id: id.to_string(),
            goal: goal.to_string(),
            goal_x: get("goal_x")?,
            goal_y: get("goal_y")?,
        })
    }

    /// The numeric parameters: `goal_x`, `goal_y`.
    pub fn params(&self) -> BTreeMap<String, f64> {
        BTreeMap::from([
            ("goal_x".to_string(), self.goal_x),
            ("goal_y".to_string(), self.goal_y),
        ])
    }

    /// Output dimension.
    pub fn dim(&self) -> usize {
        Self::DIM
    }

    /// The observation of one state.
    #[inline]
    pub fn apply(&self, x: State) -> [f64; 6] {
        self.apply_with(x, sin_cos(x[2]))
    }

    /// The observation of `x` given `(sin θ, cos θ)` (as [`crate::math::sin_cos`] or
    /// [`crate::math::sin_cos_slice`] computes them: the same bits).
    #[inline]
    pub fn apply_with(&self, x: State, (s, c): (f64, f64)) -> [f64; 6] {
        let (dx, dy) = (self.goal_x - x[0], self.goal_y - x[1]);
        [x[0], x[1], c, s, c * dx + s * dy, -s * dx + c * dy]
    }

    /// Observations of many states into `out` (row-major, `states.len() × dim`); parallel above
    /// [`PAR_THRESHOLD`] states.
    pub fn apply_batch(&self, states: &[State], out: &mut [f64]) -> Result<(), ObservationError> {
        let expected = states.len() * Self::DIM;
        if out.len() != expected {
            return Err(ObservationError::BufferSize {
                expected,
                got: out.len(),
                rows: states.len(),
            });
        }
        let one = |(row, x): (&mut [f64], &State)| row.copy_from_slice(&self.apply(*x));
        if states.len() >= PAR_THRESHOLD {
            out.par_chunks_mut(Self::DIM)
                .zip(states.par_iter())
                .for_each(one);
        } else {
            out.chunks_mut(Self::DIM).zip(states.iter()).for_each(one);
        }
        Ok(())
    }

    /// `‖∂o/∂x‖₂` at `x`: `√(2 + |g − p|²)` (see the module docs).
    pub fn local_lipschitz(&self, x: State) -> f64 {
        let (dx, dy) = (self.goal_x - x[0], self.goal_y - x[1]);
        (2.0 + dx * dx + dy * dy).sqrt()
    }

    /// Lipschitz constant on states whose positions are within `max_goal_distance` of the goal
    /// (a convex set): `√(2 + ρ_max²)`.
    pub fn lipschitz_bound(&self, max_goal_distance: f64) -> f64 {
        (2.0 + max_goal_distance * max_goal_distance).sqrt()
    }

    /// Lipschitz constant over the whole workspace.
    pub fn lipschitz_on_workspace(&self, ws: &Workspace) -> f64 {
        let [x0, x1, y0, y1] = ws.bounds();
        let far = [[x0, y0], [x0, y1], [x1, y0], [x1, y1]]
            .iter()
            .map(|c| (c[0] - self.goal_x).hypot(c[1] - self.goal_y))
            .fold(0.0, f64::max);
        self.lipschitz_bound(far)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::noise::{seeded_rng, uniform};
    use nalgebra::DMatrix;

    fn transform() -> ObservationTransform {
        let s = Scenario::builtin("paper").unwrap();
        ObservationTransform::new(&s, "l3", GOAL_RELATIVE_V1).unwrap()
    }

    #[test]
    fn closed_form_values() {
        let t = transform();
        assert!((t.goal_x - 2.6).abs() < 1e-15 && (t.goal_y - 1.8).abs() < 1e-15);
        // Facing +y from (2.6, 0.8): the goal is 1 m straight ahead -> body (1, 0).
        let o = t.apply([2.6, 0.8, std::f64::consts::FRAC_PI_2]);
        assert!((o[4] - 1.0).abs() < 1e-12 && o[5].abs() < 1e-12);
        // Facing +x from there: the goal is to the left -> body (0, 1).
        let o = t.apply([2.6, 0.8, 0.0]);
        let want = [2.6, 0.8, 1.0, 0.0, 0.0, 1.0];
        assert!((0..6).all(|i| (o[i] - want[i]).abs() < 1e-12), "{o:?}");
        // Unwrapped heading: theta and theta + 2 pi give the same observation.
        let a = t.apply([1.0, 1.0, 0.3]);
        let b = t.apply([1.0, 1.0, 0.3 + std::f64::consts::TAU]);
        for i in 0..6 {
            assert!((a[i] - b[i]).abs() < 1e-12);
        }
    }

    #[test]
    fn params_round_trip_and_bad_ids() {
        let t = transform();
        let back = ObservationTransform::from_params(&t.id, &t.goal, &t.params()).unwrap();
        assert_eq!(back, t);
        let s = Scenario::builtin("paper").unwrap();
        assert!(matches!(
            ObservationTransform::new(&s, "l3", "v0"),
            Err(ObservationError::UnknownId { .. })
        ));
        assert!(ObservationTransform::new(&s, "nowhere", GOAL_RELATIVE_V1).is_err());
        let mut p = t.params();
        p.remove("goal_y");
        assert!(matches!(
            ObservationTransform::from_params(GOAL_RELATIVE_V1, "l3", &p),
            Err(ObservationError::BadParam { name: "goal_y", .. })
        ));
    }

    #[test]
    fn batch_matches_single_and_checks_buffer() {
        let t = transform();
        let xs: Vec<State> = (0..PAR_THRESHOLD + 5)
            .map(|i| [i as f64 * 1e-3, 2.0, i as f64 * 0.01])
            .collect();
        let mut out = vec![0.0; xs.len() * 6];
        t.apply_batch(&xs, &mut out).unwrap();
        for (i, x) in xs.iter().enumerate() {
            assert_eq!(&out[6 * i..6 * i + 6], &t.apply(*x));
        }
        assert!(t.apply_batch(&xs, &mut out[1..]).is_err());
    }

    #[test]
    fn lipschitz_constant_is_the_jacobian_norm_and_bounds_differences() {
        let t = transform();
        let mut rng = seeded_rng(5, 0);
        let h = 1e-6;
        for _ in 0..50 {
            let x = [
                uniform(&mut rng, 0.0, 5.0),
                uniform(&mut rng, 0.0, 5.0),
                uniform(&mut rng, -4.0, 4.0),
            ];
            let mut j = DMatrix::zeros(6, 3);
            for k in 0..3 {
                let (mut xp, mut xm) = (x, x);
                xp[k] += h;
                xm[k] -= h;
                let (op, om) = (t.apply(xp), t.apply(xm));
                for i in 0..6 {
                    j[(i, k)] = (op[i] - om[i]) / (2.0 * h);
                }
            }
            let norm = j.svd(false, false).singular_values[0];
            assert!(
                (norm - t.local_lipschitz(x)).abs() < 1e-6,
                "{norm} vs {}",
                t.local_lipschitz(x)
            );
        }
        let ws = Workspace::new(0.0, 5.0, 0.0, 5.0).unwrap();
        let bound = t.lipschitz_on_workspace(&ws);
        for _ in 0..2000 {
            let a = [
                uniform(&mut rng, 0.0, 5.0),
                uniform(&mut rng, 0.0, 5.0),
                uniform(&mut rng, -4.0, 4.0),
            ];
            let b = [
                uniform(&mut rng, 0.0, 5.0),
                uniform(&mut rng, 0.0, 5.0),
                uniform(&mut rng, -4.0, 4.0),
            ];
            let (oa, ob) = (t.apply(a), t.apply(b));
            let num: f64 = (0..6).map(|i| (oa[i] - ob[i]).powi(2)).sum::<f64>().sqrt();
            let den: f64 = (0..3).map(|i| (a[i] - b[i]).powi(2)).sum::<f64>().sqrt();
            assert!(num <= bound * den + 1e-12);
        }
    }
}
