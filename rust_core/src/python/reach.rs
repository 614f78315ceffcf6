//! Python bindings for [`crate::reach`]: the hand-written laws `GoToPoint` and `ConstantInput`,
//! `ReachSet`, `ReachStep`, `ReachResult`, `reach(...)` (the GIL released for the whole run, the
//! progress callback called every step with the GIL reacquired briefly) and `reach_sample_size`.
//! `reach` drives the closed loop with a hand-written law, a loaded `Skill`, a `ComposeSkill` (the
//! composer's object) or a skill file path, all through the same `FeedbackLaw` trait.
//! Every core error maps to a typed exception: `ShapeError` for shapes and non-finite values,
//! `ScenarioError`/`GeometryError` for unknown regions, `SkillError` for a skill that does not fit
//! the robot or workspace (or a skill file that does not load), `ReachError` for everything else.

use std::path::PathBuf;
use std::sync::Arc;

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use super::arrays::{from_rows, matrix, rows, vector};
use super::compose::PyComposeSkill;
use super::errors::{skill_file_error, ReachError as PyReachError, ShapeError, SkillError};
use super::options::{apply_reach, precision_of, PyReachParams};
use super::policy::PySkill;
use super::progress::Callback;
use super::scenario::PyScenario;
use crate::policy::feedback::SkillLaw;
use crate::policy::{NetworkPrecision, PolicyError, PositionBox};
use crate::reach::{
    self as core, Dnf, FeedbackLaw, GuardCheck, ReachError, ReachSet, RegionAnswer, Scaling, Start,
    System, Transition,
};

/// Maps a reach error to its Python exception.
pub(crate) fn to_py(e: ReachError) -> PyErr {
    if let Some(p) = Python::attach(|py| super::limits::special(py, &e)) {
        return p;
    }
    match e {
        ReachError::NonFinite { .. } | ReachError::Empty { .. } | ReachError::InvalidBox { .. } => {
            ShapeError::new_err(e.to_string())
        }
        ReachError::Dynamics(d) => super::dynamics::to_py(d),
        ReachError::LawMismatch { .. } => SkillError::new_err(e.to_string()),
        ReachError::InvalidParam { .. } => super::errors::parameter_error(e.to_string()),
        _ => PyReachError::new_err(e.to_string()),
    }
}

impl From<ReachError> for PyErr {
    fn from(e: ReachError) -> Self {
        to_py(e)
    }
}

/// Go to a point with saturation (see `reach::law::GoToPoint`); an analytic Lipschitz bound.
#[pyclass(name = "GoToPoint", module = "skillweave._core", frozen)]
pub struct PyGoToPoint {
    inner: core::GoToPoint,
}

#[pymethods]
impl PyGoToPoint {
    #[new]
    #[pyo3(signature = (goal, max_distance=7.5, k_lin=1.0, k_ang=1.0, c_lin=0.22, c_ang=0.15, forward_only=true, cone=0.0))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        goal: &Bound<'_, PyAny>,
        max_distance: f64,
        k_lin: f64,
        k_ang: f64,
        c_lin: f64,
        c_ang: f64,
        forward_only: bool,
        cone: f64,
    ) -> PyResult<Self> {
        let goal = vector::<2>(goal, "goal")?;
        for (name, v, positive) in [
            ("max_distance", max_distance, true),
            ("k_lin", k_lin, false),
            ("k_ang", k_ang, false),
            ("c_lin", c_lin, false),
            ("c_ang", c_ang, false),
            ("cone", cone, false),
        ] {
            if !v.is_finite() || v < 0.0 || (positive && v == 0.0) {
                let req = if positive {
                    "finite and > 0"
                } else {
                    "finite and >= 0"
                };
                return Err(to_py(ReachError::param(name, req, v)));
            }
        }
        Ok(Self {
            inner: core::GoToPoint {
                goal,
                k_lin,
                k_ang,
                c_lin,
                c_ang,
                max_distance,
                forward_only,
                cone,
            },
        })
    }

    /// The analytic Lipschitz bound of the law (physical coordinates, before Proj_U).
    #[getter]
    fn lipschitz_bound(&self) -> f64 {
        self.inner.lipschitz_bound().unwrap_or(f64::INFINITY)
    }

    /// `(N, 3)` states to `(N, 2)` physical inputs (before Proj_U).
    fn __call__<'py>(
        &self,
        py: Python<'py>,
        states: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        let x = rows::<3>(states, "states")?;
        let mut u = vec![[0.0; 2]; x.len()];
        self.inner.inputs(&x, &mut u);
        from_rows(py, &u)
    }

    fn __repr__(&self) -> String {
        format!("GoToPoint(goal={:?})", self.inner.goal)
    }
}

