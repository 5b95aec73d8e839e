//! The menu bar (File, Edit, Tools, Window), the global shortcuts (undo, redo, save), and the modal
//! dialogs: path entry, importing, the unsaved-changes question and the recovery offer.

use egui::{Key, KeyboardShortcut, Modifiers};

use super::GuiState;
use super::console::report;
use super::files::{self, CloseState, PathAction, PathDialog};
use crate::core::{Editor, EditorCommand};

const UNDO: KeyboardShortcut = KeyboardShortcut::new(Modifiers::COMMAND, Key::Z);
const REDO: KeyboardShortcut = KeyboardShortcut::new(Modifiers::COMMAND.plus(Modifiers::SHIFT), Key::Z);
const REDO_Y: KeyboardShortcut = KeyboardShortcut::new(Modifiers::COMMAND, Key::Y);
const SAVE: KeyboardShortcut = KeyboardShortcut::new(Modifiers::COMMAND, Key::S);

fn run(editor: &mut Editor, command: EditorCommand) -> bool {
    match editor.execute(command) {
        Ok(()) => true,
        Err(e) => {
            report(log::Level::Error, &format!("{e:#}"));
            false
        }
    }
}

/// Undo / redo / save shortcuts (redo is consumed before undo: it has more modifiers).
pub fn shortcuts(ctx: &egui::Context, editor: &mut Editor, gui: &mut GuiState) {
    if ctx.text_edit_focused() {
        return;
    }
    let (redo, undo, save) = ctx.input_mut(|i| {
        let redo = i.consume_shortcut(&REDO) || i.consume_shortcut(&REDO_Y);
        (redo, i.consume_shortcut(&UNDO), i.consume_shortcut(&SAVE))
    });
    if redo {
        run(editor, EditorCommand::Redo);
    } else if undo {
        run(editor, EditorCommand::Undo);
    }
    if save {
        super::save(editor, gui);
    }
}

fn open_dialog(gui: &mut GuiState, action: PathAction) {
    gui.panels.files.dialog = Some(PathDialog { action, text: String::new() });
}

/// Brings a panel's tab to the front (adding it to the focused leaf if the layout lacks it).
pub fn show_tab(gui: &mut GuiState, tab: super::dock::Tab) {
    match gui.dock.find_tab(&tab) {
        Some(path) => {
            let _ = gui.dock.set_active_tab(path);
            gui.dock.set_focused_node_and_surface(path.node_path());
        }
        None => gui.dock.push_to_focused_leaf(tab),
    }
}

