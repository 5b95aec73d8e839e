//! The desktop shell: a winit window, egui through egui-winit and egui-wgpu, docking panels
//! (egui_dock) over the windowless [`Editor`]. Each panel is a `*_ui` function taking
//! `&mut egui::Ui`, `&mut Editor` and its state, so tests host panels in an egui_kittest harness.

pub mod app;
pub mod assets_panel;
pub mod camera_ui;
pub mod console;
pub mod dock;
pub mod file_browser;
pub mod files;
pub mod gizmo;
pub mod groups;
pub mod inspector;
pub mod material_ui;
pub mod menu;
pub mod outliner;
pub mod picking;
pub mod profiler;
pub mod profiler_checks;
pub mod redraw;
pub mod render_settings;
pub mod shaders;
pub mod variants_ui;
pub mod viewport;
pub mod viewport_mirror;

use std::path::{Path, PathBuf};

use egui_dock::{DockArea, DockState};

use crate::core::{Editor, EditorCommand};
pub use app::run;
use dock::Tab;

/// State of every panel (apart from the dock layout, which borrows separately).
#[derive(Debug)]
pub struct Panels {
    pub viewport: viewport::ViewportState,
    pub outliner: outliner::OutlinerState,
    pub inspector: inspector::InspectorState,
    pub console: console::ConsoleState,
    pub toasts: console::Toasts,
    pub files: files::FilesState,
    pub groups: groups::GroupsState,
    pub profiler: profiler::ProfilerState,
    pub shaders: shaders::ShadersState,
}

/// Everything the shell keeps between frames.
pub struct GuiState {
    pub dock: DockState<Tab>,
    pub panels: Panels,
}

impl GuiState {
    /// Shell state with the default layout; the recent list is read from `config_dir`.
    pub fn new(config_dir: Option<PathBuf>) -> Self {
        Self {
            dock: dock::default_layout(),
            panels: Panels {
                viewport: viewport::ViewportState::new(),
                outliner: outliner::OutlinerState::default(),
                inspector: inspector::InspectorState::default(),
                console: console::ConsoleState::default(),
                toasts: console::Toasts::default(),
                files: files::FilesState::with_config_dir(config_dir),
                groups: groups::GroupsState::default(),
                profiler: profiler::ProfilerState::default(),
                shaders: shaders::ShadersState::default(),
            },
        }
    }
}

/// Saves the scene (or asks for a folder when there is no project); true when it was saved.
pub fn save(editor: &mut Editor, gui: &mut GuiState) -> bool {
    if editor.project.is_none() {
        gui.panels.files.dialog = Some(files::PathDialog::new(files::PathAction::SaveAs, String::new()));
        return false;
    }
    match editor.execute(EditorCommand::Save) {
        Ok(()) => {
            files::remove_recovery(editor);
            save_layout(editor, gui);
            let path = editor.scene_path().map(|p| p.display().to_string()).unwrap_or_default();
            gui.panels.toasts.info(format!("Saved {path}"));
            log::info!("saved {path}");
            true
        }
        Err(e) => {
            console::report(log::Level::Error, &format!("save failed: {e:#}"));
            false
        }
    }
}

/// Stores the dock layout in the open project.
pub fn save_layout(editor: &Editor, gui: &GuiState) {
    if let Some(p) = &editor.project
        && let Err(e) = dock::save_layout(&p.root, &gui.dock)
    {
        log::warn!("cannot save the layout: {e:#}");
    }
}

/// Opens a project (its layout, recent entry and recovery offer come with it).
pub fn open_project(editor: &mut Editor, gui: &mut GuiState, path: &Path) {
    save_layout(editor, gui);
    match editor.execute(EditorCommand::OpenProject { path: path.to_path_buf(), scene: None }) {
        Ok(()) => after_open(editor, gui),
        Err(e) => console::report(log::Level::Error, &format!("{e:#}")),
    }
}

/// Updates the shell after a project was opened or created.
pub fn after_open(editor: &mut Editor, gui: &mut GuiState) {
    if let Some(p) = editor.project.clone() {
        gui.dock = dock::load_layout(&p.root);
        gui.panels.files.add_recent(&p.root);
        gui.panels.files.check_recovery(editor);
        log::info!("opened {} ({} entities)", p.root.display(), editor.world.len());
    }
    gui.panels.outliner = outliner::OutlinerState::default();
    gui.panels.viewport.rendered_camera = None;
}

