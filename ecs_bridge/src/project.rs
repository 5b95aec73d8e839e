//! Projects: a folder with `project.ron`, `scenes/*.scene.ron` and `assets/`. Creating one
//! writes the skeleton; opening one checks the header like a scene file, refuses a default
//! scene that is not a plain name and sweeps the temporaries of saves that were killed.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::atomic_file::{is_temporary_name, remove_stale_temporaries};
use crate::project_path::{self, PathError};
use crate::scene_file::{FileError, check_header, parse_error, write_atomic};

pub const PROJECT_FORMAT: &str = "scene-editor/project";
pub const PROJECT_VERSION: u32 = 1;
pub const PROJECT_FILE: &str = "project.ron";
/// The editor's own files inside a project (layout, recovery file, traces).
pub const EDITOR_DIR: &str = ".editor";

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ProjectFile {
    pub format: String,
    pub version: u32,
    pub name: String,
    /// Scene opened by default (a name under `scenes/`, without `.scene.ron`; no separators).
    pub default_scene: String,
}

/// An open project folder.
#[derive(Clone, Debug, PartialEq)]
pub struct Project {
    pub root: PathBuf,
    pub file: ProjectFile,
}

impl Project {
    /// Opens `root/project.ron`.
    pub fn open(root: &Path) -> Result<Self, FileError> {
        let path = root.join(PROJECT_FILE);
        let text = std::fs::read_to_string(&path).map_err(|error| FileError::Io { path: path.clone(), error })?;
        check_header(&path, &text, PROJECT_FORMAT, PROJECT_VERSION)?;
        let file: ProjectFile = ron::from_str(&text).map_err(|e| parse_error(&path, &e))?;
        project_path::check_scene_name(&file.default_scene)
            .map_err(|error| FileError::Path { path: path.clone(), error })?;
        // Temporaries of saves that were killed (one editor per project: none is in use now).
        for dir in [root.to_owned(), root.join("scenes"), root.join(EDITOR_DIR)] {
            let removed = remove_stale_temporaries(&dir);
            if removed > 0 {
                log::info!("{}: removed {removed} temporary files of interrupted saves", dir.display());
            }
        }
        Ok(Self { root: root.to_owned(), file })
    }

    /// Creates a project in `root` (which must be missing or empty of a project file).
    pub fn create(root: &Path, name: &str) -> Result<Self, FileError> {
        let path = root.join(PROJECT_FILE);
        if path.exists() {
            return Err(FileError::Invalid { path, message: "a project already exists here".into() });
        }
        for dir in ["scenes", "assets"] {
            std::fs::create_dir_all(root.join(dir)).map_err(|error| FileError::Io { path: root.join(dir), error })?;
        }
        let project = Self {
            root: root.to_owned(),
            file: ProjectFile {
                format: PROJECT_FORMAT.into(),
                version: PROJECT_VERSION,
                name: name.to_owned(),
                default_scene: "main".into(),
            },
        };
        project.save()?;
        Ok(project)
    }

    /// Opens the project in `root`, creating it when the folder is missing or has no project.
    /// Makes way for a new project at `root` (a script's `overwrite: true`): deletes the folder
    /// when it holds a project (its project file), leaves a missing or empty one alone, and
    /// refuses anything else, so an arbitrary folder is never deleted.
    pub fn clear_for_new(root: &Path) -> Result<(), FileError> {
        let io = |error| FileError::Io { path: root.to_owned(), error };
        let meta = match std::fs::symlink_metadata(root) {
            Ok(m) => m,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
            Err(e) => return Err(io(e)),
        };
        if !meta.is_dir() {
            return Err(FileError::Invalid { path: root.to_owned(), message: "cannot overwrite: not a folder".into() });
        }
        if std::fs::symlink_metadata(root.join(PROJECT_FILE)).is_ok_and(|m| m.is_file()) {
            return std::fs::remove_dir_all(root).map_err(io);
        }
        if std::fs::read_dir(root).map_err(io)?.next().is_none() {
            return Ok(());
        }
        Err(FileError::Invalid {
            path: root.to_owned(),
            message: format!(
                "cannot overwrite: the folder is not empty and holds no {PROJECT_FILE}, so it is not a project"
            ),
        })
    }

    pub fn open_or_create(root: &Path) -> Result<(Self, bool), FileError> {
        if root.join(PROJECT_FILE).exists() {
            return Self::open(root).map(|p| (p, false));
        }
        let name = root.file_name().map_or_else(|| "project".to_owned(), |n| n.to_string_lossy().into_owned());
        Self::create(root, &name).map(|p| (p, true))
    }

    pub fn save(&self) -> Result<(), FileError> {
        let path = self.root.join(PROJECT_FILE);
        project_path::check_scene_name(&self.file.default_scene)
            .map_err(|error| FileError::Path { path: path.clone(), error })?;
        let config = ron::ser::PrettyConfig::new().indentor("  ".to_owned());
        let mut text = ron::ser::to_string_pretty(&self.file, config)
            .map_err(|e| FileError::Invalid { path: path.clone(), message: e.to_string() })?;
        text.push('\n');
        write_atomic(&path, text.as_bytes())
    }

    /// The file of scene `scene` (`scenes/NAME.scene.ron`), for reading or writing. A name
    /// with separators, or a `scenes/` that links out of the project, is an error.
    pub fn scene_path(&self, scene: &str) -> Result<PathBuf, FileError> {
        self.resolve(&project_path::scene_file_name(scene).map_err(|error| self.path_error(error))?)
    }

    /// The file at the project-relative `path` (see [`project_path::resolve`]).
    pub fn resolve(&self, path: &str) -> Result<PathBuf, FileError> {
        project_path::resolve(&self.root, path).map_err(|error| self.path_error(error))
    }

    fn path_error(&self, error: PathError) -> FileError {
        FileError::Path { path: self.root.clone(), error }
    }

    /// Names of the scenes under `scenes/`, sorted (files whose name is no scene name, such
    /// as temporaries, are not scenes).
    pub fn scenes(&self) -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(self.root.join("scenes"))
            .into_iter()
            .flatten()
            .flatten()
            .filter_map(|e| e.file_name().to_str().and_then(|n| n.strip_suffix(".scene.ron")).map(str::to_owned))
            .filter(|n| !is_temporary_name(n) && project_path::check_scene_name(n).is_ok())
            .collect();
        names.sort();
        names
    }

    /// A path relative to the project root with `/` separators, if `path` is inside it.
    pub fn relative(&self, path: &Path) -> Option<String> {
        let root = self.root.canonicalize().ok()?;
        let path = path.canonicalize().ok()?;
        let rel = path.strip_prefix(root).ok()?;
        Some(rel.components().map(|c| c.as_os_str().to_string_lossy()).collect::<Vec<_>>().join("/"))
    }
}
