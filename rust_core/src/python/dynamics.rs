//! Python bindings for [`crate::dynamics`]: `RobotParams`, `sinc`, `project_inputs`, `step`,
//! `Simulator`, and the batch-step conversions that `SlipSimulator` shares ([`step_args`],
//! [`batch_states`], [`batch_set_states`], [`batch_step`]).

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use super::arrays::{from_rows, rows, rows_n};
use super::errors::{ShapeError, SkillweaveError};
use crate::dynamics::{self as core, DynamicsError, Input, RobotBatch, State};

/// Maps a dynamics error to its Python exception.
pub(crate) fn to_py(e: DynamicsError) -> PyErr {
    match e {
        DynamicsError::InvalidParam { .. } => SkillweaveError::new_err(e.to_string()),
        DynamicsError::LengthMismatch { .. } | DynamicsError::NonFinite { .. } => {
            ShapeError::new_err(e.to_string())
        }
    }
}

impl From<DynamicsError> for PyErr {
    fn from(e: DynamicsError) -> Self {
        to_py(e)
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
        p.validate()?;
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
        inner.validate()?;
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

    /// Pickling: rebuilt from its five parameters.
    #[allow(clippy::type_complexity)]
    fn __reduce__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, (f64, f64, f64, f64, f64))> {
        let p = &self.inner;
        Ok((
            py.get_type::<PyRobotParams>().into_any(),
            (p.u1_max, p.u2_max, p.tau, p.noise_bound, p.radius),
        ))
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

/// The arguments of a batch step: (N, 3) states, (N, 2) inputs and optional (N, 3) noise, all
/// with the states' N.
pub(crate) type StepArgs = (Vec<State>, Vec<Input>, Option<Vec<State>>);

/// Reads the arguments of a batch step (see [`StepArgs`]).
pub(crate) fn step_args(
    states: &Bound<'_, PyAny>,
    inputs: &Bound<'_, PyAny>,
    noise: Option<&Bound<'_, PyAny>>,
) -> PyResult<StepArgs> {
    let x = rows::<3>(states, "states")?;
    let u = rows_n::<2>(inputs, "inputs", x.len())?;
    let nu = noise
        .map(|n| rows_n::<3>(n, "noise", x.len()))
        .transpose()?;
    Ok((x, u, nu))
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
    let (mut x, u, nu) = step_args(states, inputs, noise)?;
    let p = params.inner;
    py.detach(|| core::step_batch(&mut x, &u, nu.as_deref(), &p))?;
    from_rows(py, &x)
}

/// The `states` getter of a batch simulator: (N, 3).
pub(crate) fn batch_states<'py>(
    py: Python<'py>,
    sim: &impl RobotBatch,
) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
    from_rows(py, sim.states())
}

/// `set_states` of a batch simulator: (N, 3) finite states, N its number of robots.
pub(crate) fn batch_set_states(
    sim: &mut impl RobotBatch,
    states: &Bound<'_, PyAny>,
) -> PyResult<()> {
    let x = rows_n::<3>(states, "states", sim.num_robots())?;
    sim.set_states(&x).map_err(to_py)
}

/// `step` of a batch simulator: (N, 2) inputs, stepped with the GIL released; the new states.
pub(crate) fn batch_step<'py>(
    py: Python<'py>,
    sim: &mut (impl RobotBatch + Send),
    inputs: &Bound<'py, PyAny>,
    noise: bool,
) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
    let u = rows_n::<2>(inputs, "inputs", sim.num_robots())?;
    py.detach(|| sim.step(&u, noise).map(|_| ()))?;
    batch_states(py, sim)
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
            inner: core::Simulator::new(params.inner, num_robots, seed)?,
        })
    }

    #[getter]
    fn num_robots(&self) -> usize {
        self.inner.num_robots()
    }

    #[getter]
    fn states<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        batch_states(py, &self.inner)
    }

    fn set_states(&mut self, states: &Bound<'_, PyAny>) -> PyResult<()> {
        batch_set_states(&mut self.inner, states)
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
        batch_step(py, &mut self.inner, inputs, noise)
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
