//! Save As for a whole project: every scene, every file under `assets/`, every model the scenes
//! name from elsewhere in the project (with the files it reads, each at its place, so the
//! project-relative asset paths resolve unchanged), and the current scene as the new default. [`ProjectCopy::plan`] checks everything and writes nothing; [`ProjectCopy::write`]
//! copies, writing `project.ron` last so an interrupted copy is never an openable project.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use crate::atomic_file::{create_dir_all_synced, is_temporary_name, sync_dir};
use crate::components::AssetRef;
use crate::import::{ImportLimits, import_file};
use crate::project::{PROJECT_FILE, Project, ProjectFile};
use crate::project_path;
use crate::scene_file::{FileError, SceneFile};

/// Why a project cannot be saved to a folder.
#[derive(Debug, thiserror::Error)]
pub enum CopyError {
    #[error("cannot save the project into {target}: it is inside the project ({project}); choose a folder outside it")]
    InsideProject { target: PathBuf, project: PathBuf },
    #[error("cannot save the project into {target}: it holds the project ({project}); choose a new or empty folder")]
    ContainsProject { target: PathBuf, project: PathBuf },
    #[error("cannot save the project into {target}: the folder is not empty; choose a new or empty folder")]
    NotEmpty { target: PathBuf },
    #[error("cannot save the project into {target}: {error}")]
    Target { target: PathBuf, error: std::io::Error },
    #[error("{path}: {error}")]
    Copy { path: PathBuf, error: std::io::Error },
    #[error(transparent)]
    File(#[from] FileError),
}

/// A checked plan to copy a project (or an untitled scene) into a new folder.
#[derive(Debug)]
pub struct ProjectCopy {
    /// The new project's folder, absolute.
    target: PathBuf,
    source_root: Option<PathBuf>,
    /// Project-relative files copied byte for byte (assets, models and other scenes).
    files: BTreeSet<String>,
    current_name: String,
    current: SceneFile,
    /// What will not come along, for the log.
    pub warnings: Vec<String>,
}

impl ProjectCopy {
    /// Checks that `target` is a new or empty folder outside `source` and lists what to copy:
    /// the scenes of `source` (the scene named `current_name` is `current`, the world as it is
    /// now), `assets/`, and the models the scenes name outside `assets/` with every file they
    /// read (found by importing them with `limits`). Writes nothing.
    pub fn plan(
        source: Option<&Project>,
        target: &Path,
        current_name: &str,
        current: SceneFile,
        limits: &ImportLimits,
    ) -> Result<Self, CopyError> {
        project_path::check_scene_name(current_name)
            .map_err(|error| FileError::Path { path: target.join(PROJECT_FILE), error })?;
        let target = check_target(source, target)?;
        let mut copy = Self {
            target,
            source_root: source.map(|p| p.root.clone()),
            files: BTreeSet::new(),
            current_name: current_name.to_owned(),
            current,
            warnings: Vec::new(),
        };
        let Some(source) = source else {
            return Ok(copy);
        };
        let mut models = BTreeSet::new();
        collect_models(&copy.current, &mut models);
        for name in source.scenes().into_iter().filter(|n| n != current_name) {
            // A scene that leads out of the project is left behind, not the whole copy.
            let path = match source.scene_path(&name) {
                Ok(path) => path,
                Err(e) => {
                    copy.warnings.push(format!("{e}; scene '{name}' not copied"));
                    continue;
                }
            };
            match SceneFile::load(&path) {
                Ok(scene) => collect_models(&scene, &mut models),
                // Copied all the same: a damaged scene is still the user's work.
                Err(e) => copy.warnings.push(format!("{e} (copied as it is)")),
            }
            copy.files.insert(project_path::scene_file_name(&name).map_err(|error| FileError::Path { path, error })?);
        }
        copy.add_tree(source, "assets", &mut BTreeSet::new())?;
        // Models outside `assets/` (imported in place) and any that the walk did not copy
        // (reached through a linked folder), with the files they read.
        for model in &models {
            if !copy.files.contains(model) {
                copy.add_model(source, model, limits);
            }
        }
        Ok(copy)
    }