/// A constant input `(u1, u2)` (Lipschitz constant 0).
#[pyclass(name = "ConstantInput", module = "skillweave._core", frozen)]
pub struct PyConstantInput {
    inner: core::ConstantInput,
}

#[pymethods]
impl PyConstantInput {
    #[new]
    fn new(u1: f64, u2: f64) -> PyResult<Self> {
        if !(u1.is_finite() && u2.is_finite()) {
            return Err(ShapeError::new_err(format!(
                "input must be finite, got ({u1}, {u2})"
            )));
        }
        Ok(Self {
            inner: core::ConstantInput { input: [u1, u2] },
        })
    }

    /// Always 0.
    #[getter]
    fn lipschitz_bound(&self) -> f64 {
        0.0
    }
}

/// A set of states: a box (physical coordinates) or an ε-padded hull (scaled coordinates).
#[pyclass(name = "ReachSet", module = "skillweave._core", frozen)]
pub struct PyReachSet {
    pub(crate) inner: ReachSet,
}

#[pymethods]
impl PyReachSet {
    /// The box `[lower, upper]` (each `(3,)`, finite, `lower < upper`).
    #[staticmethod]
    #[pyo3(name = "box")]
    fn make_box(lower: &Bound<'_, PyAny>, upper: &Bound<'_, PyAny>) -> PyResult<Self> {
        let lo = vector::<3>(lower, "lower")?;
        let hi = vector::<3>(upper, "upper")?;
        Ok(Self {
            inner: ReachSet::Box(core::BoxSet::new(lo, hi)?),
        })
    }

    /// `hull(points) ⊕ B(epsilon)` in coordinates scaled by `scaling = (position, heading)`;
    /// `points` is `(N, 3)` physical states.
    #[staticmethod]
    #[pyo3(signature = (points, epsilon, scaling=(1.0, 1.0)))]
    fn padded_hull(points: &Bound<'_, PyAny>, epsilon: f64, scaling: (f64, f64)) -> PyResult<Self> {
        let x = rows::<3>(points, "points")?;
        let s = make_scaling(scaling)?;
        let z: Vec<[f64; 3]> = x.iter().map(|x| s.to_scaled(*x)).collect();
        let hull = core::Hull::of_points(&z)?;
        Ok(Self {
            inner: ReachSet::Padded(core::PaddedHull::new(hull, epsilon, s)?),
        })
    }

