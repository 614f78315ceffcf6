//! The memory budget: a process-wide `max_memory` in bytes (default half of the machine's
//! physical memory, read from `/proc/meminfo`, or 8 GiB where that cannot be read; the
//! environment variable `SKILLWEAVE_MAX_MEMORY` — bytes, or with a `K`/`M`/`G`/`T` suffix —
//! overrides the default; [`set_max_memory`] changes it at run time). Batch computations estimate
//! their memory from their sizes with [`check_memory`] before allocating anything.

use std::sync::atomic::{AtomicU64, Ordering};

use super::{human_bytes, LimitDetail, LimitError};

/// 0: not yet initialised from the environment.
static MAX_MEMORY: AtomicU64 = AtomicU64::new(0);

/// The fallback budget when the machine's memory cannot be read.
const FALLBACK: u64 = 8 << 30;

/// Parses `4G`, `512M`, `1073741824` (binary multiples).
pub fn parse_bytes(text: &str) -> Option<u64> {
    let t = text.trim();
    let (num, mult) = match t.char_indices().last()? {
        (i, 'k' | 'K') => (&t[..i], 1u64 << 10),
        (i, 'm' | 'M') => (&t[..i], 1 << 20),
        (i, 'g' | 'G') => (&t[..i], 1 << 30),
        (i, 't' | 'T') => (&t[..i], 1 << 40),
        _ => (t, 1),
    };
    let v: f64 = num.trim().parse().ok()?;
    (v.is_finite() && v >= 1.0).then(|| (v * mult as f64).min(u64::MAX as f64) as u64)
}

/// Physical memory of the machine in bytes, when it can be read.
fn physical_memory() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemTotal:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// The default budget: `SKILLWEAVE_MAX_MEMORY`, else half of the physical memory.
pub fn default_max_memory() -> u64 {
    if let Some(v) = std::env::var("SKILLWEAVE_MAX_MEMORY")
        .ok()
        .and_then(|s| parse_bytes(&s))
    {
        return v;
    }
    physical_memory().map_or(FALLBACK, |m| (m / 2).max(1 << 28))
}

/// The current memory budget in bytes.
pub fn max_memory() -> u64 {
    let v = MAX_MEMORY.load(Ordering::Relaxed);
    if v != 0 {
        return v;
    }
    let d = default_max_memory();
    MAX_MEMORY.store(d, Ordering::Relaxed);
    d
}

/// Sets the memory budget (bytes, at least 1); `None` restores the default.
pub fn set_max_memory(bytes: Option<u64>) {
    MAX_MEMORY.store(
        bytes.map_or_else(default_max_memory, |b| b.max(1)),
        Ordering::Relaxed,
    );
}

/// Checks that `value` items of `bytes_per_item` bytes each (plus `fixed` bytes) fit the budget;
/// the error names `parameter`, the largest value that fits and the estimate.
pub fn check_memory(
    parameter: &str,
    value: u128,
    bytes_per_item: u128,
    fixed: u128,
) -> Result<(), LimitError> {
    let budget = max_memory() as u128;
    let need = value.saturating_mul(bytes_per_item).saturating_add(fixed);
    if need <= budget {
        return Ok(());
    }
    let limit = budget.saturating_sub(fixed) / bytes_per_item.max(1);
    Err(LimitDetail {
        parameter: parameter.into(),
        value,
        limit,
        why: format!(
            " (estimated memory {} > max_memory {})",
            human_bytes(need),
            human_bytes(budget)
        ),
        raise: "raise max_memory with skillweave.set_limits(max_memory=BYTES) or the \
                SKILLWEAVE_MAX_MEMORY environment variable (e.g. 32G)"
            .into(),
    }
    .into())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_suffixes() {
        assert_eq!(parse_bytes("4G"), Some(4 << 30));
        assert_eq!(parse_bytes("512m"), Some(512 << 20));
        assert_eq!(parse_bytes("1000"), Some(1000));
        assert_eq!(parse_bytes("-3"), None);
        assert_eq!(parse_bytes("x"), None);
    }

    #[test]
    fn refuses_what_does_not_fit() {
        let e = check_memory("samples", 1 << 60, 64, 0).unwrap_err();
        assert_eq!(e.parameter, "samples");
        assert!(e.limit < 1 << 60);
        assert!(e.to_string().contains("max_memory"), "{e}");
        assert!(check_memory("samples", 10, 64, 0).is_ok());
    }
}
