//! The Console panel and the toasts: a `log` logger that keeps recent records for the panel
//! (and still prints them to stderr), a level filter, a search box, and transient toasts that
//! errors raise. Repeats fold: a line equal to a recent one bumps its count and moves to the
//! bottom, and an error raises a toast at most once per [`Toasts::QUIET`], so an error raised
//! every frame cannot flood either. Uncaptured wgpu errors come from the renderer's record
//! ([`report_gpu_errors`]) with their counts, not from the log.

use std::collections::VecDeque;
use std::sync::{Mutex, OnceLock};
use std::time::{Duration, Instant};

use egui::{Color32, RichText};
use renderer::gpu_errors::{self, UncapturedErrors};

/// Most log lines the console keeps.
const MAX_LINES: usize = 5000;

/// How many of the latest lines a new line is compared with to fold repeats.
const MERGE_WINDOW: usize = 64;

/// Target the console shows uncaptured wgpu errors under.
pub const GPU_ERROR_TARGET: &str = "wgpu";

/// One captured log record (or several equal ones folded together).
#[derive(Clone, Debug)]
pub struct LogLine {
    pub level: log::Level,
    pub target: String,
    pub message: String,
    /// How many times it was logged.
    pub count: u64,
    /// Increases with every line pushed or folded (the toast scanner reads lines after the
    /// last sequence number it saw).
    seq: u64,
}

#[derive(Default)]
struct Lines {
    lines: VecDeque<LogLine>,
    next_seq: u64,
}

fn lines() -> &'static Mutex<Lines> {
    static LINES: OnceLock<Mutex<Lines>> = OnceLock::new();
    LINES.get_or_init(|| Mutex::new(Lines { lines: VecDeque::new(), next_seq: 1 }))
}

/// Appends a line to the console (the logger does this for every record).
pub fn push(level: log::Level, target: &str, message: String) {
    push_counted(level, target, message, 1);
}

/// Appends a line seen `count` times; equal to one of the latest lines, it folds into it.
pub fn push_counted(level: log::Level, target: &str, message: String, count: u64) {
    let Ok(mut all) = lines().lock() else { return };
    let seq = all.next_seq;
    all.next_seq += 1;
    let len = all.lines.len();
    let same = |l: &LogLine| l.level == level && l.target == target && l.message == message;
    let found = all.lines.iter().rev().take(MERGE_WINDOW).position(same).map(|back| len - 1 - back);
    let line = match found.and_then(|i| all.lines.remove(i)) {
        Some(mut line) => {
            line.count += count;
            line.seq = seq;
            line
        }
        None => LogLine { level, target: target.to_owned(), message, count, seq },
    };
    if all.lines.len() >= MAX_LINES {
        all.lines.pop_front();
    }
    all.lines.push_back(line);
}

/// A copy of the console's lines, oldest first (tests read them).
pub fn entries() -> Vec<LogLine> {
    lines().lock().map(|all| all.lines.iter().cloned().collect()).unwrap_or_default()
}

/// Moves the uncaptured wgpu errors recorded since the last call into the console (one line
/// per distinct error, with its count); the toast scanner raises their toasts.
pub fn report_gpu_errors(errors: &UncapturedErrors) {
    for error in errors.take_unreported() {
        push_counted(log::Level::Error, GPU_ERROR_TARGET, one_line(&error.message), error.count);
    }
}

/// wgpu's multi-line error text as one line (the console shows a line per entry).
fn one_line(message: &str) -> String {
    message.lines().map(str::trim).filter(|l| !l.is_empty()).collect::<Vec<_>>().join(" — ")
}

/// Logs `message` through `log` and also into the console, whichever logger is installed.
pub fn report(level: log::Level, message: &str) {
    if !LOGGER_INSTALLED.get().copied().unwrap_or(false) {
        push(level, "editor::gui", message.to_owned());
    }
    log::log!(level, "{message}");
}

static LOGGER_INSTALLED: OnceLock<bool> = OnceLock::new();

struct ConsoleLogger {
    filter: log::LevelFilter,
}

impl log::Log for ConsoleLogger {
    fn enabled(&self, metadata: &log::Metadata) -> bool {
        metadata.level() <= self.filter
    }

    fn log(&self, record: &log::Record) {
        if !self.enabled(record.metadata()) {
            return;
        }
        let message = record.args().to_string();
        eprintln!("[{} {}] {message}", record.level(), record.target());
        // The shell takes these from the renderer with their counts (`report_gpu_errors`).
        if record.target() != gpu_errors::LOG_TARGET {
            push(record.level(), record.target(), message);
        }
    }

    fn flush(&self) {}
}

