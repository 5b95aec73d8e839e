//! Model importers (glTF 2.0, OBJ/MTL, FBX and USD) that turn a file into renderer-ready CPU data.
//!
//! Import is bounded in time and memory by [`ImportLimits`], never panics on bad input and
//! returns an [`ImportError`] that names the file and the problem. Memory is one budget per
//! import ([`ImportBudget`], `ImportLimits::memory_budget_bytes`), reserved before every
//! allocation the file's numbers decide; files are read once per import however often they
//! are named. A texture that is missing or cannot be decoded is left out with a warning.

mod budget;
mod error;
mod fbx;
mod fbx_material;
mod geometry;
mod glb;
mod gltf;
mod gltf_accessor;
mod gltf_draco;
mod gltf_instancing;
mod gltf_material;
mod gltf_material_layers;
mod gltf_meshopt;
mod gltf_scene;
mod gltf_specgloss;
mod gltf_variants;
mod images;
mod ktx2_image;
mod meshopt_filters;
mod obj;
#[cfg(test)]
mod tests;
#[cfg(test)]
mod tests_primitive_modes;
mod texture_compress;
mod uri;
mod usd;
mod usd_material;

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use glam::{Quat, Vec3};
use renderer::{LightKind, MaterialDesc, MeshData, TextureData, TextureId, TextureRef, UvTransform};

pub use budget::{
    DEFAULT_MEMORY_BUDGET_BYTES, ImportBudget, MEMORY_BUDGET_ENV, budget_from_env, format_bytes, parse_byte_size,
};
pub use error::ImportError;
pub use texture_compress::{COMPRESSION_ENV, TextureCompression};

/// Upper bounds an import must stay within; checked before allocating.
#[derive(Clone, Debug, PartialEq, Eq)]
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
    /// Bytes the import may allocate for file data, decoded buffers, geometry and pixels,
    /// summed over the whole import and all its threads ([`ImportBudget`]).
    pub memory_budget_bytes: u64,
    /// Block compression of textures and its cache folder (none by default: textures stay
    /// RGBA8; the editor names its project's cache).
    pub textures: TextureCompression,
}

impl Default for ImportLimits {
    /// The built-in limits; the memory budget is [`DEFAULT_MEMORY_BUDGET_BYTES`] (4 GiB)
    /// unless `IMPORT_MEMORY_BUDGET` says otherwise.
    fn default() -> Self {
        Self {
            max_file_bytes: 2 << 30,
            max_accessor_elements: 50_000_000,
            max_image_pixels: 64 << 20,
            max_total_vertices: 50_000_000,
            time_limit: Duration::from_secs(60),
            memory_budget_bytes: budget_from_env(),
            textures: TextureCompression::default(),
        }
    }
}

