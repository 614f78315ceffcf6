//! Closed-loop controllers as the engine sees them: the [`FeedbackLaw`] trait (physical inputs,
//! before `Proj_U`; the engine projects and applies [`crate::dynamics`]) and two hand-written laws
//! with analytic Lipschitz bounds, for tests, the Python layer and the benchmark until trained
//! skills exist.

use super::error::ReachError;
use super::scaling::Scaling;
use super::set::ReachSet;
use crate::dynamics::{Input, RobotParams, State};
use crate::geometry::Layout;
use crate::math::sin_cos;
use crate::proof::{LocalBound, LocalGrid};

/// A state-feedback law `u = ξ(x)`.
///
/// The engine calls [`FeedbackLaw::inputs`] from several threads at once on disjoint chunks of
/// states (hence `Sync`); an implementation must be a pure function of the states.
pub trait FeedbackLaw: Sync {
    /// Writes `ξ(states[i])` into `out[i]` (both slices have the same length). Physical inputs
    /// `(u1, u2)`; the engine applies `Proj_U` afterwards.
    fn inputs(&self, states: &[State], out: &mut [Input]);

    /// A sound upper bound of the law's Lipschitz constant (Euclidean norms, physical
    /// coordinates, before `Proj_U`), or `None` when none is known (then no finite-sample bound
    /// is reported).
    fn lipschitz_bound(&self) -> Option<f64>;

    /// A sound upper bound of the Lipschitz constant of the whole noise-free closed-loop step
    /// `g(x) = f(x, Proj_U(ξ(x)))` over the convex set `set` (scaled coordinates, Euclidean
    /// norm; its bounding box split by `grid`), or `None` when the law has none (the default;
    /// step mode with [`super::LipschitzSource::Local`] then refuses the law).
    fn local_lipschitz(
        &self,
        robot: &RobotParams,
        scaling: &Scaling,
        set: &ReachSet,
        grid: LocalGrid,
    ) -> Option<LocalBound> {
        let _ = (robot, scaling, set, grid);
        None
    }

    /// A short name for reports.
    fn name(&self) -> &str;

    /// Whether the law is evaluated as the exact map its Lipschitz bound is about (`f64`
    /// arithmetic). Step mode's finite-sample theorem needs it: [`super::run`] refuses a law
    /// that is not exact in step mode, so every entry point gets the rule. Hand-written laws
    /// are exact (the default).
    fn exact(&self) -> bool {
        true
    }

    /// Checks, before any computation, that the law fits the robot and the workspace it is
    /// about to drive; [`super::run`] calls it first. A mismatch is a
    /// [`ReachError::LawMismatch`] naming the law's field. Hand-written laws have nothing to
    /// check (the default).
    fn check_system(&self, robot: &RobotParams, layout: &Layout) -> Result<(), ReachError> {
        let _ = (robot, layout);
        Ok(())
    }
}

/// A constant input (Lipschitz constant 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConstantInput {
    /// The input.
    pub input: Input,
}

impl FeedbackLaw for ConstantInput {
    fn inputs(&self, _states: &[State], out: &mut [Input]) {
        out.fill(self.input);
    }
    fn lipschitz_bound(&self) -> Option<f64> {
        Some(0.0)
    }
    fn name(&self) -> &str {
        "constant"
    }
}

/// Go to a point with saturation: with `e = clip_D(g − p)` (the goal offset, radially clipped to
/// length `D = max_distance`) in the robot frame, `e_b = R(−θ) e`,
///
/// ```text
/// u1 = k_lin · clip(e_b,x − a·|e_b,y|, lo, c_lin)   lo = 0 when forward_only, else −c_lin
/// u2 = k_ang · clip(e_b,y, −c_ang, c_ang)
/// ```
///
/// (`a = cone ≥ 0`: with `forward_only`, drive only when the goal is within `atan(1/a)` of the
/// heading; turn in place otherwise.)
///
/// Lipschitz bound: the radial clip, `|·|` and `clip` are 1-Lipschitz; `∂e_b/∂p` is a rotation
/// times the radial clip's Jacobian (norm ≤ 1) and `|∂e_b/∂θ| = |e| ≤ D`. For `a = 0`, row `i`
/// of the Jacobian has norm `≤ k_i·√(1 + e_⊥²)` and the Frobenius norm is
/// `≤ √(k_lin² + k_ang² + max(k_lin, k_ang)²·D²)`; for `a > 0` each gradient of `e_b,x`,
/// `e_b,y` has norm `≤ √(1 + D²)`, giving `√(k_lin²(1 + a)² + k_ang²)·√(1 + D²)`. Either is an
/// upper bound of the spectral norm everywhere; the law is piecewise smooth and continuous, so it
/// bounds its global Lipschitz constant.
#[derive(Debug, Clone, PartialEq)]
pub struct GoToPoint {
    /// Goal position.
    pub goal: [f64; 2],
    /// Linear gain `k_lin` (≥ 0).
    pub k_lin: f64,
    /// Angular gain `k_ang` (≥ 0).
    pub k_ang: f64,
    /// Clip of the forward error `c_lin` (≥ 0).
    pub c_lin: f64,
    /// Clip of the lateral error `c_ang` (≥ 0).
    pub c_ang: f64,
    /// Radial clip `D` of the goal offset (> 0), e.g. the workspace diagonal.
    pub max_distance: f64,
    /// Never drive backwards (turn in place when the goal is behind).
    pub forward_only: bool,
    /// The cone factor `a ≥ 0` (see the type docs).
    pub cone: f64,
}

