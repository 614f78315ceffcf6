//! Python bindings for [`crate::dfa`]: the `Dfa`, `Guard`, `ReachAvoidEdge` and `Unrolled`
//! classes, `to_dfa(formula, realisable=None, propositions=None)` and
//! `dfa_from_hoa(text, propositions=None)`. Errors map to `FormulaError` (formula problems, size
//! limits), `AutomatonError` (HOA text, naming the line), `IndexError` (bad state index) and
//! `SkillweaveError` (rendering, unrolling limit); shapes of numpy inputs raise `ShapeError`.

use std::collections::BTreeSet;
use std::path::PathBuf;

use numpy::{PyArray1, PyReadonlyArray2};
use pyo3::exceptions::PyIndexError;
use pyo3::prelude::*;
use pyo3::types::PyFrozenSet;

use super::errors::{AutomatonError, FormulaError, ShapeError, SkillweaveError};
use super::ltl::{label_from, labels_from, ltl_err, PyFormula};
use crate::dfa::{Dfa, DfaError, Guard, ReachAvoid, Unrolled};
use crate::ltl::{parse_with_propositions, Formula};

/// Maps a [`DfaError`] to its Python exception.
pub fn dfa_err(py: Python<'_>, e: DfaError) -> PyErr {
    match &e {
        DfaError::Limit(l) => super::limits::limit_err(py, l),
        DfaError::Interrupted(_) => pyo3::exceptions::PyKeyboardInterrupt::new_err("interrupted"),
        DfaError::Formula(f) => ltl_err(py, f),
        DfaError::TooManyPropositions { .. } | DfaError::TooManyStates { .. } => {
            FormulaError::new_err(e.to_string())
        }
        DfaError::StateOutOfRange { .. } => PyIndexError::new_err(e.to_string()),
        DfaError::Hoa { .. } => AutomatonError::new_err(e.to_string()),
        DfaError::UnrollTooLarge { .. }
        | DfaError::GraphvizMissing { .. }
        | DfaError::UnsupportedFormat { .. }
        | DfaError::Render { .. } => SkillweaveError::new_err(e.to_string()),
    }
}

fn frozen<'py>(py: Python<'py>, s: &BTreeSet<String>) -> PyResult<Bound<'py, PyFrozenSet>> {
    PyFrozenSet::new(py, s.iter())
}

/// A propositional edge guard, printed as a small DNF (`l1 & !l4 | l2`).
#[pyclass(name = "Guard", module = "skillweave._core", frozen)]
pub struct PyGuard {
    inner: Guard,
}

#[pymethods]
impl PyGuard {
    fn __str__(&self) -> String {
        self.inner.to_string()
    }

    fn __repr__(&self) -> String {
        format!("Guard({:?})", self.inner.to_string())
    }

    /// Whether the label (regions the robot is in) satisfies the guard; other names are ignored.
    fn holds(&self, label: &Bound<'_, PyAny>) -> PyResult<bool> {
        Ok(self.inner.holds_label(&label_from(label, "label")?))
    }

    /// (N, R) boolean region membership with columns named by `region_names` -> (N,) bool.
    fn holds_matrix<'py>(
        &self,
        py: Python<'py>,
        membership: PyReadonlyArray2<'py, bool>,
        region_names: Vec<String>,
    ) -> PyResult<Bound<'py, PyArray1<bool>>> {
        let m = membership.as_array();
        if m.ncols() != region_names.len() {
            return Err(ShapeError::new_err(format!(
                "membership has shape {:?} but {} region names were given",
                m.shape(),
                region_names.len()
            )));
        }
        let bits: Vec<Option<u32>> = region_names
            .iter()
            .map(|r| {
                self.inner
                    .props()
                    .iter()
                    .position(|p| p == r)
                    .map(|i| i as u32)
            })
            .collect();
        let m = m.to_owned();
        let g = self.inner.clone();
        let out = py.detach(move || {
            m.rows()
                .into_iter()
                .map(|row| {
                    let letter = row
                        .iter()
                        .zip(&bits)
                        .filter(|(v, b)| **v && b.is_some())
                        .fold(0u64, |l, (_, b)| l | (1u64 << b.expect("filtered")));
                    g.holds(letter)
                })
                .collect::<Vec<bool>>()
        });
        Ok(PyArray1::from_vec(py, out))
    }

    /// The DNF cubes as (positive regions, negated regions).
    #[getter]
    fn cubes<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<Vec<(Bound<'py, PyFrozenSet>, Bound<'py, PyFrozenSet>)>> {
        self.inner
            .named_cubes()
            .iter()
            .map(|(p, n)| Ok((frozen(py, p)?, frozen(py, n)?)))
            .collect()
    }

    /// Regions occurring positively (candidate skills when this is an edge guard).
    #[getter]
    fn positive<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyFrozenSet>> {
        frozen(py, &self.inner.positive_props())
    }

    /// Whether the guard is `true`.
    #[getter]
    fn is_true(&self) -> bool {
        self.inner.is_true()
    }

    /// Whether the guard is `false`.
    #[getter]
    fn is_false(&self) -> bool {
        self.inner.is_false()
    }
}

