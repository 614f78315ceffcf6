//! The pyo3 binding layer: thin conversions between numpy/Python values and the core, the GIL
//! released around every batch computation, and each core error mapped to a typed Python exception.
//! One file per core module; this file only assembles the `skillweave._core` extension module.

use pyo3::prelude::*;

pub mod arrays;
pub mod certificate;
pub mod compose;
pub mod convert;
pub mod dfa;
pub mod dynamics;
pub mod envcore;
pub mod errors;
pub mod geometry;
pub mod limits;
pub mod ltl;
pub mod monitor;
pub mod observation;
pub mod options;
pub mod policy;
pub mod progress;
pub mod proof;
pub mod reach;
pub mod scenario;
pub mod slip;

/// The compiled extension module, imported as `skillweave._core`.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    errors::register(m)?;
    limits::register(m)?;
    dynamics::register(m)?;
    geometry::register(m)?;
    scenario::register(m)?;
    observation::register(m)?;
    envcore::register(m)?;
    ltl::register(m)?;
    dfa::register(m)?;
    policy::register(m)?;
    proof::register(m)?;
    options::register(m)?;
    reach::register(m)?;
    slip::register(m)?;
    monitor::register(m)?;
    compose::register(m)?;
    certificate::register(m)?;
    Ok(())
}
