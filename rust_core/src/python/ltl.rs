//! Python bindings for [`crate::ltl`]: `parse(text, propositions=None) -> Formula` and the
//! `Formula` class. Every [`LtlError`] becomes a `FormulaError` whose `span` attribute is the
//! (start, end) byte range of the offending text.

use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::PyString;
use std::collections::BTreeSet;

use super::dfa::{dfa_err, PyDfa};
use super::errors::FormulaError;
use crate::dfa::Dfa;
use crate::ltl::{parse_with_propositions, CoSafe, Formula, LtlError};

/// A `FormulaError` carrying the message and a `span` attribute.
pub fn ltl_err(py: Python<'_>, e: &LtlError) -> PyErr {
    let err = FormulaError::new_err(e.to_string());
    if let Some(span) = e.span() {
        // Attribute setting on a fresh exception instance cannot fail in practice; if it does,
        // the exception still carries the full message.
        let _ = err.value(py).setattr("span", (span.start, span.end));
    }
    err
}

/// Reads a sequence of labels (each an iterable of region names, not a bare string).
pub fn labels_from(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<BTreeSet<String>>> {
    obj.try_iter()?
        .enumerate()
        .map(|(i, item)| label_from(&item?, &format!("{what}[{i}]")))
        .collect()
}

/// Reads one label: an iterable of region names (a bare string is refused, it is a typo).
pub fn label_from(item: &Bound<'_, PyAny>, what: &str) -> PyResult<BTreeSet<String>> {
    if item.is_instance_of::<PyString>() {
        return Err(PyTypeError::new_err(format!(
            "{what} is the string {:?}; a label is a set of region names, e.g. {{\"l1\"}}",
            item.extract::<String>()?
        )));
    }
    let mut label = BTreeSet::new();
    for name in item.try_iter()? {
        let name = name?;
        let s: String = name.extract().map_err(|_| {
            PyTypeError::new_err(format!("{what} holds a non-string region name {name}"))
        })?;
        label.insert(s);
    }
    Ok(label)
}

/// A parsed LTL formula (Spot syntax or the paper's Unicode notation).
#[pyclass(name = "Formula", module = "skillweave._core", frozen)]
pub struct PyFormula {
    pub(crate) inner: Formula,
    pub(crate) cosafe: Result<CoSafe, LtlError>,
}

impl PyFormula {
    pub(crate) fn new(inner: Formula) -> Self {
        let cosafe = CoSafe::new(&inner);
        PyFormula { inner, cosafe }
    }

    /// Translates (GIL released), then prunes to `realisable` when given.
    pub(crate) fn dfa(
        &self,
        py: Python<'_>,
        realisable: Option<&Bound<'_, PyAny>>,
        known: Option<Vec<String>>,
    ) -> PyResult<PyDfa> {
        let cs = self.cosafe.as_ref().map_err(|e| ltl_err(py, e))?;
        let labels = realisable
            .map(|r| labels_from(r, "realisable"))
            .transpose()?;
        if let (Some(labels), Some(known)) = (&labels, &known) {
            for (i, l) in labels.iter().enumerate() {
                super::dfa::check_known(l, known, &format!("realisable[{i}]"))?;
            }
        }
        let d = super::limits::interruptible(py, || -> Result<Dfa, crate::dfa::DfaError> {
            let d = Dfa::from_cosafe(cs)?;
            Ok(match &labels {
                Some(l) => d.prune(l),
                None => d,
            })
        })?;
        Ok(PyDfa {
            inner: d.map_err(|e| dfa_err(py, e))?,
            known,
        })
    }
}

#[pymethods]
impl PyFormula {
    /// Pickling: a formula travels as its text (`parse`).
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        let f = py.import("skillweave._core")?.getattr("parse")?;
        Ok((f, (self.inner.to_string(),)))
    }

    /// A Formula is immutable: a copy is the object itself.
    fn __copy__(slf: Py<Self>) -> Py<Self> {
        slf
    }

    /// A Formula is immutable: a deep copy is the object itself.
    fn __deepcopy__(slf: Py<Self>, _memo: &Bound<'_, PyAny>) -> Py<Self> {
        slf
    }

    fn __str__(&self) -> String {
        self.inner.to_string()
    }

    fn __repr__(&self) -> String {
        format!("Formula({:?})", self.inner.to_string())
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .cast::<PyFormula>()
            .is_ok_and(|o| o.get().inner == self.inner)
    }

    fn __hash__(&self) -> u64 {
        use std::hash::{Hash, Hasher};
        let mut h = std::collections::hash_map::DefaultHasher::new();
        self.inner.hash(&mut h);
        h.finish()
    }

    /// Whether the formula is syntactically co-safe (a guarantee formula).
    #[getter]
    fn is_cosafe(&self) -> bool {
        self.cosafe.is_ok()
    }

    /// Why the formula is not co-safe (the message `to_dfa` would raise), or None.
    #[getter]
    fn cosafety_error(&self) -> Option<String> {
        self.cosafe.as_ref().err().map(|e| e.to_string())
    }

    /// The atomic propositions, sorted (letter bit i of the DFA is propositions[i]).
    #[getter]
    fn propositions(&self) -> Vec<String> {
        self.inner.propositions().into_iter().collect()
    }

    /// The negation normal form (raises FormulaError when not co-safe).
    fn nnf(&self, py: Python<'_>) -> PyResult<String> {
        let cs = self.cosafe.as_ref().map_err(|e| ltl_err(py, e))?;
        Ok(cs.to_formula().to_string())
    }

    /// The minimal good-prefix DFA, pruned to the realisable labels when given.
    #[pyo3(signature = (realisable=None))]
    fn to_dfa(&self, py: Python<'_>, realisable: Option<&Bound<'_, PyAny>>) -> PyResult<PyDfa> {
        self.dfa(py, realisable, None)
    }
}

/// Parses `text`; with `propositions`, every proposition must be one of them.
#[pyfunction]
#[pyo3(signature = (text, propositions=None))]
fn parse(py: Python<'_>, text: &str, propositions: Option<Vec<String>>) -> PyResult<PyFormula> {
    let f = match propositions {
        Some(known) => parse_with_propositions(text, &known),
        None => Formula::parse(text),
    };
    Ok(PyFormula::new(f.map_err(|e| ltl_err(py, &e))?))
}

/// Adds this module's classes and functions to the extension module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyFormula>()?;
    m.add_function(wrap_pyfunction!(parse, m)?)?;
    Ok(())
}
