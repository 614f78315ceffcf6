//! The exact-discretised unicycle step and its Jacobians.
//!
//! For a constant input `(u1, u2)` held for the sampling time τ, the continuous unicycle
//! `ṗ = u1 (cos θ, sin θ)`, `θ̇ = u2` integrates in closed form to
//!
//! ```text
//! x1' = x1 + u1·τ·sinc(u2τ/2)·cos(θ + u2τ/2) + ν1
//! x2' = x2 + u1·τ·sinc(u2τ/2)·sin(θ + u2τ/2) + ν2
//! θ'  = θ  + τ·u2                             + ν3
//! ```
//!
//! (the chord of the arc of radius `u1/u2` swept by the angle `u2τ`). With the default τ = 1 this
//! is literally the paper's ground-robot equation (Sec. V-A), which writes the position increment
//! without the factor τ; for τ ≠ 1 we keep the factor so the discretisation stays exact.
//!
//! # Jacobian bounds (for Lipschitz bounds of the closed loop)
//!
//! Write `z = u2τ/2`, `s = sinc z`, `φ = θ + z`, `L = u1·τ·s`, `e(φ) = (cos φ, sin φ)` and
//! `e⊥(φ) = (−sin φ, cos φ)`.
//!
//! **State.** `∂x'/∂x = I + L·[e⊥(φ); 0]·e₃ᵀ`: the identity plus a rank-one term in the θ column.
//! In the orthonormal basis `(e⊥(φ), e₃)` of the plane it acts on, the matrix is `[[1, L], [0, 1]]`,
//! whose largest singular value is `(|L| + √(L² + 4))/2`; on the orthogonal complement it is the
//! identity. Since `|sinc| ≤ 1` and `|u1| ≤ u1_max`, `|L| ≤ u1_max·τ`, so
//! `‖∂x'/∂x‖₂ ≤ (c + √(c² + 4))/2` with `c = u1_max·τ`, attained at `u2 = 0, |u1| = u1_max`
//! ([`state_jacobian_norm_bound`]).
//!
//! **Input.** `∂p'/∂u1 = τ·s·e(φ)` (norm `≤ τ`), `∂θ'/∂u1 = 0`;
//! `∂p'/∂u2 = u1·τ·(τ/2)·(sinc'(z)·e(φ) + s·e⊥(φ))`, `∂θ'/∂u2 = τ`. Because
//! `(sinc z, sinc' z) = ∫₀¹ (cos zt, −t·sin zt) dt` has norm `≤ ∫₀¹ 1 dt = 1`,
//! `‖∂p'/∂u2‖ ≤ u1_max·τ²/2`. The Frobenius norm, an upper bound of the spectral norm, is therefore
//! at most `√(2τ² + (u1_max·τ²/2)²)` ([`input_jacobian_norm_bound`]). `Proj_U` is 1-Lipschitz, so
//! the same bound holds with respect to unprojected inputs.
//!
//! The noise enters additively: `∂x'/∂ν = I`.
//!
//! Every `sin`/`cos` here is [`crate::math::sin_cos`] (within 1 ulp; the same bits one at a
//! time and in [`step_projected_many`]'s SIMD slices), so the simulator, the envs and the
//! engine step the same bits.

use nalgebra::{Matrix3, Matrix3x2, Vector3};

use super::{project_input, Input, RobotParams, State};
use crate::math::{sin_cos, sin_cos_slice};

/// Below this `|z|`, [`sinc`] uses its Taylor polynomial instead of `sin z / z`.
const SINC_TAYLOR_BELOW: f64 = 0.1;

