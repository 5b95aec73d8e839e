//! Scene files (`scenes/NAME.scene.ron`): the world's material table and its entities in
//! hierarchy order, as RON. Saving is deterministic (sorted materials, entities parents
//! first by stable id, shortest float forms) and atomic (temporary file, fsync, rename).
//! Loading checks the format name and version first; a newer or damaged file is a clear
//! error and nothing is written. Asset paths and entity ids are checked on load and on save
//! ([`SceneFile::validate`]): a path out of the project or an id out of range is an error.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

pub use crate::atomic_file::write_atomic;
use crate::components::AssetRef;
use crate::materials::MaterialDef;
use crate::project_path::{self, PathError};
use crate::records::{EntityRecord, MAX_ENTITY_ID};
use crate::world::{GroupDef, TrackedWorld, Viewpoint, WorldError};

pub const SCENE_FORMAT: &str = "scene-editor/scene";
pub const SCENE_VERSION: u32 = 1;

#[derive(Debug, thiserror::Error)]
pub enum FileError {
    // Errors are part of the message, not a `source`, so error chains print them once.
    #[error("{path}: {error}")]
    Io { path: PathBuf, error: std::io::Error },
    #[error("{path}:{line}:{column}: {message}")]
    Parse { path: PathBuf, line: usize, column: usize, message: String },
    #[error("{path}: written by a newer editor (format version {found}, this editor reads up to {supported})")]
    NewerVersion { path: PathBuf, found: u32, supported: u32 },
    #[error("{path}: not a {expected} file (format '{found}')")]
    WrongFormat { path: PathBuf, expected: &'static str, found: String },
    #[error("{path}: {error}")]
    World { path: PathBuf, error: WorldError },
    #[error("{path}: {message}")]
    Invalid { path: PathBuf, message: String },
    #[error("{path}: {error}")]
    Path { path: PathBuf, error: PathError },
    /// An asset path in a scene file that would leave the project.
    #[error("{path}: {owner}: {error}")]
    AssetPath { path: PathBuf, owner: String, error: PathError },
    #[error("{path}: {owner}: id {id} is out of range (entity ids are 1 to {max})", max = MAX_ENTITY_ID)]
    IdOutOfRange { path: PathBuf, owner: String, id: u64 },
}

/// The on-disk form of a scene.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SceneFile {
    pub format: String,
    pub version: u32,
    #[serde(default)]
    pub hidden_groups: u64,
    /// Soloed groups (absent in older files and while nothing is soloed).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub solo_groups: u64,
    /// Named groups by bit index.
    #[serde(default)]
    pub groups: BTreeMap<u8, GroupDef>,
    /// Where the viewport looked when the scene was saved.
    #[serde(default)]
    pub viewpoint: Option<Viewpoint>,
    /// Tonemapper, encoding, exposure, background, camera... (absent in older files).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub render_settings: Option<crate::RenderSettingsDef>,
    #[serde(default)]
    pub materials: BTreeMap<String, MaterialDef>,
    #[serde(default)]
    pub entities: Vec<EntityRecord>,
}

fn is_zero(value: &u64) -> bool {
    *value == 0
}

impl SceneFile {
    pub fn from_world(world: &TrackedWorld) -> Self {
        Self {
            format: SCENE_FORMAT.to_owned(),
            version: SCENE_VERSION,
            hidden_groups: world.hidden_groups(),
            solo_groups: world.solo_groups(),
            groups: world.group_defs().clone(),
            viewpoint: world.viewpoint,
            render_settings: world.render_settings.clone(),
            materials: world.materials().clone(),
            entities: world.hierarchy_order().into_iter().filter_map(|e| world.record_of(e)).collect(),
        }
    }