    /// `"box"` or `"padded"`.
    #[getter]
    fn kind(&self) -> &'static str {
        match self.inner {
            ReachSet::Box(_) => "box",
            ReachSet::Padded(_) => "padded",
        }
    }

    /// `(K, 3)` physical vertices: the box corners or the hull vertices.
    #[getter]
    fn vertices<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        from_rows(py, &self.inner.outline_points())
    }

    /// `(K, 2)` counter-clockwise polygon of the position-plane projection (before the disc).
    #[getter]
    fn polygon<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        from_rows(py, &core::project(&self.inner).polygon)
    }

    /// Radius of the disc the projected polygon is padded by (`(ε + slack)/s_pos`; 0 for a box).
    #[getter]
    fn padding(&self) -> f64 {
        self.inner.position_padding()
    }

    /// ε (scaled coordinates) of a padded hull, `None` for a box.
    #[getter]
    fn epsilon(&self) -> Option<f64> {
        match &self.inner {
            ReachSet::Box(_) => None,
            ReachSet::Padded(p) => Some(p.epsilon()),
        }
    }

    /// `(position, heading)` scaling of a padded hull, `None` for a box.
    #[getter]
    fn scaling(&self) -> Option<(f64, f64)> {
        match &self.inner {
            ReachSet::Box(_) => None,
            ReachSet::Padded(p) => Some((p.scaling().position, p.scaling().heading)),
        }
    }

    /// How the hull was built (`"solid"`, `"flat"`, `"linear"`, `"fallback"`), `None` for a box.
    #[getter]
    fn hull_kind(&self) -> Option<&'static str> {
        match &self.inner {
            ReachSet::Box(_) => None,
            ReachSet::Padded(p) => Some(match p.hull().kind() {
                core::HullKind::Solid => "solid",
                core::HullKind::Flat => "flat",
                core::HullKind::Linear => "linear",
                core::HullKind::Fallback => "fallback",
            }),
        }
    }

    /// Volume in the set's scaled coordinates (Steiner's formula for a padded hull).
    #[getter]
    fn volume(&self) -> f64 {
        let s = match &self.inner {
            ReachSet::Box(_) => Scaling::default(),
            ReachSet::Padded(p) => p.scaling(),
        };
        self.inner.scaled_volume(&s)
    }

    /// `(N,)` bool: which of the `(N, 3)` states are in the set (exact test).
    fn contains<'py>(
        &self,
        py: Python<'py>,
        states: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, numpy::PyArray1<bool>>> {
        let x = rows::<3>(states, "states")?;
        let inner = &self.inner;
        let v: Vec<bool> = py.detach(|| {
            use rayon::prelude::*;
            x.par_iter().map(|x| inner.contains(*x)).collect()
        });
        Ok(super::arrays::bools(py, v))
    }

    /// `(n, 3)` states uniform in the set (exact; reproducible from `seed`).
    #[pyo3(signature = (n, seed=0))]
    fn sample<'py>(
        &self,
        py: Python<'py>,
        n: usize,
        seed: u64,
    ) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        let inner = &self.inner;
        let (x, _) = py.detach(|| core::sample_set(inner, n, seed, 0));
        from_rows(py, &x)
    }

    fn __repr__(&self) -> String {
        match &self.inner {
            ReachSet::Box(b) => format!("ReachSet.box({:?}, {:?})", b.lower(), b.upper()),
            ReachSet::Padded(p) => format!(
                "ReachSet(padded hull: {} vertices, epsilon={})",
                p.hull().vertices().len(),
                p.epsilon()
            ),
        }
    }
}

/// One estimated set R̄_t and what was decided on it.
#[pyclass(name = "ReachStep", module = "skillweave._core", frozen)]
pub struct PyReachStep {
    record: core::StepRecord,
    names: Vec<String>,
}

fn guard_value(g: &Option<GuardCheck>) -> Option<bool> {
    g.as_ref().map(GuardCheck::holds)
}

#[pymethods]
impl PyReachStep {
    /// `t` (0 for the input set).
    #[getter]
    fn step(&self) -> usize {
        self.record.step
    }
    /// `(K, 3)` hull vertices (physical).
    #[getter]
    fn vertices<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        from_rows(py, &self.record.set.outline_points())
    }
    /// `(K, 2)` projected polygon (physical, before the disc padding).
    #[getter]
    fn polygon<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        from_rows(py, &self.record.projection.polygon)
    }
    /// Radius of the disc padding of the projected polygon.
    #[getter]
    fn padding(&self) -> f64 {
        self.record.projection.padding
    }
    /// The set itself.
    #[getter]
    fn set(&self) -> PyReachSet {
        PyReachSet {
            inner: self.record.set.clone(),
        }
    }
    /// Region name to `"inside"`, `"disjoint"` or `"undetermined"`.
    #[getter]
    fn answers<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (name, a) in self.names.iter().zip(&self.record.checks.answers) {
            let v = match a {
                RegionAnswer::Inside => "inside",
                RegionAnswer::Disjoint => "disjoint",
                RegionAnswer::Undetermined => "undetermined",
            };
            d.set_item(name, v)?;
        }
        Ok(d)
    }
    /// Region name to the set's clearance: the distance by which the padded set misses the
    /// region inflated by the robot radius (`≤ 0`: they meet; positive for `"disjoint"`).
    #[getter]
    fn clearances<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (name, c) in self.names.iter().zip(&self.record.checks.clearances) {
            d.set_item(name, *c)?;
        }
        Ok(d)
    }
    /// Whether the set is inside the radius-shrunk workspace (`None`: not a collision here).
    #[getter]
    fn in_workspace(&self) -> Option<bool> {
        self.record.checks.in_workspace
    }
    /// Whether the stay guard holds (`None`: no self-loop).
    #[getter]
    fn stay(&self) -> Option<bool> {
        guard_value(&self.record.stay)
    }
    /// Whether the reach guard holds (`None` for the input set).
    #[getter]
    fn reach(&self) -> Option<bool> {
        guard_value(&self.record.reach)
    }
    /// Step mode: accepted / drawn candidates when sampling the previous set.
    #[getter]
    fn acceptance(&self) -> Option<f64> {
        self.record.acceptance
    }
}

