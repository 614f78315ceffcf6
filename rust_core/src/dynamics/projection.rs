//! `Proj_U`: the projection of an input onto the box `[−u1_max, u1_max] × [−u2_max, u2_max]`.
//!
//! The projection onto a box is coordinate-wise clipping; it is 1-Lipschitz (non-expansive), so the
//! Jacobian bounds of [`super::unicycle`] also hold for unprojected inputs.

use super::{Input, RobotParams};

/// Clips `u1` to `[−u1_max, u1_max]` and `u2` to `[−u2_max, u2_max]`. NaN inputs stay NaN (callers
/// validate finiteness first).
#[inline]
pub fn project_input(input: Input, params: &RobotParams) -> Input {
    [
        input[0].clamp(-params.u1_max, params.u1_max),
        input[1].clamp(-params.u2_max, params.u2_max),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clips_each_component_and_keeps_interior_points() {
        let p = RobotParams::default();
        assert_eq!(project_input([1.0, -1.0], &p), [0.22, -0.15]);
        assert_eq!(project_input([-0.3, 0.2], &p), [-0.22, 0.15]);
        assert_eq!(project_input([0.1, -0.05], &p), [0.1, -0.05]);
    }

    #[test]
    fn is_idempotent_and_non_expansive() {
        let p = RobotParams::default();
        let pts = [[0.5, 0.1], [-0.01, 0.3], [0.2, -0.2], [-1.0, 0.0]];
        for a in pts {
            let pa = project_input(a, &p);
            assert_eq!(project_input(pa, &p), pa);
            for b in pts {
                let pb = project_input(b, &p);
                let d = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
                let dp = ((pa[0] - pb[0]).powi(2) + (pa[1] - pb[1]).powi(2)).sqrt();
                assert!(dp <= d + 1e-15);
            }
        }
    }
}
