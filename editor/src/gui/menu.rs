//! The menu bar (File, Edit, Tools, Window, and the recording indicator), the global shortcuts
//! (undo, redo, save), and the modal dialogs: path entry with the in-app browser, importing,
//! the unsaved-changes question and the recovery offer.

use egui::{Key, KeyboardShortcut, Modifiers};

use super::GuiState;
use super::console::report;
use super::file_browser::BrowseOutcome;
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

/// Opens the path dialog for `action`; an import opens straight into the in-app browser when
/// no native dialog is available.
pub fn open_dialog(editor: &Editor, gui: &mut GuiState, action: PathAction, text: String) {
    let mut dialog = PathDialog::new(action, text);
    if action == PathAction::Import && !gui.panels.files.native_dialogs {
        dialog.browser = Some(action.browser(&files::browse_start(editor)));
    }
    gui.panels.files.dialog = Some(dialog);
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
                open_dialog(editor, gui, PathAction::NewProject, String::new());
            }
            if ui.button("Open project…").clicked() {
                open_dialog(editor, gui, PathAction::OpenProject, String::new());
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
                open_dialog(editor, gui, PathAction::SaveAs, String::new());
            }
            ui.separator();
            if ui.button("Import…").clicked() {
                open_dialog(editor, gui, PathAction::Import, String::new());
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
        ui.menu_button("Tools", |ui| tools_menu_ui(ui, editor, gui));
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
            recording_indicator_ui(ui, editor);
        });
    });
}

/// The red dot and "REC" shown in the menu bar while commands are being recorded.
fn recording_indicator_ui(ui: &mut egui::Ui, editor: &Editor) {
    let Some(steps) = editor.recording.as_ref().map(Vec::len) else { return };
    let red = egui::Color32::from_rgb(230, 40, 40);
    ui.separator();
    let hover = format!("Recording commands as a script ({steps} steps); Tools > Stop recording");
    ui.label(egui::RichText::new("REC").strong().color(red)).on_hover_text(hover);
    // A painted dot: the default fonts have no "●".
    let (dot, _) = ui.allocate_exact_size(egui::vec2(10.0, 10.0), egui::Sense::hover());
    ui.painter().circle_filled(dot.center(), 5.0, red);
}

/// Tools > Record script: records every command as script steps; stopping asks where to save
/// the script (default `<project>/.editor/recorded-<unix time>.script.ron`; docs/scripting.md).
pub fn tools_menu_ui(ui: &mut egui::Ui, editor: &mut Editor, gui: &mut GuiState) {
    if editor.recording.is_none() {
        if ui.button("Record script").clicked() {
            editor.start_recording();
            report(log::Level::Info, "recording commands as a script");
        }
        return;
    }
    let steps = editor.recording.as_ref().map_or(0, Vec::len);
    if ui.button(format!("Stop recording… ({steps} steps)")).clicked() {
        gui.panels.files.pending_script = Some(editor.stop_recording());
        let path = files::default_script_path(editor).display().to_string();
        open_dialog(editor, gui, PathAction::SaveScript, path);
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
            let r = ui
                .add(egui::TextEdit::singleline(&mut dialog.text).desired_width(420.0).hint_text(dialog.action.hint()));
            if dialog.browser.is_none() {
                r.request_focus();
                submit |= ui.input(|i| i.key_pressed(Key::Enter));
            }
            if ui.button("Browse…").clicked() {
                if gui.panels.files.native_dialogs {
                    if let Some(p) = files::browse(dialog.action) {
                        dialog.text = p.display().to_string();
                    }
                } else {
                    dialog.browser = Some(dialog.action.browser(&files::browse_start(editor)));
                }
            }
        });
        if let Some(browser) = &mut dialog.browser {
            match browser.ui(ui) {
                BrowseOutcome::Browsing => {}
                BrowseOutcome::Picked(path) => {
                    dialog.text = path.display().to_string();
                    dialog.browser = None;
                    submit = true;
                }
                BrowseOutcome::Cancelled => dialog.browser = None,
            }
            ui.separator();
        }
        ui.horizontal(|ui| {
            submit |= ui.button("OK").clicked();
            close |= ui.button("Cancel").clicked() || ui.input(|i| i.key_pressed(Key::Escape));
        });
    });
    gui.panels.files.dialog = Some(dialog.clone());
    if close {
        gui.panels.files.dialog = None;
        if dialog.action == PathAction::SaveScript && gui.panels.files.pending_script.take().is_some() {
            report(log::Level::Info, "the recorded script was discarded");
        }
    } else if submit && !dialog.text.trim().is_empty() {
        gui.panels.files.dialog = None;
        let path = std::path::PathBuf::from(dialog.text.trim());
        match dialog.action {
            PathAction::OpenProject => super::open_project(editor, gui, &path),
            PathAction::NewProject => {
                super::save_layout(editor, gui);
                if run(editor, EditorCommand::NewStarterProject { path: path.clone(), overwrite: false }) {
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
            PathAction::SaveScript => {
                if let Some(script) = gui.panels.files.pending_script.take() {
                    match files::write_script(&script, &path) {
                        Ok(()) => report(log::Level::Info, &format!("recorded script written to {}", path.display())),
                        Err(e) => {
                            report(log::Level::Error, &format!("cannot write {}: {e:#}", path.display()));
                            // Keep it: the dialog asks again.
                            gui.panels.files.pending_script = Some(script);
                            gui.panels.files.dialog = Some(dialog);
                        }
                    }
                }
            }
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
