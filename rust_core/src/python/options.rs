//! The parameters of a run as frozen Python classes: `ReachParams` (one transition,
//! [`crate::reach::ReachParams`]) and `VerifyOptions` (a whole verification,
//! [`crate::compose::VerifyOptions`]). Their defaults are the core's `Default` (never restated
//! here or in Python), and every entry point (`reach`, `Verifier.verify`, `skillweave.verify`,
//! the CLI) builds them the same way: a base (the defaults, or an object given) with keyword
//! overrides ([`apply_reach`], [`apply_verify`]), then the core's `validate`. One name per
//! parameter (`num_samples`, `epsilon`); the old spellings `samples` and `eps` are read as
//! aliases. A value out of range raises `ParameterError` naming it, whatever the entry point.

use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::errors::parameter_error;
use crate::compose::{ComposeError, SearchMode, VerifyOptions};
use crate::policy::NetworkPrecision;
use crate::reach::{LipschitzSource, Mode, ReachError, ReachParams, Scaling};

/// A reach error raised by a parameter check (limits keep their own class).
pub(crate) fn reach_param_error(e: ReachError) -> PyErr {
    Python::attach(|py| super::limits::special(py, &e))
        .unwrap_or_else(|| parameter_error(e.to_string()))
}

/// A composer error raised by a parameter check (limits keep their own class).
pub(crate) fn compose_param_error(e: ComposeError) -> PyErr {
    Python::attach(|py| super::limits::special(py, &e))
        .unwrap_or_else(|| parameter_error(e.to_string()))
}

/// `mode` by name (`ParameterError` otherwise).
pub(crate) fn mode_of(name: &str) -> PyResult<Mode> {
    Mode::parse(name).map_err(reach_param_error)
}

/// `precision` by name (`ParameterError` otherwise).
pub(crate) fn precision_of(name: &str) -> PyResult<NetworkPrecision> {
    NetworkPrecision::parse(name).map_err(|e| parameter_error(e.to_string()))
}

/// `lipschitz` by name (`ParameterError` naming it otherwise).
pub(crate) fn lipschitz_of(name: &str) -> PyResult<LipschitzSource> {
    LipschitzSource::parse(name).ok_or_else(|| {
        reach_param_error(ReachError::param(
            "lipschitz",
            "\"global\" or \"local\"",
            format!("{name:?}"),
        ))
    })
}

fn scaling_of(s: (f64, f64)) -> Scaling {
    Scaling {
        position: s.0,
        heading: s.1,
    }
}

/// Sets the reach field `key` from `value`; `false` when `key` is not a reach parameter.
fn set_reach(p: &mut ReachParams, key: &str, value: &Bound<'_, PyAny>) -> PyResult<bool> {
    match key {
        "num_samples" | "samples" => p.num_samples = value.extract()?,
        "epsilon" | "eps" => p.epsilon = value.extract()?,
        "horizon" => p.horizon = value.extract()?,
        "mode" => p.mode = mode_of(&value.extract::<String>()?)?,
        "seed" => p.seed = value.extract()?,
        "scaling" => p.scaling = scaling_of(value.extract()?),
        "confidence" => p.confidence = value.extract()?,
        _ => return Ok(false),
    }
    Ok(true)
}

fn unexpected(what: &str, key: &str) -> PyErr {
    PyTypeError::new_err(format!("{what} got an unexpected keyword argument {key:?}"))
}

/// `base` with the keyword overrides `kwargs` (a `None` value keeps the base's), validated.
pub(crate) fn apply_reach(
    base: ReachParams,
    kwargs: Option<&Bound<'_, PyDict>>,
    what: &str,
) -> PyResult<ReachParams> {
    let mut p = base;
    for (k, v) in kwargs.into_iter().flat_map(|d| d.iter()) {
        let key: String = k.extract()?;
        if v.is_none() {
            continue;
        }
        if key == "check_initial" {
            p.check_initial = v.extract()?;
        } else if !set_reach(&mut p, &key, &v)? {
            return Err(unexpected(what, &key));
        }
    }
    p.validate().map_err(reach_param_error)?;
    Ok(p)
}

