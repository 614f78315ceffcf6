//! Python bindings for [`crate::monitor`]: `CertifiedTube` (the certified sets in step order,
//! built from boxes and padded hulls) and `Monitor` (the online monitor of N robots with the stop
//! fallback). Batch checks release the GIL.

use std::sync::Arc;

use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyTuple;

use super::arrays::{bools, floats, from_rows, matrix, rows, rows_n, vector};
use super::errors::{GeometryError, ShapeError};
use crate::monitor::{self as core, Alarm, CertifiedTube, MonitorError};
use crate::reach::{BoxSet, Hull, PaddedHull, ReachError, ReachSet, Scaling};

/// Maps a monitor error to its Python exception.
pub(crate) fn to_py(e: MonitorError) -> PyErr {
    match e {
        MonitorError::NonFinite { .. } | MonitorError::LengthMismatch { .. } => {
            ShapeError::new_err(e.to_string())
        }
        MonitorError::Empty
        | MonitorError::ScalingMismatch { .. }
        | MonitorError::Scaling(_)
        | MonitorError::NotCertified { .. } => GeometryError::new_err(e.to_string()),
    }
}

impl From<MonitorError> for PyErr {
    fn from(e: MonitorError) -> Self {
        to_py(e)
    }
}

fn reach_to_py(index: usize, e: ReachError) -> PyErr {
    let msg = format!("certified set {index}: {e}");
    match e {
        ReachError::NonFinite { .. } => ShapeError::new_err(msg),
        _ => GeometryError::new_err(msg),
    }
}

/// Reads `("box", lower, upper)` or `("hull", points, epsilon)` as a set of the tube.
fn parse_set(index: usize, item: &Bound<'_, PyAny>, scaling: Scaling) -> PyResult<ReachSet> {
    let tuple = item.cast::<PyTuple>().map_err(|_| {
        GeometryError::new_err(format!(
            "certified set {index} must be a tuple (\"box\", lower, upper) or (\"hull\", points, epsilon), got {}",
            item.repr().map_or_else(|_| "?".to_string(), |r| r.to_string())
        ))
    })?;
    let kind: String = tuple.get_item(0).and_then(|k| k.extract()).map_err(|_| {
        GeometryError::new_err(format!(
            "certified set {index}: the first item must be \"box\" or \"hull\""
        ))
    })?;
    if tuple.len() != 3 {
        return Err(GeometryError::new_err(format!(
            "certified set {index} ({kind:?}) must have 3 items, got {}",
            tuple.len()
        )));
    }
    let name = format!("sets[{index}]");
    match kind.as_str() {
        "box" => {
            let lower = vector::<3>(&tuple.get_item(1)?, &format!("{name} lower"))?;
            let upper = vector::<3>(&tuple.get_item(2)?, &format!("{name} upper"))?;
            Ok(ReachSet::Box(
                BoxSet::new(lower, upper).map_err(|e| reach_to_py(index, e))?,
            ))
        }
        "hull" => {
            let points = rows::<3>(&tuple.get_item(1)?, &format!("{name} points"))?;
            let eps: f64 = tuple.get_item(2)?.extract().map_err(|_| {
                GeometryError::new_err(format!("certified set {index}: epsilon must be a float"))
            })?;
            let scaled: Vec<[f64; 3]> = points.iter().map(|x| scaling.to_scaled(*x)).collect();
            let hull = Hull::of_points(&scaled).map_err(|e| reach_to_py(index, e))?;
            Ok(ReachSet::Padded(
                PaddedHull::new(hull, eps, scaling).map_err(|e| reach_to_py(index, e))?,
            ))
        }
        other => Err(GeometryError::new_err(format!(
            "certified set {index}: kind must be \"box\" or \"hull\", got {other:?}"
        ))),
    }
}

/// Reads an `(N, S, 3)` array of trajectories as robot-major rows; returns `(rows, N, S)`.
fn trajectories(obj: &Bound<'_, PyAny>) -> PyResult<(Vec<[f64; 3]>, usize, usize)> {
    let np = obj.py().import("numpy")?;
    let arr = np
        .getattr("asarray")?
        .call1((obj, "float64"))
        .map_err(|e| ShapeError::new_err(format!("trajectories must be a float array: {e}")))?;
    let shape: Vec<usize> = arr.getattr("shape")?.extract()?;
    if shape.len() != 3 || shape[2] != 3 {
        return Err(ShapeError::new_err(format!(
            "trajectories must have shape (N, S, 3), got {shape:?}"
        )));
    }
    let flat = arr.call_method1("reshape", ((-1i64, 3i64),))?;
    Ok((rows::<3>(&flat, "trajectories")?, shape[0], shape[1]))
}

