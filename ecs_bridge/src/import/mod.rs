//! Model importers (glTF 2.0 and OBJ/MTL) that turn a file into renderer-ready CPU data.
//!
//! Import is bounded in time and memory by [`ImportLimits`], never panics on bad input and
//! returns an [`ImportError`] that names the file and the problem.

mod error;
mod geometry;
mod glb;
mod gltf;
mod gltf_accessor;
mod gltf_material;
mod gltf_scene;
mod images;
mod obj;
#[cfg(test)]
mod tests;
mod uri;

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use glam::{Quat, Vec3};
use renderer::{LightKind, MaterialDesc, MeshData, TextureData, TextureId, TextureRef, UvTransform};

pub use error::ImportError;

/// Upper bounds an import must stay within; checked before allocating.
#[derive(Clone, Debug)]
pub struct ImportLimits {
    /// Largest model, buffer, material library or image file read from disk.
    pub max_file_bytes: u64,
    /// Largest element count of one glTF accessor.
    pub max_accessor_elements: u64,
    /// Largest width * height of one decoded image.
    pub max_image_pixels: u64,
    /// Largest vertex count summed over all meshes of the file.
    pub max_total_vertices: u64,
    /// Wall-clock budget for the whole import, checked between steps.
    pub time_limit: Duration,
}

impl Default for ImportLimits {
    fn default() -> Self {
        Self {
            max_file_bytes: 2 << 30,
            max_accessor_elements: 50_000_000,
            max_image_pixels: 64 << 20,
            max_total_vertices: 50_000_000,
            time_limit: Duration::from_secs(60),
        }
    }
}

/// Counters of one import.
#[derive(Clone, Debug, Default)]
pub struct ImportStats {
    /// Bytes read from disk and from `data:` URIs.
    pub bytes_read: u64,
    /// Number of images decoded.
    pub images_decoded: usize,
    /// Wall-clock time of the (parallel) image decoding step.
    pub image_decode_time: Duration,
    /// Wall-clock time of loading buffers (reading external `.bin` files, decoding `data:` URIs).
    pub buffer_load_time: Duration,
    /// Wall-clock time of turning accessors into meshes (parallel across meshes): decoding,
    /// index conversion, missing normals and tangents, merging primitives.
    pub geometry_time: Duration,
    /// Threads of the pool that decodes meshes and images in parallel.
    pub threads: usize,
    /// Wall-clock time of the whole import.
    pub total_time: Duration,
}

/// Everything imported from one file; indices refer into the vectors of this struct.
#[derive(Clone, Debug)]
pub struct ImportedScene {
    pub source: PathBuf,
    /// One per glTF mesh with triangles (its primitives are sections) / per OBJ model.
    pub meshes: Vec<MeshData>,
    /// Decoded RGBA8 textures (sRGB for base colour and emissive, linear otherwise).
    pub textures: Vec<TextureData>,
    pub materials: Vec<ImportedMaterial>,
    /// Parents come before their children.
    pub nodes: Vec<ImportedNode>,
    /// Unsupported features and repaired problems, each listed once.
    pub warnings: Vec<String>,
    pub stats: ImportStats,
    /// Every file read, the model first; all inside the model's folder.
    pub files_read: Vec<PathBuf>,
}

/// A material's use of one of [`ImportedScene::textures`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImportedTextureRef {
    /// Index into [`ImportedScene::textures`].
    pub texture: usize,
    pub tex_coord: u32,
    pub transform: UvTransform,
}

/// A material whose textures are indices into the imported scene, not renderer handles yet.
#[derive(Clone, Debug, PartialEq)]
pub struct ImportedMaterial {
    /// Every `*_texture` field is `None`; see the fields below.
    pub desc: MaterialDesc,
    pub base_color_texture: Option<ImportedTextureRef>,
    pub metallic_roughness_texture: Option<ImportedTextureRef>,
    pub normal_texture: Option<ImportedTextureRef>,
    pub occlusion_texture: Option<ImportedTextureRef>,
    pub emissive_texture: Option<ImportedTextureRef>,
}

impl ImportedMaterial {
    /// The renderer material, with `texture_ids[i]` standing for imported texture `i`.
    /// A reference to a texture that has no id is dropped.
    pub fn to_desc(&self, texture_ids: &[TextureId]) -> MaterialDesc {
        let resolve = |r: &Option<ImportedTextureRef>| {
            r.as_ref().and_then(|r| {
                texture_ids.get(r.texture).map(|&texture| TextureRef {
                    texture,
                    tex_coord: r.tex_coord,
                    transform: r.transform,
                })
            })
        };
        MaterialDesc {
            base_color_texture: resolve(&self.base_color_texture),
            metallic_roughness_texture: resolve(&self.metallic_roughness_texture),
            normal_texture: resolve(&self.normal_texture),
            occlusion_texture: resolve(&self.occlusion_texture),
            emissive_texture: resolve(&self.emissive_texture),
            ..self.desc.clone()
        }
    }

    fn from_desc(desc: MaterialDesc) -> Self {
        Self {
            desc,
            base_color_texture: None,
            metallic_roughness_texture: None,
            normal_texture: None,
            occlusion_texture: None,
            emissive_texture: None,
        }
    }
}

