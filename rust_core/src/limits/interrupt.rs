//! The process-wide interrupt flag. Long loops (automaton construction, reachability, searches,
//! rollouts) call [`check_interrupt`] at least every few milliseconds of work; the Python binding
//! sets the flag with [`request`] when Ctrl-C arrives (the core never calls Python). The flag is
//! cleared when the last computation that was running under an [`Active`] guard ends, so an
//! interrupt stops every computation of the process, as Ctrl-C does.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use thiserror::Error;

static REQUESTED: AtomicBool = AtomicBool::new(false);
static ACTIVE: AtomicUsize = AtomicUsize::new(0);

/// A computation stopped by an interrupt.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Error)]
#[error("interrupted")]
pub struct Interrupted;

/// Whether an interrupt is pending.
#[inline]
pub fn requested() -> bool {
    REQUESTED.load(Ordering::Relaxed)
}

/// `Err(Interrupted)` when an interrupt is pending.
#[inline]
pub fn check_interrupt() -> Result<(), Interrupted> {
    if requested() {
        Err(Interrupted)
    } else {
        Ok(())
    }
}

/// Asks every running computation to stop.
pub fn request() {
    REQUESTED.store(true, Ordering::SeqCst);
}

/// Marks a computation as running; the flag is cleared when the last guard drops.
pub struct Active(());

impl Active {
    /// Starts a guarded computation.
    #[allow(clippy::new_without_default)]
    pub fn new() -> Self {
        ACTIVE.fetch_add(1, Ordering::SeqCst);
        Self(())
    }
}

impl Drop for Active {
    fn drop(&mut self) {
        if ACTIVE.fetch_sub(1, Ordering::SeqCst) == 1 {
            REQUESTED.store(false, Ordering::SeqCst);
        }
    }
}
