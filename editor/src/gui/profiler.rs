//! The Profiler panel: the latest frame as a CPU and a GPU lane of pass bars, the last 300
//! frames stacked by pass on a scale that follows them (with the 16.6 ms line when in range),
//! per-pass statistics, pass toggles, frame totals and Chrome trace export. GPU times that
//! cannot be real are marked unreliable and left out of the charts and statistics. While it is
//! shown and not paused the viewport renders every frame.

use egui::{Color32, Rect, RichText, Sense, Stroke, pos2, vec2};
use renderer::FrameSpan;
use renderer::graph::PassTiming;

use super::profiler_checks::{frame_interval_ms, history_top_ms, implausible_gpu_time};
use crate::core::Editor;
use crate::profile_trace::{self, TimeStats};

/// Which times the history chart stacks.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Lane {
    #[default]
    Cpu,
    Gpu,
}

/// State of the Profiler panel.
#[derive(Debug, Default)]
pub struct ProfilerState {
    pub paused: bool,
    /// The frames (and their spans) held while paused.
    frozen: Option<(Vec<Vec<PassTiming>>, Vec<FrameSpan>)>,
    pub history_lane: Lane,
    /// Where "Export trace" writes (empty: `<project>/.editor/trace.json`).
    pub trace_path: String,
    /// Result of the last export or toggle: (is an error, text).
    pub message: Option<(bool, String)>,
    /// Set when the panel was drawn this frame (the window loop clears it before each frame).
    pub shown: bool,
}

impl ProfilerState {
    /// Whether the viewport should render continuously for the panel.
    pub fn wants_live_frames(&self) -> bool {
        self.shown && !self.paused
    }
}

/// Height of the 16.6 ms line (60 frames per second).
const BUDGET_MS: f64 = 1000.0 / 60.0;

/// The frames shown, with the GPU times of frames whose times cannot be real taken out.
struct Shown {
    frames: Vec<Vec<PassTiming>>,
    spans: Vec<FrameSpan>,
    /// Per frame: why its GPU times were dropped.
    unreliable: Vec<Option<String>>,
}

impl Shown {
    fn new(mut frames: Vec<Vec<PassTiming>>, spans: Vec<FrameSpan>) -> Self {
        // The spans match the frames one to one (the renderer keeps them together).
        let unreliable: Vec<Option<String>> =
            frames.iter().enumerate().map(|(i, f)| implausible_gpu_time(f, spans.get(i))).collect();
        for (frame, why) in frames.iter_mut().zip(&unreliable) {
            if why.is_some() {
                for t in frame {
                    t.gpu_ms = None;
                }
            }
        }
        Self { frames, spans, unreliable }
    }

    fn unreliable_count(&self) -> usize {
        self.unreliable.iter().filter(|u| u.is_some()).count()
    }
}

