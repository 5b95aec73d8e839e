//! The Console panel and the toasts: a `log` logger that keeps recent records for the panel
//! (and still prints them to stderr), a level filter, a search box, and transient toasts that
//! errors raise.

use std::collections::VecDeque;
use std::sync::{Mutex, OnceLock};
use std::time::{Duration, Instant};

use egui::{Color32, RichText};

/// Most log lines the console keeps.
const MAX_LINES: usize = 5000;

/// One captured log record.
#[derive(Clone, Debug)]
pub struct LogLine {
    pub level: log::Level,
    pub target: String,
    pub message: String,
}

fn lines() -> &'static Mutex<VecDeque<LogLine>> {
    static LINES: OnceLock<Mutex<VecDeque<LogLine>>> = OnceLock::new();
    LINES.get_or_init(|| Mutex::new(VecDeque::new()))
}

/// Appends a line to the console (the logger does this for every record).
pub fn push(level: log::Level, target: &str, message: String) {
    if let Ok(mut l) = lines().lock() {
        if l.len() >= MAX_LINES {
            l.pop_front();
        }
        l.push_back(LogLine { level, target: target.to_owned(), message });
    }
}

/// A copy of the lines the console holds, oldest first (tests read them).
pub fn snapshot() -> Vec<LogLine> {
    lines().lock().map(|l| l.iter().cloned().collect()).unwrap_or_default()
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
        push(record.level(), record.target(), message);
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
    /// Lines seen by the toast scanner.
    seen: usize,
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
        egui::ComboBox::from_id_salt("console-level").selected_text(format!("{}", state.level)).show_ui(ui, |ui| {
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
        ui.add(egui::TextEdit::singleline(&mut state.search).hint_text("search"));
        if ui.button("Clear").clicked()
            && let Ok(mut l) = lines().lock()
        {
            l.clear();
            state.seen = 0;
        }
    });
    ui.separator();
    let Ok(all) = lines().lock() else { return };
    let needle = state.search.to_lowercase();
    let shown: Vec<&LogLine> = all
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
                ui.label(
                    RichText::new(format!("{:<5} {}: {}", line.level, line.target, line.message))
                        .monospace()
                        .color(level_color(line.level)),
                );
            }
        },
    );
}

/// Short messages in the corner of the window that fade after a few seconds.
#[derive(Debug, Default)]
pub struct Toasts {
    items: Vec<(log::Level, String, Instant)>,
}

impl Toasts {
    const LIFETIME: Duration = Duration::from_secs(6);

    pub fn error(&mut self, text: impl Into<String>) {
        self.items.push((log::Level::Error, text.into(), Instant::now()));
    }

    pub fn info(&mut self, text: impl Into<String>) {
        self.items.push((log::Level::Info, text.into(), Instant::now()));
    }

    /// Raises a toast for every new error line in the log.
    pub fn scan_log(&mut self, console: &mut ConsoleState) {
        let Ok(all) = lines().lock() else { return };
        if console.seen > all.len() {
            console.seen = 0;
        }
        for line in all.iter().skip(console.seen) {
            if line.level == log::Level::Error {
                self.items.push((line.level, line.message.clone(), Instant::now()));
            }
        }
        console.seen = all.len();
    }

    /// Texts of the toasts on screen (tests read them).
    pub fn texts(&self) -> Vec<&str> {
        self.items.iter().map(|(_, t, _)| t.as_str()).collect()
    }

    /// Draws the toasts in the bottom-right corner.
    pub fn toasts_ui(&mut self, ctx: &egui::Context) {
        self.items.retain(|(_, _, at)| at.elapsed() < Self::LIFETIME);
        if self.items.is_empty() {
            return;
        }
        ctx.request_repaint_after(Duration::from_millis(500));
        egui::Area::new(egui::Id::unique("toasts"))
            .anchor(egui::Align2::RIGHT_BOTTOM, [-12.0, -12.0])
            .order(egui::Order::Tooltip)
            .show(ctx, |ui| {
                let mut close = None;
                for (i, (level, text, _)) in self.items.iter().enumerate() {
                    egui::Frame::popup(ui.style()).show(ui, |ui| {
                        ui.set_max_width(420.0);
                        ui.horizontal(|ui| {
                            let (icon, color) = match level {
                                log::Level::Error => ("⚠", level_color(*level)),
                                _ => ("ℹ", Color32::from_rgb(120, 180, 240)),
                            };
                            ui.label(RichText::new(icon).color(color).strong());
                            ui.label(text.as_str());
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
