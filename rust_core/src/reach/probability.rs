//! The ε-RandUP probability (Lew et al., L4DC 2022, Theorem 2 and Corollary 1), computed
//! honestly, in the scaled coordinates of [`super::scaling`] (dimension `p = 3`).
//!
//! For a set `X` sampled uniformly with `M` samples and a map `f` with Lipschitz bound `L`,
//! `P(f(X) ⊄ H(f(x_i)) ⊕ B(ε)) ≤ δ = D(∂X, ρ) · (1 − Λ)^M` with `ρ = ε/(2L)`, where
//!
//! * `Λ = vol(B(x, ρ) ∩ X) / vol(X)` lower-bounded over boundary points: for an `r`-padded set
//!   (every boundary point on a ball of radius `r` inside `X`; `r = ε` for `H ⊕ B(ε)`) by the
//!   lens `vol(B(0, ρ) ∩ B(r e₁, r))` ([`lens_volume`]); for a box by the corner orthant
//!   `(4/3)πρ³/8` when `ρ` is at most the shortest side ([`box_lambda`]);
//! * `D(∂X, ρ) ≤ (2R√p/ρ)^p`, `R` the radius of a ball around `X` ([`log_covering`]).
//!
//! Everything is kept in logarithms; a bound `δ ≥ 1` is *vacuous* and reported as such, never
//! clipped into a number that looks like a guarantee. The per-step bounds combine by the union
//! bound `1 − Σ δ_t` (valid without independence) and by the paper's product `Π (1 − δ_t)`
//! (which assumes independence between steps; reported for comparison, labelled).
//!
//! The theorem also needs `∂f(X) ⊆ f(∂X)`; a sufficient condition is `f = id + Δ` with
//! `Lip(Δ) < 1` (then `f` is a homeomorphism onto its image). [`delta_lipschitz`] bounds
//! `Lip(Δ)` for one closed-loop step; whether it is `< 1` is reported.
//!
//! In `segment` and `trajectory` modes the sampled input includes every step's noise, so the
//! theorem gives no useful bound; the paper's convention (a per-set confidence `p`, 0.9996 by
//! default, and `p^F` over `F` sets) is reported instead, labelled as a convention.

use serde::Serialize;

use super::scaling::Scaling;
use crate::dynamics::{input_jacobian_norm_bound, RobotParams};

/// The paper's per-set confidence (Sec. V): "greater than 0.9996".
pub const PAPER_CONFIDENCE: f64 = 0.9996;

/// State dimension `p`.
const DIM: f64 = 3.0;

/// `vol(B(0, ρ) ∩ B(r·e₁, r))` in three dimensions (a lens of two balls whose centres are `r`
/// apart): `π ρ³ (8r − 3ρ) / (12 r)` for `ρ ≤ 2r`, the whole small ball `(4/3)πr³` beyond.
pub fn lens_volume(rho: f64, r: f64) -> f64 {
    let pi = std::f64::consts::PI;
    if rho >= 2.0 * r {
        4.0 / 3.0 * pi * r.powi(3)
    } else {
        pi * rho.powi(3) * (8.0 * r - 3.0 * rho) / (12.0 * r)
    }
}

/// Λ for uniform sampling of an `r`-padded set of volume `volume` (Corollary 1).
pub fn padded_lambda(rho: f64, r: f64, volume: f64) -> f64 {
    (lens_volume(rho, r) / volume).min(1.0)
}

/// Λ for uniform sampling of a box with the given (scaled) sides: the corner orthant
/// `(π/6)ρ³ / vol` when `ρ ≤ min side` (every boundary point's ball then contains a corner's
/// orthant piece); otherwise the sound lower bound `Π min(side, ρ/√3) / vol` (a cube inside the
/// ball, inside the box).
pub fn box_lambda(rho: f64, sides: [f64; 3]) -> f64 {
    let vol: f64 = sides.iter().product();
    let smin = sides.iter().cloned().fold(f64::INFINITY, f64::min);
    let piece = if rho <= smin {
        std::f64::consts::PI / 6.0 * rho.powi(3)
    } else {
        sides.iter().map(|s| s.min(rho / 3f64.sqrt())).product()
    };
    (piece / vol).min(1.0)
}

