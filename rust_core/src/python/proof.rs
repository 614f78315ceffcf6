//! Python bindings for [`crate::proof`]: `prove_strategy` (a chain of legs proven on pieces,
//! the GIL released) and `proof_step` (one closed-loop step of a box piece: the enclosure the
//! NumPy cross-check compares with). Proof errors raise `VerificationError`.

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use super::errors::{ProofUnsupportedError, VerificationError};
use super::policy::PySkill;
use super::scenario::PyScenario;
use crate::proof::{
    self, NamedLeg, Piece, ProofError, ProofOptions, ProofVerdict, ProvableSkill, StageTimes,
    Symbol,
};
use crate::reach::BoxSet;

fn to_py(e: ProofError) -> PyErr {
    match e {
        e @ ProofError::NoRelaxation { .. } => ProofUnsupportedError::new_err(e.to_string()),
        e => VerificationError::new_err(e.to_string()),
    }
}

impl From<ProofError> for PyErr {
    fn from(e: ProofError) -> Self {
        to_py(e)
    }
}

type Guard = Vec<(Vec<String>, Vec<String>)>;

fn times<'py>(py: Python<'py>, t: &StageTimes) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("observation", t.observation)?;
    d.set_item("network", t.network)?;
    d.set_item("dynamics", t.dynamics)?;
    d.set_item("piece", t.piece)?;
    d.set_item("guards", t.guards)?;
    Ok(d)
}

fn piece<'py>(py: Python<'py>, p: &Piece) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("centre", p.centre.to_vec())?;
    d.set_item(
        "gens",
        p.gens.iter().map(|g| g.to_vec()).collect::<Vec<_>>(),
    )?;
    let tags: Vec<(String, i64, i64)> = p
        .tags
        .iter()
        .map(|t| match t {
            Symbol::Start(i) => ("start".to_string(), -1, *i as i64),
            Symbol::Noise { step, dim } => ("noise".to_string(), *step as i64, *dim as i64),
            Symbol::Error => ("error".to_string(), -1, -1),
        })
        .collect();
    d.set_item("tags", tags)?;
    d.set_item("rb", p.rb.to_vec())?;
    d.set_item("start_mid", p.start_mid.to_vec())?;
    d.set_item("start_half", p.start_half.to_vec())?;
    Ok(d)
}