/// Counters of one import.
#[derive(Clone, Debug, Default)]
pub struct ImportStats {
    /// Bytes read from disk and from `data:` URIs (each file once).
    pub bytes_read: u64,
    /// Bytes reserved from the memory budget ([`ImportLimits::memory_budget_bytes`]).
    pub budget_used_bytes: u64,
    /// Number of images decoded.
    pub images_decoded: usize,
    /// Wall-clock time of the (parallel) image decoding step.
    pub image_decode_time: Duration,
    /// Textures whose blocks came from the project's cache (no image decoded for them).
    pub texture_cache_hits: usize,
    /// Textures block-compressed by this import (and written to the cache).
    pub textures_encoded: usize,
    /// Wall-clock time of the (parallel) block compression step.
    pub texture_encode_time: Duration,
    /// Wall-clock time of loading buffers (reading external `.bin` files, decoding `data:` URIs,
    /// decoding EXT_meshopt_compression buffer views).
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
    /// One per glTF mesh with triangles (its primitives are sections) / per OBJ model / per
    /// FBX mesh (its materials are sections).
    pub meshes: Vec<MeshData>,
    /// Decoded RGBA8 textures (sRGB for base colour and emissive, linear otherwise).
    pub textures: Vec<TextureData>,
    pub materials: Vec<ImportedMaterial>,
    /// Parents come before their children.
    pub nodes: Vec<ImportedNode>,
    /// KHR_materials_variants names, in order ([`ImportedNode::material_variants`] follows it).
    pub variants: Vec<String>,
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
    /// The layers' textures, in `renderer::MaterialLayers::texture_slots` order.
    pub layer_textures: [Option<ImportedTextureRef>; 7],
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
        let [specular, specular_color, clearcoat, clearcoat_roughness, clearcoat_normal, sheen_color, sheen_roughness] =
            self.layer_textures.each_ref().map(resolve);
        MaterialDesc {
            base_color_texture: resolve(&self.base_color_texture),
            metallic_roughness_texture: resolve(&self.metallic_roughness_texture),
            normal_texture: resolve(&self.normal_texture),
            occlusion_texture: resolve(&self.occlusion_texture),
            emissive_texture: resolve(&self.emissive_texture),
            layers: renderer::MaterialLayers {
                specular_texture: specular,
                specular_color_texture: specular_color,
                clearcoat_texture: clearcoat,
                clearcoat_roughness_texture: clearcoat_roughness,
                clearcoat_normal_texture: clearcoat_normal,
                sheen_color_texture: sheen_color,
                sheen_roughness_texture: sheen_roughness,
                ..self.desc.layers
            },
            ..self.desc.clone()
        }
    }

    /// Every texture slot, for rewriting their texture indices.
    fn texture_slots_mut(&mut self) -> impl Iterator<Item = &mut Option<ImportedTextureRef>> {
        [
            &mut self.base_color_texture,
            &mut self.metallic_roughness_texture,
            &mut self.normal_texture,
            &mut self.occlusion_texture,
            &mut self.emissive_texture,
        ]
        .into_iter()
        .chain(self.layer_textures.iter_mut())
    }

    fn from_desc(desc: MaterialDesc) -> Self {
        Self {
            desc,
            base_color_texture: None,
            metallic_roughness_texture: None,
            normal_texture: None,
            occlusion_texture: None,
            emissive_texture: None,
            layer_textures: [None; 7],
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
    /// Per variant of [`ImportedScene::variants`], one material per section; empty when the
    /// mesh maps no variant.
    pub material_variants: Vec<Vec<Option<usize>>>,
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
            material_variants: Vec::new(),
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

/// A camera looking along the node's -Z: the component the entity will carry.
pub type ImportedCamera = crate::components::CameraComponent;

/// The model file extensions [`import_file`] reads (lower case; compared case-insensitively):
/// every list of importable files in the editor (File > Import, the assets panel, drag and
/// drop, `editor import` and `editor render`) is this one.
pub const MODEL_EXTENSIONS: [&str; 8] = ["gltf", "glb", "obj", "fbx", "usd", "usda", "usdc", "usdz"];

/// Whether `path` has one of the [`MODEL_EXTENSIONS`].
pub fn is_model_file(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| MODEL_EXTENSIONS.iter().any(|m| e.eq_ignore_ascii_case(m)))
}

/// Imports a `.gltf`, `.glb`, `.obj`, `.fbx` or `.usda`/`.usdc`/`.usdz` (and `.usd`) file (extension compared case-insensitively).
pub fn import_file(path: &Path, limits: &ImportLimits) -> Result<ImportedScene, ImportError> {
    let extension = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).unwrap_or_default();
    let format = match extension.as_str() {
        "gltf" | "glb" => Format::Gltf,
        "obj" => Format::Obj,
        "fbx" => Format::Fbx,
        "usd" | "usda" | "usdc" | "usdz" => Format::Usd,
        _ => {
            return Err(ImportError::UnsupportedFileType { path: path.to_owned(), extension });
        }
    };
    let ctx = Ctx::new(path, limits)?;
    let bytes = ctx.read_file(path, "the model file")?;
    let mut scene = match format {
        Format::Gltf => gltf::import(&ctx, &bytes)?,
        Format::Obj => obj::import(&ctx, &bytes)?,
        Format::Fbx => fbx::import(&ctx, &bytes)?,
        Format::Usd => usd::import(&ctx, &bytes)?,
    };
    scene.warnings = ctx.take_warnings();
    let files = std::mem::take(&mut *ctx.files.lock().unwrap_or_else(std::sync::PoisonError::into_inner));
    scene.files_read = files.into_iter().map(|f| f.path).collect();
    scene.stats.bytes_read = ctx.bytes_read.load(Ordering::Relaxed);
    scene.stats.budget_used_bytes = ctx.budget.used_bytes();
    scene.stats.total_time = ctx.start.elapsed();
    scene.stats.threads = rayon::current_num_threads();
    Ok(scene)
}

enum Format {
    Gltf,
    Obj,
    Fbx,
    Usd,
}