/// `ln D(∂X, ρ) ≤ p · ln(2R√p/ρ)` (clamped at 0: a covering needs at least one ball).
pub fn log_covering(radius: f64, rho: f64) -> f64 {
    (DIM * (2.0 * radius * DIM.sqrt() / rho).ln()).max(0.0)
}

/// `ln δ = ln D + M ln(1 − Λ)`.
pub fn log_delta(log_d: f64, lambda: f64, m: usize) -> f64 {
    if lambda >= 1.0 {
        return f64::NEG_INFINITY;
    }
    log_d + m as f64 * (-lambda).ln_1p()
}

/// The smallest `M` with `D (1 − Λ)^M ≤ δ`: `⌈(ln δ − ln D) / ln(1 − Λ)⌉` (0 when `D ≤ δ`);
/// `None` when `Λ = 0`.
pub fn samples_needed(log_d: f64, lambda: f64, target_delta: f64) -> Option<u64> {
    let need = target_delta.ln() - log_d;
    if need >= 0.0 {
        return Some(0);
    }
    if lambda >= 1.0 {
        return Some(1);
    }
    let per = (-lambda).ln_1p();
    if per == 0.0 {
        return None;
    }
    let m = (need / per).ceil();
    (m.is_finite() && m < u64::MAX as f64).then_some(m as u64)
}

/// A bound on the Lipschitz constant of one noise-free closed-loop step
/// `g(x) = f(x, Proj_U(ξ(x)))` in scaled coordinates `z = S x`, `S = diag(s, s, s_θ)`:
///
/// `‖S J_x S⁻¹‖ + ‖S J_u‖·‖J_ξ S⁻¹‖ ≤ (c' + √(c'² + 4))/2 + max(S)·B_u · L_ξ / min(S)`,
///
/// with `c' = u1_max·τ·s/s_θ` (the state Jacobian is `I` plus a rank-one term in the θ column,
/// see [`crate::dynamics::unicycle`]; scaling multiplies that term by `s/s_θ`), `B_u` the input
/// Jacobian bound and `L_ξ` the law's bound (`Proj_U` is 1-Lipschitz).
pub fn closed_loop_lipschitz(robot: &RobotParams, scaling: &Scaling, law: f64) -> f64 {
    let c = robot.u1_max * robot.tau * scaling.position / scaling.heading;
    let smax = scaling.position.max(scaling.heading);
    let smin = scaling.position.min(scaling.heading);
    0.5 * (c + (c * c + 4.0).sqrt()) + smax * input_jacobian_norm_bound(robot) * law / smin
}

/// A bound on `Lip(Δ)`, `Δ = g − id`, in scaled coordinates: `c' + max(S)·B_u·L_ξ/min(S)`.
pub fn delta_lipschitz(robot: &RobotParams, scaling: &Scaling, law: f64) -> f64 {
    let c = robot.u1_max * robot.tau * scaling.position / scaling.heading;
    let smax = scaling.position.max(scaling.heading);
    let smin = scaling.position.min(scaling.heading);
    c + smax * input_jacobian_norm_bound(robot) * law / smin
}

/// δ for one estimated set.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StepBound {
    /// The step `t` of the set R̄_t.
    pub step: usize,
    /// `ρ = ε / (2L)`.
    pub rho: f64,
    /// Λ.
    pub lambda: f64,
    /// `ln D(∂X, ρ)` (upper bound).
    pub log_covering: f64,
    /// `log₁₀ δ` (may be far below the smallest double: read this, not `delta`).
    pub log10_delta: f64,
    /// δ itself when `< 1`, `None` when vacuous (`δ ≥ 1`).
    pub delta: Option<f64>,
}

impl StepBound {
    /// δ for `M` samples of a set with the given Λ, covering radius, ε and `L`.
    pub fn new(step: usize, eps: f64, lipschitz: f64, lambda: f64, radius: f64, m: usize) -> Self {
        let rho = if lipschitz > 0.0 {
            eps / (2.0 * lipschitz)
        } else {
            f64::INFINITY
        };
        let (log_d, ld) = if rho.is_finite() {
            let log_d = log_covering(radius, rho);
            (log_d, log_delta(log_d, lambda, m))
        } else {
            // L = 0: the image is a point; one sample suffices.
            (0.0, f64::NEG_INFINITY)
        };
        let log10_delta = ld / std::f64::consts::LN_10;
        Self {
            step,
            rho,
            lambda,
            log_covering: log_d,
            log10_delta,
            delta: (ld < 0.0).then(|| ld.exp()),
        }
    }

