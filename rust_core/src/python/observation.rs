//! Python bindings for [`crate::observation`]: `ObservationTransform`.

use std::collections::BTreeMap;

use pyo3::prelude::*;

use super::arrays::{matrix, rows};
use super::errors::{ScenarioError as PyScenarioError, ShapeError, SkillweaveError};
use super::scenario::PyScenario;
use crate::observation::{ObservationError, ObservationTransform};

/// Maps an observation error to its Python exception.
pub(crate) fn to_py(e: ObservationError) -> PyErr {
    match e {
        ObservationError::Scenario(_) => PyScenarioError::new_err(e.to_string()),
        ObservationError::BufferSize { .. } => ShapeError::new_err(e.to_string()),
        _ => SkillweaveError::new_err(e.to_string()),
    }
}

impl From<ObservationError> for PyErr {
    fn from(e: ObservationError) -> Self {
        to_py(e)
    }
}

/// The skill observation (id "goal_relative_v1").
#[pyclass(name = "ObservationTransform", module = "skillweave._core")]
#[derive(Clone)]
pub struct PyObservationTransform {
    pub(crate) inner: ObservationTransform,
}

#[pymethods]
impl PyObservationTransform {
    #[new]
    #[pyo3(signature = (scenario, goal, id="goal_relative_v1"))]
    fn new(scenario: &PyScenario, goal: &str, id: &str) -> PyResult<Self> {
        Ok(Self {
            inner: ObservationTransform::new(&scenario.inner, goal, id)?,
        })
    }

    #[getter]
    fn id(&self) -> &str {
        &self.inner.id
    }

    #[getter]
    fn dim(&self) -> usize {
        self.inner.dim()
    }

    #[getter]
    fn goal(&self) -> &str {
        &self.inner.goal
    }

    #[getter]
    fn params(&self) -> BTreeMap<String, f64> {
        self.inner.params()
    }

    /// (N, 3) states -> (N, dim) observations.
    fn __call__<'py>(
        &self,
        py: Python<'py>,
        states: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        let xs = rows::<3>(states, "states")?;
        let t = &self.inner;
        let out = py.detach(|| {
            let mut out = vec![0.0; xs.len() * t.dim()];
            t.apply_batch(&xs, &mut out).map(|_| out)
        })?;
        matrix(py, out, self.inner.dim())
    }

    fn __repr__(&self) -> String {
        format!(
            "ObservationTransform(id={:?}, goal={:?}, params={:?})",
            self.inner.id,
            self.inner.goal,
            self.inner.params()
        )
    }
}

/// Adds this module's classes and functions to the extension module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyObservationTransform>()?;
    Ok(())
}
