//! The automaton-construction budget: formula progression evaluates one successor per letter
//! class of each state; the total number of letters evaluated is bounded by `max_dfa_work`
//! (default 2^18, about a second of construction; `SKILLWEAVE_MAX_DFA_WORK` or
//! [`set_max_dfa_work`] change it). The check is made before each state's letters are
//! enumerated, so a formula whose automaton blows up is refused early.

use std::sync::atomic::{AtomicU64, Ordering};

use super::{LimitDetail, LimitError};

/// Default budget of letters evaluated during one translation.
pub const DEFAULT_MAX_DFA_WORK: u64 = 1 << 18;

static MAX_DFA_WORK: AtomicU64 = AtomicU64::new(0);

fn default_work() -> u64 {
    std::env::var("SKILLWEAVE_MAX_DFA_WORK")
        .ok()
        .and_then(|s| s.trim().parse::<u64>().ok())
        .filter(|&v| v >= 1)
        .unwrap_or(DEFAULT_MAX_DFA_WORK)
}

/// The current budget.
pub fn max_dfa_work() -> u64 {
    let v = MAX_DFA_WORK.load(Ordering::Relaxed);
    if v != 0 {
        return v;
    }
    let d = default_work();
    MAX_DFA_WORK.store(d, Ordering::Relaxed);
    d
}

/// Sets the budget (at least 1); `None` restores the default.
pub fn set_max_dfa_work(letters: Option<u64>) {
    MAX_DFA_WORK.store(
        letters.map_or_else(default_work, |v| v.max(1)),
        Ordering::Relaxed,
    );
}

/// The error for a construction that would evaluate `value` letters.
pub fn dfa_work_error(value: u128, states: usize) -> LimitError {
    LimitDetail {
        parameter: "automaton construction work (letters evaluated)".into(),
        value,
        limit: max_dfa_work() as u128,
        why: format!(" after {states} states"),
        raise: "the formula's automaton blows up (e.g. many independent F p_i); raise the budget \
                with skillweave.set_limits(max_dfa_work=N) or SKILLWEAVE_MAX_DFA_WORK"
            .into(),
    }
    .into()
}