/// One node of the imported hierarchy, transform relative to its parent.
#[derive(Clone, Debug, PartialEq)]
pub struct ImportedNode {
    pub name: String,
    /// Index into [`ImportedScene::nodes`], always smaller than this node's own index.
    pub parent: Option<usize>,
    pub translation: Vec3,
    pub rotation: Quat,
    pub scale: Vec3,
    /// Index into [`ImportedScene::meshes`].
    pub mesh: Option<usize>,
    /// One per section of the mesh; `None` means the default material.
    pub materials: Vec<Option<usize>>,
    pub light: Option<ImportedLight>,
    pub camera: Option<ImportedCamera>,
}

impl ImportedNode {
    fn named(name: String) -> Self {
        Self {
            name,
            parent: None,
            translation: Vec3::ZERO,
            rotation: Quat::IDENTITY,
            scale: Vec3::ONE,
            mesh: None,
            materials: Vec::new(),
            light: None,
            camera: None,
        }
    }
}

/// A punctual light; it shines along the node's -Z from the node's origin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImportedLight {
    pub kind: LightKind,
    pub color: Vec3,
    pub casts_shadows: bool,
}

/// A perspective camera looking along the node's -Z.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImportedCamera {
    pub yfov_rad: f32,
    pub znear: f32,
    pub zfar: Option<f32>,
    pub aspect: Option<f32>,
}

/// Imports a `.gltf`, `.glb` or `.obj` file (extension compared case-insensitively).
pub fn import_file(path: &Path, limits: &ImportLimits) -> Result<ImportedScene, ImportError> {
    let extension = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).unwrap_or_default();
    let format = match extension.as_str() {
        "gltf" | "glb" => Format::Gltf,
        "obj" => Format::Obj,
        _ => {
            return Err(ImportError::UnsupportedFileType { path: path.to_owned(), extension });
        }
    };
    let ctx = Ctx::new(path, limits)?;
    let bytes = ctx.read_file(path, "the model file")?;
    let mut scene = match format {
        Format::Gltf => gltf::import(&ctx, &bytes)?,
        Format::Obj => obj::import(&ctx, &bytes)?,
    };
    scene.warnings = ctx.take_warnings();
    scene.files_read = std::mem::take(&mut *ctx.files.lock().unwrap_or_else(std::sync::PoisonError::into_inner));
    scene.stats.bytes_read = ctx.bytes_read.load(Ordering::Relaxed);
    scene.stats.total_time = ctx.start.elapsed();
    scene.stats.threads = rayon::current_num_threads();
    Ok(scene)
}

enum Format {
    Gltf,
    Obj,
}

/// State shared by the steps of one import: file, limits, clock, warnings, byte counter.
pub(crate) struct Ctx<'a> {
    pub path: &'a Path,
    /// The model's folder, canonical; no file outside it is read.
    pub base_dir: PathBuf,
    pub limits: &'a ImportLimits,
    start: Instant,
    bytes_read: AtomicU64,
    warnings: Mutex<Vec<String>>,
    files: Mutex<Vec<PathBuf>>,
}

impl<'a> Ctx<'a> {
    fn new(path: &'a Path, limits: &'a ImportLimits) -> Result<Self, ImportError> {
        let parent = match path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p,
            _ => Path::new("."),
        };
        let base_dir = parent.canonicalize().map_err(|error| ImportError::Io {
            path: path.to_owned(),
            what: format!("the model's folder {}", parent.display()),
            error,
        })?;
        Ok(Self {
            path,
            base_dir,
            limits,
            start: Instant::now(),
            bytes_read: AtomicU64::new(0),
            warnings: Mutex::new(Vec::new()),
            files: Mutex::new(Vec::new()),
        })
    }

    /// Adds a warning unless the same text was already added.
    pub fn warn(&self, message: impl Into<String>) {
        let message = message.into();
        let mut warnings = self.warnings.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        if !warnings.contains(&message) {
            warnings.push(message);
        }
    }

    fn take_warnings(&self) -> Vec<String> {
        std::mem::take(&mut *self.warnings.lock().unwrap_or_else(std::sync::PoisonError::into_inner))
    }

    pub fn count_bytes(&self, n: usize) {
        self.bytes_read.fetch_add(n as u64, Ordering::Relaxed);
    }

    /// Fails once the time limit has passed; `step` says where the import was.
    pub fn check_time(&self, step: &str) -> Result<(), ImportError> {
        if self.start.elapsed() > self.limits.time_limit {
            return Err(ImportError::TimedOut {
                path: self.path.to_owned(),
                limit: self.limits.time_limit,
                step: step.to_owned(),
            });
        }
        Ok(())
    }

    pub fn malformed(&self, message: impl Into<String>) -> ImportError {
        ImportError::Malformed { path: self.path.to_owned(), message: message.into() }
    }

    pub fn limit(&self, message: impl Into<String>) -> ImportError {
        ImportError::LimitExceeded { path: self.path.to_owned(), message: message.into() }
    }

    /// Reads a whole file after checking its size against `max_file_bytes`.
    pub fn read_file(&self, file: &Path, what: &str) -> Result<Vec<u8>, ImportError> {
        let bytes = uri::read_bounded(self, file, what)?;
        let mut files = self.files.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        if !files.iter().any(|f| f == file) {
            files.push(file.to_owned());
        }
        Ok(bytes)
    }
}