/// The menu bar.
pub fn menu_bar_ui(ui: &mut egui::Ui, editor: &mut Editor, gui: &mut GuiState) {
    egui::MenuBar::new().ui(ui, |ui| {
        ui.menu_button("File", |ui| {
            if ui.button("New project…").clicked() {
                open_dialog(gui, PathAction::NewProject);
            }
            if ui.button("Open project…").clicked() {
                open_dialog(gui, PathAction::OpenProject);
            }
            ui.menu_button("Open recent", |ui| {
                if gui.panels.files.recent.is_empty() {
                    ui.weak("(none)");
                }
                for path in gui.panels.files.recent.clone() {
                    if ui.button(path.display().to_string()).clicked() {
                        super::open_project(editor, gui, &path);
                    }
                }
            });
            ui.separator();
            if ui.add(egui::Button::new("Save").shortcut_text(ui.ctx().format_shortcut(&SAVE))).clicked() {
                super::save(editor, gui);
            }
            if ui.button("Save As…").clicked() {
                open_dialog(gui, PathAction::SaveAs);
            }
            ui.separator();
            if ui.button("Import…").clicked() {
                open_dialog(gui, PathAction::Import);
            }
            ui.separator();
            if ui.button("Quit").clicked() {
                gui.panels.files.close = if editor.dirty { CloseState::Asking } else { CloseState::Quit };
            }
        });
        ui.menu_button("Edit", |ui| {
            let undo = editor.undo.undo_label().map(|l| format!("Undo {l}"));
            let redo = editor.undo.redo_label().map(|l| format!("Redo {l}"));
            let b = egui::Button::new(undo.as_deref().unwrap_or("Undo")).shortcut_text(ui.ctx().format_shortcut(&UNDO));
            if ui.add_enabled(undo.is_some(), b).clicked() {
                run(editor, EditorCommand::Undo);
            }
            let b = egui::Button::new(redo.as_deref().unwrap_or("Redo")).shortcut_text(ui.ctx().format_shortcut(&REDO));
            if ui.add_enabled(redo.is_some(), b).clicked() {
                run(editor, EditorCommand::Redo);
            }
            ui.separator();
            super::outliner::entity_menu_ui(ui, editor, None);
            ui.separator();
            if ui.button("Frame selected  (F)").clicked() {
                editor.frame_selection();
            }
            if ui.button("Frame all").clicked() {
                editor.frame_all();
            }
        });
        ui.menu_button("Tools", |ui| tools_menu_ui(ui, editor));
        ui.menu_button("Window", |ui| {
            for tab in super::dock::Tab::ALL {
                if ui.button(tab.title()).clicked() {
                    show_tab(gui, tab);
                }
            }
            ui.separator();
            if ui.button("Reset layout").clicked() {
                gui.dock = super::dock::default_layout();
            }
        });
        ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
            ui.weak(editor.title());
        });
    });
}

/// Tools > Record script: records every command as script steps; stopping writes the script
/// to `<project>/.editor/recorded-<unix time>.script.ron` (see docs/scripting.md).
pub fn tools_menu_ui(ui: &mut egui::Ui, editor: &mut Editor) {
    if editor.recording.is_none() {
        if ui.button("Record script").clicked() {
            editor.start_recording();
            report(log::Level::Info, "recording commands as a script");
        }
        return;
    }
    let steps = editor.recording.as_ref().map_or(0, Vec::len);
    if ui.button(format!("Stop recording and save ({steps} steps)")).clicked() {
        let script = editor.stop_recording();
        let dir = editor.project.as_ref().map_or_else(std::env::temp_dir, |p| p.root.join(".editor"));
        let stamp = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_secs());
        let path = dir.join(format!("recorded-{stamp}.script.ron"));
        let written = ron::ser::to_string_pretty(&script, ron::ser::PrettyConfig::new())
            .map_err(|e| e.to_string())
            .and_then(|text| {
                std::fs::create_dir_all(&dir).and_then(|()| std::fs::write(&path, text)).map_err(|e| e.to_string())
            });
        match written {
            Ok(()) => report(log::Level::Info, &format!("recorded script written to {}", path.display())),
            Err(e) => report(log::Level::Error, &format!("cannot write {}: {e}", path.display())),
        }
    }
}

fn path_dialog_ui(ctx: &egui::Context, editor: &mut Editor, gui: &mut GuiState) {
    let Some(mut dialog) = gui.panels.files.dialog.clone() else {
        return;
    };
    let mut close = false;
    let mut submit = false;
    egui::Modal::new(egui::Id::unique("path-dialog")).show(ctx, |ui| {
        ui.heading(dialog.action.title());
        ui.horizontal(|ui| {
            let r =
                ui.add(egui::TextEdit::singleline(&mut dialog.text).desired_width(420.0).hint_text("/path/to/folder"));
            r.request_focus();
            submit |= ui.input(|i| i.key_pressed(Key::Enter));
            if ui.button("Browse…").clicked() {
                match files::browse(dialog.action) {
                    Some(p) => dialog.text = p.display().to_string(),
                    None => report(log::Level::Info, "no native file dialog answered; type the path"),
                }
            }
        });
        ui.horizontal(|ui| {
            submit |= ui.button("OK").clicked();
            close |= ui.button("Cancel").clicked() || ui.input(|i| i.key_pressed(Key::Escape));
        });
    });
    gui.panels.files.dialog = Some(dialog.clone());
    if close {
        gui.panels.files.dialog = None;
    } else if submit && !dialog.text.trim().is_empty() {
        gui.panels.files.dialog = None;
        let path = std::path::PathBuf::from(dialog.text.trim());
        match dialog.action {
            PathAction::OpenProject => super::open_project(editor, gui, &path),
            PathAction::NewProject => {
                super::save_layout(editor, gui);
                if run(editor, EditorCommand::NewStarterProject { path: path.clone() }) {
                    super::after_open(editor, gui);
                }
            }
            PathAction::SaveAs => {
                if run(editor, EditorCommand::SaveAs { path: path.clone() }) {
                    gui.panels.files.add_recent(&path);
                    super::save_layout(editor, gui);
                    gui.panels.toasts.info(format!("Saved as {}", path.display()));
                }
            }
            PathAction::Import => gui.panels.files.request_import(path, None),
        }
    }
}

