//! Projects: a folder with `project.ron`, `scenes/*.scene.ron` and `assets/`. Creating one
//! writes the skeleton; opening one checks the header like a scene file.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::scene_file::{FileError, check_header, parse_error, write_atomic};

pub const PROJECT_FORMAT: &str = "scene-editor/project";
pub const PROJECT_VERSION: u32 = 1;
pub const PROJECT_FILE: &str = "project.ron";

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ProjectFile {
    pub format: String,
    pub version: u32,
    pub name: String,
    /// Scene opened by default (a name under `scenes/`, without `.scene.ron`).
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
    pub fn open_or_create(root: &Path) -> Result<(Self, bool), FileError> {
        if root.join(PROJECT_FILE).exists() {
            return Self::open(root).map(|p| (p, false));
        }
        let name = root.file_name().map_or_else(|| "project".to_owned(), |n| n.to_string_lossy().into_owned());
        Self::create(root, &name).map(|p| (p, true))
    }

    pub fn save(&self) -> Result<(), FileError> {
        let path = self.root.join(PROJECT_FILE);
        let config = ron::ser::PrettyConfig::new().indentor("  ".to_owned());
        let mut text = ron::ser::to_string_pretty(&self.file, config)
            .map_err(|e| FileError::Invalid { path: path.clone(), message: e.to_string() })?;
        text.push('\n');
        write_atomic(&path, text.as_bytes())
    }

    pub fn scene_path(&self, scene: &str) -> PathBuf {
        self.root.join("scenes").join(format!("{scene}.scene.ron"))
    }

    /// Names of the scenes under `scenes/`, sorted.
    pub fn scenes(&self) -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(self.root.join("scenes"))
            .into_iter()
            .flatten()
            .flatten()
            .filter_map(|e| e.file_name().to_str().and_then(|n| n.strip_suffix(".scene.ron")).map(str::to_owned))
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