/// One reach-avoid sub-task q -> q' (paper Sec. III-B).
#[pyclass(name = "ReachAvoidEdge", module = "skillweave._core", frozen)]
pub struct PyReachAvoid {
    inner: ReachAvoid,
}

#[pymethods]
impl PyReachAvoid {
    /// The source state q.
    #[getter]
    fn source(&self) -> usize {
        self.inner.source
    }

    /// The target state q'.
    #[getter]
    fn target(&self) -> usize {
        self.inner.target
    }

    /// X_{q->q}: the self-loop guard, or None when q has no self-loop.
    #[getter]
    fn stay(&self) -> Option<PyGuard> {
        self.inner.stay.clone().map(|g| PyGuard { inner: g })
    }

    /// X_{q->q'}: the edge guard.
    #[getter]
    fn reach(&self) -> PyGuard {
        PyGuard {
            inner: self.inner.reach.clone(),
        }
    }

    /// Xi_{q->q'}: regions occurring positively in the edge guard, sorted.
    #[getter]
    fn candidates(&self) -> Vec<String> {
        self.inner.candidates.iter().cloned().collect()
    }

    /// Whether q has a self-loop.
    #[getter]
    fn has_self_loop(&self) -> bool {
        self.inner.has_self_loop()
    }

    fn __repr__(&self) -> String {
        let stay = self
            .inner
            .stay
            .as_ref()
            .map_or("None".to_string(), |g| format!("{:?}", g.to_string()));
        format!(
            "ReachAvoidEdge(q{} -> q{}, stay={stay}, reach={:?}, candidates={:?})",
            self.inner.source,
            self.inner.target,
            self.inner.reach.to_string(),
            self.inner.candidates.iter().collect::<Vec<_>>()
        )
    }
}

/// The unrolled graph D' (paper Sec. III-D, along simple paths): a tree whose node 0 replicates
/// q0 and where each node has a unique path from the root.
#[pyclass(name = "Unrolled", module = "skillweave._core", frozen)]
pub struct PyUnrolled {
    inner: Unrolled,
}

#[pymethods]
impl PyUnrolled {
    fn __len__(&self) -> usize {
        self.inner.nodes.len()
    }

    /// The DFA state each node replicates.
    #[getter]
    fn states(&self) -> Vec<usize> {
        self.inner.nodes.iter().map(|n| n.state).collect()
    }

    /// Each node's parent (None for the root).
    #[getter]
    fn parents(&self) -> Vec<Option<usize>> {
        self.inner.nodes.iter().map(|n| n.parent).collect()
    }

    /// Each node's incoming edge as an index into `Dfa.decompose()` (None for the root).
    #[getter]
    fn edges(&self) -> Vec<Option<usize>> {
        self.inner.nodes.iter().map(|n| n.edge).collect()
    }

    /// The children of `node`.
    fn children(&self, node: usize) -> PyResult<Vec<usize>> {
        self.node(node).map(|n| n.children.clone())
    }

    /// The DFA states on the path from the root to `node`.
    fn path(&self, node: usize) -> PyResult<Vec<usize>> {
        self.node(node)?;
        Ok(self.inner.path(node))
    }
}

impl PyUnrolled {
    fn node(&self, node: usize) -> PyResult<&crate::dfa::UnrolledNode> {
        self.inner.nodes.get(node).ok_or_else(|| {
            PyIndexError::new_err(format!(
                "node {node} does not exist (D' has {} nodes)",
                self.inner.nodes.len()
            ))
        })
    }
}

/// What `Dfa.__reduce__` returns: `dfa_from_hoa` and its arguments.
type Reduced<'py> = (Bound<'py, PyAny>, (String, Option<Vec<String>>));

/// A minimal DFA accepting the good prefixes of a co-safe formula (see `skillweave.ltl`).
#[pyclass(name = "Dfa", module = "skillweave._core", frozen)]
pub struct PyDfa {
    pub(crate) inner: Dfa,
    /// The propositions a label may name (given to `to_dfa`/`dfa_from_hoa` as `propositions`):
    /// a label naming another one is refused. `None`: any name, those not read are ignored.
    pub(crate) known: Option<Vec<String>>,
}