/// `sinc z = sin z / z`, with `sinc 0 = 1`. For `|z| < 0.1` (every physical input: `|u2·τ/2| ≤
/// 0.075` for the paper's robot) the Taylor polynomial `1 − z²/6 + z⁴/120 − z⁶/5040 + z⁸/362880`,
/// whose truncation error is below `z¹⁰/11! < 2.6e-18`, i.e. below half an ulp of 1: exact to
/// machine precision, stable at 0, and cheaper than a `sin` call in the simulator's hot loop.
#[inline]
pub fn sinc(z: f64) -> f64 {
    if z.abs() < SINC_TAYLOR_BELOW {
        sinc_taylor(z)
    } else {
        sin_cos(z).0 / z
    }
}

/// [`sinc`]'s Taylor polynomial (its value for `|z| <` [`SINC_TAYLOR_BELOW`]).
#[inline(always)]
fn sinc_taylor(z: f64) -> f64 {
    let z2 = z * z;
    1.0 + z2 * (-1.0 / 6.0 + z2 * (1.0 / 120.0 + z2 * (-1.0 / 5040.0 + z2 * (1.0 / 362_880.0))))
}

/// `d/dz sinc z = (z cos z − sin z)/z²`, with the Taylor polynomial `−z/3 + z³/30` near 0.
#[inline]
pub fn sinc_derivative(z: f64) -> f64 {
    if z.abs() < 1e-3 {
        -z / 3.0 + z * z * z / 30.0
    } else {
        let (s, c) = sin_cos(z);
        (z * c - s) / (z * z)
    }
}

/// One exact-discretised unicycle step with the input used as given (no projection) and additive
/// noise `noise = (ν1, ν2, ν3)`. Pure and allocation-free: the building block of every simulator
/// and of the reachability engine.
#[inline]
pub fn step(state: State, input: Input, noise: State, tau: f64) -> State {
    let (length, angle) = chord(state[2], input, tau);
    step_along(state, input, noise, tau, length, sin_cos(angle))
}

/// The chord of a step from heading `theta` with `input` (used as given): its length
/// `u1·τ·sinc(u2τ/2)` and its angle `θ + u2τ/2`.
#[inline]
pub fn chord(theta: f64, input: Input, tau: f64) -> (f64, f64) {
    let z = 0.5 * input[1] * tau;
    (input[0] * tau * sinc(z), theta + z)
}

/// [`step`] given the chord's length and `(sin, cos)` of its angle ([`chord`]).
#[inline]
pub fn step_along(
    state: State,
    input: Input,
    noise: State,
    tau: f64,
    length: f64,
    (s, c): (f64, f64),
) -> State {
    let [x1, x2, theta] = state;
    [
        x1 + length * c + noise[0],
        x2 + length * s + noise[1],
        theta + tau * input[1] + noise[2],
    ]
}

/// States per block of [`step_projected_many`] (the chords' angles go through the SIMD
/// `sin_cos` a block at a time, on the stack).
const BLOCK: usize = 64;

/// [`step_projected`] of every state with its input and noise, the chords' `sin`/`cos` computed a
/// block at a time on the SIMD path: the same bits as [`step_projected`] state by state.
/// `noise(block)` writes the noise of a block of consecutive states (blocks in order; e.g.
/// [`super::noise::NoiseSource::fill`]). Each block runs in passes (inputs and chords,
/// `sin`/`cos`, the noise, the new states), each the same operations per state as
/// [`step_projected`], so the compiler can vectorise the arithmetic; a block with a chord whose
/// `|u2·τ/2|` is not below [`SINC_TAYLOR_BELOW`] (none for inputs within the paper robot's
/// bounds) has its chords computed again by [`chord`].
pub fn step_projected_many(
    states: &mut [State],
    inputs: &[Input],
    mut noise: impl FnMut(&mut [State]),
    params: &RobotParams,
) {
    assert_eq!(states.len(), inputs.len(), "step_projected_many: lengths");
    let tau = params.tau;
    let mut length = [0.0; BLOCK];
    let mut angle = [0.0; BLOCK];
    let mut projected = [[0.0; 2]; BLOCK];
    let mut nu = [[0.0; 3]; BLOCK];
    let (mut sin, mut cos) = ([0.0; BLOCK], [0.0; BLOCK]);
    for (xs, us) in states.chunks_mut(BLOCK).zip(inputs.chunks(BLOCK)) {
        let n = xs.len();
        let mut far = false;
        for (i, (x, u)) in xs.iter().zip(us).enumerate() {
            let p = project_input(*u, params);
            let z = 0.5 * p[1] * tau;
            // `sinc` takes `sin z / z` here (NaN included).
            far |= z.abs() >= SINC_TAYLOR_BELOW || z.is_nan();
            projected[i] = p;
            (length[i], angle[i]) = (p[0] * tau * sinc_taylor(z), x[2] + z);
        }
        if far {
            for (i, x) in xs.iter().enumerate() {
                (length[i], angle[i]) = chord(x[2], projected[i], tau);
            }
        }
        sin_cos_slice(&angle[..n], &mut sin[..n], &mut cos[..n]);
        noise(&mut nu[..n]);
        for (i, x) in xs.iter_mut().enumerate() {
            *x = step_along(*x, projected[i], nu[i], tau, length[i], (sin[i], cos[i]));
        }
    }
}