/// `base` with the keyword overrides `kwargs` (a `None` value keeps the base's), validated.
/// `seed` is the session seed (the search's and the legs').
pub(crate) fn apply_verify(
    base: VerifyOptions,
    kwargs: Option<&Bound<'_, PyDict>>,
    what: &str,
) -> PyResult<VerifyOptions> {
    let mut o = base;
    for (k, v) in kwargs.into_iter().flat_map(|d| d.iter()) {
        let key: String = k.extract()?;
        if v.is_none() {
            continue;
        }
        if set_reach(&mut o.reach, &key, &v)? {
            if key == "seed" {
                o.search.seed = o.reach.seed;
            }
            continue;
        }
        match key.as_str() {
            "search" => {
                o.search.mode =
                    SearchMode::parse(&v.extract::<String>()?).map_err(compose_param_error)?
            }
            "prefix_lengths" => o.search.prefix_lengths = v.extract()?,
            "max_runs" => o.search.max_runs = v.extract()?,
            "record_hulls" => o.record_hulls = v.extract()?,
            "precision" => o.precision = precision_of(&v.extract::<String>()?)?,
            "proof_grid" => {
                let g: (usize, usize, usize) = v.extract()?;
                o.proof.grid = [g.0, g.1, g.2];
            }
            "proof_max_pieces" => o.proof.max_pieces = v.extract()?,
            "proof_max_errors" => o.proof.max_errors = v.extract()?,
            "lipschitz" => o.lipschitz.source = lipschitz_of(&v.extract::<String>()?)?,
            "lipschitz_grid" => {
                let g: (usize, usize, usize) = v.extract()?;
                o.lipschitz.grid.cells = [g.0, g.1, g.2];
            }
            "lipschitz_refine" => o.lipschitz.grid.refine = v.extract()?,
            _ => return Err(unexpected(what, &key)),
        }
    }
    o.validate().map_err(compose_param_error)?;
    Ok(o)
}

/// The parameters of one ε-RandUP transition (`reach`). Defaults are the core's.
#[pyclass(frozen, name = "ReachParams", module = "skillweave._core")]
#[derive(Clone)]
pub struct PyReachParams {
    pub(crate) inner: ReachParams,
}

#[pymethods]
impl PyReachParams {
    /// Keyword arguments: `num_samples`, `epsilon`, `horizon`, `mode`, `seed`, `scaling`,
    /// `check_initial`, `confidence`; the rest are the core's defaults.
    #[new]
    #[pyo3(signature = (**kwargs))]
    fn new(kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        Ok(Self {
            inner: apply_reach(ReachParams::default(), kwargs, "ReachParams()")?,
        })
    }

    /// A copy with the given fields changed.
    #[pyo3(signature = (**kwargs))]
    fn replace(&self, kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        Ok(Self {
            inner: apply_reach(self.inner, kwargs, "ReachParams.replace()")?,
        })
    }

    /// M, samples per set.
    #[getter]
    fn num_samples(&self) -> usize {
        self.inner.num_samples
    }
    /// ε, the padding (scaled coordinates).
    #[getter]
    fn epsilon(&self) -> f64 {
        self.inner.epsilon
    }
    /// H̄, the horizon bound.
    #[getter]
    fn horizon(&self) -> usize {
        self.inner.horizon
    }
    /// The propagation mode's name.
    #[getter]
    fn mode(&self) -> &'static str {
        self.inner.mode.as_str()
    }
    /// The seed.
    #[getter]
    fn seed(&self) -> u64 {
        self.inner.seed
    }
    /// `(position, heading)` state scaling.
    #[getter]
    fn scaling(&self) -> (f64, f64) {
        (self.inner.scaling.position, self.inner.scaling.heading)
    }
    /// Whether the start set is checked against the stay guard.
    #[getter]
    fn check_initial(&self) -> bool {
        self.inner.check_initial
    }
    /// The per-set confidence of the paper's convention.
    #[getter]
    fn confidence(&self) -> f64 {
        self.inner.confidence
    }

    fn __eq__(&self, other: &Self) -> bool {
        self.inner == other.inner
    }

    fn __repr__(&self) -> String {
        let p = &self.inner;
        format!(
            "ReachParams(num_samples={}, epsilon={}, horizon={}, mode={:?}, seed={}, scaling=({}, {}), check_initial={}, confidence={})",
            p.num_samples,
            p.epsilon,
            p.horizon,
            p.mode.as_str(),
            p.seed,
            p.scaling.position,
            p.scaling.heading,
            if p.check_initial { "True" } else { "False" },
            p.confidence
        )
    }
}

/// Every option of a verification (`Verifier.verify`, `skillweave.verify`, `skillweave verify`).
/// Defaults are the core's.
#[pyclass(frozen, name = "VerifyOptions", module = "skillweave._core")]
#[derive(Clone)]
pub struct PyVerifyOptions {
    pub(crate) inner: VerifyOptions,
}