    /// The new project's folder.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Copies the files, writes the scenes and finally `project.ron` (default scene: the current
    /// one); returns the new project.
    pub fn write(&self) -> Result<Project, CopyError> {
        for dir in ["scenes", "assets"] {
            let dir = self.target.join(dir);
            create_dir_all_synced(&dir).map_err(|error| CopyError::Copy { path: dir, error })?;
        }
        if let Some(root) = &self.source_root {
            let mut folders = BTreeSet::new();
            for rel in &self.files {
                let (from, to) = (root.join(rel), self.target.join(rel));
                if let Some(folder) = to.parent() {
                    create_dir_all_synced(folder).map_err(|error| CopyError::Copy { path: to.clone(), error })?;
                    folders.insert(folder.to_owned());
                }
                copy_synced(&from, &to)?;
            }
            // The copies' names are durable before `project.ron` makes the folder a project.
            for folder in folders {
                sync_dir(&folder).map_err(|error| CopyError::Copy { path: folder.clone(), error })?;
            }
        }
        let scene_rel = project_path::scene_file_name(&self.current_name)
            .map_err(|error| FileError::Path { path: self.target.clone(), error })?;
        self.current.save(&self.target.join(scene_rel))?;
        let name = self.target.file_name().map_or_else(|| "project".to_owned(), |n| n.to_string_lossy().into_owned());
        let project = Project {
            root: self.target.clone(),
            file: ProjectFile {
                format: crate::project::PROJECT_FORMAT.into(),
                version: crate::project::PROJECT_VERSION,
                name,
                default_scene: self.current_name.clone(),
            },
        };
        project.save()?;
        if let Some(parent) = self.target.parent() {
            sync_dir(parent).map_err(|error| CopyError::Copy { path: parent.to_owned(), error })?;
        }
        Ok(project)
    }

    /// Every regular file under the project-relative folder `dir` (links that stay inside the
    /// project count as their target, a linked folder as a folder of its own, so a model reached
    /// through it keeps its files beside it; temporaries of killed saves do not count).
    /// `walked` holds the real folders walked so far: a link back up is not followed.
    fn add_tree(&mut self, source: &Project, dir: &str, walked: &mut BTreeSet<PathBuf>) -> Result<(), CopyError> {
        let folder = source.root.join(dir);
        if let Ok(real) = folder.canonicalize() {
            // A folder already walked, or one holding a walked folder (a link back up).
            if walked.iter().any(|done| done.starts_with(&real)) {
                self.warnings
                    .push(format!("{}: links back to a folder being copied; not copied again", folder.display()));
                return Ok(());
            }
            walked.insert(real);
        }
        let Ok(entries) = std::fs::read_dir(&folder) else {
            return Ok(());
        };
        for entry in entries {
            let entry = entry.map_err(|error| CopyError::Copy { path: folder.clone(), error })?;
            let Some(name) = entry.file_name().to_str().map(str::to_owned) else {
                self.warnings.push(format!("{}: the name is not UTF-8; not copied", entry.path().display()));
                continue;
            };
            let rel = format!("{dir}/{name}");
            let kind = entry.file_type().map_err(|error| CopyError::Copy { path: entry.path(), error })?;
            let linked_folder = kind.is_symlink() && source.resolve(&rel).is_ok_and(|path| path.is_dir());
            if kind.is_dir() || linked_folder {
                self.add_tree(source, &rel, walked)?;
            } else if is_temporary_name(&name) {
                continue;
            } else {
                match source.resolve(&rel) {
                    Ok(path) if path.is_file() => {
                        self.files.insert(rel);
                    }
                    Ok(_) => self.warnings.push(format!("{}: not a file; not copied", entry.path().display())),
                    Err(e) => self.warnings.push(format!("{e}; not copied")),
                }
            }
        }
        Ok(())
    }