/// `FormulaError` when `label` names a proposition outside `known`.
pub(crate) fn check_known(label: &BTreeSet<String>, known: &[String], what: &str) -> PyResult<()> {
    match label.iter().find(|n| !known.contains(n)) {
        None => Ok(()),
        Some(n) => Err(FormulaError::new_err(format!(
            "{what} names unknown proposition {n:?} (known: {})",
            known.join(", ")
        ))),
    }
}

impl PyDfa {
    /// Checks a label against the known propositions, when there are any.
    fn check_label(&self, label: &BTreeSet<String>, what: &str) -> PyResult<()> {
        match &self.known {
            Some(k) => check_known(label, k, what),
            None => Ok(()),
        }
    }
}

#[pymethods]
impl PyDfa {
    /// Pickling: an unpruned DFA travels as its HOA text (read back by `dfa_from_hoa`, which
    /// gives the same minimal automaton); a pruned one (edges removed) cannot be written as HOA
    /// faithfully and raises `TypeError`: pickle the formula and the realisable labels instead.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Reduced<'py>> {
        if self.inner.is_pruned() {
            return Err(pyo3::exceptions::PyTypeError::new_err(
                "a pruned Dfa cannot be pickled; pickle its formula and realisable labels and \
                 translate again",
            ));
        }
        let text = self.inner.to_hoa(None, None).map_err(|e| dfa_err(py, e))?;
        let f = py.import("skillweave._core")?.getattr("dfa_from_hoa")?;
        Ok((f, (text, self.known.clone())))
    }

    /// A Dfa is immutable: a copy is the object itself.
    fn __copy__(slf: Py<Self>) -> Py<Self> {
        slf
    }

    /// A Dfa is immutable: a deep copy is the object itself.
    fn __deepcopy__(slf: Py<Self>, _memo: &Bound<'_, PyAny>) -> Py<Self> {
        slf
    }

    fn __repr__(&self) -> String {
        format!(
            "Dfa(states={}, initial={}, accepting={:?}, sink={}, propositions={:?}{})",
            self.inner.num_states(),
            self.inner.initial(),
            self.inner.accepting_states(),
            self.inner
                .sink()
                .map_or("None".to_string(), |s| s.to_string()),
            self.inner.props(),
            if self.inner.is_pruned() {
                ", pruned"
            } else {
                ""
            }
        )
    }

    /// The states, 0..n.
    #[getter]
    fn states(&self) -> Vec<usize> {
        (0..self.inner.num_states()).collect()
    }

    /// Number of states.
    #[getter]
    fn num_states(&self) -> usize {
        self.inner.num_states()
    }

    /// The initial state.
    #[getter]
    fn initial(&self) -> usize {
        self.inner.initial()
    }

    /// The accepting states (one, or none for an unsatisfiable formula).
    #[getter]
    fn accepting(&self) -> Vec<usize> {
        self.inner.accepting_states()
    }

    /// The rejecting sink, or None.
    #[getter]
    fn sink(&self) -> Option<usize> {
        self.inner.sink()
    }

    /// The propositions (letter bit i is propositions[i]).
    #[getter]
    fn propositions(&self) -> Vec<String> {
        self.inner.props().to_vec()
    }

    /// Whether an accepting state is reachable from q (pruning can leave dead states).
    fn is_live(&self, q: usize) -> bool {
        self.inner.is_live(q)
    }

    /// Whether infeasible edges were pruned (then the DFA is not complete).
    #[getter]
    fn is_pruned(&self) -> bool {
        self.inner.is_pruned()
    }

    /// Every edge as (source, target, guard text).
    fn transitions(&self) -> Vec<(usize, usize, String)> {
        self.inner
            .transitions()
            .into_iter()
            .map(|(s, t, g)| (s, t, g.to_string()))
            .collect()
    }

    /// The guard of the edge source -> target, or None.
    fn guard(&self, py: Python<'_>, source: usize, target: usize) -> PyResult<Option<PyGuard>> {
        let g = self
            .inner
            .guard(source, target)
            .map_err(|e| dfa_err(py, e))?;
        Ok(g.map(|g| PyGuard { inner: g.clone() }))
    }

    /// The successors R_q of state q.
    fn successors(&self, py: Python<'_>, q: usize) -> PyResult<Vec<usize>> {
        self.inner.successors(q).map_err(|e| dfa_err(py, e))
    }

    /// Whether the word (a list of labels, each a set of region names) is a good prefix.
    fn accepts(&self, word: &Bound<'_, PyAny>) -> PyResult<bool> {
        let w = labels_from(word, "word")?;
        for (i, l) in w.iter().enumerate() {
            self.check_label(l, &format!("word[{i}]"))?;
        }
        Ok(self.inner.accepts_labels(&w))
    }

    /// The successor of q under a label, or None when a pruned DFA has no edge for it.
    fn step(&self, py: Python<'_>, q: usize, label: &Bound<'_, PyAny>) -> PyResult<Option<usize>> {
        let l = label_from(label, "label")?;
        self.check_label(&l, "label")?;
        let letter = self.inner.letter(l.iter().map(String::as_str));
        self.inner.step(q, letter).map_err(|e| dfa_err(py, e))
    }

    /// This DFA without the edges no realisable label enables (and the unreachable states).
    fn prune(&self, py: Python<'_>, realisable: &Bound<'_, PyAny>) -> PyResult<PyDfa> {
        let labels = labels_from(realisable, "realisable")?;
        for (i, l) in labels.iter().enumerate() {
            self.check_label(l, &format!("realisable[{i}]"))?;
        }
        Ok(PyDfa {
            inner: py.detach(|| self.inner.prune(&labels)),
            known: self.known.clone(),
        })
    }

    /// The reach-avoid edges (q, q') with q' != q and acceptance still reachable from q'.
    fn decompose(&self) -> Vec<PyReachAvoid> {
        self.inner
            .decompose()
            .into_iter()
            .map(|r| PyReachAvoid { inner: r })
            .collect()
    }

    /// The unrolled graph D' (along simple paths), at most `limit` nodes.
    #[pyo3(signature = (limit=crate::dfa::unroll::DEFAULT_UNROLL_LIMIT))]
    fn unroll(&self, py: Python<'_>, limit: usize) -> PyResult<PyUnrolled> {
        let u = py
            .detach(|| self.inner.unroll(limit))
            .map_err(|e| dfa_err(py, e))?;
        Ok(PyUnrolled { inner: u })
    }

    /// Graphviz DOT text.
    fn to_dot(&self) -> String {
        self.inner.to_dot()
    }

    /// HOA v1 text (state-based Büchi acceptance, explicit labels); `propositions` is the AP
    /// list (a superset of the DFA's, e.g. a scenario's regions), `name` the `name:` header.
    #[pyo3(signature = (propositions=None, name=None))]
    fn to_hoa(
        &self,
        py: Python<'_>,
        propositions: Option<Vec<String>>,
        name: Option<String>,
    ) -> PyResult<String> {
        self.inner
            .to_hoa(propositions.as_deref(), name.as_deref())
            .map_err(|e| dfa_err(py, e))
    }

    /// Draws the DFA to `path` (.png, .svg, .pdf via Graphviz `dot`, or .dot text).
    fn render(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        py.detach(|| self.inner.render(&path))
            .map_err(|e| dfa_err(py, e))
    }
}