#[pymethods]
impl PyVerifyOptions {
    /// Keyword arguments: the `ReachParams` fields but `check_initial`, and `search`,
    /// `prefix_lengths`, `max_runs`, `record_hulls`, `precision`, `proof_grid`,
    /// `proof_max_pieces`, `proof_max_errors`, `lipschitz`, `lipschitz_grid`,
    /// `lipschitz_refine`; the rest are the core's defaults.
    #[new]
    #[pyo3(signature = (**kwargs))]
    fn new(kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        Ok(Self {
            inner: apply_verify(VerifyOptions::default(), kwargs, "VerifyOptions()")?,
        })
    }

    /// A copy with the given fields changed.
    #[pyo3(signature = (**kwargs))]
    fn replace(&self, kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        Ok(Self {
            inner: apply_verify(self.inner.clone(), kwargs, "VerifyOptions.replace()")?,
        })
    }

    /// The reachability parameters of every leg.
    #[getter]
    fn reach(&self) -> PyReachParams {
        PyReachParams {
            inner: self.inner.reach,
        }
    }
    /// M, samples per set.
    #[getter]
    fn num_samples(&self) -> usize {
        self.inner.reach.num_samples
    }
    /// ε, the padding (scaled coordinates).
    #[getter]
    fn epsilon(&self) -> f64 {
        self.inner.reach.epsilon
    }
    /// H̄, the horizon bound of every leg.
    #[getter]
    fn horizon(&self) -> usize {
        self.inner.reach.horizon
    }
    /// The propagation mode's name.
    #[getter]
    fn mode(&self) -> &'static str {
        self.inner.reach.mode.as_str()
    }
    /// The session seed.
    #[getter]
    fn seed(&self) -> u64 {
        self.inner.reach.seed
    }
    /// `(position, heading)` state scaling.
    #[getter]
    fn scaling(&self) -> (f64, f64) {
        let s = self.inner.reach.scaling;
        (s.position, s.heading)
    }
    /// The per-set confidence of the paper's convention.
    #[getter]
    fn confidence(&self) -> f64 {
        self.inner.reach.confidence
    }
    /// The search's name.
    #[getter]
    fn search(&self) -> &'static str {
        self.inner.search.mode.as_str()
    }
    /// Self-loop prefix lengths tried.
    #[getter]
    fn prefix_lengths(&self) -> Vec<usize> {
        self.inner.search.prefix_lengths.clone()
    }
    /// The run budget.
    #[getter]
    fn max_runs(&self) -> usize {
        self.inner.search.max_runs
    }
    /// Whether hull vertices are recorded.
    #[getter]
    fn record_hulls(&self) -> bool {
        self.inner.record_hulls
    }
    /// The skills' network arithmetic (`"f64"` or `"f32"`).
    #[getter]
    fn precision(&self) -> &'static str {
        self.inner.precision.as_str()
    }
    /// Proven mode: the initial split of X0.
    #[getter]
    fn proof_grid(&self) -> (usize, usize, usize) {
        let g = self.inner.proof.grid;
        (g[0], g[1], g[2])
    }
    /// Proven mode: the piece budget.
    #[getter]
    fn proof_max_pieces(&self) -> usize {
        self.inner.proof.max_pieces
    }
    /// Proven mode: the error-generator budget.
    #[getter]
    fn proof_max_errors(&self) -> usize {
        self.inner.proof.max_errors
    }
    /// Step mode: the Lipschitz constant of Theorem 2 (`"global"` or `"local"`).
    #[getter]
    fn lipschitz(&self) -> &'static str {
        self.inner.lipschitz.source.as_str()
    }
    /// Step mode, local constant: the initial covering of each set's bounding box.
    #[getter]
    fn lipschitz_grid(&self) -> (usize, usize, usize) {
        let g = self.inner.lipschitz.grid.cells;
        (g[0], g[1], g[2])
    }
    /// Step mode, local constant: the refining evaluations per set.
    #[getter]
    fn lipschitz_refine(&self) -> usize {
        self.inner.lipschitz.grid.refine
    }

    fn __eq__(&self, other: &Self) -> bool {
        self.inner == other.inner
    }

    fn __repr__(&self) -> String {
        let o = &self.inner;
        format!(
            "VerifyOptions(num_samples={}, epsilon={}, horizon={}, mode={:?}, seed={}, search={:?}, precision={:?}, max_runs={}, lipschitz={:?})",
            o.reach.num_samples,
            o.reach.epsilon,
            o.reach.horizon,
            o.reach.mode.as_str(),
            o.reach.seed,
            o.search.mode.as_str(),
            o.precision.as_str(),
            o.search.max_runs,
            o.lipschitz.source.as_str()
        )
    }
}

/// Adds `ReachParams` and `VerifyOptions`.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyReachParams>()?;
    m.add_class::<PyVerifyOptions>()?;
    Ok(())
}