    /// A model outside `assets/` and the files it reads, each kept at its place in the project.
    fn add_model(&mut self, source: &Project, model: &str, limits: &ImportLimits) {
        let path = match source.resolve(model) {
            Ok(path) if path.is_file() => path,
            Ok(path) => {
                self.warnings.push(format!("{}: missing; the scenes that use it still name it", path.display()));
                return;
            }
            Err(e) => {
                self.warnings.push(e.to_string());
                return;
            }
        };
        self.files.insert(model.to_owned());
        let files_read = match import_file(&path, limits) {
            Ok(scene) => scene.files_read,
            Err(e) => {
                self.warnings.push(format!("{e}; only the model file itself is copied"));
                return;
            }
        };
        for file in files_read {
            match source.relative(&file) {
                Some(rel) if project_path::check_relative(&rel).is_ok() => {
                    self.files.insert(rel);
                }
                _ => self
                    .warnings
                    .push(format!("{model} reads {}, which is outside the project; not copied", file.display())),
            }
        }
    }
}

/// Copies `from` to `to` and waits until the copy is on disk.
fn copy_synced(from: &Path, to: &Path) -> Result<(), CopyError> {
    std::fs::copy(from, to).map_err(|error| CopyError::Copy { path: from.to_owned(), error })?;
    std::fs::File::open(to).and_then(|f| f.sync_all()).map_err(|error| CopyError::Copy { path: to.to_owned(), error })
}

/// The model files (non-built-in mesh and texture paths) a scene names.
fn collect_models(scene: &SceneFile, models: &mut BTreeSet<String>) {
    let meshes = scene.entities.iter().filter_map(|e| e.mesh.as_ref());
    let textures = scene.materials.values().flat_map(crate::materials::MaterialDef::textures);
    for asset in meshes.chain(textures).filter(|a: &&AssetRef| !a.is_builtin()) {
        models.insert(asset.path.clone());
    }
}

/// `target` made absolute (through its deepest existing folder, so links count), checked to be
/// a new or empty folder that neither is inside `source` nor holds it.
fn check_target(source: Option<&Project>, target: &Path) -> Result<PathBuf, CopyError> {
    let target_error = |error| CopyError::Target { target: target.to_owned(), error };
    let absolute = std::path::absolute(target).map_err(target_error)?;
    let resolved = resolve_existing_prefix(&absolute).map_err(target_error)?;
    if let Some(source) = source {
        let project =
            source.root.canonicalize().map_err(|error| CopyError::Copy { path: source.root.clone(), error })?;
        if resolved.starts_with(&project) {
            return Err(CopyError::InsideProject { target: target.to_owned(), project });
        }
        if project.starts_with(&resolved) {
            return Err(CopyError::ContainsProject { target: target.to_owned(), project });
        }
    }
    match std::fs::read_dir(&resolved).map(|mut entries| entries.next().is_some()) {
        Ok(true) => Err(CopyError::NotEmpty { target: target.to_owned() }),
        Ok(false) => Ok(resolved),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(resolved),
        Err(e) => Err(target_error(e)),
    }
}

/// `path` with its deepest existing ancestor canonicalized and the missing rest appended.
fn resolve_existing_prefix(path: &Path) -> std::io::Result<PathBuf> {
    let mut existing = path;
    let mut rest = Vec::new();
    while existing.symlink_metadata().is_err() {
        // A `..` has no file name: the canonicalize below then fails on the missing folder.
        let (Some(parent), Some(name)) = (existing.parent(), existing.file_name()) else {
            break;
        };
        rest.push(name);
        existing = parent;
    }
    let mut resolved = existing.canonicalize()?;
    resolved.extend(rest.into_iter().rev());
    Ok(resolved)
}
