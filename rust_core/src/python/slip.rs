//! Python bindings for [`crate::dynamics::slip`]: `SlipModel` (one slipping robot model, batch
//! functions over inputs and states) and `SlipSimulator` (N slipping robots with the nominal
//! simulator's seeded noise streams).

use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;

use super::arrays::{floats, from_rows, rows, rows_n};
use super::dynamics::{to_py, PyRobotParams};
use super::errors::{ShapeError, SkillweaveError};
use crate::dynamics::slip::{self as core, step_batch_slip, SlipModel, SlipSimulator, Wheel};

fn parse_wheel(name: &str) -> PyResult<Wheel> {
    match name {
        "left" => Ok(Wheel::Left),
        "right" => Ok(Wheel::Right),
        other => Err(SkillweaveError::new_err(format!(
            "wheel must be \"left\" or \"right\", got {other:?}"
        ))),
    }
}

fn wheel_name(w: Wheel) -> &'static str {
    match w {
        Wheel::Left => "left",
        Wheel::Right => "right",
    }
}

/// A 1-D array of finite floats (any array-like; numpy converts it).
fn flat_floats(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<f64>> {
    let np = obj.py().import("numpy")?;
    let arr = np
        .getattr("asarray")?
        .call1((obj, "float64"))
        .map_err(|e| ShapeError::new_err(format!("{name} must be a float array: {e}")))?;
    let ndim: usize = arr.getattr("ndim")?.extract()?;
    if ndim != 1 {
        let shape = arr.getattr("shape")?.str()?.to_string();
        return Err(ShapeError::new_err(format!(
            "{name} must have shape (N,), got {shape}"
        )));
    }
    let column = arr.call_method1("reshape", ((-1i64, 1i64),))?;
    Ok(rows::<1>(&column, name)?
        .into_iter()
        .map(|r| r[0])
        .collect())
}

/// A differential-drive robot whose `wheel` delivers `(1 − slip)` of its commanded speed.
#[pyclass(name = "SlipModel", module = "skillweave._core")]
#[derive(Clone)]
pub struct PySlipModel {
    inner: SlipModel,
}

#[pymethods]
impl PySlipModel {
    #[new]
    #[pyo3(signature = (slip=0.0, wheel="right", wheel_radius=core::TURTLEBOT3_WHEEL_RADIUS, track=core::TURTLEBOT3_TRACK))]
    fn new(slip: f64, wheel: &str, wheel_radius: f64, track: f64) -> PyResult<Self> {
        let geometry = core::WheelGeometry {
            wheel_radius,
            track,
        };
        Ok(Self {
            inner: SlipModel::new(geometry, parse_wheel(wheel)?, slip).map_err(to_py)?,
        })
    }

    #[getter]
    fn slip(&self) -> f64 {
        self.inner.slip()
    }

    #[getter]
    fn wheel(&self) -> &'static str {
        wheel_name(self.inner.wheel())
    }

    #[getter]
    fn wheel_radius(&self) -> f64 {
        self.inner.geometry().wheel_radius
    }

    #[getter]
    fn track(&self) -> f64 {
        self.inner.geometry().track
    }

    /// Wheel speeds `[ω_L, ω_R]` realising (N, 2) unicycle inputs.
    fn wheel_speeds<'py>(
        &self,
        py: Python<'py>,
        inputs: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let u = rows::<2>(inputs, "inputs")?;
        let g = self.inner.geometry();
        let out: Vec<[f64; 2]> = u.iter().map(|x| core::wheel_speeds(&g, *x)).collect();
        from_rows(py, &out)
    }

    /// Unicycle inputs `(v, ω)` of (N, 2) wheel speeds `[ω_L, ω_R]`.
    fn body_velocities<'py>(
        &self,
        py: Python<'py>,
        wheels: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let w = rows::<2>(wheels, "wheels")?;
        let g = self.inner.geometry();
        let out: Vec<[f64; 2]> = w.iter().map(|x| core::body_velocity(&g, *x)).collect();
        from_rows(py, &out)
    }

    /// The delivered inputs `(v', ω')` for (N, 2) commanded inputs (not projected).
    fn effective_inputs<'py>(
        &self,
        py: Python<'py>,
        inputs: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let u = rows::<2>(inputs, "inputs")?;
        let m = self.inner;
        let out: Vec<[f64; 2]> = u.iter().map(|x| m.effective_input(*x)).collect();
        from_rows(py, &out)
    }

    /// One step of (N, 3) states under (N, 2) commands (projected, then through the slipping
    /// wheel) with optional (N, 3) noise; the nominal `step` when `slip == 0`.
    #[pyo3(signature = (states, inputs, noise, params))]
    fn step<'py>(
        &self,
        py: Python<'py>,
        states: &Bound<'py, PyAny>,
        inputs: &Bound<'py, PyAny>,
        noise: Option<&Bound<'py, PyAny>>,
        params: &PyRobotParams,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let mut x = rows::<3>(states, "states")?;
        let u = rows_n::<2>(inputs, "inputs", x.len())?;
        let nu = noise
            .map(|n| rows_n::<3>(n, "noise", x.len()))
            .transpose()?;
        let models = vec![self.inner; x.len()];
        let p = params.inner;
        py.detach(|| step_batch_slip(&mut x, &u, nu.as_deref(), &models, &p))
            .map_err(to_py)?;
        from_rows(py, &x)
    }

    fn __repr__(&self) -> String {
        let g = self.inner.geometry();
        format!(
            "SlipModel(slip={}, wheel={:?}, wheel_radius={}, track={})",
            self.inner.slip(),
            wheel_name(self.inner.wheel()),
            g.wheel_radius,
            g.track
        )
    }
}