/// Everything a run computed.
#[pyclass(name = "ReachResult", module = "skillweave._core", frozen)]
pub struct PyReachResult {
    result: core::ReachResult,
    names: Vec<String>,
    params: core::ReachParams,
}

fn json_to_py<'py>(py: Python<'py>, value: &impl serde::Serialize) -> PyResult<Bound<'py, PyAny>> {
    super::convert::to_py(py, value)
}

#[pymethods]
impl PyReachResult {
    /// `"segment"`, `"step"` or `"trajectory"`.
    #[getter]
    fn mode(&self) -> &'static str {
        self.result.mode.as_str()
    }
    /// Whether the transition was verified.
    #[getter]
    fn verified(&self) -> bool {
        self.result.verdict.verified()
    }
    /// H when verified, else `None`.
    #[getter]
    fn horizon(&self) -> Option<usize> {
        match self.result.verdict {
            core::Verdict::Verified { horizon } => Some(horizon),
            _ => None,
        }
    }
    /// The verdict as a dict: `kind` (`verified` | `failed` | `not_reached`) and its fields;
    /// `regions` are names.
    #[getter]
    fn verdict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let v = json_to_py(py, &self.result.verdict)?;
        if let core::Verdict::Failed { regions, .. } = &self.result.verdict {
            let names: Vec<&str> = regions
                .iter()
                .map(|&i| self.names.get(i).map(String::as_str).unwrap_or("?"))
                .collect();
            v.set_item("regions", names)?;
        }
        Ok(v)
    }
    /// The per-step records.
    #[getter]
    fn steps<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let items: Vec<PyReachStep> = self
            .result
            .steps
            .iter()
            .map(|r| PyReachStep {
                record: r.clone(),
                names: self.names.clone(),
            })
            .collect();
        PyList::new(py, items)
    }
    /// The last set computed (R̄_H when verified): the next transition's input.
    #[getter]
    fn final_set(&self) -> Option<PyReachSet> {
        self.result
            .final_set
            .clone()
            .map(|inner| PyReachSet { inner })
    }
    /// `trajectory` mode: the final `(M, 3)` particles.
    #[getter]
    fn particles<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<Option<Bound<'py, numpy::PyArray2<f64>>>> {
        self.result
            .particles
            .as_ref()
            .map(|p| from_rows(py, p))
            .transpose()
    }
    /// The probability statement as a dict (`kind`: `theorem`, `no_lipschitz_bound` or
    /// `paper_convention`). Vacuous figures are `None`, never rounded.
    #[getter]
    fn probability<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_py(py, &self.result.probability)
    }
    /// Seconds per stage: sampling, network, dynamics, hull, checks, total.
    #[getter]
    fn timings<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_py(py, &self.result.timings)
    }
    /// Region names in label order.
    #[getter]
    fn region_names(&self) -> Vec<String> {
        self.names.clone()
    }
    /// The parameters the run used (the defaults filled in).
    #[getter]
    fn params(&self) -> PyReachParams {
        PyReachParams { inner: self.params }
    }
    fn __repr__(&self) -> String {
        format!(
            "ReachResult(mode={}, verdict={:?})",
            self.mode(),
            self.result.verdict
        )
    }
}

fn make_scaling(s: (f64, f64)) -> PyResult<Scaling> {
    let s = Scaling {
        position: s.0,
        heading: s.1,
    };
    s.validate()?;
    Ok(s)
}

type GuardSpec = Vec<(Vec<String>, Vec<String>)>;

fn dnf(sc: &crate::scenario::Scenario, spec: GuardSpec) -> PyResult<Dnf> {
    let layout = sc.layout();
    let mut terms = Vec::with_capacity(spec.len());
    for (pos, neg) in spec {
        let idx = |names: Vec<String>| -> PyResult<Vec<usize>> {
            names
                .iter()
                .map(|n| layout.region_index(n).map_err(super::geometry::to_py))
                .collect()
        };
        terms.push((idx(pos)?, idx(neg)?));
    }
    Dnf::new(terms, layout.regions().len()).map_err(to_py)
}

enum Law {
    Go(core::GoToPoint),
    Constant(core::ConstantInput),
    Skill(SkillLaw),
    Shared(Arc<dyn FeedbackLaw + Send + Sync>),
}