/// State shared by the steps of one import: file, limits, clock, memory budget, warnings,
/// byte counter and the files read so far.
pub(crate) struct Ctx<'a> {
    pub path: &'a Path,
    /// The model's folder, canonical; no file outside it is read.
    pub base_dir: PathBuf,
    pub limits: &'a ImportLimits,
    start: Instant,
    /// Time not counted against the time limit: block compression, bounded by the pixel count
    /// (itself bounded by the limits), not by what a malformed file can make the import do.
    excluded_ns: AtomicU64,
    budget: ImportBudget,
    bytes_read: AtomicU64,
    warnings: Mutex<Vec<String>>,
    /// Every file read, in first-read order, with its bytes: a file named twice is read once.
    files: Mutex<Vec<ReadFile>>,
}

/// A file an import read and its contents.
struct ReadFile {
    path: PathBuf,
    /// `path` canonicalized where possible: the key that finds the file again.
    key: PathBuf,
    bytes: Arc<Vec<u8>>,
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
            excluded_ns: AtomicU64::new(0),
            budget: ImportBudget::new(limits.memory_budget_bytes),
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
        let excluded = Duration::from_nanos(self.excluded_ns.load(Ordering::Relaxed));
        if self.start.elapsed().saturating_sub(excluded) > self.limits.time_limit {
            return Err(ImportError::TimedOut {
                path: self.path.to_owned(),
                limit: self.limits.time_limit,
                step: step.to_owned(),
            });
        }
        Ok(())
    }

    /// Leaves `spent` out of the time limit (see `excluded_ns`).
    pub fn exclude_from_time_limit(&self, spent: Duration) {
        self.excluded_ns.fetch_add(u64::try_from(spent.as_nanos()).unwrap_or(u64::MAX), Ordering::Relaxed);
    }

    pub fn malformed(&self, message: impl Into<String>) -> ImportError {
        ImportError::Malformed { path: self.path.to_owned(), message: message.into() }
    }

    pub fn limit(&self, message: impl Into<String>) -> ImportError {
        ImportError::LimitExceeded { path: self.path.to_owned(), message: message.into() }
    }

    /// Reserves `bytes` of the memory budget for `what`, before allocating them.
    pub fn reserve(&self, bytes: u64, what: impl FnOnce() -> String) -> Result<(), ImportError> {
        self.budget.reserve(bytes).map_err(|over| ImportError::BudgetExceeded {
            path: self.path.to_owned(),
            what: what(),
            requested_bytes: over.requested_bytes,
            used_bytes: over.used_bytes,
            budget_bytes: over.limit_bytes,
        })
    }

    /// Fails as [`Self::reserve`] would if `bytes` were reserved now, without reserving them:
    /// a check of a whole step's plan before its pieces reserve what they allocate.
    pub fn check_fits(&self, bytes: u64, what: impl FnOnce() -> String) -> Result<(), ImportError> {
        let used_bytes = self.budget.used_bytes();
        if used_bytes.saturating_add(bytes) <= self.budget.limit_bytes() {
            return Ok(());
        }
        Err(ImportError::BudgetExceeded {
            path: self.path.to_owned(),
            what: what(),
            requested_bytes: bytes,
            used_bytes,
            budget_bytes: self.budget.limit_bytes(),
        })
    }

    /// [`Self::reserve`] for `count` values of `T`.
    pub fn reserve_array<T>(&self, count: usize, what: impl FnOnce() -> String) -> Result<(), ImportError> {
        let bytes = (count as u64).saturating_mul(std::mem::size_of::<T>() as u64);
        self.reserve(bytes, what)
    }

    /// Reads a whole file after checking its size against `max_file_bytes` and reserving
    /// it from the budget; a file already read by this import is not read again.
    pub fn read_file(&self, file: &Path, what: &str) -> Result<Arc<Vec<u8>>, ImportError> {
        let key = file.canonicalize().unwrap_or_else(|_| file.to_owned());
        let known = |files: &[ReadFile]| files.iter().find(|f| f.key == key).map(|f| Arc::clone(&f.bytes));
        if let Some(bytes) = known(&self.files.lock().unwrap_or_else(std::sync::PoisonError::into_inner)) {
            return Ok(bytes);
        }
        // Read without holding the lock (images are read while other threads decode); two
        // threads racing for the same new file both read it, and the first one is kept.
        let bytes = Arc::new(uri::read_bounded(self, file, what)?);
        let mut files = self.files.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        if let Some(bytes) = known(&files) {
            return Ok(bytes);
        }
        files.push(ReadFile { path: file.to_owned(), key, bytes: Arc::clone(&bytes) });
        Ok(bytes)
    }
}
