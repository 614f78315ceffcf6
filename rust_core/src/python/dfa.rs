//! Python bindings for [`crate::dfa`] (placeholder until the module's issue lands).

use pyo3::prelude::*;

/// Adds this module's classes and functions to the extension module.
pub fn register(_m: &Bound<'_, PyModule>) -> PyResult<()> {
    Ok(())
}