/// Proves a chain of legs of `scenario` from the box `initial = (lower, upper)`: leg `k` is
/// `(skill index, reach guard, stay guard, max_steps)` with guards as `(positive, negative)`
/// region-name terms; `grid`, `max_pieces` and `max_errors` default to the engine's
/// (`ProofOptions::default`). Returns a dict: `verdict` (`proven` / `failed`), `failure` (`leg`,
/// `step`, `reason`) or None, `legs` (per leg: `skill`, `horizon`, `splits`, `seconds`,
/// `times`, `steps` with `pieces`, `lower`, `upper`, `max_piece_width`, `straddling`,
/// `reached`), `seconds`, and with `record` the pieces per leg and step (`tubes`).
#[pyfunction]
#[pyo3(signature = (scenario, skills, initial, legs, *, noise=None, grid=None, max_pieces=None, max_errors=None, record=false))]
#[allow(clippy::too_many_arguments)]
fn prove_strategy<'py>(
    py: Python<'py>,
    scenario: &PyScenario,
    skills: Vec<PyRef<'py, PySkill>>,
    initial: ([f64; 3], [f64; 3]),
    legs: Vec<(usize, Guard, Guard, usize)>,
    noise: Option<f64>,
    grid: Option<(usize, usize, usize)>,
    max_pieces: Option<usize>,
    max_errors: Option<usize>,
    record: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let sc = scenario.inner.clone();
    let arcs: Vec<_> = skills.iter().map(|s| s.inner().clone()).collect();
    let x0 = BoxSet::new(initial.0, initial.1)
        .map_err(|e| VerificationError::new_err(format!("initial: {e}")))?;
    let named: Vec<NamedLeg> = legs
        .into_iter()
        .map(|(skill, reach, stay, max_steps)| NamedLeg {
            skill,
            reach,
            stay,
            max_steps,
        })
        .collect();
    let defaults = ProofOptions::default();
    let opts = ProofOptions {
        noise: noise.unwrap_or(sc.robot().noise_bound),
        grid: grid.map_or(defaults.grid, |g| [g.0, g.1, g.2]),
        max_pieces: max_pieces.unwrap_or(defaults.max_pieces),
        max_errors: max_errors.unwrap_or(defaults.max_errors),
        record,
    };
    let rep = py.detach(move || {
        let refs: Vec<&crate::policy::Skill> = arcs.iter().map(|a| a.as_ref()).collect();
        proof::prove_strategy(&sc, &refs, &x0, &named, &opts)
    })?;
    let out = PyDict::new(py);
    match &rep.verdict {
        ProofVerdict::Proven => {
            out.set_item("verdict", "proven")?;
            out.set_item("failure", py.None())?;
        }
        ProofVerdict::Failed { leg, step, reason } => {
            out.set_item("verdict", "failed")?;
            let f = PyDict::new(py);
            f.set_item("leg", leg)?;
            f.set_item("step", step)?;
            f.set_item("reason", reason)?;
            out.set_item("failure", f)?;
        }
    }
    let legs = PyList::empty(py);
    for l in &rep.legs {
        let d = PyDict::new(py);
        d.set_item("leg", l.leg)?;
        d.set_item("skill", &l.skill)?;
        d.set_item("horizon", l.horizon)?;
        d.set_item("splits", l.splits)?;
        d.set_item("seconds", l.seconds)?;
        d.set_item("times", times(py, &l.times)?)?;
        let steps = PyList::empty(py);
        for s in &l.steps {
            let e = PyDict::new(py);
            e.set_item("step", s.step)?;
            e.set_item("pieces", s.pieces)?;
            e.set_item("lower", s.lower.to_vec())?;
            e.set_item("upper", s.upper.to_vec())?;
            e.set_item("max_piece_width", s.max_piece_width.to_vec())?;
            e.set_item("straddling", s.straddling)?;
            e.set_item("reached", s.reached)?;
            steps.append(e)?;
        }
        d.set_item("steps", steps)?;
        legs.append(d)?;
    }
    out.set_item("legs", legs)?;
    out.set_item("seconds", rep.seconds)?;
    if record {
        let tubes = PyList::empty(py);
        for leg in &rep.tubes {
            let steps = PyList::empty(py);
            for pieces in leg {
                let ps = PyList::empty(py);
                for p in pieces {
                    ps.append(piece(py, p)?)?;
                }
                steps.append(ps)?;
            }
            tubes.append(steps)?;
        }
        out.set_item("tubes", tubes)?;
    }
    Ok(out)
}

/// One closed-loop step of the box piece `[lower, upper]` under `skill` on `scenario`'s robot,
/// noise `noise` per component: the next piece as a dict (`centre`, `gens`, `tags`, `rb`, and its
/// interval hull `lower`, `upper`).
#[pyfunction]
#[pyo3(signature = (scenario, skill, lower, upper, noise=0.0))]
fn proof_step<'py>(
    py: Python<'py>,
    scenario: &PyScenario,
    skill: &PySkill,
    lower: [f64; 3],
    upper: [f64; 3],
    noise: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let prov = ProvableSkill::new(skill.inner(), scenario.inner.robot())?;
    let mut t = StageTimes::default();
    let next = Piece::from_box(lower, upper).step(&prov, noise, 1, usize::MAX, &mut t);
    let d = piece(py, &next)?;
    let (lo, hi) = next.hull();
    d.set_item("lower", lo.to_vec())?;
    d.set_item("upper", hi.to_vec())?;
    d.set_item("straddling", next.straddling)?;
    Ok(d)
}

/// Registers the functions.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(prove_strategy, m)?)?;
    m.add_function(wrap_pyfunction!(proof_step, m)?)?;
    Ok(())
}
