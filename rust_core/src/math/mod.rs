//! Elementary functions the simulator, the observation and the engine share, so that they
//! compute the same bits: [`sincos`] (`sin` and `cos` together, one value or a slice of them on
//! the CPU's SIMD path, bit-identical on every path), and [`reference`], the slow
//! double-double evaluation its accuracy is measured against.

pub mod reference;
pub mod sincos;

pub use sincos::{sin_cos, sin_cos_slice, MAX_ARG};
