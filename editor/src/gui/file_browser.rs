//! An in-app file browser for when no native dialog answers (no desktop portal, no zenity):
//! walk up and into folders (one click), see the files with the wanted extensions, pick one
//! with a double-click or the action button. It can also pick a folder or name a file to save.

use std::path::{Path, PathBuf};

/// What the browser picks.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum BrowseMode {
    /// An existing file with one of these extensions (lower case, no dot).
    OpenFile { extensions: Vec<String> },
    /// A file name to write, given the extension it gets when typed without one.
    SaveFile { extension: String },
    /// A folder (the one shown).
    Folder,
}

/// What a frame of the browser ended with.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum BrowseOutcome {
    Browsing,
    Picked(PathBuf),
    Cancelled,
}

/// The folders and wanted files of one folder, sorted by name.
#[derive(Clone, Debug, Default)]
struct Listing {
    folders: Vec<PathBuf>,
    files: Vec<PathBuf>,
    error: Option<String>,
}

/// The browser's state: where it is, what is selected, what it picks.
#[derive(Clone, Debug)]
pub struct FileBrowser {
    pub mode: BrowseMode,
    pub dir: PathBuf,
    pub selected: Option<PathBuf>,
    /// The name typed in save mode.
    pub file_name: String,
    /// The action button's label ("Import", "Save", "Choose folder").
    pub action: String,
    listing: Option<(PathBuf, Listing)>,
}

/// Whether `path` has one of `extensions` (case-insensitive).
pub fn has_extension(path: &Path, extensions: &[String]) -> bool {
    path.extension().and_then(|e| e.to_str()).is_some_and(|e| extensions.iter().any(|x| x.eq_ignore_ascii_case(e)))
}

fn name_of(path: &Path) -> String {
    path.file_name().map_or_else(|| path.display().to_string(), |n| n.to_string_lossy().into_owned())
}

impl FileBrowser {
    /// A browser in `dir` that picks an existing file with one of `extensions`.
    pub fn open_file(dir: &Path, extensions: &[&str], action: &str) -> Self {
        let extensions = extensions.iter().map(|e| e.to_ascii_lowercase()).collect();
        Self::new(BrowseMode::OpenFile { extensions }, dir, action)
    }

    /// A browser in `dir` that names a file to write (`file_name` to start with).
    pub fn save_file(dir: &Path, file_name: &str, extension: &str, action: &str) -> Self {
        let mut browser = Self::new(BrowseMode::SaveFile { extension: extension.to_owned() }, dir, action);
        browser.file_name = file_name.to_owned();
        browser
    }

    /// A browser in `dir` that picks a folder.
    pub fn folder(dir: &Path, action: &str) -> Self {
        Self::new(BrowseMode::Folder, dir, action)
    }

    fn new(mode: BrowseMode, dir: &Path, action: &str) -> Self {
        let dir = dir.canonicalize().unwrap_or_else(|_| dir.to_path_buf());
        Self { mode, dir, selected: None, file_name: String::new(), action: action.to_owned(), listing: None }
    }

    /// Shows `dir` from now on.
    pub fn enter(&mut self, dir: PathBuf) {
        self.dir = dir;
        self.selected = None;
        self.listing = None;
    }

    /// The folders and the files this mode shows in the current folder (hidden ones left out).
    fn listing(&mut self) -> Listing {
        match &self.listing {
            Some((dir, listing)) if *dir == self.dir => listing.clone(),
            _ => {
                let listing = self.read_listing();
                self.listing = Some((self.dir.clone(), listing.clone()));
                listing
            }
        }
    }

    fn read_listing(&self) -> Listing {
        let entries = match std::fs::read_dir(&self.dir) {
            Ok(entries) => entries,
            Err(e) => {
                return Listing {
                    error: Some(format!("cannot read {}: {e}", self.dir.display())),
                    ..Listing::default()
                };
            }
        };
        let mut listing = Listing::default();
        for entry in entries.flatten() {
            let path = entry.path();
            if name_of(&path).starts_with('.') {
                continue;
            }
            if path.is_dir() {
                listing.folders.push(path);
            } else if match &self.mode {
                BrowseMode::OpenFile { extensions } => has_extension(&path, extensions),
                BrowseMode::SaveFile { extension } => has_extension(&path, std::slice::from_ref(extension)),
                BrowseMode::Folder => false,
            } {
                listing.files.push(path);
            }
        }
        let key = |p: &PathBuf| name_of(p).to_lowercase();
        listing.folders.sort_by_key(key);
        listing.files.sort_by_key(key);
        listing
    }

