//! The feed-forward network and its batched forward pass.
//!
//! Precision: weights are stored as `F32` in the file and widened exactly to `f64` on load; a
//! layer keeps them in both types (the `f32` copy is the file's values exactly; for weights that
//! did not come from a file it is their rounding to nearest). [`Mlp::forward`] computes in `f64`,
//! [`Mlp::forward_f32`] in `f32` (as torch runs the network). A batch of `M` inputs (row-major `(M, in)`) is cut into blocks of
//! [`BLOCK_ROWS`] rows; each block goes through the layers with the SIMD kernel of
//! `tile.rs` (`Y = X Wᵀ + 1 bᵀ` per layer, the activation after every layer but the last).
//! Blocks run in parallel on the rayon pool when there is more than one. A row's result depends
//! only on the row, never on the SIMD path, the batch or the
//! thread count, so results are bit-identical between runs.

use rayon::prelude::*;

use super::error::PolicyError;
use super::format::{Activation, SkillMetadata};
use super::simd::{active_kernel, Kernel, SimdPath};
use super::tile::{Element, TileIo};

/// Rows per block of the batched forward pass (the unit of parallel work).
pub const BLOCK_ROWS: usize = 1024;

/// One affine layer `y = W x + b`.
#[derive(Clone, Debug, PartialEq)]
pub struct Layer {
    weight: Vec<f64>,
    bias: Vec<f64>,
    weight_f32: Vec<f32>,
    bias_f32: Vec<f32>,
    /// Whether every entry of `weight_f32` is finite (`weight` always is; its `f32` copy
    /// overflows to infinity where `|w| > f32::MAX`).
    weight_f32_finite: bool,
    rows: usize,
    cols: usize,
}

impl Layer {
    /// From a row-major `(out, in)` weight and an `out`-vector bias; checks the sizes and that
    /// every value is finite (naming `layers.{index}.weight` / `.bias` and the entry otherwise).
    pub fn new(
        index: usize,
        weight: Vec<f64>,
        shape: [usize; 2],
        bias: Vec<f64>,
    ) -> Result<Self, PolicyError> {
        let [rows, cols] = shape;
        let wname = SkillMetadata::weight_name(index);
        let bname = SkillMetadata::bias_name(index);
        if rows == 0 || cols == 0 || weight.len() != rows * cols {
            return Err(PolicyError::TensorShape {
                tensor: wname,
                expected: vec![rows, cols],
                found: vec![weight.len()],
                reason: "values must fill the declared non-empty shape".into(),
            });
        }
        if bias.len() != rows {
            return Err(PolicyError::TensorShape {
                tensor: bname,
                expected: vec![rows],
                found: vec![bias.len()],
                reason: format!("one bias per row of `{wname}`"),
            });
        }
        if let Some(i) = weight.iter().position(|v| !v.is_finite()) {
            return Err(PolicyError::NonFinite {
                tensor: wname,
                index: vec![i / cols, i % cols],
                value: weight[i],
            });
        }
        if let Some(i) = bias.iter().position(|v| !v.is_finite()) {
            return Err(PolicyError::NonFinite {
                tensor: bname,
                index: vec![i],
                value: bias[i],
            });
        }
        let weight_f32: Vec<f32> = weight.iter().map(|&v| v as f32).collect();
        Ok(Layer {
            weight_f32_finite: weight_f32.iter().all(|v| v.is_finite()),
            weight_f32,
            bias_f32: bias.iter().map(|&v| v as f32).collect(),
            weight,
            bias,
            rows,
            cols,
        })
    }

    /// Output size.
    pub fn out_dim(&self) -> usize {
        self.rows
    }

    /// Input size.
    pub fn in_dim(&self) -> usize {
        self.cols
    }

    /// The weight, row-major `(out, in)`.
    pub fn weight(&self) -> &[f64] {
        &self.weight
    }

    /// The bias.
    pub fn bias(&self) -> &[f64] {
        &self.bias
    }

    /// The weight rounded to `f32` (exactly the file's values for a loaded skill), row-major
    /// `(out, in)`.
    pub fn weight_f32(&self) -> &[f32] {
        &self.weight_f32
    }

    /// The bias rounded to `f32`.
    pub fn bias_f32(&self) -> &[f32] {
        &self.bias_f32
    }

    /// Whether every entry of [`Layer::weight_f32`] is finite (those of [`Layer::weight`] are).
    pub fn weight_f32_finite(&self) -> bool {
        self.weight_f32_finite
    }
}

/// A multilayer perceptron: affine layers with one activation after each but the last.
#[derive(Clone, Debug, PartialEq)]
pub struct Mlp {
    layers: Vec<Layer>,
    activation: Activation,
}

