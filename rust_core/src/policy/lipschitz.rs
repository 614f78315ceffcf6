//! Sound Lipschitz upper bounds (Euclidean norms) of a skill: observation → action and
//! state → physical input. Derivation in `docs/lipschitz.md`; in short, for any two inputs every
//! component-wise monotone 1-Lipschitz map (ReLU, tanh, clip) acts as a diagonal matrix with entries
//! in `[0, 1]`, so the difference of outputs is
//! `S Λ_L W_L Λ_{L−1} ⋯ Λ_1 W_1 Λ_0 D (o − o')` with diagonal `D` (normalisation scales) and `S`
//! (action rescale times input scaling), which commute with the `Λ`s; hence
//! `L ≤ ‖S W_L‖ · ∏ ‖W_i‖ · ‖W_1 D‖` (both folds in one factor when there is a single layer).
//! Spectral norms are the largest singular value from an SVD, inflated by a relative safety
//! margin, and never above the cheap certain bound `sqrt(‖W‖₁ ‖W‖_∞)` (also inflated).

use nalgebra::DMatrix;

use super::mlp::Mlp;

/// Relative inflation of every computed norm, covering floating-point error of the SVD (whose
/// backward error is a small multiple of `n ε ‖W‖` for these sizes, far below this).
pub const NORM_MARGIN: f64 = 1e-9;

/// An upper bound on `‖W‖₂` (largest singular value) of a row-major `(rows, cols)` matrix.
pub fn spectral_norm_bound(weight: &[f64], rows: usize, cols: usize) -> f64 {
    let w = DMatrix::from_row_slice(rows, cols, weight);
    let svd = w.clone().svd(false, false).singular_values.max();
    let one = (0..cols)
        .map(|j| (0..rows).map(|i| w[(i, j)].abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let inf = (0..rows)
        .map(|i| (0..cols).map(|j| w[(i, j)].abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let holder = (one * inf).sqrt();
    svd.min(holder) * (1.0 + NORM_MARGIN)
}

/// The factors of a network bound.
#[derive(Clone, Debug, PartialEq)]
pub struct NetworkBound {
    /// Per-layer spectral-norm bounds, input first; the first includes the input scales, the last
    /// the output scales.
    pub layer_norms: Vec<f64>,
    /// Their product: the Lipschitz bound of the whole map.
    pub product: f64,
}

/// Bound of `o ↦ diag(out_scales) σ(W_L ⋯ σ(W_1 diag(in_scales) o))` where every nonlinearity
/// (including any clip after the input scaling or before the output scaling) is component-wise
/// monotone and 1-Lipschitz.
pub fn network_bound(mlp: &Mlp, in_scales: &[f64], out_scales: &[f64]) -> NetworkBound {
    let n = mlp.layers().len();
    let layer_norms: Vec<f64> = mlp
        .layers()
        .iter()
        .enumerate()
        .map(|(k, l)| {
            let (rows, cols) = (l.out_dim(), l.in_dim());
            let mut w = l.weight().to_vec();
            if k == 0 {
                for i in 0..rows {
                    for j in 0..cols {
                        w[i * cols + j] *= in_scales[j];
                    }
                }
            }
            if k + 1 == n {
                for i in 0..rows {
                    for j in 0..cols {
                        w[i * cols + j] *= out_scales[i];
                    }
                }
            }
            spectral_norm_bound(&w, rows, cols)
        })
        .collect();
    let product = layer_norms.iter().product();
    NetworkBound {
        layer_norms,
        product,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn power_iteration(w: &DMatrix<f64>) -> f64 {
        let mut v = nalgebra::DVector::from_element(w.ncols(), 1.0);
        for _ in 0..2000 {
            let u = w.transpose() * (w * &v);
            v = &u / u.norm();
        }
        (w * &v).norm()
    }

    #[test]
    fn matches_closed_forms_and_power_iteration() {
        // Diagonal: the largest |entry|.
        let d = [3.0, 0.0, 0.0, 0.0, -5.0, 0.0];
        let b = spectral_norm_bound(&d, 2, 3);
        assert!((5.0..=5.0 * (1.0 + 2.0 * NORM_MARGIN)).contains(&b), "{b}");
        // Rank one u vᵀ: |u| |v|.
        let (u, v) = ([1.0, 2.0, 2.0], [3.0, 4.0]);
        let w: Vec<f64> = u
            .iter()
            .flat_map(|a| v.iter().map(move |b| a * b))
            .collect();
        let b = spectral_norm_bound(&w, 3, 2);
        assert!((b - 15.0).abs() < 1e-7, "{b}");
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for _ in 0..5 {
            let w: Vec<f64> = (0..40 * 40).map(|_| rng.random_range(-1.0..1.0)).collect();
            let m = DMatrix::from_row_slice(40, 40, &w);
            let p = power_iteration(&m);
            let b = spectral_norm_bound(&w, 40, 40);
            assert!(b >= p && b <= p * (1.0 + 1e-6), "{b} vs {p}");
        }
    }
}
