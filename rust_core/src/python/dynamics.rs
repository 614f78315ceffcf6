//! Python bindings for [`crate::dynamics`]: `RobotParams`, `sinc`, `project_inputs`, `step`,
//! `Simulator`.

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use super::arrays::{from_rows, rows, rows_n};
use super::errors::{ShapeError, SkillweaveError};
use crate::dynamics::{self as core, DynamicsError};

/// Maps a dynamics error to its Python exception.
pub(crate) fn to_py(e: DynamicsError) -> PyErr {
    match e {
        DynamicsError::InvalidParam { .. } => SkillweaveError::new_err(e.to_string()),
        DynamicsError::LengthMismatch { .. } | DynamicsError::NonFinite { .. } => {
            ShapeError::new_err(e.to_string())
        }
    }
}

/// Unicycle parameters: input bounds, sampling time, noise bound V, robot radius.
#[pyclass(name = "RobotParams", module = "skillweave._core", from_py_object)]
#[derive(Clone)]
pub struct PyRobotParams {
    pub(crate) inner: core::RobotParams,
}

impl PyRobotParams {
    fn set(&mut self, f: impl FnOnce(&mut core::RobotParams)) -> PyResult<()> {
        let mut p = self.inner;
        f(&mut p);
        p.validate().map_err(to_py)?;
        self.inner = p;
        Ok(())
    }
}

#[pymethods]
impl PyRobotParams {
    #[new]
    #[pyo3(signature = (u1_max=0.22, u2_max=0.15, tau=1.0, noise_bound=0.002, radius=0.0))]
    fn new(u1_max: f64, u2_max: f64, tau: f64, noise_bound: f64, radius: f64) -> PyResult<Self> {
        let inner = core::RobotParams {
            u1_max,
            u2_max,
            tau,
            noise_bound,
            radius,
        };
        inner.validate().map_err(to_py)?;
        Ok(Self { inner })
    }

    #[getter]
    fn u1_max(&self) -> f64 {
        self.inner.u1_max
    }
    #[setter]
    fn set_u1_max(&mut self, v: f64) -> PyResult<()> {
        self.set(|p| p.u1_max = v)
    }
    #[getter]
    fn u2_max(&self) -> f64 {
        self.inner.u2_max
    }
    #[setter]
    fn set_u2_max(&mut self, v: f64) -> PyResult<()> {
        self.set(|p| p.u2_max = v)
    }
    #[getter]
    fn tau(&self) -> f64 {
        self.inner.tau
    }
    #[setter]
    fn set_tau(&mut self, v: f64) -> PyResult<()> {
        self.set(|p| p.tau = v)
    }
    #[getter]
    fn noise_bound(&self) -> f64 {
        self.inner.noise_bound
    }
    #[setter]
    fn set_noise_bound(&mut self, v: f64) -> PyResult<()> {
        self.set(|p| p.noise_bound = v)
    }
    #[getter]
    fn radius(&self) -> f64 {
        self.inner.radius
    }
    #[setter]
    fn set_radius(&mut self, v: f64) -> PyResult<()> {
        self.set(|p| p.radius = v)
    }

    fn __eq__(&self, other: &Self) -> bool {
        self.inner == other.inner
    }

    fn __repr__(&self) -> String {
        let p = &self.inner;
        format!(
            "RobotParams(u1_max={}, u2_max={}, tau={}, noise_bound={}, radius={})",
            p.u1_max, p.u2_max, p.tau, p.noise_bound, p.radius
        )
    }
}

/// `sin z / z`, stable near 0.
#[pyfunction]
fn sinc(z: f64) -> PyResult<f64> {
    if !z.is_finite() {
        return Err(PyValueError::new_err(format!("z must be finite, got {z}")));
    }
    Ok(core::sinc(z))
}

/// Proj_U: clips (N, 2) inputs to the bounds.
#[pyfunction]
fn project_inputs<'py>(
    py: Python<'py>,
    actions: &Bound<'py, PyAny>,
    params: &PyRobotParams,
) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
    let u = rows::<2>(actions, "actions")?;
    let p = params.inner;
    let out: Vec<[f64; 2]> = u.iter().map(|a| core::project_input(*a, &p)).collect();
    from_rows(py, &out)
}

/// One exact-discretised step of (N, 3) states with (N, 2) inputs (projected first) and optional
/// (N, 3) noise.
#[pyfunction]
#[pyo3(signature = (states, inputs, noise, params))]
fn step<'py>(
    py: Python<'py>,
    states: &Bound<'py, PyAny>,
    inputs: &Bound<'py, PyAny>,
    noise: Option<&Bound<'py, PyAny>>,
    params: &PyRobotParams,
) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
    let mut x = rows::<3>(states, "states")?;
    let u = rows_n::<2>(inputs, "inputs", x.len())?;
    let nu = noise
        .map(|n| rows_n::<3>(n, "noise", x.len()))
        .transpose()?;
    let p = params.inner;
    py.detach(|| core::step_batch(&mut x, &u, nu.as_deref(), &p))
        .map_err(to_py)?;
    from_rows(py, &x)
}

/// N robots with their own seeded noise streams.
#[pyclass(name = "Simulator", module = "skillweave._core")]
pub struct PySimulator {
    inner: core::Simulator,
}

#[pymethods]
impl PySimulator {
    #[new]
    #[pyo3(signature = (params, num_robots, seed=0))]
    fn new(params: &PyRobotParams, num_robots: usize, seed: u64) -> PyResult<Self> {
        Ok(Self {
            inner: core::Simulator::new(params.inner, num_robots, seed).map_err(to_py)?,
        })
    }

    #[getter]
    fn num_robots(&self) -> usize {
        self.inner.num_robots()
    }

    #[getter]
    fn states<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        from_rows(py, self.inner.states())
    }

    fn set_states(&mut self, states: &Bound<'_, PyAny>) -> PyResult<()> {
        let x = rows_n::<3>(states, "states", self.inner.num_robots())?;
        self.inner.set_states(&x).map_err(to_py)
    }

    fn reseed(&mut self, seed: u64) {
        self.inner.reseed(seed);
    }

    #[pyo3(signature = (inputs, noise=true))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        inputs: &Bound<'py, PyAny>,
        noise: bool,
    ) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        let u = rows_n::<2>(inputs, "inputs", self.inner.num_robots())?;
        let sim = &mut self.inner;
        py.detach(|| sim.step(&u, noise).map(|_| ()))
            .map_err(to_py)?;
        from_rows(py, self.inner.states())
    }
}

/// Adds this module's classes and functions to the extension module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyRobotParams>()?;
    m.add_class::<PySimulator>()?;
    m.add_function(wrap_pyfunction!(sinc, m)?)?;
    m.add_function(wrap_pyfunction!(project_inputs, m)?)?;
    m.add_function(wrap_pyfunction!(step, m)?)?;
    Ok(())
}