impl Mlp {
    /// Chains the layers, checking that each layer's output size is the next one's input size
    /// (naming both weight tensors otherwise).
    pub fn new(layers: Vec<Layer>, activation: Activation) -> Result<Self, PolicyError> {
        if layers.is_empty() {
            return Err(PolicyError::MissingTensor {
                tensor: SkillMetadata::weight_name(0),
                layers: 0,
            });
        }
        for (i, pair) in layers.windows(2).enumerate() {
            if pair[0].rows != pair[1].cols {
                return Err(PolicyError::LayerMismatch {
                    previous: SkillMetadata::weight_name(i),
                    previous_shape: vec![pair[0].rows, pair[0].cols],
                    next: SkillMetadata::weight_name(i + 1),
                    next_shape: vec![pair[1].rows, pair[1].cols],
                });
            }
        }
        Ok(Mlp { layers, activation })
    }

    /// The layers, input first.
    pub fn layers(&self) -> &[Layer] {
        &self.layers
    }

    /// The hidden activation.
    pub fn activation(&self) -> Activation {
        self.activation
    }

    /// Input size.
    pub fn input_dim(&self) -> usize {
        self.layers[0].cols
    }

    /// Output size.
    pub fn output_dim(&self) -> usize {
        self.layers[self.layers.len() - 1].rows
    }

    /// `[input, hidden..., output]`.
    pub fn layer_sizes(&self) -> Vec<usize> {
        let mut s = vec![self.input_dim()];
        s.extend(self.layers.iter().map(|l| l.rows));
        s
    }

    /// Forward pass of a batch in `f64`: `inputs` row-major `(M, input_dim)` → row-major
    /// `(M, output_dim)`, on the configured SIMD path ([`SimdPath::active`], whose error this
    /// returns where `SKILLWEAVE_SIMD` is bad).
    pub fn forward(&self, inputs: &[f64]) -> Result<Vec<f64>, PolicyError> {
        self.forward_checked(active_kernel()?, inputs)
    }

    /// Forward pass of a batch in `f32` (the `f32` weights, `f32` arithmetic with fused
    /// multiply–adds; bit-identical on every CPU, see `tile.rs`): `inputs` row-major
    /// `(M, input_dim)` → row-major `(M, output_dim)`.
    pub fn forward_f32(&self, inputs: &[f32]) -> Result<Vec<f32>, PolicyError> {
        self.forward_checked(active_kernel()?, inputs)
    }

    /// As [`Mlp::forward`] on the SIMD path `path` ([`PolicyError::UnsupportedSimd`] where the
    /// CPU lacks it): every path gives the same bits.
    pub fn forward_on(&self, path: SimdPath, inputs: &[f64]) -> Result<Vec<f64>, PolicyError> {
        self.forward_checked(path.supported_kernel()?, inputs)
    }

    /// As [`Mlp::forward_f32`] on the SIMD path `path`.
    pub fn forward_f32_on(&self, path: SimdPath, inputs: &[f32]) -> Result<Vec<f32>, PolicyError> {
        self.forward_checked(path.supported_kernel()?, inputs)
    }

    fn forward_checked<E: Element>(
        &self,
        kernel: Kernel,
        inputs: &[E],
    ) -> Result<Vec<E>, PolicyError> {
        let d = self.input_dim();
        if !inputs.len().is_multiple_of(d) {
            return Err(PolicyError::InputShape {
                argument: "inputs".into(),
                expected: format!("(M, {d}) row-major"),
                found: vec![inputs.len()],
            });
        }
        let m = inputs.len() / d;
        let mut out = vec![E::ZERO; m * self.output_dim()];
        self.forward_into(kernel, inputs, &mut out);
        Ok(out)
    }

    /// Forward pass into a preallocated output, in the element type `E`, on `kernel`'s path;
    /// `inputs.len() / input_dim` rows (the lengths must agree: `out.len() == rows * output_dim`).
    pub(crate) fn forward_into<E: Element>(&self, kernel: Kernel, inputs: &[E], out: &mut [E]) {
        let (d, o) = (self.input_dim(), self.output_dim());
        let m = inputs.len() / d;
        assert_eq!(out.len(), m * o, "forward_into: output length");
        if m <= BLOCK_ROWS {
            self.forward_block(kernel, inputs, out, m);
        } else {
            inputs
                .par_chunks(BLOCK_ROWS * d)
                .zip(out.par_chunks_mut(BLOCK_ROWS * o))
                .for_each(|(x, y)| self.forward_block(kernel, x, y, x.len() / d));
        }
    }

    /// The network for `n` rows that `io` fills and takes tile by tile, on the calling thread
    /// (for callers that build the inputs in place, see [`TileIo`]).
    pub(crate) fn forward_tiles<E: Element, I: TileIo<E>>(
        &self,
        kernel: Kernel,
        n: usize,
        io: &mut I,
    ) {
        super::tile::forward_io(kernel, &self.layers, self.activation, n, io);
    }