impl GoToPoint {
    /// A law toward `goal` with unit gains, clips `(0.22, 0.15)` (the paper's input bounds) and
    /// radial clip `max_distance`, forward only.
    pub fn new(goal: [f64; 2], max_distance: f64) -> Self {
        Self {
            goal,
            k_lin: 1.0,
            k_ang: 1.0,
            c_lin: 0.22,
            c_ang: 0.15,
            max_distance,
            forward_only: true,
            cone: 0.0,
        }
    }

    /// The law at one state.
    #[inline]
    pub fn input(&self, x: State) -> Input {
        let mut e = [self.goal[0] - x[0], self.goal[1] - x[1]];
        let len = e[0].hypot(e[1]);
        if len > self.max_distance {
            let k = self.max_distance / len;
            e = [e[0] * k, e[1] * k];
        }
        let (s, c) = sin_cos(x[2]);
        let ex = c * e[0] + s * e[1];
        let ey = -s * e[0] + c * e[1];
        let lo = if self.forward_only { 0.0 } else { -self.c_lin };
        [
            self.k_lin * (ex - self.cone * ey.abs()).clamp(lo, self.c_lin),
            self.k_ang * ey.clamp(-self.c_ang, self.c_ang),
        ]
    }
}

impl FeedbackLaw for GoToPoint {
    fn inputs(&self, states: &[State], out: &mut [Input]) {
        for (x, u) in states.iter().zip(out.iter_mut()) {
            *u = self.input(*x);
        }
    }
    fn lipschitz_bound(&self) -> Option<f64> {
        let d2 = self.max_distance.powi(2);
        if self.cone == 0.0 {
            let k = self.k_lin.max(self.k_ang);
            Some((self.k_lin.powi(2) + self.k_ang.powi(2) + k * k * d2).sqrt())
        } else {
            let a = 1.0 + self.cone.abs();
            Some(((self.k_lin * a).powi(2) + self.k_ang.powi(2)).sqrt() * (1.0 + d2).sqrt())
        }
    }
    fn name(&self) -> &str {
        "go_to_point"
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::noise::{seeded_rng, uniform};

    #[test]
    fn go_to_point_lipschitz_bound_holds_on_random_pairs() {
        for cone in [0.0, 1.5] {
            check_bound(cone);
        }
    }

    fn check_bound(cone: f64) {
        let law = GoToPoint {
            cone,
            goal: [1.0, 2.0],
            k_lin: 0.8,
            k_ang: 1.7,
            c_lin: 0.3,
            c_ang: 0.5,
            max_distance: 2.5,
            forward_only: false,
        };
        let l = law.lipschitz_bound().unwrap();
        let mut rng = seeded_rng(1, 0);
        let mut worst: f64 = 0.0;
        for _ in 0..200_000 {
            let x = [
                uniform(&mut rng, -3.0, 5.0),
                uniform(&mut rng, -3.0, 5.0),
                uniform(&mut rng, -7.0, 7.0),
            ];
            let h = uniform(&mut rng, 1e-6, 1e-2);
            let d = [
                uniform(&mut rng, -1.0, 1.0) * h,
                uniform(&mut rng, -1.0, 1.0) * h,
                uniform(&mut rng, -1.0, 1.0) * h,
            ];
            let y = [x[0] + d[0], x[1] + d[1], x[2] + d[2]];
            let (a, b) = (law.input(x), law.input(y));
            let du = (a[0] - b[0]).hypot(a[1] - b[1]);
            let dx = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            worst = worst.max(du / dx);
        }
        assert!(worst <= l, "{worst} > {l}");
        // The bound is not absurdly loose: within a factor 3 of the observed slope.
        assert!(worst > l / 3.0, "{worst} vs {l}");
    }

    #[test]
    fn go_to_point_steers_toward_the_goal() {
        let law = GoToPoint::new([1.0, 0.0], 10.0);
        // Facing the goal: full speed ahead, no turn.
        assert_eq!(law.input([0.0, 0.0, 0.0]), [0.22, 0.0]);
        // Goal to the left: turn left; behind: turn in place (forward only).
        assert!(law.input([0.0, 0.0, -1.0])[1] > 0.0);
        assert_eq!(law.input([2.0, 0.0, 0.0])[0], 0.0);
        let mut out = [[9.0; 2]; 2];
        ConstantInput { input: [0.1, -0.1] }.inputs(&[[0.0; 3]; 2], &mut out);
        assert_eq!(out, [[0.1, -0.1]; 2]);
    }
}