/// Installs the console logger (info and above, debug with `RUST_LOG=debug`). When another
/// logger is already installed (the CLI's env_logger), the console shows the GUI's own
/// reports only.
pub fn install_logger() {
    let filter = match std::env::var("RUST_LOG").as_deref() {
        Ok("trace") => log::LevelFilter::Trace,
        Ok("debug") => log::LevelFilter::Debug,
        Ok("warn") => log::LevelFilter::Warn,
        Ok("error") => log::LevelFilter::Error,
        _ => log::LevelFilter::Info,
    };
    let ok = log::set_boxed_logger(Box::new(ConsoleLogger { filter })).is_ok();
    if ok {
        log::set_max_level(filter);
    }
    let _ = LOGGER_INSTALLED.set(ok);
}

/// State of the Console panel.
#[derive(Debug)]
pub struct ConsoleState {
    pub level: log::LevelFilter,
    pub search: String,
    /// The sequence number of the latest line the toast scanner saw.
    seen: u64,
}

impl Default for ConsoleState {
    fn default() -> Self {
        Self { level: log::LevelFilter::Info, search: String::new(), seen: 0 }
    }
}

fn level_color(level: log::Level) -> Color32 {
    match level {
        log::Level::Error => Color32::from_rgb(240, 90, 80),
        log::Level::Warn => Color32::from_rgb(230, 190, 80),
        log::Level::Info => Color32::from_gray(210),
        _ => Color32::from_gray(140),
    }
}

/// The Console panel: filter, search, clear, and the lines.
pub fn console_ui(ui: &mut egui::Ui, state: &mut ConsoleState) {
    ui.horizontal(|ui| {
        let combo = egui::ComboBox::from_id_salt("console-level").selected_text(format!("{}", state.level));
        let shown = combo.show_ui(ui, |ui| {
            for l in [
                log::LevelFilter::Error,
                log::LevelFilter::Warn,
                log::LevelFilter::Info,
                log::LevelFilter::Debug,
                log::LevelFilter::Trace,
            ] {
                ui.selectable_value(&mut state.level, l, format!("{l}"));
            }
        });
        let _ = shown.response.accessible_name("Level");
        let _ = ui.add(egui::TextEdit::singleline(&mut state.search).hint_text("search")).accessible_name("Search");
        if ui.button("Clear").clicked()
            && let Ok(mut all) = lines().lock()
        {
            all.lines.clear();
        }
    });
    ui.separator();
    let Ok(all) = lines().lock() else { return };
    let needle = state.search.to_lowercase();
    let shown: Vec<&LogLine> = all
        .lines
        .iter()
        .filter(|l| l.level <= state.level)
        .filter(|l| needle.is_empty() || l.message.to_lowercase().contains(&needle))
        .collect();
    let row_h = ui.text_style_height(&egui::TextStyle::Monospace);
    egui::ScrollArea::vertical().auto_shrink(false).stick_to_bottom(true).show_rows(
        ui,
        row_h,
        shown.len(),
        |ui, range| {
            for line in &shown[range] {
                let repeats = if line.count > 1 { format!("  (×{})", line.count) } else { String::new() };
                ui.label(
                    RichText::new(format!("{:<5} {}: {}{repeats}", line.level, line.target, line.message))
                        .monospace()
                        .color(level_color(line.level)),
                );
            }
        },
    );
}

/// One toast on screen.
#[derive(Debug)]
struct Toast {
    level: log::Level,
    text: String,
    /// How many times its error happened (shown from 2 on).
    count: u64,
    raised_at: Instant,
    /// Frames it was drawn in.
    frames_shown: u32,
}

impl Toast {
    /// Whether it has been on screen long enough: [`Toasts::LIFETIME`] and
    /// [`Toasts::MIN_FRAMES_SHOWN`] frames, so a slow frame rate cannot hide it.
    fn expired(&self, now: Instant) -> bool {
        self.frames_shown >= Toasts::MIN_FRAMES_SHOWN
            && now.saturating_duration_since(self.raised_at) >= Toasts::LIFETIME
    }
}

/// Short messages in the corner of the window that fade after a few seconds and a number of
/// frames drawn.
#[derive(Debug, Default)]
pub struct Toasts {
    items: Vec<Toast>,
    /// Error texts toasted within the last [`Self::QUIET`], with when.
    recent: Vec<(String, Instant)>,
}

impl Toasts {
    const LIFETIME: Duration = Duration::from_secs(6);
    /// Frames a toast is drawn in at least (at the idle redraw of [`Self::REDRAW_EVERY`] that is
    /// about its lifetime; with slow frames it stays longer).
    pub const MIN_FRAMES_SHOWN: u32 = 12;
    /// How often the window redraws while a toast is up.
    const REDRAW_EVERY: Duration = Duration::from_millis(500);
    /// An error repeated within this time of its toast updates that toast's count (or, once it
    /// faded, only the console's): at most one toast per error and period.
    pub const QUIET: Duration = Duration::from_secs(30);

    pub fn error(&mut self, text: impl Into<String>) {
        self.push(log::Level::Error, text.into(), 1);
    }

    pub fn info(&mut self, text: impl Into<String>) {
        self.push(log::Level::Info, text.into(), 1);
    }

    fn push(&mut self, level: log::Level, text: String, count: u64) {
        self.items.push(Toast { level, text, count, raised_at: Instant::now(), frames_shown: 0 });
    }

