//! Observation normalisation exactly as stable-baselines3's `VecNormalize.normalize_obs`:
//! `clip((obs − mean) / sqrt(var + ε), −clip, clip)`, component-wise, in `f64`.

use super::format::NormalizeSpec;

/// A ready-to-apply normaliser (the square roots precomputed).
#[derive(Clone, Debug, PartialEq)]
pub struct Normalizer {
    mean: Vec<f64>,
    std: Vec<f64>,
    clip: f64,
}

impl Normalizer {
    /// From validated metadata (`var ≥ 0`, `ε > 0`, `clip > 0`).
    pub fn new(spec: &NormalizeSpec) -> Self {
        Normalizer {
            mean: spec.mean.clone(),
            std: spec.var.iter().map(|v| (v + spec.epsilon).sqrt()).collect(),
            clip: spec.clip,
        }
    }

    /// Observation size.
    pub fn dim(&self) -> usize {
        self.mean.len()
    }

    /// Normalises one observation in place (`row.len() == dim`).
    pub fn apply(&self, row: &mut [f64]) {
        for ((x, m), s) in row.iter_mut().zip(&self.mean).zip(&self.std) {
            *x = ((*x - m) / s).clamp(-self.clip, self.clip);
        }
    }

    /// Normalises feature-major columns in place: feature `k` of row `r` at `cols[k * stride + r]`,
    /// rows `0..rows` (the same values as [`Normalizer::apply`] row by row).
    pub fn apply_columns(&self, cols: &mut [f64], stride: usize, rows: usize) {
        for ((col, m), s) in cols.chunks_exact_mut(stride).zip(&self.mean).zip(&self.std) {
            for x in &mut col[..rows] {
                *x = ((*x - m) / s).clamp(-self.clip, self.clip);
            }
        }
    }

    /// The Lipschitz constant of each component map: `1 / sqrt(var_i + ε)` (the clip is
    /// 1-Lipschitz and does not increase it).
    pub fn scales(&self) -> Vec<f64> {
        self.std.iter().map(|s| 1.0 / s).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_the_vecnormalize_formula() {
        let n = Normalizer::new(&NormalizeSpec {
            mean: vec![1.0, -2.0, 0.0],
            var: vec![4.0, 0.25, 0.0],
            clip: 3.0,
            epsilon: 1e-8,
        });
        let mut row = [5.0, -2.5, 1.0];
        n.apply(&mut row);
        assert!((row[0] - 4.0 / (4.0f64 + 1e-8).sqrt()).abs() < 1e-15);
        assert!((row[1] - (-0.5 / (0.25f64 + 1e-8).sqrt())).abs() < 1e-15);
        assert_eq!(row[2], 3.0, "zero variance: huge value clipped");
        let s = n.scales();
        assert!((s[2] - 1e4).abs() < 1e-6);
    }
}
