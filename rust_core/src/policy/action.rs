//! Action post-processing, exactly as stable-baselines3's `predict(deterministic=True)`: clip the
//! Gaussian mean to the action box (PPO), or squash with `tanh` and rescale from `[−1, 1]` to the
//! box (SAC); then the scaling of a `[−1, 1]²` action to physical unicycle inputs.

use super::error::PolicyError;
use super::format::{ActionKind, ActionSpec};

/// The post-processing of a network output into an action in the box `[low, high]`.
#[derive(Clone, Debug, PartialEq)]
pub struct ActionMap {
    kind: ActionKind,
    low: Vec<f64>,
    high: Vec<f64>,
}

impl ActionMap {
    /// From validated metadata (`low < high` component-wise).
    pub fn new(spec: &ActionSpec) -> Self {
        ActionMap {
            kind: spec.kind,
            low: spec.low.clone(),
            high: spec.high.clone(),
        }
    }

    /// Action size.
    pub fn dim(&self) -> usize {
        self.low.len()
    }

    /// The post-processing kind.
    pub fn kind(&self) -> ActionKind {
        self.kind
    }

    /// Maps one network output row to the action in place.
    pub fn apply(&self, row: &mut [f64]) {
        for ((z, lo), hi) in row.iter_mut().zip(&self.low).zip(&self.high) {
            *z = match self.kind {
                ActionKind::Clip => z.clamp(*lo, *hi),
                ActionKind::TanhSquash => squash(*z, *lo, *hi),
            };
        }
    }

    /// `u = apply(a) ⊙ u_max` for every row of two outputs `(y0[r], y1[r])` into `out[r]`: the
    /// same values as [`ActionMap::apply`] row by row and the scaling, the kind matched once.
    #[inline(always)]
    pub(crate) fn inputs_into(
        &self,
        y0: impl Iterator<Item = f64>,
        y1: impl Iterator<Item = f64>,
        u_max: [f64; 2],
        out: &mut [[f64; 2]],
    ) {
        let (lo, hi) = ([self.low[0], self.low[1]], [self.high[0], self.high[1]]);
        let rows = out.iter_mut().zip(y0.zip(y1));
        match self.kind {
            ActionKind::Clip => {
                for (u, (a0, a1)) in rows {
                    *u = [
                        a0.clamp(lo[0], hi[0]) * u_max[0],
                        a1.clamp(lo[1], hi[1]) * u_max[1],
                    ];
                }
            }
            ActionKind::TanhSquash => {
                for (u, (a0, a1)) in rows {
                    *u = [
                        squash(a0, lo[0], hi[0]) * u_max[0],
                        squash(a1, lo[1], hi[1]) * u_max[1],
                    ];
                }
            }
        }
    }

    /// The Lipschitz constant of each component map (clip: 1; squash: `(high − low) / 2`, since
    /// `tanh` is 1-Lipschitz).
    pub fn scales(&self) -> Vec<f64> {
        match self.kind {
            ActionKind::Clip => vec![1.0; self.dim()],
            ActionKind::TanhSquash => self
                .low
                .iter()
                .zip(&self.high)
                .map(|(lo, hi)| 0.5 * (hi - lo))
                .collect(),
        }
    }
}

/// SB3's `unscale_action` of `tanh(z)`: `low + 0.5 · (tanh z + 1) · (high − low)`.
#[inline(always)]
fn squash(z: f64, lo: f64, hi: f64) -> f64 {
    lo + 0.5 * (z.tanh() + 1.0) * (hi - lo)
}

/// Validates the physical input bounds `(u1_max, u2_max)` (finite, positive).
pub fn check_input_bounds(u_max: [f64; 2]) -> Result<(), PolicyError> {
    if u_max.iter().all(|u| u.is_finite() && *u > 0.0) {
        Ok(())
    } else {
        Err(PolicyError::BadArgument {
            argument: "u_max".into(),
            value: format!("({}, {})", u_max[0], u_max[1]),
            expected: "two finite positive input bounds".into(),
        })
    }
}

/// Scales `[−1, 1]²` actions (row-major `(M, 2)`) to physical inputs in place:
/// `u = a ⊙ (u1_max, u2_max)`, as the environments do.
pub fn scale_to_inputs(actions: &mut [f64], u_max: [f64; 2]) {
    for row in actions.chunks_exact_mut(2) {
        row[0] *= u_max[0];
        row[1] *= u_max[1];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clip_and_squash_follow_sb3() {
        let clip = ActionMap::new(&ActionSpec {
            kind: ActionKind::Clip,
            low: vec![-1.0, -1.0],
            high: vec![1.0, 1.0],
        });
        let mut r = [1.7, -0.3];
        clip.apply(&mut r);
        assert_eq!(r, [1.0, -0.3]);
        let sq = ActionMap::new(&ActionSpec {
            kind: ActionKind::TanhSquash,
            low: vec![0.0, -2.0],
            high: vec![1.0, 2.0],
        });
        let mut r = [0.0, 0.5];
        sq.apply(&mut r);
        assert!((r[0] - 0.5).abs() < 1e-15);
        assert!((r[1] - 2.0 * 0.5f64.tanh()).abs() < 1e-15);
        assert_eq!(sq.scales(), vec![0.5, 2.0]);
        assert_eq!(clip.scales(), vec![1.0, 1.0]);
    }

    #[test]
    fn scaling_and_bounds() {
        let mut a = [1.0, -1.0, 0.5, 0.25];
        scale_to_inputs(&mut a, [0.22, 0.15]);
        assert_eq!(a, [0.22, -0.15, 0.11, 0.0375]);
        assert!(check_input_bounds([0.22, 0.0]).is_err());
        assert!(check_input_bounds([f64::INFINITY, 1.0]).is_err());
        assert!(check_input_bounds([0.22, 0.15]).is_ok());
    }
}
