//! Python bindings for [`crate::dynamics::slip`]: `SlipModel` (one slipping robot model, batch
//! functions over inputs and states) and `SlipSimulator` (N slipping robots with the nominal
//! simulator's seeded noise streams). The batch conversions are those of [`super::dynamics`].

use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;

use super::arrays::{flat, floats, from_rows, rows};
use super::dynamics::{
    batch_set_states, batch_states, batch_step, step_args, to_py, PyRobotParams,
};
use super::errors::SkillweaveError;
use crate::dynamics::slip::{self as core, step_batch_slip, SlipModel, SlipSimulator, Wheel};
use crate::dynamics::RobotBatch;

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
            inner: SlipModel::new(geometry, parse_wheel(wheel)?, slip)?,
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
        let (mut x, u, nu) = step_args(states, inputs, noise)?;
        let models = vec![self.inner; x.len()];
        let p = params.inner;
        py.detach(|| step_batch_slip(&mut x, &u, nu.as_deref(), &models, &p))?;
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
        let s = flat(slips, "slips")?;
        let geometry = core::WheelGeometry {
            wheel_radius,
            track,
        };
        let inner = SlipSimulator::new(params.inner, geometry, parse_wheel(wheel)?, &s, seed)?;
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
        let s = flat(slips, "slips")?;
        self.inner.set_slips(&s).map_err(to_py)
    }

    #[getter]
    fn states<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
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
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        batch_step(py, &mut self.inner, inputs, noise)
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
