//! The Assets panel: the files under the project's `assets/` folder as a tree, then the editor's
//! built-in starter models (`core::builtin`); model files (glTF, GLB, OBJ, FBX) have an Import button
//! that brings them into the scene (an import copies the files into the project).

use std::path::{Path, PathBuf};

use crate::core::Editor;

/// Model files the editor imports (`ecs_bridge::import::MODEL_EXTENSIONS`).
pub fn is_model(path: &Path) -> bool {
    ecs_bridge::import::is_model_file(path)
}

fn dir_ui(ui: &mut egui::Ui, dir: &Path, depth: usize, import: &mut Option<PathBuf>) {
    let Ok(read) = std::fs::read_dir(dir) else {
        return;
    };
    let mut entries: Vec<_> = read.filter_map(Result::ok).map(|e| e.path()).collect();
    entries.sort();
    for path in entries.into_iter().take(2000) {
        let name = path.file_name().map_or_else(String::new, |n| n.to_string_lossy().into_owned());
        if path.is_dir() {
            if depth < 8 {
                egui::CollapsingHeader::new(format!("📁 {name}"))
                    .id_salt(&path)
                    .show(ui, |ui| dir_ui(ui, &path, depth + 1, import));
            }
        } else {
            ui.horizontal(|ui| {
                ui.label(format!("🗋 {name}"));
                if is_model(&path) && ui.small_button("Import").clicked() {
                    *import = Some(path.clone());
                }
            });
        }
    }
}

/// The built-in starter models, each with an Import button.
fn starter_ui(ui: &mut egui::Ui, import: &mut Option<PathBuf>) {
    let models = crate::core::builtin::starter_models();
    egui::CollapsingHeader::new("Starter models").default_open(true).show(ui, |ui| {
        if models.is_empty() {
            ui.weak(format!("No built-in models at {}", crate::core::builtin::assets_dir().display()));
        }
        for model in models {
            let name = model.file_stem().map_or_else(String::new, |n| n.to_string_lossy().into_owned());
            ui.horizontal(|ui| {
                ui.label(format!("🗋 {name}"));
                if ui.small_button("Import").on_hover_text(model.display().to_string()).clicked() {
                    *import = Some(model.clone());
                }
            });
        }
    });
}

/// The Assets panel; returns a model file the user asked to import.
pub fn assets_ui(ui: &mut egui::Ui, editor: &Editor) -> Option<PathBuf> {
    let Some(project) = &editor.project else {
        ui.weak("No project is open.");
        return None;
    };
    let root = project.root.join("assets");
    ui.weak(root.display().to_string());
    ui.separator();
    let mut import = None;
    egui::ScrollArea::vertical().auto_shrink(false).show(ui, |ui| {
        if root.is_dir() {
            dir_ui(ui, &root, 0, &mut import);
        } else {
            ui.weak("The project has no assets yet; File > Import adds some.");
        }
        ui.separator();
        starter_ui(ui, &mut import);
    });
    import
}