    /// Builds a world from the file; entities whose parent is missing become roots.
    pub fn to_world(&self, path: &Path) -> Result<TrackedWorld, FileError> {
        let mut world = TrackedWorld::new();
        for (key, def) in &self.materials {
            world.set_material(key, def.clone());
        }
        world.set_hidden_groups(self.hidden_groups);
        world.set_solo_groups(self.solo_groups);
        world.viewpoint = self.viewpoint;
        world.render_settings = self.render_settings.clone();
        for (bit, def) in &self.groups {
            world.set_group_def(*bit, Some(def.clone()));
        }
        let known: std::collections::HashSet<u64> = self.entities.iter().map(|e| e.id).collect();
        for record in &self.entities {
            let mut record = record.clone();
            if record.parent.is_some_and(|p| !known.contains(&p) || world.entity(p).is_none()) {
                log::warn!("{}: entity {} has a missing parent; it becomes a root", path.display(), record.id);
                record.parent = None;
            }
            world.spawn_record(&record).map_err(|error| FileError::World { path: path.to_owned(), error })?;
        }
        Ok(world)
    }

    pub fn to_ron(&self) -> Result<String, ron::Error> {
        let config = ron::ser::PrettyConfig::new().struct_names(false).indentor("  ".to_owned());
        ron::ser::to_string_pretty(self, config).map(|mut s| {
            s.push('\n');
            s
        })
    }

    pub fn parse(path: &Path, text: &str) -> Result<Self, FileError> {
        check_header(path, text, SCENE_FORMAT, SCENE_VERSION)?;
        let file: Self = ron::from_str(text).map_err(|e| parse_error(path, &e))?;
        file.validate(path)?;
        Ok(file)
    }

    /// Checks what the file names outside itself: every asset path is project-relative (see
    /// [`project_path::check_relative`]) and every entity and parent id is in `1..=MAX_ENTITY_ID`.
    pub fn validate(&self, path: &Path) -> Result<(), FileError> {
        let check_asset = |owner: &dyn Fn() -> String, asset: &AssetRef| {
            if asset.is_builtin() {
                return Ok(());
            }
            project_path::check_relative(&asset.path).map_err(|error| FileError::AssetPath {
                path: path.to_owned(),
                owner: owner(),
                error,
            })
        };
        for (key, def) in &self.materials {
            for texture in def.textures() {
                check_asset(&|| format!("material '{key}'"), texture)?;
            }
        }
        for record in &self.entities {
            let owner = || format!("entity '{}'", record.name);
            for id in std::iter::once(record.id).chain(record.parent) {
                if id == 0 || id > MAX_ENTITY_ID {
                    return Err(FileError::IdOutOfRange { path: path.to_owned(), owner: owner(), id });
                }
            }
            if let Some(mesh) = &record.mesh {
                check_asset(&|| format!("entity '{}' (id {})", record.name, record.id), mesh)?;
            }
        }
        Ok(())
    }

    pub fn load(path: &Path) -> Result<Self, FileError> {
        let text = std::fs::read_to_string(path).map_err(|error| FileError::Io { path: path.to_owned(), error })?;
        Self::parse(path, &text)
    }

    pub fn save(&self, path: &Path) -> Result<(), FileError> {
        self.validate(path)?;
        let text = self.to_ron().map_err(|e| FileError::Invalid { path: path.to_owned(), message: e.to_string() })?;
        write_atomic(path, text.as_bytes())
    }
}

pub(crate) fn parse_error(path: &Path, e: &ron::error::SpannedError) -> FileError {
    FileError::Parse {
        path: path.to_owned(),
        line: e.span.start.line,
        column: e.span.start.col,
        message: e.code.to_string(),
    }
}

/// Checks `format` and `version` before the body is interpreted.
pub(crate) fn check_header(path: &Path, text: &str, format: &'static str, supported: u32) -> Result<(), FileError> {
    // Unknown fields are fine here: only the header is read.
    let options = ron::Options::default();
    let header: Header = match options.from_str::<ron::Value>(text) {
        Ok(value) => match value.into_rust::<Header>() {
            Ok(h) => h,
            Err(e) => {
                return Err(FileError::Invalid { path: path.to_owned(), message: format!("missing header: {e}") });
            }
        },
        Err(e) => return Err(parse_error(path, &e)),
    };
    if header.format != format {
        return Err(FileError::WrongFormat { path: path.to_owned(), expected: format, found: header.format });
    }
    if header.version > supported {
        return Err(FileError::NewerVersion { path: path.to_owned(), found: header.version, supported });
    }
    Ok(())
}

/// Just enough to check the header before parsing the rest.
#[derive(Deserialize)]
struct Header {
    format: String,
    version: u32,
}