impl Law {
    fn get(&self) -> &dyn FeedbackLaw {
        match self {
            Law::Go(g) => g,
            Law::Constant(c) => c,
            Law::Skill(s) => s,
            Law::Shared(s) => s.as_ref(),
        }
    }
}

fn skill_error(what: &str, e: PolicyError) -> PyErr {
    SkillError::new_err(format!("{what}: {e}"))
}

/// A skill as the law of `sc`'s robot: input scaling `(u1_max, u2_max)` and the Lipschitz bound
/// over the workspace; the network in `precision`.
fn skill_law(
    sc: &crate::scenario::Scenario,
    name: &str,
    skill: Arc<crate::policy::Skill>,
    precision: NetworkPrecision,
) -> PyResult<SkillLaw> {
    let [x0, x1, y0, y1] = sc.layout().workspace().bounds();
    let domain = PositionBox::new(x0, x1, y0, y1).map_err(|e| skill_error("workspace", e))?;
    let r = sc.robot();
    SkillLaw::new(name, skill, [r.u1_max, r.u2_max], &domain)
        .map(|l| l.with_precision(precision))
        .map_err(|e| skill_error(name, e))
}

/// The law argument of [`reach`]: a hand-written law, a `Skill`, a `ComposeSkill` or a skill file
/// path (loaded and checked against the scenario's hash).
fn law_of(
    py: Python<'_>,
    sc: &crate::scenario::Scenario,
    law: &Bound<'_, PyAny>,
    precision: NetworkPrecision,
) -> PyResult<Law> {
    if let Ok(g) = law.cast::<PyGoToPoint>() {
        return Ok(Law::Go(g.get().inner.clone()));
    }
    if let Ok(c) = law.cast::<PyConstantInput>() {
        return Ok(Law::Constant(c.get().inner));
    }
    if let Ok(s) = law.cast::<PySkill>() {
        let skill = s.get().inner().clone();
        let name = format!("skill for {}", skill.metadata().goal);
        return skill_law(sc, &name, skill, precision).map(Law::Skill);
    }
    if let Ok(c) = law.cast::<PyComposeSkill>() {
        return Ok(Law::Shared(c.get().inner.law_in(precision).clone()));
    }
    if let Ok(path) = law.extract::<PathBuf>() {
        let hash = sc.hash();
        let skill = py
            .detach(|| crate::policy::load_skill(&path, Some(&hash)))
            .map_err(|e| skill_file_error(format!("skill file {}: {e}", path.display())))?;
        let name = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "skill".into());
        return skill_law(sc, &name, Arc::new(skill), precision).map(Law::Skill);
    }
    Err(PyReachError::new_err(format!(
        "law must be a GoToPoint, ConstantInput, Skill, ComposeSkill or a skill file path, got {}",
        law.get_type().name()?
    )))
}