    /// Whether the bound says nothing (`δ ≥ 1`).
    pub fn vacuous(&self) -> bool {
        self.delta.is_none()
    }
}

/// The combined bounds over several sets.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Combined {
    /// `Σ δ_t` (`None` when some δ_t is vacuous).
    pub sum_delta: Option<f64>,
    /// The union bound `1 − Σ δ_t`; `None` when vacuous (`Σ δ_t ≥ 1` or a vacuous δ_t).
    pub union_bound: Option<f64>,
    /// The paper's product `Π (1 − δ_t)` (assumes independence); `None` when vacuous.
    pub product: Option<f64>,
}

/// Combines per-step bounds (see the module docs).
pub fn combine(steps: &[StepBound]) -> Combined {
    let mut sum = 0.0;
    let mut log_prod = 0.0;
    for s in steps {
        match s.delta {
            Some(d) => {
                sum += d;
                log_prod += (-d).ln_1p();
            }
            None => {
                return Combined {
                    sum_delta: None,
                    union_bound: None,
                    product: None,
                }
            }
        }
    }
    Combined {
        sum_delta: Some(sum),
        union_bound: (sum < 1.0).then_some(1.0 - sum),
        product: Some(log_prod.exp()).filter(|p| *p > 0.0),
    }
}

/// The paper's convention for `segment`/`trajectory` modes: confidence `p` per set and `p^F`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PaperConvention {
    /// Per-set confidence `p` (a convention, not derived from the theorem in these modes).
    pub per_set: f64,
    /// Number of sets `F`.
    pub sets: usize,
    /// `p^F`.
    pub value: f64,
}