fn alarm_arrays(alarms: &[Option<Alarm>]) -> (Vec<i64>, Vec<f64>) {
    alarms
        .iter()
        .map(|a| match a {
            Some(a) => (a.step as i64, a.distance),
            None => (-1, f64::NAN),
        })
        .unzip()
}

/// The certified sets of a strategy in step order: `sets[k]` certifies the state after
/// `first_step + k` steps.
#[pyclass(name = "CertifiedTube", module = "skillweave._core", frozen)]
pub struct PyCertifiedTube {
    pub(crate) inner: Arc<CertifiedTube>,
}

impl PyCertifiedTube {
    /// Wraps a tube built in Rust (e.g. from a certificate).
    pub(crate) fn from_core(tube: CertifiedTube) -> Self {
        Self {
            inner: Arc::new(tube),
        }
    }
}

#[pymethods]
impl PyCertifiedTube {
    #[new]
    #[pyo3(signature = (sets, first_step=0, scaling_position=1.0, scaling_heading=1.0))]
    fn new(
        sets: &Bound<'_, PyAny>,
        first_step: usize,
        scaling_position: f64,
        scaling_heading: f64,
    ) -> PyResult<Self> {
        let scaling = Scaling {
            position: scaling_position,
            heading: scaling_heading,
        };
        scaling
            .validate()
            .map_err(|e| to_py(MonitorError::Scaling(e)))?;
        let mut parsed = Vec::new();
        for (index, item) in sets.try_iter()?.enumerate() {
            parsed.push(parse_set(index, &item?, scaling)?);
        }
        let tube = CertifiedTube::new(parsed, first_step, scaling)?;
        Ok(Self::from_core(tube))
    }

    /// The tube of a verified certificate (a document dict, or JSON text) recorded with its
    /// hulls: the initial box at step 0, then every leg's padded hulls in order.
    #[staticmethod]
    fn from_certificate(certificate: &Bound<'_, PyAny>) -> PyResult<Self> {
        let cert = super::certificate::document(certificate)?;
        Ok(Self::from_core(core::tube_from_certificate(&cert)?))
    }

    fn __len__(&self) -> usize {
        self.inner.sets().len()
    }

    #[getter]
    fn first_step(&self) -> usize {
        self.inner.first_step()
    }

    #[getter]
    fn last_step(&self) -> usize {
        self.inner.last_step()
    }

    #[getter]
    fn scaling(&self) -> (f64, f64) {
        let s = self.inner.scaling();
        (s.position, s.heading)
    }