/// N slipping robots (one slip factor each) with the nominal simulator's noise streams.
#[pyclass(name = "SlipSimulator", module = "skillweave._core")]
pub struct PySlipSimulator {
    inner: SlipSimulator,
}

#[pymethods]
impl PySlipSimulator {
    #[new]
    #[pyo3(signature = (params, slips, wheel="right", seed=0, wheel_radius=core::TURTLEBOT3_WHEEL_RADIUS, track=core::TURTLEBOT3_TRACK))]
    fn new(
        params: &PyRobotParams,
        slips: &Bound<'_, PyAny>,
        wheel: &str,
        seed: u64,
        wheel_radius: f64,
        track: f64,
    ) -> PyResult<Self> {
        let s = flat_floats(slips, "slips")?;
        let geometry = core::WheelGeometry {
            wheel_radius,
            track,
        };
        let inner = SlipSimulator::new(params.inner, geometry, parse_wheel(wheel)?, &s, seed)
            .map_err(to_py)?;
        Ok(Self { inner })
    }

    #[getter]
    fn num_robots(&self) -> usize {
        self.inner.num_robots()
    }

    #[getter]
    fn wheel(&self) -> &'static str {
        self.inner
            .models()
            .first()
            .map_or("right", |m| wheel_name(m.wheel()))
    }

    #[getter]
    fn slips<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        floats(py, self.inner.models().iter().map(|m| m.slip()).collect())
    }

    fn set_slips(&mut self, slips: &Bound<'_, PyAny>) -> PyResult<()> {
        let s = flat_floats(slips, "slips")?;
        self.inner.set_slips(&s).map_err(to_py)
    }

    #[getter]
    fn states<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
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
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let u = rows_n::<2>(inputs, "inputs", self.inner.num_robots())?;
        let sim = &mut self.inner;
        py.detach(|| sim.step(&u, noise).map(|_| ()))
            .map_err(to_py)?;
        from_rows(py, self.inner.states())
    }
}

/// Adds this module's classes to the extension module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PySlipModel>()?;
    m.add_class::<PySlipSimulator>()?;
    m.add("TURTLEBOT3_WHEEL_RADIUS", core::TURTLEBOT3_WHEEL_RADIUS)?;
    m.add("TURTLEBOT3_TRACK", core::TURTLEBOT3_TRACK)?;
    Ok(())
}
