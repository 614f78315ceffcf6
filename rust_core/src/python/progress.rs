//! The one progress adapter of the binding layer: every long call (`reach`, `Verifier.verify`,
//! `check_certificate`, `rollout_certificate`) reports progress through a [`Callback`] with one
//! contract: the callback returning `False` cancels the work; an exception it raises cancels the
//! work and is re-raised once the work has stopped ([`Callback::finish`]); anything else
//! (`None`, `True`, another value) goes on.

use std::sync::Mutex;

use pyo3::prelude::*;

/// A Python progress callback (or none), with the first exception it raised.
pub(crate) struct Callback {
    callback: Option<Py<PyAny>>,
    error: Mutex<Option<PyErr>>,
}

impl Callback {
    /// Wraps `callback` (`None`: no progress reported).
    pub(crate) fn new(callback: Option<Py<PyAny>>) -> Self {
        Self {
            callback,
            error: Mutex::new(None),
        }
    }

    /// Calls the callback with `args` (the GIL taken briefly); `false` cancels the work.
    pub(crate) fn call<A>(&self, args: A) -> bool
    where
        A: for<'py> pyo3::call::PyCallArgs<'py>,
    {
        let Some(cb) = &self.callback else {
            return true;
        };
        Python::attach(|py| match cb.bind(py).call1(args) {
            Ok(v) => v.is_none() || v.is_truthy().unwrap_or(true),
            Err(e) => {
                let mut slot = self.error.lock().unwrap_or_else(|p| p.into_inner());
                if slot.is_none() {
                    *slot = Some(e);
                }
                false
            }
        })
    }

    /// The callback's exception when it raised one (the work's own result, a cancellation,
    /// is dropped), else `result`.
    pub(crate) fn finish<T>(self, result: PyResult<T>) -> PyResult<T> {
        match self.error.into_inner().unwrap_or_else(|p| p.into_inner()) {
            Some(e) => Err(e),
            None => result,
        }
    }
}
