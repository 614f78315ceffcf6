//! Python face of [`crate::limits`]: the `LimitError` exception (a size over its limit, with
//! `parameter`, `value` and `limit` attributes), `set_limits` / `get_limits`, the mapping of a
//! core error whose cause is a limit or an interrupt to `LimitError` / `KeyboardInterrupt`, and
//! [`interruptible`], which runs a long computation off the calling thread (GIL released) while
//! the calling thread polls Python's signal handlers and raises the core's interrupt flag on
//! Ctrl-C.

use std::sync::{Condvar, Mutex};
use std::time::Duration;

use pyo3::create_exception;
use pyo3::exceptions::{
    PyFileNotFoundError, PyIsADirectoryError, PyKeyboardInterrupt, PyOSError, PyPermissionError,
};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::errors::SkillweaveError;
use crate::limits::{self, interrupt, Interrupted};

create_exception!(
    _core,
    LimitError,
    SkillweaveError,
    "A size (samples, rollouts, environments, horizon, automaton work, regions, vertices, file \
     size) is over its limit; refused before any work. Attributes: parameter, value, limit."
);

/// Stack of the worker thread of [`interruptible`].
const WORKER_STACK: usize = 64 << 20;

create_exception!(
    _core,
    InputFileError,
    SkillweaveError,
    "An input file is not a regular file (a device, FIFO, socket or directory), is larger than \
     its size cap, or is not UTF-8 text."
);

/// How often the calling thread looks for a pending signal.
const POLL: Duration = Duration::from_millis(20);

/// The `LimitError` for a core limit error, with its attributes set.
pub(crate) fn limit_err(py: Python<'_>, e: &limits::LimitError) -> PyErr {
    let err = LimitError::new_err(e.to_string());
    let v = err.value(py);
    // Setting attributes on a fresh exception cannot fail in practice; the message has it all.
    let _ = v.setattr("parameter", e.parameter.clone());
    let _ = v.setattr("value", e.value);
    let _ = v.setattr("limit", e.limit);
    err
}

/// `LimitError` or `KeyboardInterrupt` when `e` or one of its sources is a limit or an interrupt.
pub(crate) fn special(py: Python<'_>, e: &(dyn std::error::Error + 'static)) -> Option<PyErr> {
    let mut cur = Some(e);
    while let Some(x) = cur {
        if let Some(l) = x.downcast_ref::<limits::LimitError>() {
            return Some(limit_err(py, l));
        }
        if x.downcast_ref::<Interrupted>().is_some() {
            return Some(PyKeyboardInterrupt::new_err("interrupted"));
        }
        cur = x.source();
    }
    None
}