/// Parses (if given text) and translates a formula; see `Formula.to_dfa`.
#[pyfunction]
#[pyo3(signature = (formula, realisable=None, propositions=None))]
fn to_dfa(
    py: Python<'_>,
    formula: &Bound<'_, PyAny>,
    realisable: Option<&Bound<'_, PyAny>>,
    propositions: Option<Vec<String>>,
) -> PyResult<PyDfa> {
    if let Ok(f) = formula.cast::<PyFormula>() {
        let f = f.get();
        if let Some(known) = &propositions {
            // Re-check the propositions of an already parsed formula.
            parse_with_propositions(&f.inner.to_string(), known).map_err(|e| ltl_err(py, &e))?;
        }
        return f.dfa(py, realisable, propositions);
    }
    let text: String = formula.extract()?;
    let parsed = match &propositions {
        Some(known) => parse_with_propositions(&text, known),
        None => Formula::parse(&text),
    }
    .map_err(|e| ltl_err(py, &e))?;
    PyFormula::new(parsed).dfa(py, realisable, propositions)
}

/// Reads a deterministic HOA v1 automaton (terminal state-based acceptance, explicit labels;
/// completed with a sink) as its minimal DFA; with `propositions`, every AP must be one of them.
#[pyfunction]
#[pyo3(signature = (text, propositions=None))]
fn dfa_from_hoa(py: Python<'_>, text: &str, propositions: Option<Vec<String>>) -> PyResult<PyDfa> {
    let inner = py
        .detach(|| Dfa::from_hoa(text, propositions.as_deref()))
        .map_err(|e| dfa_err(py, e))?;
    Ok(PyDfa {
        inner,
        known: propositions,
    })
}

/// Adds this module's classes and functions to the extension module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(dfa_from_hoa, m)?)?;
    m.add_class::<PyDfa>()?;
    m.add_class::<PyGuard>()?;
    m.add_class::<PyReachAvoid>()?;
    m.add_class::<PyUnrolled>()?;
    m.add_function(wrap_pyfunction!(to_dfa, m)?)?;
    Ok(())
}