    /// The path the action button would pick now, if any.
    pub fn choice(&self) -> Option<PathBuf> {
        match &self.mode {
            BrowseMode::OpenFile { .. } => self.selected.clone().filter(|p| p.is_file()),
            BrowseMode::SaveFile { extension } => {
                let name = self.file_name.trim();
                if name.is_empty() {
                    return None;
                }
                let path = self.dir.join(name);
                Some(if has_extension(&path, std::slice::from_ref(extension)) {
                    path
                } else {
                    self.dir.join(format!("{name}.{extension}"))
                })
            }
            BrowseMode::Folder => Some(self.dir.clone()),
        }
    }

    /// Draws the browser; says whether something was picked or the user cancelled.
    pub fn ui(&mut self, ui: &mut egui::Ui) -> BrowseOutcome {
        let mut outcome = BrowseOutcome::Browsing;
        ui.horizontal(|ui| {
            let parent = self.dir.parent().map(Path::to_path_buf);
            if ui.add_enabled(parent.is_some(), egui::Button::new("⬆ Up")).on_hover_text("Parent folder").clicked()
                && let Some(parent) = parent
            {
                self.enter(parent);
            }
            ui.label(self.dir.display().to_string());
        });
        if let BrowseMode::OpenFile { extensions } = &self.mode {
            let shown: Vec<String> = extensions.iter().map(|e| format!(".{e}")).collect();
            ui.weak(format!("Showing folders and {} files", shown.join(", ")));
        }
        let listing = self.listing();
        let mut enter = None;
        egui::Frame::group(ui.style()).show(ui, |ui| {
            egui::ScrollArea::vertical().max_height(260.0).min_scrolled_height(260.0).auto_shrink([false, false]).show(
                ui,
                |ui| {
                    if let Some(error) = &listing.error {
                        ui.colored_label(ui.visuals().error_fg_color, error);
                    }
                    for folder in &listing.folders {
                        // One click opens a folder (a folder is picked with the action button
                        // while it is shown).
                        if ui.selectable_label(false, format!("📁 {}", name_of(folder))).clicked() {
                            enter = Some(folder.clone());
                        }
                    }
                    for file in &listing.files {
                        let selected = self.selected.as_ref() == Some(file);
                        let r = ui.selectable_label(selected, name_of(file));
                        if r.clicked() || r.double_clicked() {
                            self.selected = Some(file.clone());
                            if matches!(self.mode, BrowseMode::SaveFile { .. }) {
                                self.file_name = name_of(file);
                            }
                        }
                        if r.double_clicked() && matches!(self.mode, BrowseMode::OpenFile { .. }) {
                            outcome = BrowseOutcome::Picked(file.clone());
                        }
                    }
                    if listing.folders.is_empty() && listing.files.is_empty() && listing.error.is_none() {
                        ui.weak("(empty)");
                    }
                },
            );
        });
        if let Some(dir) = enter {
            self.enter(dir);
        }
        if matches!(self.mode, BrowseMode::SaveFile { .. }) {
            ui.horizontal(|ui| {
                let label = ui.label("File name");
                ui.add(egui::TextEdit::singleline(&mut self.file_name).desired_width(320.0)).labelled_by(label.id);
            });
        }
        ui.horizontal(|ui| {
            let choice = self.choice();
            if ui.add_enabled(choice.is_some(), egui::Button::new(self.action.as_str())).clicked()
                && let Some(path) = choice
            {
                outcome = BrowseOutcome::Picked(path);
            }
            if ui.button("Cancel").clicked() {
                outcome = BrowseOutcome::Cancelled;
            }
        });
        outcome
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lists_folders_and_wanted_files_only_and_saves_with_the_extension() {
        let dir = std::env::temp_dir().join(format!("editor-file-browser-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("models")).expect("dir");
        std::fs::create_dir_all(dir.join(".hidden")).expect("dir");
        for f in ["b.GLB", "a.gltf", "c.obj", "d.Fbx", "notes.txt"] {
            std::fs::write(dir.join(f), "x").expect("file");
        }
        let mut browser = FileBrowser::open_file(&dir, &ecs_bridge::import::MODEL_EXTENSIONS, "Import");
        let listing = browser.listing();
        let names = |v: &[PathBuf]| v.iter().map(|p| name_of(p)).collect::<Vec<_>>();
        assert_eq!(names(&listing.folders), ["models"]);
        assert_eq!(names(&listing.files), ["a.gltf", "b.GLB", "c.obj", "d.Fbx"]);
        assert_eq!(browser.choice(), None, "nothing selected yet");
        let mut save = FileBrowser::save_file(&dir, "session", "ron", "Save");
        assert_eq!(save.choice(), Some(browser.dir.join("session.ron")));
        save.file_name = "x.ron".into();
        assert_eq!(save.choice(), Some(browser.dir.join("x.ron")));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