/// Runs `f` on a worker thread with the GIL released; meanwhile the calling thread checks for
/// pending Python signals every 20 ms. A signal handler that raises (Ctrl-C: `KeyboardInterrupt`)
/// sets the core's interrupt flag, the computation stops at its next check, and the handler's
/// exception is returned (the computation's result, partial or not, is dropped).
pub(crate) fn interruptible<T, F>(py: Python<'_>, f: F) -> PyResult<T>
where
    F: FnOnce() -> T + Send,
    T: Send,
{
    let _active = interrupt::Active::new();
    let done = (Mutex::new(false), Condvar::new());
    std::thread::scope(|scope| {
        // A large stack: the formula passes recurse over trees up to `ltl::MAX_HEIGHT` high.
        let handle = std::thread::Builder::new()
            .stack_size(WORKER_STACK)
            .spawn_scoped(scope, || {
                let r = f();
                let (m, c) = &done;
                *m.lock().unwrap_or_else(|p| p.into_inner()) = true;
                c.notify_all();
                r
            })
            .map_err(|e| PyOSError::new_err(format!("cannot start a worker thread: {e}")))?;
        let mut signal: Option<PyErr> = None;
        loop {
            let finished = py.detach(|| {
                let (m, c) = &done;
                let g = m.lock().unwrap_or_else(|p| p.into_inner());
                let (g, _) = c
                    .wait_timeout_while(g, POLL, |d| !*d)
                    .unwrap_or_else(|p| p.into_inner());
                *g
            });
            if finished {
                break;
            }
            if signal.is_none() {
                if let Err(e) = py.check_signals() {
                    interrupt::request();
                    signal = Some(e);
                }
            }
        }
        let r = handle
            .join()
            .unwrap_or_else(|p| std::panic::resume_unwind(p));
        match signal {
            Some(e) => Err(e),
            None => Ok(r),
        }
    })
}

/// The Python exception for a file that was not read.
pub(crate) fn file_err(e: &limits::FileError) -> PyErr {
    use std::io::ErrorKind;
    let m = e.to_string();
    match e {
        limits::FileError::Io { kind, .. } => match kind {
            ErrorKind::NotFound => PyFileNotFoundError::new_err(m),
            ErrorKind::PermissionDenied => PyPermissionError::new_err(m),
            ErrorKind::IsADirectory => PyIsADirectoryError::new_err(m),
            _ => PyOSError::new_err(m),
        },
        _ => InputFileError::new_err(m),
    }
}

/// What an input file holds, which sets its size cap.
fn input_cap(what: &str) -> PyResult<u64> {
    Ok(match what {
        "scenario" => limits::MAX_SCENARIO_BYTES,
        "certificate" => limits::MAX_CERTIFICATE_BYTES,
        "automaton" => limits::MAX_AUTOMATON_BYTES,
        "skill" => limits::MAX_SKILL_BYTES,
        other => {
            return Err(SkillweaveError::new_err(format!(
                "unknown input kind {other:?} (scenario, certificate, automaton, skill)"
            )))
        }
    })
}

/// Reads an input file as text: a regular file only (a device, FIFO or directory raises
/// `InputFileError` before it is opened), at most the size cap of `what` (`"scenario"`,
/// `"certificate"`, `"automaton"`, `"skill"`), UTF-8; OS errors raise the matching `OSError`.
#[pyfunction]
fn read_input(py: Python<'_>, path: std::path::PathBuf, what: &str) -> PyResult<String> {
    let cap = input_cap(what)?;
    let label = format!("{what} file");
    py.detach(|| limits::read_regular_text(&path, &label, cap))
        .map_err(|e| file_err(&e))
}

/// Sets the process-wide limits: `max_memory` (bytes, or text such as `"32G"`) and
/// `max_dfa_work` (letters evaluated during one automaton construction); `None` leaves a limit
/// as it is, `"default"` restores its default.
#[pyfunction]
#[pyo3(signature = (*, max_memory=None, max_dfa_work=None))]
fn set_limits(
    max_memory: Option<&Bound<'_, PyAny>>,
    max_dfa_work: Option<&Bound<'_, PyAny>>,
) -> PyResult<()> {
    let memory = max_memory
        .map(|v| amount(v, "max_memory", true))
        .transpose()?;
    let work = max_dfa_work
        .map(|v| amount(v, "max_dfa_work", false))
        .transpose()?;
    if let Some(m) = memory {
        limits::set_max_memory(m);
    }
    if let Some(w) = work {
        limits::set_max_dfa_work(w);
    }
    Ok(())
}

/// A positive amount (`Some`), or `"default"` (`None`).
fn amount(v: &Bound<'_, PyAny>, name: &str, suffixes: bool) -> PyResult<Option<u64>> {
    let bad = || {
        SkillweaveError::new_err(format!(
            "{name} must be a positive integer{} or \"default\", got {v}",
            if suffixes {
                " (bytes) or text like \"32G\""
            } else {
                ""
            }
        ))
    };
    if v.is_instance_of::<pyo3::types::PyBool>() {
        return Err(bad());
    }
    if let Ok(n) = v.extract::<u64>() {
        return if n >= 1 { Ok(Some(n)) } else { Err(bad()) };
    }
    let text: String = v.extract().map_err(|_| bad())?;
    if text == "default" {
        return Ok(None);
    }
    if suffixes {
        limits::memory::parse_bytes(&text).map(Some).ok_or_else(bad)
    } else {
        Err(bad())
    }
}

/// The current limits as a dict (`max_memory` in bytes, `max_dfa_work` in letters, and the fixed
/// limits).
#[pyfunction]
fn get_limits(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("max_memory", limits::max_memory())?;
    d.set_item("max_dfa_work", limits::max_dfa_work())?;
    for (k, v) in limits::FIXED {
        d.set_item(*k, *v)?;
    }
    Ok(d)
}

/// Adds `LimitError`, `set_limits` and `get_limits`.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("LimitError", m.py().get_type::<LimitError>())?;
    m.add("InputFileError", m.py().get_type::<InputFileError>())?;
    m.add_function(wrap_pyfunction!(read_input, m)?)?;
    m.add_function(wrap_pyfunction!(set_limits, m)?)?;
    m.add_function(wrap_pyfunction!(get_limits, m)?)?;
    Ok(())
}