    fn forward_block<E: Element>(&self, kernel: Kernel, x: &[E], y: &mut [E], rows: usize) {
        super::tile::forward(kernel, &self.layers, self.activation, x, y, rows);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    pub(crate) fn random_mlp(sizes: &[usize], act: Activation, seed: u64) -> Mlp {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let layers = sizes
            .windows(2)
            .enumerate()
            .map(|(i, w)| {
                let (inp, out) = (w[0], w[1]);
                let weight = (0..inp * out)
                    .map(|_| rng.random_range(-1.0..1.0))
                    .collect();
                let bias = (0..out).map(|_| rng.random_range(-0.5..0.5)).collect();
                Layer::new(i, weight, [out, inp], bias).unwrap()
            })
            .collect();
        Mlp::new(layers, act).unwrap()
    }

    /// Textbook per-sample evaluation, the oracle for the batched path.
    fn naive(mlp: &Mlp, x: &[f64]) -> Vec<f64> {
        let mut h = x.to_vec();
        for (li, l) in mlp.layers.iter().enumerate() {
            let mut next: Vec<f64> = (0..l.rows)
                .map(|i| {
                    l.bias[i]
                        + (0..l.cols)
                            .map(|j| l.weight[i * l.cols + j] * h[j])
                            .sum::<f64>()
                })
                .collect();
            if li + 1 < mlp.layers.len() {
                match mlp.activation {
                    Activation::Relu => next.iter_mut().for_each(|x| *x = x.max(0.0)),
                    Activation::Tanh => next.iter_mut().for_each(|x| *x = x.tanh()),
                }
            }
            h = next;
        }
        h
    }

    #[test]
    fn batched_matches_naive_for_every_block_boundary() {
        for (sizes, act) in [
            (&[6, 40, 40, 2][..], Activation::Relu),
            (&[6, 7, 3, 5, 2][..], Activation::Tanh),
            (&[3, 2][..], Activation::Relu),
        ] {
            let mlp = random_mlp(sizes, act, 1);
            let d = sizes[0];
            let mut rng = ChaCha8Rng::seed_from_u64(2);
            for m in [0, 1, 5, BLOCK_ROWS, BLOCK_ROWS + 1, 3 * BLOCK_ROWS + 17] {
                let x: Vec<f64> = (0..m * d).map(|_| rng.random_range(-3.0..3.0)).collect();
                let y = mlp.forward(&x).unwrap();
                assert_eq!(y.len(), m * mlp.output_dim());
                for r in 0..m {
                    let want = naive(&mlp, &x[r * d..(r + 1) * d]);
                    for (a, b) in y[r * mlp.output_dim()..(r + 1) * mlp.output_dim()]
                        .iter()
                        .zip(&want)
                    {
                        assert!(
                            (a - b).abs() <= 1e-12 * (1.0 + b.abs()),
                            "m={m} r={r}: {a} vs {b}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn results_do_not_depend_on_batch_position() {
        let mlp = random_mlp(&[6, 40, 40, 2], Activation::Relu, 4);
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let x: Vec<f64> = (0..(2 * BLOCK_ROWS + 3) * 6)
            .map(|_| rng.random_range(-3.0..3.0))
            .collect();
        let all = mlp.forward(&x).unwrap();
        let tail = mlp.forward(&x[(2 * BLOCK_ROWS) * 6..]).unwrap();
        assert_eq!(&all[(2 * BLOCK_ROWS) * 2..], &tail[..]);
        assert_eq!(mlp.forward(&x).unwrap(), all, "reproducible across runs");
    }

    #[test]
    fn chaining_and_values_are_validated() {
        let l0 = Layer::new(0, vec![0.0; 12], [4, 3], vec![0.0; 4]).unwrap();
        let l1 = Layer::new(1, vec![0.0; 10], [2, 5], vec![0.0; 2]).unwrap();
        match Mlp::new(vec![l0, l1], Activation::Relu) {
            Err(PolicyError::LayerMismatch {
                previous,
                next,
                previous_shape,
                next_shape,
            }) => {
                assert_eq!(
                    (previous.as_str(), next.as_str()),
                    ("layers.0.weight", "layers.1.weight")
                );
                assert_eq!((previous_shape, next_shape), (vec![4, 3], vec![2, 5]));
            }
            other => panic!("{other:?}"),
        }
        let mut w = vec![0.0; 6];
        w[4] = f64::NAN;
        match Layer::new(2, w, [2, 3], vec![0.0; 2]) {
            Err(PolicyError::NonFinite { tensor, index, .. }) => {
                assert_eq!((tensor.as_str(), index), ("layers.2.weight", vec![1, 1]))
            }
            other => panic!("{other:?}"),
        }
        match Layer::new(0, vec![0.0; 6], [2, 3], vec![0.0, f64::INFINITY]) {
            Err(PolicyError::NonFinite {
                tensor,
                index,
                value,
            }) => {
                assert_eq!(
                    (tensor.as_str(), index, value),
                    ("layers.0.bias", vec![1], f64::INFINITY)
                )
            }
            other => panic!("{other:?}"),
        }
        assert!(matches!(
            Layer::new(0, vec![0.0; 6], [2, 3], vec![0.0; 3]),
            Err(PolicyError::TensorShape { .. })
        ));
        let mlp = random_mlp(&[3, 2], Activation::Relu, 0);
        assert!(matches!(
            mlp.forward(&[1.0; 4]),
            Err(PolicyError::InputShape { .. })
        ));
    }
}