/// Decides one DFA transition with ε-RandUP (see `reach::propagate`).
///
/// `law` is a `GoToPoint`, a `ConstantInput`, a loaded `Skill` (driven with the scenario's input
/// bounds), a `ComposeSkill`, or the path of a skill file (checked against the scenario's hash; a
/// `Skill` object is taken as loaded: `load_skill(path, scenario_hash)` checks the hash at load,
/// so a skill may be tried on a variant of its scenario on purpose). A skill that does not fit
/// the scenario's robot or workspace raises `SkillError` before anything is computed. `start` is
/// a `ReachSet` or, in trajectory mode, an `(M, 3)` array of particles. Guards are DNF lists of
/// `(positive region names, negative region names)` terms; `stay=None` means no self-loop.
/// The parameters are `params` (a `ReachParams`; default: the core's) with the keyword
/// `overrides` (`num_samples`, `epsilon`, ...: the `ReachParams` fields), built and checked as
/// `ReachParams(...)` does (`ParameterError`). `progress(step, horizon, elapsed)` is called
/// before every step (the one contract of `python::progress`: `False` cancels with
/// `ReachError`, an exception cancels and is re-raised). `precision` (`"f64"` or `"f32"`) is the
/// arithmetic of a skill's network (a hand-written law ignores it); the engine refuses a network
/// not evaluated in `f64` in step mode (its finite-sample theorem needs the exact map's
/// Lipschitz bound). `lipschitz` (`"global"` or `"local"`) is the constant step mode's δ_t uses:
/// the skill's global bound, or a sound local bound over each sampled set (`docs/lipschitz.md`;
/// the result's `probability["local"]` then lists both side by side).
#[pyfunction]
#[pyo3(signature = (scenario, law, start, reach, stay=None, *, params=None, progress=None, precision="f64", lipschitz="global", **overrides))]
#[allow(clippy::too_many_arguments)]
fn reach(
    py: Python<'_>,
    scenario: &PyScenario,
    law: &Bound<'_, PyAny>,
    start: &Bound<'_, PyAny>,
    reach: GuardSpec,
    stay: Option<GuardSpec>,
    params: Option<PyRef<'_, PyReachParams>>,
    progress: Option<Py<PyAny>>,
    precision: &str,
    lipschitz: &str,
    overrides: Option<&Bound<'_, PyDict>>,
) -> PyResult<PyReachResult> {
    let sc = &scenario.inner;
    let base = params.map(|p| p.inner).unwrap_or_default();
    let params = apply_reach(base, overrides, "reach()")?;
    let source = super::options::lipschitz_of(lipschitz)?;
    let lipschitz = core::LipschitzOptions {
        source,
        ..Default::default()
    };
    let precision = precision_of(precision)?;
    let law = law_of(py, sc, law, precision)?;
    let start = if let Ok(s) = start.cast::<PyReachSet>() {
        Start::Set(s.get().inner.clone())
    } else {
        Start::Particles(rows::<3>(start, "start")?)
    };
    let reach_g = dnf(sc, reach)?;
    let stay_g = stay.map(|s| dnf(sc, s)).transpose()?;
    let names = sc.layout().region_names();
    let callback = Callback::new(progress);
    let result = super::limits::interruptible(py, || {
        let system = System {
            robot: sc.robot(),
            law: law.get(),
            layout: sc.layout(),
        };
        let transition = Transition {
            stay: stay_g.as_ref().map(|g| g as &dyn core::Guard),
            reach: &reach_g,
        };
        let mut on_step = |p: core::Progress| callback.call((p.step, p.horizon, p.elapsed));
        core::run_with(
            system,
            &start,
            transition,
            &params,
            &lipschitz,
            &mut on_step,
        )
    });
    let result = callback.finish(result)?;
    Ok(PyReachResult {
        result: result?,
        names,
        params,
    })
}

/// The ε-RandUP sample-size calculator: the smallest M giving δ ≤ `delta` for uniform sampling
/// of `set` with padding `epsilon` and Lipschitz bound `lipschitz` of the sampled map (scaled
/// coordinates); `None` when no finite M does.
#[pyfunction]
#[pyo3(signature = (set, epsilon, lipschitz, delta, scaling=(1.0, 1.0)))]
fn reach_sample_size(
    set: &PyReachSet,
    epsilon: f64,
    lipschitz: f64,
    delta: f64,
    scaling: (f64, f64),
) -> PyResult<Option<u64>> {
    if !(epsilon.is_finite() && epsilon > 0.0) {
        return Err(to_py(ReachError::param(
            "epsilon",
            "finite and > 0",
            epsilon,
        )));
    }
    if !(lipschitz.is_finite() && lipschitz >= 0.0) {
        return Err(to_py(ReachError::param(
            "lipschitz",
            "finite and >= 0",
            lipschitz,
        )));
    }
    if !(delta > 0.0 && delta < 1.0) {
        return Err(to_py(ReachError::param("delta", "in (0, 1)", delta)));
    }
    let s = match &set.inner {
        ReachSet::Padded(p) => p.scaling(),
        ReachSet::Box(_) => make_scaling(scaling)?,
    };
    Ok(core::sample_size(&set.inner, &s, epsilon, lipschitz, delta))
}

/// `(N, 3)` points to the `(K, 3)` vertices of their convex hull (robust to degenerate input).
#[pyfunction]
fn convex_hull_3d<'py>(
    py: Python<'py>,
    points: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
    let x = rows::<3>(points, "points")?;
    let h = py.detach(|| core::Hull::of_points(&x))?;
    matrix(py, h.vertices().iter().flatten().copied().collect(), 3)
}

/// Adds this module's classes and functions to the extension module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyGoToPoint>()?;
    m.add_class::<PyConstantInput>()?;
    m.add_class::<PyReachSet>()?;
    m.add_class::<PyReachStep>()?;
    m.add_class::<PyReachResult>()?;
    m.add_function(wrap_pyfunction!(reach, m)?)?;
    m.add_function(wrap_pyfunction!(reach_sample_size, m)?)?;
    m.add_function(wrap_pyfunction!(convex_hull_3d, m)?)?;
    Ok(())
}