/// One colour per pass, by its position in the render graph (golden-ratio hue steps keep
/// neighbours apart); unknown names fall back to grey.
struct Palette(Vec<(&'static str, Color32)>);

impl Palette {
    fn of(editor: &Editor) -> Self {
        let passes = editor.renderer().map(renderer::Renderer::passes).unwrap_or_default();
        let colors = passes
            .iter()
            .enumerate()
            .map(|(i, (name, _, _))| {
                let hue = (0.08 + i as f32 * 0.618_034).fract();
                let value = if i % 2 == 0 { 0.9 } else { 0.75 };
                (*name, egui::ecolor::Hsva::new(hue, 0.6, value, 1.0).into())
            })
            .collect();
        Self(colors)
    }

    fn color(&self, name: &str) -> Color32 {
        self.0.iter().find(|(n, _)| *n == name).map_or(Color32::GRAY, |(_, c)| *c)
    }
}

/// The default trace path: `<project>/.editor/trace.json`, else one in the temp folder.
pub fn default_trace_path(editor: &Editor) -> std::path::PathBuf {
    editor
        .project
        .as_ref()
        .map_or_else(|| std::env::temp_dir().join("trace.json"), |p| p.root.join(".editor").join("trace.json"))
}

fn ms(v: Option<f64>) -> String {
    v.map_or_else(|| "–".to_owned(), |v| format!("{v:.3}"))
}

fn lane_ui(
    ui: &mut egui::Ui,
    palette: &Palette,
    rect: Rect,
    scale: f32,
    bars: &[(&'static str, f64, f64)],
    lane: &str,
) {
    let painter = ui.painter_at(rect);
    painter.rect_filled(rect, 2.0, ui.visuals().extreme_bg_color);
    for (i, (name, start_ms, dur_ms)) in bars.iter().enumerate() {
        let x0 = rect.left() + *start_ms as f32 * scale;
        let x1 = (x0 + (*dur_ms as f32 * scale).max(1.0)).min(rect.right());
        let bar = Rect::from_min_max(pos2(x0, rect.top() + 1.0), pos2(x1, rect.bottom() - 1.0));
        painter.rect_filled(bar, 1.0, palette.color(name));
        if bar.width() > 40.0 {
            painter.text(
                bar.left_center() + vec2(3.0, 0.0),
                egui::Align2::LEFT_CENTER,
                *name,
                egui::FontId::proportional(11.0),
                Color32::BLACK,
            );
        }
        let id = ui.scope_id().with(("timeline", lane, i));
        ui.interact(bar, id, Sense::hover()).on_hover_text(format!(
            "{name} ({lane})\n{dur_ms:.3} ms, from {start_ms:.3} to {:.3} ms",
            start_ms + dur_ms
        ));
    }
}

/// The latest frame: one lane of pass bars for the CPU (back to back from the frame start)
/// and one for the GPU (measured durations in order).
fn timeline_ui(ui: &mut egui::Ui, palette: &Palette, frame: &[PassTiming], timestamps: bool, unreliable: Option<&str>) {
    let mut cpu = Vec::new();
    let mut gpu = Vec::new();
    let (mut cpu_at, mut gpu_at) = (0.0, 0.0);
    for t in frame {
        cpu.push((t.name, cpu_at, t.cpu_ms));
        cpu_at += t.cpu_ms;
        if let Some(g) = t.gpu_ms {
            gpu.push((t.name, gpu_at, g));
            gpu_at += g;
        }
    }
    let label_w = 34.0;
    let width = (ui.available_width() - label_w - 8.0).max(50.0);
    // Each lane spans its own total: CPU recording is often a thousand times shorter than
    // the GPU work it records, and a shared axis would hide it.
    for (lane, bars, total_ms) in [("CPU", &cpu, cpu_at), ("GPU", &gpu, gpu_at)] {
        ui.horizontal(|ui| {
            ui.add_sized([label_w, 20.0], egui::Label::new(RichText::new(lane).strong()));
            let (rect, _) = ui.allocate_exact_size(vec2(width, 20.0), Sense::hover());
            if lane == "GPU" && bars.is_empty() {
                let text = match unreliable {
                    Some(_) => "GPU times unreliable (cannot be real): not shown",
                    None if timestamps => "waiting for GPU times…",
                    None => "GPU times are unavailable",
                };
                let color =
                    if unreliable.is_some() { ui.visuals().warn_fg_color } else { ui.visuals().weak_text_color() };
                ui.painter_at(rect).rect_filled(rect, 2.0, ui.visuals().extreme_bg_color);
                ui.painter().text(
                    rect.center(),
                    egui::Align2::CENTER_CENTER,
                    text,
                    egui::FontId::proportional(11.0),
                    color,
                );
                if let Some(why) = unreliable {
                    ui.interact(rect, ui.scope_id().with("gpu unreliable"), Sense::hover())
                        .on_hover_text(format!("The device reported {why}. Lavapipe's timestamps do this at times."));
                }
            } else {
                lane_ui(ui, palette, rect, width / total_ms.max(1e-6) as f32, bars, lane);
            }
        });
    }
    ui.horizontal(|ui| {
        ui.add_space(label_w + 8.0);
        ui.weak(format!(
            "from the frame start; each lane spans its total: CPU {cpu_at:.3} ms (recording the passes), GPU {gpu_at:.3} ms"
        ));
    });
}

fn value(t: &PassTiming, lane: Lane) -> f64 {
    match lane {
        Lane::Cpu => t.cpu_ms,
        Lane::Gpu => t.gpu_ms.unwrap_or(0.0),
    }
}

/// The last 300 frames, one column each, stacked by pass, on a scale that follows them, with
/// the 16.6 ms line when it is in range; in the GPU lane frames with unreliable times are a
/// thin warning mark at the bottom, not a column.
fn history_ui(ui: &mut egui::Ui, palette: &Palette, shown: &Shown, lane: Lane) {
    let frames = &shown.frames;
    let height = 130.0;
    let (rect, response) = ui.allocate_exact_size(vec2(ui.available_width().max(50.0), height), Sense::hover());
    let painter = ui.painter_at(rect);
    painter.rect_filled(rect, 2.0, ui.visuals().extreme_bg_color);
    let slots = renderer::TIMING_HISTORY.max(1);
    let col_w = rect.width() / slots as f32;
    // A robust maximum of what is shown; taller columns are clipped at the top.
    let totals: Vec<f64> = frames
        .iter()
        .zip(&shown.unreliable)
        .filter(|(_, u)| lane == Lane::Cpu || u.is_none())
        .map(|(f, _)| f.iter().map(|t| value(t, lane)).sum())
        .collect();
    let top_ms = history_top_ms(&totals) as f32;
    let y_of = |v: f32| rect.bottom() - v / top_ms * rect.height();
    let first_slot = slots.saturating_sub(frames.len());
    for (i, frame) in frames.iter().enumerate() {
        let x0 = rect.left() + (first_slot + i) as f32 * col_w;
        if lane == Lane::Gpu && shown.unreliable[i].is_some() {
            let mark = Rect::from_min_max(pos2(x0, rect.bottom() - 4.0), pos2(x0 + col_w.max(1.0), rect.bottom()));
            painter.rect_filled(mark, 0.0, ui.visuals().warn_fg_color);
            continue;
        }
        let mut acc = 0.0f32;
        for t in frame {
            let v = value(t, lane) as f32;
            if v <= 0.0 {
                continue;
            }
            let seg = Rect::from_min_max(pos2(x0, y_of(acc + v)), pos2(x0 + col_w.max(1.0), y_of(acc)));
            painter.rect_filled(seg, 0.0, palette.color(t.name));
            acc += v;
        }
    }
    if BUDGET_MS < f64::from(top_ms) {
        let y = y_of(BUDGET_MS as f32);
        let red = Color32::from_rgb(230, 80, 80);
        painter.line_segment([pos2(rect.left(), y), pos2(rect.right(), y)], Stroke::new(1.0, red));
        painter.text(
            pos2(rect.left() + 4.0, y - 2.0),
            egui::Align2::LEFT_BOTTOM,
            "16.6 ms",
            egui::FontId::proportional(11.0),
            red,
        );
    }
    painter.text(
        rect.right_top() + vec2(-4.0, 2.0),
        egui::Align2::RIGHT_TOP,
        format!("{top_ms:.1} ms"),
        egui::FontId::proportional(11.0),
        ui.visuals().weak_text_color(),
    );
    if let Some(pos) = response.hover_pos() {
        let slot = ((pos.x - rect.left()) / col_w) as usize;
        if let Some(i) = slot.checked_sub(first_slot).filter(|i| *i < frames.len()) {
            let frame = &frames[i];
            let lines: Vec<String> = frame.iter().map(|t| format!("{}: {:.3} ms", t.name, value(t, lane))).collect();
            let total: f64 = frame.iter().map(|t| value(t, lane)).sum();
            let warning = match &shown.unreliable[i] {
                Some(why) if lane == Lane::Gpu => format!("\nGPU times unreliable, not plotted ({why})"),
                _ => String::new(),
            };
            response.on_hover_text_at_pointer(format!(
                "frame {} of {}: {total:.3} ms{warning}\n{}",
                i + 1,
                frames.len(),
                lines.join("\n")
            ));
        }
    }
}

fn stats_cells_ui(ui: &mut egui::Ui, stats: Option<TimeStats>) {
    for v in [stats.map(|s| s.mean_ms), stats.map(|s| s.min_ms), stats.map(|s| s.max_ms), stats.map(|s| s.p95_ms)] {
        ui.monospace(ms(v));
    }
}

/// Per-pass statistics with the enable toggles of the optional passes; true if one changed.
fn table_ui(
    ui: &mut egui::Ui,
    editor: &mut Editor,
    state: &mut ProfilerState,
    palette: &Palette,
    frames: &[Vec<PassTiming>],
) -> bool {
    let summary = profile_trace::summarize(frames);
    let mut toggled = false;
    let Some(renderer) = editor.renderer_mut() else {
        return false;
    };
    egui::Grid::new("profiler-table").striped(true).num_columns(10).spacing([10.0, 3.0]).show(ui, |ui| {
        for h in ["pass", "on", "CPU mean", "min", "max", "p95", "GPU mean", "min", "max", "p95"] {
            ui.strong(h);
        }
        ui.end_row();
        for (name, enabled, optional) in renderer.passes() {
            ui.horizontal(|ui| {
                let (r, _) = ui.allocate_exact_size(vec2(10.0, 10.0), Sense::hover());
                ui.painter().rect_filled(r, 2.0, palette.color(name));
                ui.label(name);
            });
            if optional {
                let mut on = enabled;
                let r = ui.checkbox(&mut on, "").on_hover_text(format!("Enable {name}"));
                r.widget_info(|| egui::WidgetInfo::selected(egui::Role::CheckBox, true, on, format!("Enable {name}")));
                if r.changed() {
                    match renderer.set_pass_enabled(name, on) {
                        Ok(()) => {
                            state.message = None;
                            toggled = true;
                        }
                        Err(e) => state.message = Some((true, format!("cannot switch {name}: {e}"))),
                    }
                }
            } else {
                ui.weak("·").on_hover_text("required pass");
            }
            let s = summary.iter().find(|s| s.name == name);
            stats_cells_ui(ui, s.and_then(|s| s.cpu));
            stats_cells_ui(ui, s.and_then(|s| s.gpu));
            ui.end_row();
        }
    });
    toggled
}

/// The frame totals: the wall time between frames against the renderer's own CPU work (the two
/// CPU numbers, explained on hover), the GPU time, draws, visibility and uploads.
fn totals_ui(ui: &mut egui::Ui, editor: &Editor, shown: &Shown) {
    let Some(stats) = editor.renderer().map(renderer::Renderer::stats) else {
        return;
    };
    let gpu = shown.frames.last().and_then(|f| profile_trace::frame_gpu_ms(f));
    let interval = frame_interval_ms(&shown.spans);
    ui.horizontal_wrapped(|ui| {
        ui.label(format!("Frame interval {}", interval.map_or_else(|| "–".to_owned(), |v| format!("{v:.1} ms"))))
            .on_hover_text(
                "Wall time between the starts of the last two rendered frames: the editor's UI, waits for the \
                 GPU and the display, and any idle time between frames are all in it.",
            );
        ui.separator();
        ui.label(format!("Renderer CPU {:.3} ms", stats.cpu_frame_ms())).on_hover_text(
            "CPU time of the renderer for the latest frame: uploads, recording every pass and submitting. \
             The CPU lane below adds up the recording of each pass; neither includes the UI or GPU waits.",
        );
        ui.separator();
        let gpu_text = match shown.unreliable.last() {
            Some(Some(_)) => "unreliable".to_owned(),
            _ => gpu.map_or_else(|| "–".to_owned(), |g| format!("{g:.3} ms")),
        };
        ui.label(format!("GPU frame {gpu_text}"))
            .on_hover_text("Sum of the GPU timestamps of the latest frame's passes");
        if shown.unreliable_count() > 0 {
            ui.separator();
            ui.colored_label(
                ui.visuals().warn_fg_color,
                format!("{} frames with impossible GPU times (not plotted)", shown.unreliable_count()),
            );
        }
        ui.separator();
        ui.label(format!("{} draws ({} commands)", stats.draw_calls, stats.draw_commands));
        ui.separator();
        ui.label(format!("{} / {} visible", stats.visible_instances, stats.instances));
        ui.separator();
        ui.label(format!("{} B uploaded ({} writes)", stats.bytes_uploaded, stats.upload_writes));
    });
}

fn export_ui(ui: &mut egui::Ui, editor: &Editor, state: &mut ProfilerState, frames: &[Vec<PassTiming>]) {
    ui.horizontal(|ui| {
        if state.trace_path.is_empty() {
            state.trace_path = default_trace_path(editor).display().to_string();
        }
        let label = ui.label("Trace file");
        ui.add(egui::TextEdit::singleline(&mut state.trace_path).desired_width(ui.available_width() - 110.0))
            .labelled_by(label.id);
        if ui.add_enabled(!frames.is_empty(), egui::Button::new("Export trace")).clicked() {
            let path = std::path::PathBuf::from(state.trace_path.trim());
            state.message = Some(match profile_trace::write_chrome_trace(&path, frames) {
                Ok(()) => (false, format!("wrote {} frames to {}", frames.len(), path.display())),
                Err(e) => (true, format!("{e:#}")),
            });
        }
    });
}

/// The Profiler panel; returns true when the viewport must render again (a pass was toggled).
pub fn profiler_ui(ui: &mut egui::Ui, editor: &mut Editor, state: &mut ProfilerState) -> bool {
    state.shown = true;
    let Some(renderer) = editor.renderer() else {
        ui.weak("Nothing has rendered yet.");
        return false;
    };
    let timestamps = renderer.caps().timestamps;
    let (frames, spans) = match &state.frozen {
        Some(f) if state.paused => f.clone(),
        _ => {
            (renderer.pass_timings().iter().cloned().collect(), renderer.pass_timing_spans().iter().copied().collect())
        }
    };
    let palette = Palette::of(editor);
    let shown = Shown::new(frames, spans.clone());
    let frames = &shown.frames;
    ui.horizontal(|ui| {
        let label = if state.paused { "▶ Resume" } else { "⏸ Pause" };
        if ui.button(label).clicked() {
            state.paused = !state.paused;
            state.frozen = state.paused.then(|| (shown.frames.clone(), spans.clone()));
        }
        ui.label("History:");
        ui.selectable_value(&mut state.history_lane, Lane::Cpu, "CPU");
        ui.add_enabled_ui(timestamps, |ui| ui.selectable_value(&mut state.history_lane, Lane::Gpu, "GPU"));
        ui.weak(format!("{} frames", frames.len()));
    });
    if !timestamps {
        ui.colored_label(
            ui.visuals().warn_fg_color,
            "GPU times are unavailable: this device has no timestamp queries. Showing CPU times.",
        );
        state.history_lane = Lane::Cpu;
    }
    let latest = frames.last();
    totals_ui(ui, editor, &shown);
    ui.separator();
    egui::ScrollArea::vertical()
        .auto_shrink(false)
        .show(ui, |ui| {
            ui.strong("Latest frame");
            match latest {
                Some(frame) => {
                    let unreliable = shown.unreliable.last().and_then(Option::as_deref);
                    timeline_ui(ui, &palette, frame, timestamps, unreliable);
                }
                None => {
                    ui.weak("No frames yet.");
                }
            }
            ui.add_space(6.0);
            ui.strong(format!(
                "Last {} frames ({})",
                renderer::TIMING_HISTORY,
                if state.history_lane == Lane::Cpu { "CPU" } else { "GPU" }
            ));
            history_ui(ui, &palette, &shown, state.history_lane);
            ui.add_space(6.0);
            let toggled = table_ui(ui, editor, state, &palette, frames);
            ui.add_space(6.0);
            export_ui(ui, editor, state, frames);
            if let Some((error, text)) = &state.message {
                let color = if *error { ui.visuals().error_fg_color } else { ui.visuals().weak_text_color() };
                ui.colored_label(color, text);
            }
            toggled
        })
        .inner
}