/// Drives the import queue: starts the next import on a worker thread, and when its thread
/// is done spawns the result into the world as one undoable step (or reports its error).
fn imports_tick(ctx: &egui::Context, editor: &mut Editor, gui: &mut GuiState) {
    let files = &mut gui.panels.files;
    if let Some(running) = files.running.take_if(|r| r.handle.is_finished()) {
        let prepared = running.handle.join().unwrap_or_else(|_| Err(anyhow::anyhow!("the import thread panicked")));
        let file = running.file;
        match prepared.and_then(|p| editor.finish_import(&file, p, None, running.position)) {
            Ok(()) => {
                let n = editor.last_import.as_ref().map_or(0, |s| s.entities);
                let seconds = running.started.elapsed().as_secs_f64();
                // `finish_import` logged each warning (skipped textures...) to the console.
                let warnings = match editor.last_import.as_ref().map_or(0, |s| s.warnings.len()) {
                    0 => String::new(),
                    1 => ", 1 warning in the Console".to_owned(),
                    w => format!(", {w} warnings in the Console"),
                };
                gui.panels.toasts.info(format!("Imported {} ({n} entities, {seconds:.1} s{warnings})", file.display()));
                log::info!("imported {} in {seconds:.2} s", file.display());
            }
            Err(e) => console::report(log::Level::Error, &format!("import of {} failed: {e:#}", file.display())),
        }
        ctx.request_repaint();
    }
    if files.running.is_none()
        && let Some((file, position)) = files.imports.pop_front()
    {
        match editor.import_job(&file) {
            Ok(job) => {
                let file_bytes = std::fs::metadata(&file).map_or(0, |m| m.len());
                let spawned = std::thread::Builder::new().name("import".into()).spawn(move || job.run());
                match spawned {
                    Ok(handle) => {
                        files.running = Some(files::RunningImport {
                            file,
                            position,
                            started: std::time::Instant::now(),
                            file_bytes,
                            handle,
                        });
                    }
                    Err(e) => console::report(log::Level::Error, &format!("cannot start the import thread: {e}")),
                }
            }
            Err(e) => console::report(log::Level::Error, &format!("import of {} failed: {e:#}", file.display())),
        }
    }
    if files.running.is_some() {
        // Keep the progress window moving and notice when the thread is done.
        ctx.request_repaint_after(std::time::Duration::from_millis(100));
    }
}

/// The whole window for one frame: menu bar, docked panels, dialogs and toasts.
pub fn shell_ui(ui: &mut egui::Ui, editor: &mut Editor, gui: &mut GuiState) {
    let ctx = ui.ctx().clone();
    let selection_before = editor.selection.clone();
    let changes_before = editor.world.journal().total();
    imports_tick(&ctx, editor, gui);
    menu::shortcuts(&ctx, editor, gui);
    egui::Panel::top("menu-bar").show(ui, |ui| menu::menu_bar_ui(ui, editor, gui));
    egui::CentralPanel::default().frame(egui::Frame::NONE).show(ui, |ui| {
        let mut viewer = dock::Viewer { editor, panels: &mut gui.panels };
        DockArea::new(&mut gui.dock)
            .style(egui_dock::Style::from_egui(ui.style().as_ref()))
            .show_leaf_close_all_buttons(false)
            .show_leaf_collapse_buttons(false)
            .show_inside(ui, &mut viewer);
    });
    for (file, at) in std::mem::take(&mut gui.panels.viewport.dropped) {
        if assets_panel::is_model(&file) {
            gui.panels.files.request_import(file, at);
        } else {
            console::report(
                log::Level::Error,
                &format!(
                    "cannot import {}: not a .{} file",
                    file.display(),
                    ecs_bridge::import::MODEL_EXTENSIONS.join(", .")
                ),
            );
        }
    }
    menu::modals_ui(&ctx, editor, gui);
    // Every panel and modal has run: the overlay shows the state the viewport renders next.
    viewport::overlay_ui(&ctx, editor, &mut gui.panels.viewport);
    gui.panels.files.autosave_tick(editor);
    if let Some(renderer) = editor.renderer() {
        console::report_gpu_errors(&renderer.gpu.uncaptured_errors);
    }
    gui.panels.toasts.scan_log(&mut gui.panels.console);
    gui.panels.toasts.toasts_ui(&ctx);
    // A command run late in the frame (a drop on an outliner row, a pick) changed what panels
    // drawn earlier show: draw once more rather than wait for the next input event.
    if editor.world.journal().total() != changes_before || editor.selection != selection_before {
        ctx.request_repaint();
    }
}