    /// Raises an error toast for a console line seen `count` times in all, unless the same
    /// error has one on screen (its count is updated) or had one within [`Self::QUIET`].
    fn raise_error(&mut self, text: &str, count: u64) {
        if let Some(toast) = self.items.iter_mut().find(|t| t.level == log::Level::Error && t.text == text) {
            toast.count = toast.count.max(count);
            return;
        }
        self.recent.retain(|(_, at)| at.elapsed() < Self::QUIET);
        if self.recent.iter().any(|(t, _)| t == text) {
            return;
        }
        self.recent.push((text.to_owned(), Instant::now()));
        self.push(log::Level::Error, text.to_owned(), count);
    }

    /// Raises a toast for every error line logged (or repeated) since the last scan.
    pub fn scan_log(&mut self, console: &mut ConsoleState) {
        let fresh: Vec<(String, u64)> = {
            let Ok(all) = lines().lock() else { return };
            let new = all.lines.iter().rev().take_while(|l| l.seq > console.seen);
            let errors = new.filter(|l| l.level == log::Level::Error).map(|l| (l.message.clone(), l.count));
            let fresh = errors.collect::<Vec<_>>().into_iter().rev().collect();
            console.seen = all.next_seq - 1;
            fresh
        };
        for (text, count) in fresh {
            self.raise_error(&text, count);
        }
    }

    /// Texts of the toasts on screen (tests read them).
    pub fn texts(&self) -> Vec<&str> {
        self.items.iter().map(|t| t.text.as_str()).collect()
    }

    /// Drops the toasts that have expired at `now` and counts this frame for the others;
    /// true when some are left to draw.
    fn next_frame(&mut self, now: Instant) -> bool {
        self.items.retain(|t| !t.expired(now));
        for toast in &mut self.items {
            toast.frames_shown = toast.frames_shown.saturating_add(1);
        }
        !self.items.is_empty()
    }

    /// Draws the toasts in the bottom-right corner.
    pub fn toasts_ui(&mut self, ctx: &egui::Context) {
        if !self.next_frame(Instant::now()) {
            return;
        }
        ctx.request_repaint_after(Self::REDRAW_EVERY);
        egui::Area::new(egui::Id::unique("toasts"))
            .anchor(egui::Align2::RIGHT_BOTTOM, [-12.0, -12.0])
            .order(egui::Order::Tooltip)
            .show(ctx, |ui| {
                let mut close = None;
                for (i, toast) in self.items.iter().enumerate() {
                    egui::Frame::popup(ui.style()).show(ui, |ui| {
                        ui.set_max_width(420.0);
                        ui.horizontal(|ui| {
                            let (icon, color) = match toast.level {
                                log::Level::Error => ("⚠", level_color(toast.level)),
                                _ => ("ℹ", Color32::from_rgb(120, 180, 240)),
                            };
                            ui.label(RichText::new(icon).color(color).strong());
                            ui.label(shortened(&toast.text));
                            if toast.count > 1 {
                                ui.weak(format!("×{}", toast.count));
                            }
                            if ui.small_button("×").clicked() {
                                close = Some(i);
                            }
                        });
                    });
                }
                if let Some(i) = close {
                    self.items.remove(i);
                }
            });
    }
}

/// At most a few lines of a long message (the console has all of it).
fn shortened(text: &str) -> String {
    const MAX_CHARS: usize = 280;
    if text.chars().count() <= MAX_CHARS {
        return text.to_owned();
    }
    let mut short: String = text.chars().take(MAX_CHARS).collect();
    short.push_str("… (see the console)");
    short
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_toast_lasts_its_frames_even_when_frames_are_slow() {
        let mut toasts = Toasts::default();
        toasts.info("saved");
        let raised = toasts.items[0].raised_at;
        // One frame every 3 s: after 4 frames (9 s, past the lifetime) it is still up.
        for frame in 0..4u32 {
            assert!(toasts.next_frame(raised + Duration::from_secs(3) * frame), "frame {frame}");
        }
        assert_eq!(toasts.texts(), ["saved"]);
        for frame in 4..Toasts::MIN_FRAMES_SHOWN {
            assert!(toasts.next_frame(raised + Duration::from_secs(3) * frame), "frame {frame}");
        }
        assert!(!toasts.next_frame(raised + Duration::from_secs(3) * Toasts::MIN_FRAMES_SHOWN), "shown enough");
    }

    #[test]
    fn a_toast_lasts_its_lifetime_even_when_frames_are_fast() {
        let mut toasts = Toasts::default();
        toasts.error("failed");
        let raised = toasts.items[0].raised_at;
        // 600 frames at 100 frames per second: 6 s, just the lifetime.
        for frame in 0..599u32 {
            assert!(toasts.next_frame(raised + Duration::from_millis(10) * frame), "frame {frame}");
        }
        assert!(!toasts.next_frame(raised + Toasts::LIFETIME), "gone after its lifetime");
    }
}
