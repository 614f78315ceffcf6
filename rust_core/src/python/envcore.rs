//! Python bindings for [`crate::envcore`]: `RewardConfig`, `ReachCore`, `TaskCore`.

use numpy::{IntoPyArray, PyArray1, PyArray2, PyArrayMethods, PyReadwriteArray};
use pyo3::exceptions::PyIndexError;
use pyo3::prelude::*;

use super::arrays::{from_vector, matrix, rows_into, rows_n, vector};
use super::errors::{
    GeometryError as PyGeometryError, ScenarioError as PyScenarioError, ShapeError, SkillweaveError,
};
use super::observation::PyObservationTransform;
use super::scenario::PyScenario;
use crate::envcore::reach::{StepColumns, ENV_PAR_THRESHOLD};
use crate::envcore::{EnvError, ReachCore, ReachOptions, RewardConfig, TaskCore};
use crate::observation::ObservationTransform;

/// Maps an env-core error to its Python exception.
pub(crate) fn to_py(e: EnvError) -> PyErr {
    match e {
        EnvError::Scenario(_) | EnvError::Observation(_) => PyScenarioError::new_err(e.to_string()),
        EnvError::Geometry(_) => PyGeometryError::new_err(e.to_string()),
        EnvError::Rows { .. } => ShapeError::new_err(e.to_string()),
        EnvError::Index { .. } => PyIndexError::new_err(e.to_string()),
        EnvError::Config { .. } => SkillweaveError::new_err(e.to_string()),
        EnvError::Limit(l) => Python::attach(|py| super::limits::limit_err(py, &l)),
    }
}

impl From<EnvError> for PyErr {
    fn from(e: EnvError) -> Self {
        to_py(e)
    }
}

/// The shaped reward of the reach env.
#[pyclass(name = "RewardConfig", module = "skillweave._core", from_py_object)]
#[derive(Clone)]
pub struct PyRewardConfig {
    inner: RewardConfig,
}

#[pymethods]
impl PyRewardConfig {
    #[new]
    #[pyo3(signature = (progress=10.0, reach_bonus=10.0, collision_penalty=10.0, time_penalty=0.01, stay_bonus=0.0, terminate_on_goal=true))]
    fn new(
        progress: f64,
        reach_bonus: f64,
        collision_penalty: f64,
        time_penalty: f64,
        stay_bonus: f64,
        terminate_on_goal: bool,
    ) -> PyResult<Self> {
        let inner = RewardConfig {
            progress,
            reach_bonus,
            collision_penalty,
            time_penalty,
            stay_bonus,
            terminate_on_goal,
        };
        inner.validate()?;
        Ok(Self { inner })
    }

    #[getter]
    fn progress(&self) -> f64 {
        self.inner.progress
    }
    #[getter]
    fn reach_bonus(&self) -> f64 {
        self.inner.reach_bonus
    }
    #[getter]
    fn collision_penalty(&self) -> f64 {
        self.inner.collision_penalty
    }
    #[getter]
    fn time_penalty(&self) -> f64 {
        self.inner.time_penalty
    }
    #[getter]
    fn stay_bonus(&self) -> f64 {
        self.inner.stay_bonus
    }
    #[getter]
    fn terminate_on_goal(&self) -> bool {
        self.inner.terminate_on_goal
    }

    fn __repr__(&self) -> String {
        let r = &self.inner;
        format!(
            "RewardConfig(progress={}, reach_bonus={}, collision_penalty={}, time_penalty={}, stay_bonus={}, terminate_on_goal={})",
            r.progress, r.reach_bonus, r.collision_penalty, r.time_penalty, r.stay_bonus,
            if r.terminate_on_goal { "True" } else { "False" }
        )
    }
}

type StepTuple<'py> = (
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<bool>>,
    Bound<'py, PyArray1<bool>>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray1<bool>>,
    Bound<'py, PyArray1<bool>>,
);

/// N reach-a-goal episodes stepped together in Rust (same-step autoreset).
#[pyclass(name = "ReachCore", module = "skillweave._core")]
pub struct PyReachCore {
    inner: ReachCore,
    /// The last step's actions (capacity kept between steps).
    actions: Vec<[f64; 2]>,
}

