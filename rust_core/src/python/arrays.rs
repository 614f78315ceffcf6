//! Shared numpy conversions for the binding files: any array-like in (a C-contiguous float64
//! ndarray is read in place; anything else is converted by numpy once), shape and finiteness
//! checked with a [`ShapeError`] naming the argument and the shape received; float64 / bool
//! arrays out.

use numpy::ndarray::{Array1, Array2};
use numpy::{
    IntoPyArray, PyArray1, PyArray2, PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn,
    PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::errors::ShapeError;

fn shape_text(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(|s| s.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// `obj` as a read-only C-contiguous float64 array: `obj` itself when it already is one (no
/// copy, no call into numpy), else `numpy.asarray(obj, dtype=float64)` made C-contiguous (the
/// number of dimensions kept: a scalar stays 0-d).
fn float_array<'py>(obj: &Bound<'py, PyAny>, name: &str) -> PyResult<PyReadonlyArrayDyn<'py, f64>> {
    if let Ok(arr) = obj.cast::<PyArrayDyn<f64>>() {
        if arr.is_c_contiguous() {
            if let Ok(ro) = arr.try_readonly() {
                return Ok(ro);
            }
        }
    }
    let py = obj.py();
    let np = py.import("numpy")?;
    let kwargs = PyDict::new(py);
    kwargs.set_item("dtype", "float64")?;
    kwargs.set_item("order", "C")?;
    let arr = np
        .getattr("asarray")?
        .call((obj,), Some(&kwargs))
        .map_err(|e| ShapeError::new_err(format!("{name} must be a float array: {e}")))?;
    let arr = arr
        .cast_into::<PyArrayDyn<f64>>()
        .map_err(|_| ShapeError::new_err(format!("{name} must be a float64 array")))?;
    arr.try_readonly()
        .map_err(|e| ShapeError::new_err(format!("{name}: {e}")))
}

/// The shape and the contiguous data of a float array (see [`float_array`]).
fn with_floats<R>(
    obj: &Bound<'_, PyAny>,
    name: &str,
    f: impl FnOnce(&[usize], &[f64]) -> PyResult<R>,
) -> PyResult<R> {
    let ro = float_array(obj, name)?;
    let data = ro
        .as_slice()
        .map_err(|e| ShapeError::new_err(format!("{name}: {e}")))?;
    f(ro.shape(), data)
}

fn check_finite(name: &str, data: &[f64], width: usize) -> PyResult<()> {
    if let Some(i) = data.iter().position(|v| !v.is_finite()) {
        let row = i / width.max(1);
        let start = row * width;
        let end = (start + width).min(data.len());
        return Err(ShapeError::new_err(format!(
            "{name} must be finite, got {:?} in row {row}",
            &data[start..end]
        )));
    }
    Ok(())
}

/// Checks an `(N, K)` array of finite values (`N == n` when `n` is given) and appends its rows
/// to `out`, read in place where it is a C-contiguous float64 array.
fn extend_rows<const K: usize>(
    obj: &Bound<'_, PyAny>,
    name: &str,
    n: Option<usize>,
    out: &mut Vec<[f64; K]>,
) -> PyResult<()> {
    with_floats(obj, name, |shape, data| {
        if shape.len() != 2 || shape[1] != K {
            return Err(ShapeError::new_err(format!(
                "{name} must have shape (N, {K}), got {}",
                shape_text(shape)
            )));
        }
        if let Some(n) = n.filter(|&n| n != shape[0]) {
            return Err(ShapeError::new_err(format!(
                "{name} must have shape ({n}, {K}), got ({}, {K})",
                shape[0]
            )));
        }
        check_finite(name, data, K)?;
        out.reserve(shape[0]);
        out.extend(data.chunks_exact(K).map(|c| {
            let mut r = [0.0; K];
            r.copy_from_slice(c);
            r
        }));
        Ok(())
    })
}

/// Reads an `(N, K)` array of finite values as rows.
pub fn rows<const K: usize>(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<[f64; K]>> {
    let mut out = Vec::new();
    extend_rows(obj, name, None, &mut out)?;
    Ok(out)
}

/// Reads an `(N, K)` array with exactly `n` rows.
pub fn rows_n<const K: usize>(
    obj: &Bound<'_, PyAny>,
    name: &str,
    n: usize,
) -> PyResult<Vec<[f64; K]>> {
    let mut out = Vec::new();
    extend_rows(obj, name, Some(n), &mut out)?;
    Ok(out)
}

/// Reads an `(N, K)` array with exactly `n` rows into `out` (its capacity reused: no allocation
/// once it has held `n` rows).
pub fn rows_into<const K: usize>(
    obj: &Bound<'_, PyAny>,
    name: &str,
    n: usize,
    out: &mut Vec<[f64; K]>,
) -> PyResult<()> {
    out.clear();
    extend_rows(obj, name, Some(n), out)
}

/// Reads a `(N,)` array of finite values.
pub fn flat(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<f64>> {
    with_floats(obj, name, |shape, data| {
        if shape.len() != 1 {
            return Err(ShapeError::new_err(format!(
                "{name} must have shape (N,), got {}",
                shape_text(shape)
            )));
        }
        check_finite(name, data, 1)?;
        Ok(data.to_vec())
    })
}

/// Reads a `(K,)` array of finite values.
pub fn vector<const K: usize>(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<[f64; K]> {
    with_floats(obj, name, |shape, data| {
        if shape != [K] {
            return Err(ShapeError::new_err(format!(
                "{name} must have shape ({K},), got {}",
                shape_text(shape)
            )));
        }
        check_finite(name, data, K)?;
        let mut r = [0.0; K];
        r.copy_from_slice(data);
        Ok(r)
    })
}

/// A `(len / k, k)` float64 array from row-major data.
pub fn matrix<'py>(
    py: Python<'py>,
    data: Vec<f64>,
    k: usize,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let n = data.len() / k.max(1);
    let a = Array2::from_shape_vec((n, k), data)
        .map_err(|e| ShapeError::new_err(format!("internal shape error: {e}")))?;
    Ok(a.into_pyarray(py))
}

/// A `(N, K)` float64 array from rows.
pub fn from_rows<'py, const K: usize>(
    py: Python<'py>,
    rows: &[[f64; K]],
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    matrix(py, rows.iter().flatten().copied().collect(), K)
}

/// A `(K,)` float64 array.
pub fn from_vector<'py, const K: usize>(py: Python<'py>, v: [f64; K]) -> Bound<'py, PyArray1<f64>> {
    Array1::from_vec(v.to_vec()).into_pyarray(py)
}

/// A 1-D float64 array.
pub fn floats<'py>(py: Python<'py>, v: Vec<f64>) -> Bound<'py, PyArray1<f64>> {
    Array1::from_vec(v).into_pyarray(py)
}

/// A 1-D bool array.
pub fn bools<'py>(py: Python<'py>, v: Vec<bool>) -> Bound<'py, PyArray1<bool>> {
    Array1::from_vec(v).into_pyarray(py)
}

/// An `(n, k)` bool array from row-major data.
pub fn bool_matrix<'py>(
    py: Python<'py>,
    data: Vec<bool>,
    n: usize,
    k: usize,
) -> PyResult<Bound<'py, PyArray2<bool>>> {
    let a = Array2::from_shape_vec((n, k), data)
        .map_err(|e| ShapeError::new_err(format!("internal shape error: {e}")))?;
    Ok(a.into_pyarray(py))
}