/// [`step`] after projecting the input with `Proj_U` ([`project_input`]).
#[inline]
pub fn step_projected(state: State, input: Input, noise: State, params: &RobotParams) -> State {
    step(state, project_input(input, params), noise, params.tau)
}

/// [`step_projected`] on nalgebra vectors (state `Vector3`, input as `[u1, u2]`).
#[inline]
pub fn step_vec(
    state: &Vector3<f64>,
    input: Input,
    noise: &Vector3<f64>,
    params: &RobotParams,
) -> Vector3<f64> {
    Vector3::from(step_projected(
        [state.x, state.y, state.z],
        input,
        [noise.x, noise.y, noise.z],
        params,
    ))
}

/// `∂x'/∂x` at `(state, input)` (input used as given). See the module docs for its form.
pub fn state_jacobian(state: State, input: Input, tau: f64) -> Matrix3<f64> {
    let z = 0.5 * input[1] * tau;
    let length = input[0] * tau * sinc(z);
    let (s, c) = sin_cos(state[2] + z);
    Matrix3::new(1.0, 0.0, -length * s, 0.0, 1.0, length * c, 0.0, 0.0, 1.0)
}

/// `∂x'/∂u` at `(state, input)` (input used as given), a 3×2 matrix. See the module docs.
pub fn input_jacobian(state: State, input: Input, tau: f64) -> Matrix3x2<f64> {
    let [u1, u2] = input;
    let z = 0.5 * u2 * tau;
    let sz = sinc(z);
    let dsz = sinc_derivative(z);
    let (s, c) = sin_cos(state[2] + z);
    let k = u1 * tau * 0.5 * tau;
    Matrix3x2::new(
        tau * sz * c,
        k * (dsz * c - sz * s),
        tau * sz * s,
        k * (dsz * s + sz * c),
        0.0,
        tau,
    )
}

/// Upper bound of `‖∂x'/∂x‖₂` over all states and all inputs in `U`: `(c + √(c² + 4))/2` with
/// `c = u1_max·τ` (tight: attained at `u2 = 0`).
pub fn state_jacobian_norm_bound(params: &RobotParams) -> f64 {
    let c = params.u1_max * params.tau;
    0.5 * (c + (c * c + 4.0).sqrt())
}

