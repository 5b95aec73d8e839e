//! The memory budget of one import: every allocation whose size the file decides (file and
//! `data:` bytes, accessors, index conversions, generated geometry, decoded pixels) reserves
//! its bytes here first, from whichever rayon thread it runs on, so a tiny file cannot ask
//! for gigabytes. Reservations add up over the import and are never given back, so the
//! budget bounds the sum of those allocations (and so their peak).

use std::sync::atomic::{AtomicU64, Ordering};

/// Built-in budget: 4 GiB, enough for a model of several hundred MB with its textures.
pub const DEFAULT_MEMORY_BUDGET_BYTES: u64 = 4 << 30;

/// Environment variable that overrides the default budget, e.g. `IMPORT_MEMORY_BUDGET=16GiB`.
pub const MEMORY_BUDGET_ENV: &str = "IMPORT_MEMORY_BUDGET";

/// Bytes reserved so far against a fixed limit; shared by the parallel steps of one import.
#[derive(Debug)]
pub struct ImportBudget {
    limit_bytes: u64,
    used_bytes: AtomicU64,
}

/// A reservation that did not fit, with the numbers for the error message.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct OverBudget {
    pub requested_bytes: u64,
    pub used_bytes: u64,
    pub limit_bytes: u64,
}

impl ImportBudget {
    pub fn new(limit_bytes: u64) -> Self {
        Self { limit_bytes, used_bytes: AtomicU64::new(0) }
    }

    /// Reserves `bytes` if they fit; a reservation that does not fit takes nothing.
    pub fn reserve(&self, bytes: u64) -> Result<(), OverBudget> {
        let fits = |used: u64| used.checked_add(bytes).filter(|&total| total <= self.limit_bytes);
        self.used_bytes
            .fetch_update(Ordering::AcqRel, Ordering::Acquire, fits)
            .map(|_| ())
            .map_err(|used_bytes| OverBudget { requested_bytes: bytes, used_bytes, limit_bytes: self.limit_bytes })
    }

    /// Bytes reserved so far.
    pub fn used_bytes(&self) -> u64 {
        self.used_bytes.load(Ordering::Acquire)
    }

    pub fn limit_bytes(&self) -> u64 {
        self.limit_bytes
    }
}

/// The budget `IMPORT_MEMORY_BUDGET` asks for, the built-in default when it is unset, and
/// the default with a warning when it cannot be read.
pub fn budget_from_env() -> u64 {
    match std::env::var(MEMORY_BUDGET_ENV) {
        Ok(text) => parse_byte_size(&text).unwrap_or_else(|| {
            log::warn!(
                "{MEMORY_BUDGET_ENV}='{text}' is not a size (e.g. 8GiB, 512MiB or a byte count); \
                 using the default of {}",
                format_bytes(DEFAULT_MEMORY_BUDGET_BYTES)
            );
            DEFAULT_MEMORY_BUDGET_BYTES
        }),
        Err(_) => DEFAULT_MEMORY_BUDGET_BYTES,
    }
}

/// Parses a byte count with an optional unit: `1000`, `64KiB`, `512 MiB`, `8GiB`, `1TiB`
/// (binary) or `8GB`, `8G` (also binary: a budget is not a disk size). Case-insensitive.
pub fn parse_byte_size(text: &str) -> Option<u64> {
    let text = text.trim();
    let split = text.find(|c: char| !(c.is_ascii_digit() || c == '.')).unwrap_or(text.len());
    let (number, unit) = text.split_at(split);
    let shift = match unit.trim().to_ascii_lowercase().as_str() {
        "" | "b" => 0,
        "k" | "kb" | "kib" => 10,
        "m" | "mb" | "mib" => 20,
        "g" | "gb" | "gib" => 30,
        "t" | "tb" | "tib" => 40,
        _ => return None,
    };
    if let Ok(whole) = number.parse::<u64>() {
        return whole.checked_mul(1 << shift);
    }
    // `2f64.powi(shift)` is exact: `shift` is at most 40.
    let value: f64 = number.parse().ok()?;
    let bytes = value * 2f64.powi(shift);
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss, reason = "checked to be in range")]
    (value.is_finite() && (0.0..1.8e19).contains(&bytes)).then_some(bytes as u64)
}

/// `bytes` in the largest binary unit that keeps a leading digit, e.g. `4.0 GiB`.
pub fn format_bytes(bytes: u64) -> String {
    const UNITS: [&str; 5] = ["B", "KiB", "MiB", "GiB", "TiB"];
    let mut unit = 0;
    #[allow(clippy::cast_precision_loss, reason = "a readable approximation")]
    let mut value = bytes as f64;
    while value >= 1024.0 && unit + 1 < UNITS.len() {
        value /= 1024.0;
        unit += 1;
    }
    if unit == 0 { format!("{bytes} B") } else { format!("{value:.1} {}", UNITS[unit]) }
}

/// A budget that would have been enough: the next power of two at or above `needed_bytes`,
/// written the way `IMPORT_MEMORY_BUDGET` reads it.
pub fn suggested_budget(needed_bytes: u64) -> String {
    let bytes = needed_bytes.checked_next_power_of_two().unwrap_or(u64::MAX).max(1 << 30);
    match bytes.trailing_zeros() {
        40.. => format!("{}TiB", bytes >> 40),
        30.. => format!("{}GiB", bytes >> 30),
        _ => format!("{bytes}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reservations_add_up_and_stop_at_the_limit() {
        let budget = ImportBudget::new(100);
        assert_eq!(budget.reserve(60), Ok(()));
        let over = budget.reserve(41).expect_err("over the limit");
        assert_eq!(over, OverBudget { requested_bytes: 41, used_bytes: 60, limit_bytes: 100 });
        assert_eq!(budget.used_bytes(), 60, "a failed reservation takes nothing");
        assert_eq!(budget.reserve(40), Ok(()));
        assert!(budget.reserve(u64::MAX).is_err(), "no overflow");
    }

    #[test]
    fn reservations_from_many_threads_never_exceed_the_limit() {
        let budget = ImportBudget::new(1000);
        let granted: u64 = std::thread::scope(|s| {
            let workers: Vec<_> =
                (0..8).map(|_| s.spawn(|| (0..100).filter(|_| budget.reserve(3).is_ok()).count() as u64 * 3)).collect();
            workers.into_iter().map(|w| w.join().unwrap_or(0)).sum()
        });
        assert_eq!(granted, budget.used_bytes());
        assert_eq!(granted, 999);
    }

    #[test]
    fn sizes_parse_and_print() {
        assert_eq!(parse_byte_size("1000"), Some(1000));
        assert_eq!(parse_byte_size("8GiB"), Some(8 << 30));
        assert_eq!(parse_byte_size(" 512 mib "), Some(512 << 20));
        assert_eq!(parse_byte_size("1.5G"), Some(3 << 29));
        assert_eq!(parse_byte_size("2TB"), Some(2 << 40));
        assert_eq!(parse_byte_size("lots"), None);
        assert_eq!(parse_byte_size("-1"), None);
        assert_eq!(parse_byte_size("99999999999999999999GiB"), None);
        assert_eq!(format_bytes(DEFAULT_MEMORY_BUDGET_BYTES), "4.0 GiB");
        assert_eq!(format_bytes(512), "512 B");
        assert_eq!(suggested_budget(5 << 30), "8GiB");
        assert_eq!(suggested_budget(100), "1GiB");
    }
}
