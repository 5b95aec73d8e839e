//! The asset library: resolves [`AssetRef`]s (project-relative path + sub-asset id) to
//! renderer handles, importing each model file once and keeping its data while any of its
//! meshes or textures is on the GPU. Built-in primitives live under the path `builtin:`.
//!
//! Release: the renderer counts who uses what (objects use meshes, materials use textures).
//! The sync hands the library the meshes and textures that may have lost their last user;
//! [`AssetLibrary::release_unused`] removes those with none from the GPU, and a model whose
//! last GPU asset went drops its CPU copy too. A later use (an undo bringing the entity back)
//! loads the asset again, reading the model from the project if needed.

use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use renderer::{LimitExceeded, MeshId, Scene, SceneError, TextureId};

use crate::components::AssetRef;
use crate::import::{ImportLimits, ImportedScene, import_file};

#[derive(Debug, Clone, thiserror::Error, PartialEq, Eq)]
pub enum AssetError {
    #[error("{asset}: {message}")]
    Unavailable { asset: String, message: String },
    /// The renderer refused the asset: it would pass a device limit.
    #[error("{asset}: {source}")]
    Refused { asset: String, source: LimitExceeded },
}

/// Sub-asset ids inside a model file.
pub fn mesh_sub(index: usize) -> String {
    format!("mesh/{index}")
}

pub fn texture_sub(index: usize) -> String {
    format!("texture/{index}")
}

fn parse_sub(sub: &str, kind: &str) -> Option<usize> {
    sub.strip_prefix(kind)?.strip_prefix('/')?.parse().ok()
}

/// Meshes and textures known to the renderer, by asset reference.
pub struct AssetLibrary {
    root: PathBuf,
    limits: ImportLimits,
    meshes: HashMap<AssetRef, (MeshId, usize)>,
    mesh_spheres: HashMap<AssetRef, (glam::Vec3, f32)>,
    textures: HashMap<AssetRef, TextureId>,
    /// The asset of each mesh and texture on the GPU (to release them by handle).
    mesh_assets: HashMap<MeshId, AssetRef>,
    texture_assets: HashMap<TextureId, AssetRef>,
    models: HashMap<String, Arc<ImportedScene>>,
    failures: HashMap<String, String>,
}

impl AssetLibrary {
    /// A library resolving paths against the project folder `root`.
    pub fn new(root: impl Into<PathBuf>) -> Self {
        Self {
            root: root.into(),
            limits: ImportLimits::default(),
            meshes: HashMap::new(),
            mesh_spheres: HashMap::new(),
            textures: HashMap::new(),
            mesh_assets: HashMap::new(),
            texture_assets: HashMap::new(),
            models: HashMap::new(),
            failures: HashMap::new(),
        }
    }

    pub fn root(&self) -> &Path {
        &self.root
    }

    pub fn set_root(&mut self, root: impl Into<PathBuf>) {
        self.root = root.into();
    }

    /// The limits a model is read again with (after its CPU copy was released, an undo or
    /// unhide reads it from disk): the same as the import that brought it in.
    pub fn set_limits(&mut self, limits: &ImportLimits) {
        if self.limits != *limits {
            self.limits = limits.clone();
            // What failed under other limits may fit these.
            self.failures.clear();
        }
    }

    /// Makes an already imported model available under its project-relative `path`.
    pub fn add_model(&mut self, path: &str, scene: Arc<ImportedScene>) {
        self.failures.remove(path);
        self.models.insert(path.to_owned(), scene);
    }

    /// Drops cached CPU copies of imported models (renderer handles stay).
    pub fn release_cpu_data(&mut self) {
        self.models.clear();
    }

    fn model(&mut self, path: &str) -> Result<Arc<ImportedScene>, AssetError> {
        if let Some(m) = self.models.get(path) {
            return Ok(m.clone());
        }
        if let Some(message) = self.failures.get(path) {
            return Err(AssetError::Unavailable { asset: path.to_owned(), message: message.clone() });
        }
        // Scene files name models by project-relative path; one that leads out is refused.
        let file = crate::project_path::resolve(&self.root, path).map_err(|e| {
            self.failures.insert(path.to_owned(), e.to_string());
            AssetError::Unavailable { asset: path.to_owned(), message: e.to_string() }
        })?;
        match import_file(&file, &self.limits) {
            Ok(scene) => {
                let scene = Arc::new(scene);
                self.models.insert(path.to_owned(), scene.clone());
                Ok(scene)
            }
            Err(e) => {
                // A read error may pass (a file being synced or copied): tried again next time.
                if !matches!(e, crate::import::ImportError::Io { .. }) {
                    self.failures.insert(path.to_owned(), e.to_string());
                }
                Err(AssetError::Unavailable { asset: path.to_owned(), message: e.to_string() })
            }
        }
    }