impl PaperConvention {
    /// `p^F` for `F = sets`.
    pub fn new(per_set: f64, sets: usize) -> Self {
        Self {
            per_set,
            sets,
            value: per_set.powi(sets as i32),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::noise::{seeded_rng, uniform};

    #[test]
    fn lens_volume_matches_monte_carlo() {
        let mut rng = seeded_rng(2, 0);
        for (rho, r) in [(0.3, 1.0), (1.0, 1.0), (1.7, 1.0), (0.05, 0.2)] {
            let n = 400_000;
            let mut hits = 0;
            for _ in 0..n {
                let p = [
                    uniform(&mut rng, -rho, rho),
                    uniform(&mut rng, -rho, rho),
                    uniform(&mut rng, -rho, rho),
                ];
                let in_small = p[0] * p[0] + p[1] * p[1] + p[2] * p[2] <= rho * rho;
                let in_big = (p[0] - r).powi(2) + p[1] * p[1] + p[2] * p[2] <= r * r;
                hits += (in_small && in_big) as usize;
            }
            let q = hits as f64 / n as f64;
            let cube = (2.0 * rho).powi(3);
            let sd = cube * (q * (1.0 - q) / n as f64).sqrt();
            let v = lens_volume(rho, r);
            assert!(
                (q * cube - v).abs() < 4.0 * sd,
                "rho {rho} r {r}: {} vs {v}",
                q * cube
            );
        }
        // Limits: a tiny ball on a big one's surface is half inside; ρ ≥ 2r swallows the ball.
        let pi = std::f64::consts::PI;
        assert!((lens_volume(1e-4, 1.0) / (4.0 / 3.0 * pi * 1e-12) - 0.5).abs() < 1e-3);
        assert_eq!(lens_volume(3.0, 1.0), 4.0 / 3.0 * pi);
    }

    #[test]
    fn box_corner_fraction_matches_monte_carlo() {
        // Worst boundary point of a box: the corner; compare Λ·vol with sampling of ball ∩ box.
        let sides = [0.5, 0.4, 0.3];
        let rho = 0.2;
        let mut rng = seeded_rng(3, 0);
        let n = 400_000;
        let mut hits = 0;
        for _ in 0..n {
            let p = [
                uniform(&mut rng, -rho, rho),
                uniform(&mut rng, -rho, rho),
                uniform(&mut rng, -rho, rho),
            ];
            let in_ball = p[0] * p[0] + p[1] * p[1] + p[2] * p[2] <= rho * rho;
            let in_box = (0..3).all(|i| p[i] >= 0.0 && p[i] <= sides[i]);
            hits += (in_ball && in_box) as usize;
        }
        let q = hits as f64 / n as f64;
        let cube = (2.0 * rho).powi(3);
        let vol = sides.iter().product::<f64>();
        let mc = q * cube / vol;
        let sd = cube / vol * (q * (1.0 - q) / n as f64).sqrt();
        assert!((box_lambda(rho, sides) - mc).abs() < 4.0 * sd);
        // Beyond the shortest side the bound stays below the true fraction.
        let big = 0.45;
        assert!(box_lambda(big, sides) <= lens_volume(big, 10.0) / vol);
    }

    #[test]
    fn sample_size_inverts_delta() {
        let (log_d, lambda) = (20.0, 1e-4);
        let m = samples_needed(log_d, lambda, 1e-3).unwrap() as usize;
        assert!(log_delta(log_d, lambda, m) <= 1e-3f64.ln());
        assert!(log_delta(log_d, lambda, m - 1) > 1e-3f64.ln());
        assert_eq!(samples_needed(-10.0, lambda, 0.1), Some(0));
        assert_eq!(samples_needed(1.0, 0.0, 0.1), None);
    }

    #[test]
    fn vacuous_bounds_stay_vacuous() {
        let tiny = StepBound::new(1, 0.03, 50.0, 1e-9, 0.2, 1000);
        assert!(tiny.vacuous() && tiny.log10_delta > 0.0);
        let good = StepBound::new(2, 0.03, 0.5, 0.05, 0.2, 2000);
        assert!(!good.vacuous());
        let c = combine(&[good, tiny]);
        assert_eq!((c.union_bound, c.product), (None, None));
        let c = combine(&[good, good]);
        let d = good.delta.unwrap();
        assert!((c.union_bound.unwrap() - (1.0 - 2.0 * d)).abs() < 1e-15);
        assert!((c.product.unwrap() - (1.0 - d).powi(2)).abs() < 1e-12);
        // Σ δ ≥ 1 with every δ < 1 is still vacuous for the union bound.
        let half = StepBound {
            delta: Some(0.6),
            ..good
        };
        assert_eq!(combine(&[half, half]).union_bound, None);
        assert!((PaperConvention::new(0.9996, 33).value - 0.9869).abs() < 1e-4);
    }

    #[test]
    fn closed_loop_bound_dominates_finite_differences() {
        use crate::dynamics::{project_input, step};
        use crate::reach::law::{FeedbackLaw, GoToPoint};
        let robot = RobotParams::default();
        let law = GoToPoint::new([1.0, 1.0], 3.0);
        for s in [
            Scaling::default(),
            Scaling {
                position: 1.0,
                heading: 0.2,
            },
        ] {
            let l = closed_loop_lipschitz(&robot, &s, law.lipschitz_bound().unwrap());
            let g = |z: [f64; 3]| {
                let x = s.to_physical(z);
                s.to_scaled(step(x, project_input(law.input(x), &robot), [0.0; 3], 1.0))
            };
            let mut rng = seeded_rng(4, 0);
            for _ in 0..20_000 {
                let z = s.to_scaled([
                    uniform(&mut rng, 0.0, 2.0),
                    uniform(&mut rng, 0.0, 2.0),
                    uniform(&mut rng, -4.0, 4.0),
                ]);
                let d = [
                    uniform(&mut rng, -1e-4, 1e-4),
                    uniform(&mut rng, -1e-4, 1e-4),
                    uniform(&mut rng, -1e-4, 1e-4),
                ];
                let (a, b) = (g(z), g([z[0] + d[0], z[1] + d[1], z[2] + d[2]]));
                let num =
                    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
                let den = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
                assert!(num / den <= l * (1.0 + 1e-9));
            }
        }
    }
}