/// Upper bound of `‖∂x'/∂u‖₂` over all states and all inputs in `U`:
/// `√(2τ² + (u1_max·τ²/2)²)` (a Frobenius-norm bound; see the module docs).
pub fn input_jacobian_norm_bound(params: &RobotParams) -> f64 {
    let t = params.tau;
    let k = 0.5 * params.u1_max * t * t;
    (2.0 * t * t + k * k).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::noise::{seeded_rng, uniform};

    /// The engine's block stepper gives the simulator's bits, state by state (SIMD `sin_cos`
    /// slices against the scalar one, blocks and a remainder, noise written a block at a time
    /// in order), with the paper robot's bounds (every chord on the Taylor branch of `sinc`) and
    /// with a turn rate bound large enough that some chords of a block are not.
    #[test]
    fn many_steps_equal_single_steps_bit_for_bit() {
        let wide = RobotParams {
            u2_max: 2.0,
            ..RobotParams::default()
        };
        for params in [RobotParams::default(), wide] {
            let mut rng = seeded_rng(21, 0);
            let n = 3 * BLOCK + 5;
            let mut draw = |lo: f64, hi: f64| uniform(&mut rng, lo, hi);
            let states: Vec<State> = (0..n)
                .map(|_| [draw(-1.0, 5.0), draw(-1.0, 5.0), draw(-100.0, 100.0)])
                .collect();
            let inputs: Vec<Input> = (0..n).map(|_| [draw(-0.5, 0.5), draw(-2.5, 2.5)]).collect();
            let noise: Vec<State> = (0..n)
                .map(|_| [draw(-0.01, 0.01), draw(-0.01, 0.01), draw(-0.01, 0.01)])
                .collect();
            let mut many = states.clone();
            let mut next = noise.iter();
            let fill = |block: &mut [State]| block.fill_with(|| *next.next().unwrap());
            step_projected_many(&mut many, &inputs, fill, &params);
            assert!(next.next().is_none(), "every noise vector used once");
            let far = inputs
                .iter()
                .filter(|u| (0.5 * project_input(**u, &params)[1] * params.tau).abs() >= 0.1)
                .count();
            assert_eq!(
                far > 0,
                params.u2_max > 0.2,
                "{far} chords off the Taylor branch"
            );
            for i in 0..n {
                let one = step_projected(states[i], inputs[i], noise[i], &params);
                assert_eq!(
                    many[i].map(f64::to_bits),
                    one.map(f64::to_bits),
                    "state {i}, u2_max {}",
                    params.u2_max
                );
            }
        }
    }

    const ZERO: State = [0.0; 3];

    #[test]
    fn sinc_is_accurate_across_the_taylor_switch() {
        assert_eq!(sinc(0.0), 1.0);
        for z in [
            1e-8, 5e-5, 1e-3, 0.05, 0.0999, -0.0999, 0.1, 0.1001, 0.5, 2.0, -3.0,
        ] {
            // Reference: the Taylor series to high order (converges for every z).
            let mut term = 1.0;
            let mut sum = 1.0;
            for k in 1..30 {
                term *= -z * z / ((2 * k) as f64 * (2 * k + 1) as f64);
                sum += term;
            }
            assert!((sinc(z) - sum).abs() < 1e-15, "sinc({z})");
        }
        assert!((sinc(std::f64::consts::PI)).abs() < 1e-15);
    }

    #[test]
    fn sinc_derivative_matches_finite_differences() {
        for z in [0.0, 1e-4, 2e-3, 0.3, -1.2, 2.5] {
            let h = 1e-6;
            let fd = (sinc(z + h) - sinc(z - h)) / (2.0 * h);
            assert!((sinc_derivative(z) - fd).abs() < 1e-8, "z={z}");
        }
    }

    #[test]
    fn straight_line_when_not_turning() {
        let x = step([1.0, 2.0, 0.7], [0.2, 0.0], ZERO, 1.0);
        assert!((x[0] - (1.0 + 0.2 * 0.7f64.cos())).abs() < 1e-15);
        assert!((x[1] - (2.0 + 0.2 * 0.7f64.sin())).abs() < 1e-15);
        assert_eq!(x[2], 0.7);
    }

    #[test]
    fn constant_input_stays_on_the_circle_for_any_tau() {
        for tau in [1.0, 0.1, 2.5] {
            let (u1, u2) = (0.2, 0.13);
            let r = u1 / u2;
            let mut x: State = [0.5, -1.0, 0.3];
            // Circle centre: left of the heading at distance r.
            let centre = [x[0] - r * x[2].sin(), x[1] + r * x[2].cos()];
            for k in 1..=200 {
                x = step(x, [u1, u2], ZERO, tau);
                let d = ((x[0] - centre[0]).powi(2) + (x[1] - centre[1]).powi(2)).sqrt();
                assert!(
                    (d - r).abs() < 1e-11,
                    "tau={tau} step {k}: radius {d} vs {r}"
                );
                assert!((x[2] - (0.3 + k as f64 * tau * u2)).abs() < 1e-11);
            }
        }
    }

    #[test]
    fn noise_is_additive_and_inputs_are_projected() {
        let p = RobotParams::default();
        let a = step_projected([0.0, 0.0, 1.0], [5.0, -5.0], [0.001, -0.002, 0.0005], &p);
        let b = step([0.0, 0.0, 1.0], [0.22, -0.15], ZERO, 1.0);
        assert!((a[0] - b[0] - 0.001).abs() < 1e-15);
        assert!((a[1] - b[1] + 0.002).abs() < 1e-15);
        assert!((a[2] - b[2] - 0.0005).abs() < 1e-15);
        let v = step_vec(
            &Vector3::new(0.0, 0.0, 1.0),
            [5.0, -5.0],
            &Vector3::zeros(),
            &p,
        );
        assert_eq!([v.x, v.y, v.z], b);
    }

    #[test]
    fn jacobians_match_central_differences() {
        let h = 1e-6;
        for (x, u, tau) in [
            ([0.3, -0.2, 4.25], [0.2, 0.1], 1.0),
            ([1.0, 1.0, -2.0], [-0.15, -0.14], 0.5),
            ([0.0, 0.0, 0.0], [0.22, 0.0], 1.0),
        ] {
            let js = state_jacobian(x, u, tau);
            let ju = input_jacobian(x, u, tau);
            for j in 0..3 {
                let mut xp = x;
                let mut xm = x;
                xp[j] += h;
                xm[j] -= h;
                let (fp, fm) = (step(xp, u, ZERO, tau), step(xm, u, ZERO, tau));
                for i in 0..3 {
                    assert!((js[(i, j)] - (fp[i] - fm[i]) / (2.0 * h)).abs() < 1e-8);
                }
            }
            for j in 0..2 {
                let mut up = u;
                let mut um = u;
                up[j] += h;
                um[j] -= h;
                let (fp, fm) = (step(x, up, ZERO, tau), step(x, um, ZERO, tau));
                for i in 0..3 {
                    assert!((ju[(i, j)] - (fp[i] - fm[i]) / (2.0 * h)).abs() < 1e-8);
                }
            }
        }
    }

    #[test]
    fn jacobian_norm_bounds_hold_and_the_state_bound_is_tight() {
        let p = RobotParams::default();
        let (bs, bu) = (state_jacobian_norm_bound(&p), input_jacobian_norm_bound(&p));
        let mut max_s: f64 = 0.0;
        for i in 0..=20 {
            for j in 0..=20 {
                for k in 0..8 {
                    let u = [
                        -p.u1_max + 2.0 * p.u1_max * i as f64 / 20.0,
                        -p.u2_max + 2.0 * p.u2_max * j as f64 / 20.0,
                    ];
                    let x = [0.0, 0.0, k as f64 * 0.9];
                    let ns = state_jacobian(x, u, p.tau)
                        .svd(false, false)
                        .singular_values[0];
                    let nu = input_jacobian(x, u, p.tau)
                        .svd(false, false)
                        .singular_values[0];
                    assert!(ns <= bs + 1e-12 && nu <= bu + 1e-12);
                    max_s = max_s.max(ns);
                }
            }
        }
        // u2 = 0 lies on the grid (j = 10) with |u1| = u1_max: the bound is attained.
        assert!((max_s - bs).abs() < 1e-12, "{max_s} vs {bs}");
    }
}