    fn unavailable(asset: &AssetRef, message: impl Into<String>) -> AssetError {
        AssetError::Unavailable { asset: asset.to_string(), message: message.into() }
    }

    fn rejected(asset: &AssetRef, error: SceneError) -> AssetError {
        match error {
            SceneError::Limit(source) => AssetError::Refused { asset: asset.to_string(), source },
            other => Self::unavailable(asset, other.to_string()),
        }
    }

    /// The renderer mesh of an asset and its section count, inserting it on first use.
    pub fn mesh(&mut self, asset: &AssetRef, scene: &mut Scene) -> Result<(MeshId, usize), AssetError> {
        if let Some(m) = self.meshes.get(asset) {
            return Ok(*m);
        }
        let data = if asset.is_builtin() {
            builtin_mesh(&asset.sub).ok_or_else(|| Self::unavailable(asset, "no such built-in mesh"))?
        } else {
            let model = self.model(&asset.path)?;
            let index = parse_sub(&asset.sub, "mesh").ok_or_else(|| Self::unavailable(asset, "not a mesh id"))?;
            model.meshes.get(index).cloned().ok_or_else(|| Self::unavailable(asset, "no such mesh in the file"))?
        };
        let sections = data.sections.len();
        self.mesh_spheres.insert(asset.clone(), data.bounding_sphere());
        let id = scene.insert_mesh(&data).map_err(|e| Self::rejected(asset, e))?;
        self.meshes.insert(asset.clone(), (id, sections));
        self.mesh_assets.insert(id, asset.clone());
        Ok((id, sections))
    }

    /// The renderer texture of an asset, inserting it on first use.
    pub fn texture(&mut self, asset: &AssetRef, scene: &mut Scene) -> Result<TextureId, AssetError> {
        if let Some(t) = self.textures.get(asset) {
            return Ok(*t);
        }
        let model = self.model(&asset.path)?;
        let index = parse_sub(&asset.sub, "texture").ok_or_else(|| Self::unavailable(asset, "not a texture id"))?;
        let data = model.textures.get(index).ok_or_else(|| Self::unavailable(asset, "no such texture in the file"))?;
        let id = scene.insert_texture(data).map_err(|e| Self::rejected(asset, e))?;
        self.textures.insert(asset.clone(), id);
        self.texture_assets.insert(id, asset.clone());
        Ok(id)
    }

    /// Removes from the GPU those of `meshes` and `textures` (handles this library inserted)
    /// that nothing uses any more, and drops the CPU copy of each model left with no asset on
    /// the GPU. Meshes go first: removing a material (the caller's part) frees textures, not
    /// meshes. Returns how many meshes and textures were removed.
    pub fn release_unused(
        &mut self,
        scene: &mut Scene,
        meshes: impl IntoIterator<Item = MeshId>,
        textures: impl IntoIterator<Item = TextureId>,
    ) -> (usize, usize) {
        let mut released_paths = HashSet::new();
        let mut counts = (0, 0);
        for id in meshes {
            // Stale (removed by someone else) counts as unused: forget it.
            if scene.mesh_users(id).is_ok_and(|users| users > 0) {
                continue;
            }
            if let Some(asset) = self.mesh_assets.remove(&id) {
                let _ = scene.remove_mesh(id);
                self.meshes.remove(&asset);
                released_paths.insert(asset.path);
                counts.0 += 1;
            }
        }
        for id in textures {
            if scene.texture_users(id).is_ok_and(|users| users > 0) {
                continue;
            }
            if let Some(asset) = self.texture_assets.remove(&id) {
                let _ = scene.remove_texture(id);
                self.textures.remove(&asset);
                released_paths.insert(asset.path);
                counts.1 += 1;
            }
        }
        for path in released_paths {
            let in_use = |a: &AssetRef| a.path == path;
            if !self.meshes.keys().any(in_use) && !self.textures.keys().any(in_use) {
                self.models.remove(&path);
            }
        }
        counts
    }

    /// Local bounding sphere (centre, radius) of a mesh already in the renderer.
    pub fn mesh_bounds(&self, asset: &AssetRef) -> Option<(glam::Vec3, f32)> {
        self.mesh_spheres.get(asset).copied()
    }

    pub fn mesh_count(&self) -> usize {
        self.meshes.len()
    }

    pub fn texture_count(&self) -> usize {
        self.textures.len()
    }
}

/// The editor's primitives by name.
pub fn builtin_mesh(name: &str) -> Option<renderer::MeshData> {
    use renderer::primitives;
    Some(match name {
        "cube" => primitives::cube(1.0),
        "sphere" => primitives::sphere(0.5, 48, 24),
        "sphere_low" => primitives::sphere(0.5, 12, 6),
        "plane" => primitives::plane(10.0, 10.0),
        _ => return None,
    })
}
