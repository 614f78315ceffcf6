//! Python bindings for [`crate::geometry`]: `Region`.

use pyo3::prelude::*;

use super::arrays::{floats, matrix, rows};
use super::errors::{GeometryError as PyGeometryError, ScenarioError as PyScenarioError};
use crate::geometry::{GeometryError, Region};

/// Maps a geometry error to its Python exception (unknown names are scenario lookups).
pub(crate) fn to_py(e: GeometryError) -> PyErr {
    match e {
        GeometryError::UnknownRegion { .. } => PyScenarioError::new_err(e.to_string()),
        _ => PyGeometryError::new_err(e.to_string()),
    }
}

impl From<GeometryError> for PyErr {
    fn from(e: GeometryError) -> Self {
        to_py(e)
    }
}

pub(crate) fn finite(what: &str, v: f64) -> PyResult<f64> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(super::errors::ShapeError::new_err(format!(
            "{what} must be finite, got {v}"
        )))
    }
}

/// A named region (rectangle or convex polygon).
#[pyclass(name = "Region", module = "skillweave._core")]
#[derive(Clone)]
pub struct PyRegion {
    pub(crate) inner: Region,
}

#[pymethods]
impl PyRegion {
    #[getter]
    fn name(&self) -> &str {
        self.inner.name()
    }

    #[getter]
    fn kind(&self) -> Option<&'static str> {
        self.inner.kind().map(|k| k.as_str())
    }

    /// (K, 2) counter-clockwise vertices.
    #[getter]
    fn vertices<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        let v = self.inner.polygon().vertices();
        matrix(py, v.iter().flatten().copied().collect(), 2)
    }

    #[getter]
    fn centroid(&self) -> (f64, f64) {
        let c = self.inner.centroid();
        (c[0], c[1])
    }

    /// Point in the region offset by `margin` (negative shrinks, positive inflates).
    #[pyo3(signature = (x, y, margin=0.0))]
    fn contains(&self, x: f64, y: f64, margin: f64) -> PyResult<bool> {
        Ok(self.inner.contains(
            [finite("x", x)?, finite("y", y)?],
            finite("margin", margin)?,
        ))
    }

    /// Negative inside, positive outside.
    fn signed_distance(&self, x: f64, y: f64) -> PyResult<f64> {
        Ok(self
            .inner
            .signed_distance([finite("x", x)?, finite("y", y)?]))
    }

    /// `(N, 2)` finite positions → `(N,)` signed distances (GIL released).
    fn signed_distances<'py>(
        &self,
        py: Python<'py>,
        positions: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, numpy::PyArray1<f64>>> {
        let p = rows::<2>(positions, "positions")?;
        let r = &self.inner;
        let d = py.detach(|| p.iter().map(|q| r.signed_distance(*q)).collect());
        Ok(floats(py, d))
    }

    fn __repr__(&self) -> String {
        format!(
            "Region(name={:?}, kind={}, vertices={:?})",
            self.inner.name(),
            self.inner
                .kind()
                .map_or("None".to_string(), |k| format!("{:?}", k.as_str())),
            self.inner.polygon().vertices()
        )
    }
}

/// Adds this module's classes and functions to the extension module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyRegion>()?;
    Ok(())
}