#[pymethods]
impl PyReachCore {
    #[new]
    #[pyo3(signature = (scenario, goal, num_envs, seed=0, max_steps=200, avoid=None, reward=None, noise=true, init_set=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        scenario: &PyScenario,
        goal: &str,
        num_envs: usize,
        seed: u64,
        max_steps: u64,
        avoid: Option<Vec<String>>,
        reward: Option<PyRewardConfig>,
        noise: bool,
        init_set: Option<String>,
    ) -> PyResult<Self> {
        let opts = ReachOptions {
            num_envs,
            seed,
            max_steps,
            avoid,
            reward: reward.map(|r| r.inner).unwrap_or_default(),
            noise,
            init_set,
        };
        let inner = ReachCore::new(&scenario.inner, goal, &opts)?;
        Ok(Self {
            actions: Vec::with_capacity(num_envs),
            inner,
        })
    }

    #[getter]
    fn num_envs(&self) -> usize {
        self.inner.num_envs()
    }

    #[getter]
    fn obs_dim(&self) -> usize {
        self.inner.obs_dim()
    }

    #[getter]
    fn transform(&self) -> PyObservationTransform {
        PyObservationTransform {
            inner: self.inner.transform().clone(),
        }
    }

    #[getter]
    fn states<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        super::arrays::from_rows(py, &self.inner.states())
    }

    #[getter]
    fn elapsed<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        let v: Vec<i64> = self.inner.elapsed().iter().map(|&e| e as i64).collect();
        numpy::ndarray::Array1::from_vec(v).into_pyarray(py)
    }

    /// Reseeds both the start-state and the noise streams.
    fn seed(&mut self, seed: u64) {
        self.inner.seed(seed);
    }

    /// Resets every episode (to the given (N, 3) states if any); returns (N, obs_dim).
    #[pyo3(signature = (states=None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        states: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let xs = states
            .map(|s| rows_n::<3>(s, "states", self.inner.num_envs()))
            .transpose()?;
        let core = &mut self.inner;
        let obs = py.detach(|| core.reset(xs.as_deref()))?;
        matrix(py, obs, ObservationTransform::DIM)
    }

    #[pyo3(signature = (index, state=None))]
    fn reset_one<'py>(
        &mut self,
        py: Python<'py>,
        index: usize,
        state: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let x = state.map(|s| vector::<3>(s, "state")).transpose()?;
        let obs = self.inner.reset_one(index, x)?;
        Ok(from_vector(py, obs))
    }

    /// Steps all episodes: (obs, reward, terminated, truncated, final_obs, reached, collided),
    /// fresh arrays written in place by the core (no intermediate copies).
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: &Bound<'py, PyAny>,
    ) -> PyResult<StepTuple<'py>> {
        let n = self.inner.num_envs();
        rows_into::<2>(actions, "actions", n, &mut self.actions)?;
        let d = ObservationTransform::DIM;
        let out = (
            PyArray2::<f64>::zeros(py, [n, d], false),
            PyArray1::<f64>::zeros(py, n, false),
            PyArray1::<bool>::zeros(py, n, false),
            PyArray1::<bool>::zeros(py, n, false),
            PyArray2::<f64>::zeros(py, [n, d], false),
            PyArray1::<bool>::zeros(py, n, false),
            PyArray1::<bool>::zeros(py, n, false),
        );
        {
            let mut obs = out.0.readwrite();
            let mut reward = out.1.readwrite();
            let mut terminated = out.2.readwrite();
            let mut truncated = out.3.readwrite();
            let mut final_obs = out.4.readwrite();
            let mut reached = out.5.readwrite();
            let mut collided = out.6.readwrite();
            let columns = StepColumns {
                obs: flat_mut(&mut obs)?,
                reward: flat_mut(&mut reward)?,
                terminated: flat_mut(&mut terminated)?,
                truncated: flat_mut(&mut truncated)?,
                final_obs: flat_mut(&mut final_obs)?,
                reached: flat_mut(&mut reached)?,
                collided: flat_mut(&mut collided)?,
            };
            let (core, a) = (&mut self.inner, &self.actions);
            if n >= ENV_PAR_THRESHOLD {
                py.detach(|| core.step_columns(a, columns))?;
            } else {
                core.step_columns(a, columns)?;
            }
        }
        Ok(out)
    }
}

/// The data of a fresh (hence contiguous) array.
fn flat_mut<'a, T: numpy::Element, D: numpy::ndarray::Dimension>(
    a: &'a mut PyReadwriteArray<'_, T, D>,
) -> PyResult<&'a mut [T]> {
    a.as_slice_mut()
        .map_err(|e| ShapeError::new_err(format!("internal array error: {e}")))
}

/// One robot in the scenario with no built-in goal.
#[pyclass(name = "TaskCore", module = "skillweave._core")]
pub struct PyTaskCore {
    inner: TaskCore,
}

#[pymethods]
impl PyTaskCore {
    #[new]
    #[pyo3(signature = (scenario, seed=0, noise=true))]
    fn new(scenario: &PyScenario, seed: u64, noise: bool) -> PyResult<Self> {
        Ok(Self {
            inner: TaskCore::new(&scenario.inner, seed, noise)?,
        })
    }

    #[getter]
    fn state<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        from_vector(py, self.inner.state())
    }

    fn seed(&mut self, seed: u64) {
        self.inner.seed(seed);
    }

    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        state: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let x = vector::<3>(state, "state")?;
        Ok(from_vector(py, self.inner.reset(x)))
    }

    /// One step: (state (3,), names of the regions containing the robot, collided).
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: &Bound<'py, PyAny>,
    ) -> PyResult<(Bound<'py, PyArray1<f64>>, Vec<String>, bool)> {
        let a = vector::<2>(action, "action")?;
        let s = self.inner.step(a);
        let names = self.inner.scenario().layout().names_of(s.label);
        Ok((from_vector(py, s.state), names, s.collided))
    }
}

/// Adds this module's classes and functions to the extension module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyRewardConfig>()?;
    m.add_class::<PyReachCore>()?;
    m.add_class::<PyTaskCore>()?;
    Ok(())
}
