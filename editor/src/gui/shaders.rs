//! The Shaders panel: every shader the renderer loaded with its state (ok, or the error's file,
//! line, column, message and offending line; when it was last reloaded), a Force reload button
//! and Open, which opens a shader file in the system's editor (`xdg-open`, `open`, `start`).

use std::path::{Path, PathBuf};
use std::time::{SystemTime, UNIX_EPOCH};

use egui::{Color32, RichText};
use renderer::{ShaderState, ShaderStatus};

use super::console;
use crate::core::Editor;

/// State of the Shaders panel.
#[derive(Debug, Default)]
pub struct ShadersState {
    /// The last file Open was clicked for (tests read it).
    pub opened: Option<PathBuf>,
}

/// `hh:mm:ss` (UTC) of a time.
pub fn clock_utc(time: SystemTime) -> String {
    let seconds = time.duration_since(UNIX_EPOCH).map_or(0, |d| d.as_secs()) % 86_400;
    format!("{:02}:{:02}:{:02}", seconds / 3600, seconds / 60 % 60, seconds % 60)
}

/// One line for a shader's state, as the panel shows it.
pub fn state_text(status: &ShaderStatus) -> String {
    match (&status.state, status.reloaded_at) {
        (ShaderState::Error(_), _) => "error".into(),
        (ShaderState::Ok, Some(at)) => format!("reloaded at {} UTC", clock_utc(at)),
        (ShaderState::Ok, None) => "ok".into(),
    }
}

/// Opens `path` with the desktop's default application for it.
pub fn open_in_system_editor(path: &Path) -> Result<(), String> {
    let (program, args): (&str, &[&str]) = if cfg!(target_os = "windows") {
        ("cmd", &["/C", "start", ""])
    } else if cfg!(target_os = "macos") {
        ("open", &[])
    } else {
        ("xdg-open", &[])
    };
    let mut child = std::process::Command::new(program)
        .args(args)
        .arg(path)
        .spawn()
        .map_err(|e| format!("cannot open {} with {program}: {e}", path.display()))?;
    // Reap the launcher when it exits so it leaves no zombie behind.
    std::thread::spawn(move || child.wait());
    Ok(())
}

fn error_ui(ui: &mut egui::Ui, diagnostic: &renderer::shader_watch::ShaderDiagnostic) {
    let red = Color32::from_rgb(240, 90, 80);
    let e = &diagnostic.error;
    ui.label(RichText::new(format!("{}:{}:{}: {}", e.file, e.line, e.column, e.message)).monospace().color(red));
    if let Some(line) = &diagnostic.line_text {
        let caret = format!("{}^", " ".repeat(e.column.saturating_sub(1) as usize));
        ui.label(RichText::new(format!("{:>5} | {line}\n      | {caret}", e.line)).monospace());
    }
}

/// The Shaders panel.
pub fn shaders_ui(ui: &mut egui::Ui, editor: &mut Editor, state: &mut ShadersState) {
    let Some(library) = editor.renderer().map(renderer::Renderer::shaders) else {
        ui.weak("Nothing has rendered yet.");
        return;
    };
    let folder = library.folder().map(Path::to_path_buf);
    let mut force = false;
    ui.horizontal(|ui| {
        force = ui.button("Force reload").on_hover_text("Validate and rebuild every shader now").clicked();
        match &folder {
            Some(dir) if library.is_watching() => ui.label(format!("watching {}", dir.display())),
            Some(dir) => ui.label(format!("{} (not watched)", dir.display())),
            None => ui.weak("built-in shaders: start with --shaders DIR to edit them"),
        };
    });
    ui.separator();
    let statuses = library.statuses();
    let mut open = None;
    egui::ScrollArea::vertical().auto_shrink(false).show(ui, |ui| {
        egui::Grid::new("shaders-grid").num_columns(4).striped(true).show(ui, |ui| {
            for status in &statuses {
                let (icon, color) = match status.state {
                    ShaderState::Ok => ("✔", Color32::from_rgb(110, 200, 120)),
                    ShaderState::Error(_) => ("⚠", Color32::from_rgb(240, 90, 80)),
                };
                ui.label(RichText::new(icon).color(color));
                ui.label(RichText::new(&status.name).strong())
                    .on_hover_text(format!("imports: {}", status.files.join(", ")));
                let file = match &status.state {
                    ShaderState::Error(d) if !d.error.file.is_empty() => d.error.file.clone(),
                    _ => status.name.clone(),
                };
                if ui.add_enabled(folder.is_some(), egui::Button::new("Open")).on_hover_text(&file).clicked() {
                    open = folder.as_ref().map(|dir| dir.join(&file));
                }
                ui.label(RichText::new(state_text(status)).color(color));
                ui.end_row();
                if let ShaderState::Error(diagnostic) = &status.state {
                    for _ in 0..3 {
                        ui.label("");
                    }
                    ui.vertical(|ui| error_ui(ui, diagnostic));
                    ui.end_row();
                }
            }
        });
    });
    if force && let Some(renderer) = editor.renderer_mut() {
        renderer.shaders_mut().force_reload();
    }
    if let Some(path) = open {
        if let Err(e) = open_in_system_editor(&path) {
            console::report(log::Level::Error, &e);
        }
        state.opened = Some(path);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn clock_shows_hours_minutes_seconds() {
        let t = UNIX_EPOCH + Duration::from_secs(3 * 86_400 + 9 * 3600 + 5 * 60 + 7);
        assert_eq!(clock_utc(t), "09:05:07");
    }
}