    /// The kind of R̄_t: `"box"` or `"hull"`, `None` when `t` is not certified.
    fn kind(&self, t: usize) -> Option<&'static str> {
        self.inner.set_at(t).map(|s| match s {
            ReachSet::Box(_) => "box",
            ReachSet::Padded(_) => "hull",
        })
    }

    /// The points (physical, (K, 3)) whose hull, padded by `position_padding(t)` in the plane,
    /// is the position-plane projection of R̄_t: box corners or hull vertices.
    fn outline_points<'py>(
        &self,
        py: Python<'py>,
        t: usize,
    ) -> PyResult<Option<Bound<'py, PyArray2<f64>>>> {
        self.inner
            .set_at(t)
            .map(|s| from_rows(py, &s.outline_points()))
            .transpose()
    }

    /// The radius of the disc padding the projection of R̄_t (0 for a box).
    fn position_padding(&self, t: usize) -> Option<f64> {
        self.inner.set_at(t).map(|s| s.position_padding())
    }

    /// Distance of (N, 3) states outside R̄_t (scaled coordinates): 0 inside, > 0 outside, NaN
    /// when `t` is not certified.
    fn distances<'py>(
        &self,
        py: Python<'py>,
        t: usize,
        states: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let x = rows::<3>(states, "states")?;
        let tube = &*self.inner;
        let n = x.len();
        let d = py.detach(|| core::distances_outside_at(tube, t, &x))?;
        debug_assert_eq!(d.len(), n);
        Ok(floats(py, d))
    }

    /// Whether each of (N, 3) states lies in R̄_t (exact test); `False` when `t` is not certified.
    fn contains<'py>(
        &self,
        py: Python<'py>,
        t: usize,
        states: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<bool>>> {
        let x = rows::<3>(states, "states")?;
        let tube = &*self.inner;
        let inside: Vec<bool> = py.detach(|| match tube.set_at(t) {
            Some(set) => x.iter().map(|s| set.contains(*s)).collect(),
            None => vec![false; x.len()],
        });
        Ok(bools(py, inside))
    }

    /// For (N, S, 3) trajectories (`x_0` first), the (N, S) distances outside the certified sets
    /// (0 inside, > 0 outside, NaN at uncertified steps).
    fn distances_outside<'py>(
        &self,
        py: Python<'py>,
        trajectories: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let (xs, n, s) = self::trajectories(trajectories)?;
        let tube = &*self.inner;
        let d = py.detach(|| core::distances_outside(tube, &xs, n))?;
        matrix(py, d, s.max(1))
    }

    /// For (N, S, 3) trajectories, every robot's first departure: `(steps, distances)`, step
    /// −1 and distance NaN for a robot that never leaves its sets.
    #[allow(clippy::type_complexity)]
    fn first_departures<'py>(
        &self,
        py: Python<'py>,
        trajectories: &Bound<'py, PyAny>,
    ) -> PyResult<(Bound<'py, PyArray1<i64>>, Bound<'py, PyArray1<f64>>)> {
        let (xs, n, _) = self::trajectories(trajectories)?;
        let tube = &*self.inner;
        let alarms = py.detach(|| core::first_departures(tube, &xs, n))?;
        let (steps, dist) = alarm_arrays(&alarms);
        Ok((steps.into_pyarray(py), floats(py, dist)))
    }

    fn __repr__(&self) -> String {
        let s = self.inner.scaling();
        format!(
            "CertifiedTube({} sets, steps {}..={}, scaling=({}, {}))",
            self.inner.sets().len(),
            self.inner.first_step(),
            self.inner.last_step(),
            s.position,
            s.heading
        )
    }
}

/// The online runtime-assurance monitor of N robots over a certified tube.
#[pyclass(name = "Monitor", module = "skillweave._core")]
pub struct PyMonitor {
    inner: core::Monitor,
}

#[pymethods]
impl PyMonitor {
    #[new]
    fn new(tube: &PyCertifiedTube, num_robots: usize) -> Self {
        Self {
            inner: core::Monitor::new(tube.inner.clone(), num_robots),
        }
    }

    #[getter]
    fn num_robots(&self) -> usize {
        self.inner.num_robots()
    }

    /// Checks the (N, 3) states at step `t` of the robots not yet fired; returns how many fired
    /// at this step.
    fn observe(&mut self, py: Python<'_>, t: usize, states: &Bound<'_, PyAny>) -> PyResult<usize> {
        let x = rows_n::<3>(states, "states", self.inner.num_robots())?;
        let m = &mut self.inner;
        py.detach(|| m.observe(t, &x)).map_err(to_py)
    }

    /// The fallback: a copy of the (N, 2) inputs with the rows of fired robots set to zero.
    fn fallback<'py>(
        &self,
        py: Python<'py>,
        inputs: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let mut u = rows_n::<2>(inputs, "inputs", self.inner.num_robots())?;
        self.inner.apply_fallback(&mut u)?;
        from_rows(py, &u)
    }

    /// (N,) bool: which robots have fired.
    #[getter]
    fn fired<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        bools(
            py,
            self.inner.alarms().iter().map(|a| a.is_some()).collect(),
        )
    }

    /// (N,) int64: the step of each robot's first departure, −1 when not fired.
    #[getter]
    fn alarm_steps<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        alarm_arrays(self.inner.alarms()).0.into_pyarray(py)
    }

    /// (N,) float: the distance outside at the first departure, NaN when not fired.
    #[getter]
    fn alarm_distances<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        floats(py, alarm_arrays(self.inner.alarms()).1)
    }

    /// Clears every alarm (a new episode).
    fn reset(&mut self) {
        self.inner.reset();
    }
}

/// Adds this module's classes to the extension module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyCertifiedTube>()?;
    m.add_class::<PyMonitor>()?;
    Ok(())
}
