//! wgpu errors that no error scope caught (the device's uncaptured-error handler): counted,
//! folded by message and kept, bounded, for whoever shows them (the editor's console and
//! toasts take them with [`UncapturedErrors::take_unreported`]). An error raised every frame
//! is logged once, then again only at 10, 100, 1000... repeats, and never grows memory.

use std::collections::VecDeque;
use std::sync::Mutex;

/// `log` target of the uncaptured-error lines, so a logger that also shows
/// [`UncapturedErrors::take_unreported`] can skip them instead of showing them twice.
pub const LOG_TARGET: &str = "wgpu::uncaptured";

/// Most distinct messages kept; older ones are forgotten first (the total still counts them).
const MAX_DISTINCT: usize = 64;

/// One distinct uncaptured error and how often it happened.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct UncapturedError {
    /// wgpu's description of the error (may span several lines).
    pub message: String,
    /// Occurrences: since start-up in [`UncapturedErrors::distinct`], since the last take in
    /// [`UncapturedErrors::take_unreported`].
    pub count: u64,
}

#[derive(Default)]
struct Log {
    total: u64,
    /// Distinct messages, oldest first, with their counts since start-up.
    distinct: VecDeque<UncapturedError>,
    /// Distinct messages not yet taken, with their counts since the last take.
    unreported: VecDeque<UncapturedError>,
    /// A message never seen before arrived since the last take.
    fresh: bool,
}

/// Adds one occurrence of `message` to `list` (folding repeats); returns its new count.
fn bump(list: &mut VecDeque<UncapturedError>, message: &str) -> u64 {
    if let Some(entry) = list.iter_mut().find(|e| e.message == message) {
        entry.count += 1;
        return entry.count;
    }
    if list.len() >= MAX_DISTINCT {
        list.pop_front();
    }
    list.push_back(UncapturedError { message: message.to_owned(), count: 1 });
    1
}

/// The device's uncaptured errors; shared between the wgpu callback and the render thread.
#[derive(Default)]
pub struct UncapturedErrors {
    log: Mutex<Log>,
}

impl UncapturedErrors {
    /// Notes one error and logs it when it is new or its repeat count reaches a power of ten.
    pub fn record(&self, message: &str) {
        let count = {
            let Ok(mut log) = self.log.lock() else { return };
            log.total += 1;
            bump(&mut log.unreported, message);
            let count = bump(&mut log.distinct, message);
            log.fresh |= count == 1;
            count
        };
        if count == 1 {
            log::error!(target: LOG_TARGET, "wgpu: {message}");
        } else if is_power_of_ten(count) {
            log::error!(target: LOG_TARGET, "wgpu (seen {count} times): {message}");
        }
    }

    /// Errors since start-up, repeats included.
    pub fn total(&self) -> u64 {
        self.log.lock().map_or(0, |log| log.total)
    }

    /// The distinct errors since start-up (the latest [`MAX_DISTINCT`]) with their counts.
    pub fn distinct(&self) -> Vec<UncapturedError> {
        self.log.lock().map(|log| log.distinct.iter().cloned().collect()).unwrap_or_default()
    }

    /// The distinct errors since the last call, each with its count since then, oldest first.
    pub fn take_unreported(&self) -> Vec<UncapturedError> {
        let Ok(mut log) = self.log.lock() else { return Vec::new() };
        log.fresh = false;
        log.unreported.drain(..).collect()
    }

    /// Whether an error never seen before is waiting to be taken (worth waking a UI for; a
    /// repeat of a known one is not).
    pub fn has_fresh(&self) -> bool {
        self.log.lock().is_ok_and(|log| log.fresh)
    }
}

fn is_power_of_ten(mut n: u64) -> bool {
    while n >= 10 && n.is_multiple_of(10) {
        n /= 10;
    }
    n == 1
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn repeats_fold_into_counts_and_memory_stays_bounded() {
        let errors = UncapturedErrors::default();
        for _ in 0..5 {
            errors.record("bad buffer");
        }
        errors.record("bad texture");
        assert_eq!(errors.total(), 6);
        assert!(errors.has_fresh());
        let taken = errors.take_unreported();
        assert_eq!(
            taken,
            vec![
                UncapturedError { message: "bad buffer".into(), count: 5 },
                UncapturedError { message: "bad texture".into(), count: 1 },
            ]
        );
        assert!(errors.take_unreported().is_empty(), "taken once");
        errors.record("bad buffer");
        assert!(!errors.has_fresh(), "a repeat is not fresh");
        assert_eq!(errors.take_unreported(), vec![UncapturedError { message: "bad buffer".into(), count: 1 }]);
        assert_eq!(errors.distinct()[0].count, 6, "the since-start-up count goes on");

        for i in 0..1000 {
            errors.record(&format!("error {i}"));
        }
        assert_eq!(errors.distinct().len(), MAX_DISTINCT);
        assert_eq!(errors.take_unreported().len(), MAX_DISTINCT);
        assert_eq!(errors.total(), 1007);
    }

    #[test]
    fn powers_of_ten() {
        let powers: Vec<u64> = (1..=1000).filter(|n| is_power_of_ten(*n)).collect();
        assert_eq!(powers, vec![1, 10, 100, 1000]);
    }
}