/// The modal dialogs of this frame.
pub fn modals_ui(ctx: &egui::Context, editor: &mut Editor, gui: &mut GuiState) {
    path_dialog_ui(ctx, editor, gui);
    if let Some(running) = &gui.panels.files.running {
        // Not modal: the editor stays usable while the worker reads the file.
        let name = running.file.file_name().map_or_else(String::new, |n| n.to_string_lossy().into_owned());
        let queued = gui.panels.files.imports.len();
        egui::Window::new("Importing")
            .collapsible(false)
            .resizable(false)
            .anchor(egui::Align2::RIGHT_BOTTOM, egui::vec2(-16.0, -16.0))
            .show(ctx, |ui| {
                ui.horizontal(|ui| {
                    ui.spinner();
                    // A .gltf's own size says little (its buffers and images are other files).
                    let size = if running.file_bytes >= 100_000 {
                        format!(" ({:.1} MB)", running.file_bytes as f64 / 1e6)
                    } else {
                        String::new()
                    };
                    ui.label(format!("{name}{size} · {:.1} s", running.started.elapsed().as_secs_f64()));
                });
                ui.weak("Reading geometry and decoding images on a worker thread");
                if queued > 0 {
                    ui.weak(format!("{queued} more queued"));
                }
            });
    }
    if gui.panels.files.close == CloseState::Asking {
        egui::Modal::new(egui::Id::unique("close-dialog")).show(ctx, |ui| {
            ui.heading("Unsaved changes");
            ui.label(format!("Save the changes to {} before closing?", editor.scene_name));
            ui.horizontal(|ui| {
                if ui.button("Save").clicked() && super::save(editor, gui) {
                    gui.panels.files.close = CloseState::Quit;
                }
                if ui.button("Discard").clicked() {
                    files::remove_recovery(editor);
                    gui.panels.files.close = CloseState::Quit;
                }
                if ui.button("Cancel").clicked() {
                    gui.panels.files.close = CloseState::Open;
                }
            });
        });
    }
    if let Some(recovery) = gui.panels.files.recovery_offer.clone() {
        egui::Modal::new(egui::Id::unique("recovery-dialog")).show(ctx, |ui| {
            ui.heading("Recover unsaved work?");
            ui.label(format!(
                "{} is newer than the saved scene (the editor did not close cleanly).",
                recovery.display()
            ));
            ui.horizontal(|ui| {
                if ui.button("Restore").clicked() {
                    gui.panels.files.recovery_offer = None;
                    match files::restore_recovery(editor) {
                        Ok(()) => gui.panels.toasts.info("Restored the recovery file; save to keep it"),
                        Err(e) => report(log::Level::Error, &format!("restore failed: {e:#}")),
                    }
                    gui.panels.viewport.rendered_camera = None;
                }
                if ui.button("Discard").clicked() {
                    gui.panels.files.recovery_offer = None;
                    files::remove_recovery(editor);
                }
            });
        });
    }
}
