//! The Profiler panel: the latest frame as a CPU and a GPU lane of pass bars, the last 300
//! frames stacked by pass with a 16.6 ms line, per-pass statistics, pass toggles, frame totals
//! and Chrome trace export. While it is shown and not paused the viewport renders every frame.

use egui::{Color32, Rect, RichText, Sense, Stroke, pos2, vec2};
use renderer::graph::PassTiming;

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
    /// The frames held while paused.
    frozen: Option<Vec<Vec<PassTiming>>>,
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
fn timeline_ui(ui: &mut egui::Ui, palette: &Palette, frame: &[PassTiming], timestamps: bool) {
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
                let text = if timestamps { "waiting for GPU times…" } else { "GPU times are unavailable" };
                ui.painter_at(rect).rect_filled(rect, 2.0, ui.visuals().extreme_bg_color);
                ui.painter().text(
                    rect.center(),
                    egui::Align2::CENTER_CENTER,
                    text,
                    egui::FontId::proportional(11.0),
                    ui.visuals().weak_text_color(),
                );
            } else {
                lane_ui(ui, palette, rect, width / total_ms.max(1e-6) as f32, bars, lane);
            }
        });
    }
    ui.horizontal(|ui| {
        ui.add_space(label_w + 8.0);
        ui.weak(format!("from the frame start; each lane spans its total: CPU {cpu_at:.3} ms, GPU {gpu_at:.3} ms"));
    });
}

fn value(t: &PassTiming, lane: Lane) -> f64 {
    match lane {
        Lane::Cpu => t.cpu_ms,
        Lane::Gpu => t.gpu_ms.unwrap_or(0.0),
    }
}

/// The last 300 frames, one column each, stacked by pass, with the 16.6 ms line.
fn history_ui(ui: &mut egui::Ui, palette: &Palette, frames: &[Vec<PassTiming>], lane: Lane) {
    let height = 130.0;
    let (rect, response) = ui.allocate_exact_size(vec2(ui.available_width().max(50.0), height), Sense::hover());
    let painter = ui.painter_at(rect);
    painter.rect_filled(rect, 2.0, ui.visuals().extreme_bg_color);
    let slots = renderer::TIMING_HISTORY.max(1);
    let col_w = rect.width() / slots as f32;
    // Scale to the 95th percentile so one slow frame (the first, a resize) does not flatten
    // the rest; taller columns are clipped at the top.
    let totals: Vec<f64> = frames.iter().map(|f| f.iter().map(|t| value(t, lane)).sum()).collect();
    let typical = TimeStats::of(&totals).map_or(0.0, |s| s.p95_ms);
    let top_ms = (typical.max(BUDGET_MS) * 1.25) as f32;
    let y_of = |v: f32| rect.bottom() - v / top_ms * rect.height();
    let first_slot = slots.saturating_sub(frames.len());
    for (i, frame) in frames.iter().enumerate() {
        let x0 = rect.left() + (first_slot + i) as f32 * col_w;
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
    let y = y_of(BUDGET_MS as f32);
    painter
        .line_segment([pos2(rect.left(), y), pos2(rect.right(), y)], Stroke::new(1.0, Color32::from_rgb(230, 80, 80)));
    painter.text(
        pos2(rect.left() + 4.0, y - 2.0),
        egui::Align2::LEFT_BOTTOM,
        "16.6 ms",
        egui::FontId::proportional(11.0),
        Color32::from_rgb(230, 80, 80),
    );
    painter.text(
        rect.right_top() + vec2(-4.0, 2.0),
        egui::Align2::RIGHT_TOP,
        format!("{top_ms:.1} ms"),
        egui::FontId::proportional(11.0),
        ui.visuals().weak_text_color(),
    );
    if let Some(pos) = response.hover_pos() {
        let slot = ((pos.x - rect.left()) / col_w) as usize;
        if let Some(frame) = slot.checked_sub(first_slot).and_then(|i| frames.get(i)) {
            let lines: Vec<String> = frame.iter().map(|t| format!("{}: {:.3} ms", t.name, value(t, lane))).collect();
            let total: f64 = frame.iter().map(|t| value(t, lane)).sum();
            response.on_hover_text_at_pointer(format!(
                "frame {} of {}: {total:.3} ms\n{}",
                slot - first_slot + 1,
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

fn totals_ui(ui: &mut egui::Ui, editor: &Editor, latest: Option<&Vec<PassTiming>>) {
    let Some(stats) = editor.renderer().map(renderer::Renderer::stats) else {
        return;
    };
    let gpu = latest.and_then(|f| profile_trace::frame_gpu_ms(f));
    ui.horizontal_wrapped(|ui| {
        ui.label(format!("CPU frame {:.3} ms", stats.cpu_frame_ms()));
        ui.separator();
        ui.label(format!("GPU frame {}", gpu.map_or_else(|| "–".to_owned(), |g| format!("{g:.3} ms"))));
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
    let frames: Vec<Vec<PassTiming>> = match &state.frozen {
        Some(f) if state.paused => f.clone(),
        _ => renderer.pass_timings().iter().cloned().collect(),
    };
    let palette = Palette::of(editor);
    ui.horizontal(|ui| {
        let label = if state.paused { "▶ Resume" } else { "⏸ Pause" };
        if ui.button(label).clicked() {
            state.paused = !state.paused;
            state.frozen = state.paused.then(|| frames.clone());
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
    totals_ui(ui, editor, latest);
    ui.separator();
    egui::ScrollArea::vertical()
        .auto_shrink(false)
        .show(ui, |ui| {
            ui.strong("Latest frame");
            match latest {
                Some(frame) => timeline_ui(ui, &palette, frame, timestamps),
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
            history_ui(ui, &palette, &frames, state.history_lane);
            ui.add_space(6.0);
            let toggled = table_ui(ui, editor, state, &palette, &frames);
            ui.add_space(6.0);
            export_ui(ui, editor, state, &frames);
            if let Some((error, text)) = &state.message {
                let color = if *error { ui.visuals().error_fg_color } else { ui.visuals().weak_text_color() };
                ui.colored_label(color, text);
            }
            toggled
        })
        .inner
}
