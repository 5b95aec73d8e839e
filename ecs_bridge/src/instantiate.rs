//! Turning an imported model into entities: copy the model (and every file it read) into the
//! project's `assets/`, add its materials to the world's table, and spawn one entity per node
//! under a root entity named after the file.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

use crate::assets::{AssetLibrary, mesh_sub, texture_sub};
use crate::components::{AssetRef, Light, MaterialVariants};
use crate::import::{ImportError, ImportLimits, ImportedScene, ImportedTextureRef, import_file};
use crate::materials::{MaterialDef, TextureSlot};
use crate::project::Project;
use crate::records::{CameraRecord, EntityRecord, LightRecord};
use crate::world::{TrackedWorld, WorldError};

#[derive(Debug, thiserror::Error)]
pub enum InstantiateError {
    #[error(transparent)]
    Import(#[from] ImportError),
    #[error("{path}: copying into the project failed: {error}")]
    Copy { path: PathBuf, error: std::io::Error },
    #[error(transparent)]
    World(#[from] WorldError),
    #[error("{path}: cannot copy into the project: {error}")]
    Destination { path: PathBuf, error: crate::project_path::PathError },
}

/// What an import brought in.
#[derive(Clone, Debug)]
pub struct ImportSummary {
    pub root: hecs::Entity,
    pub entities: usize,
    pub meshes: usize,
    pub materials: usize,
    pub textures: usize,
    pub file_bytes: u64,
    pub duration: Duration,
    pub image_decode: Duration,
    /// Textures read from the project's texture cache / block-compressed by this import.
    pub texture_cache_hits: usize,
    pub textures_encoded: usize,
    pub images_decoded: usize,
    pub texture_encode: Duration,
    /// Project-relative path of the copied model.
    pub asset_path: String,
    pub warnings: Vec<String>,
}

fn slot(scene_path: &str, r: &Option<ImportedTextureRef>) -> Option<TextureSlot> {
    r.as_ref().map(|r| TextureSlot {
        texture: AssetRef::new(scene_path, texture_sub(r.texture)),
        tex_coord: r.tex_coord,
        offset: r.transform.offset.into(),
        rotation_rad: r.transform.rotation_rad,
        scale: r.transform.scale.into(),
    })
}

/// Spawns the entities of `imported`, whose file is at project-relative `asset_path`, under a
/// new root named `root_name` with `parent` (if any). Returns the root and the entity count.
pub fn spawn_imported(
    world: &mut TrackedWorld,
    imported: &ImportedScene,
    asset_path: &str,
    root_name: &str,
    parent: Option<hecs::Entity>,
) -> Result<(hecs::Entity, usize), WorldError> {
    let stem =
        Path::new(asset_path).file_stem().map_or_else(|| "model".to_owned(), |s| s.to_string_lossy().into_owned());
    let material_keys: Vec<String> = imported
        .materials
        .iter()
        .enumerate()
        .map(|(i, m)| {
            let label = if m.desc.label.is_empty() { format!("material {i}") } else { m.desc.label.clone() };
            let key = world.unique_material_key(&format!("{stem}/{label}"));
            let mut def = MaterialDef::from_desc(&m.desc);
            def.base_color_texture = slot(asset_path, &m.base_color_texture);
            def.metallic_roughness_texture = slot(asset_path, &m.metallic_roughness_texture);
            def.normal_texture = slot(asset_path, &m.normal_texture);
            def.occlusion_texture = slot(asset_path, &m.occlusion_texture);
            def.emissive_texture = slot(asset_path, &m.emissive_texture);
            for (to, from) in def.layers.texture_slots_mut().into_iter().zip(&m.layer_textures) {
                *to = slot(asset_path, from);
            }
            world.set_material(&key, def);
            key
        })
        .collect();
    let default_key = "default".to_owned();
    if world.material(&default_key).is_none() && imported.nodes.iter().any(|n| n.materials.iter().any(Option::is_none))
    {
        world.set_material(&default_key, MaterialDef::default());
    }

    let mut root_record = EntityRecord::named(0, root_name);
    root_record.parent = parent.and_then(|p| world.id_of(p));
    let root = world.spawn(root_record)?;
    let root_id = world.id_of(root).unwrap_or_default();
    let mut ids: Vec<u64> = Vec::with_capacity(imported.nodes.len());
    for (i, node) in imported.nodes.iter().enumerate() {
        let name = if node.name.is_empty() { format!("node {i}") } else { node.name.clone() };
        let mut r = EntityRecord::named(0, &name);
        r.parent = Some(node.parent.and_then(|p| ids.get(p).copied()).unwrap_or(root_id));
        r.translation = node.translation.into();
        r.rotation = node.rotation.to_array();
        r.scale = node.scale.into();
        if let Some(mesh) = node.mesh {
            let keys = |materials: &[Option<usize>]| -> Vec<String> {
                let key = |m: &Option<usize>| m.and_then(|m| material_keys.get(m).cloned());
                materials.iter().map(|m| key(m).unwrap_or_else(|| default_key.clone())).collect()
            };
            r.mesh = Some(AssetRef::new(asset_path, mesh_sub(mesh)));
            r.materials = keys(&node.materials);
            if !node.material_variants.is_empty() {
                let variants = imported.variants.iter().zip(&node.material_variants);
                r.material_variants = Some(MaterialVariants {
                    default: r.materials.clone(),
                    variants: variants.map(|(name, materials)| (name.clone(), keys(materials))).collect(),
                });
            }
        }
        r.light = node
            .light
            .map(|l| LightRecord::from(&Light { kind: l.kind, color: l.color, casts_shadows: l.casts_shadows }));
        r.camera = node.camera.as_ref().map(CameraRecord::from);
        let e = world.spawn(r)?;
        ids.push(world.id_of(e).unwrap_or_default());
    }
    Ok((root, imported.nodes.len() + 1))
}

/// Copies `files` (all inside `model_dir`) to `dest_dir`, keeping relative paths.
fn copy_into(files: &[PathBuf], model_dir: &Path, dest_dir: &Path) -> Result<u64, InstantiateError> {
    let mut bytes = 0;
    for file in files {
        // The importer reads only inside the model's folder; anything else is never joined
        // (an absolute path would replace `dest_dir`).
        let Ok(rel) = file.strip_prefix(model_dir) else {
            log::warn!("{}: not inside the model's folder; not copied", file.display());
            continue;
        };
        bytes += copy_file(file, &dest_dir.join(rel))?;
    }
    Ok(bytes)
}

/// Imports `file` into `project`: copies it under `assets/<stem>/` (unless it already is in
/// the project), then spawns it into `world` under `parent`. The same as
/// [`prepare_import`] followed by [`finish_import`].
pub fn import_into_project(
    project: &Project,
    world: &mut TrackedWorld,
    assets: &mut AssetLibrary,
    file: &Path,
    parent: Option<hecs::Entity>,
    limits: &ImportLimits,
) -> Result<ImportSummary, InstantiateError> {
    let prepared = prepare_import(project, file, limits)?;
    finish_import(world, assets, prepared, parent)
}

/// A model read, decoded and copied into the project, not yet in any world.
#[derive(Debug)]
pub struct PreparedImport {
    imported: ImportedScene,
    asset_path: String,
    started: Instant,
}

impl PreparedImport {
    /// Project-relative path the model was copied to.
    pub fn asset_path(&self) -> &str {
        &self.asset_path
    }
}

/// The slow half of an import, safe on a worker thread (it touches no world): parses the
/// model, decodes its images and copies it with every file it read into the project.
pub fn prepare_import(
    project: &Project,
    file: &Path,
    limits: &ImportLimits,
) -> Result<PreparedImport, InstantiateError> {
    let started = Instant::now();
    let imported = import_file(file, limits)?;
    // A model already in the project is used where it is, if its path can be written in a
    // scene file; anything else is copied under `assets/` with a name that can.
    let asset_path = match project.relative(file).filter(|rel| crate::project_path::check_relative(rel).is_ok()) {
        Some(rel) => rel,
        None => copy_model(project, file, &imported)?,
    };
    debug_assert!(crate::project_path::check_relative(&asset_path).is_ok(), "{asset_path}");
    Ok(PreparedImport { imported, asset_path, started })
}

/// Copies `file` and every file its import read into a new folder `assets/<stem>/` and returns
/// the model's project-relative path. The folder and the model's own file get names a scene
/// file can hold (a name's `\\`, NUL or non-UTF-8 bytes become `_`; the files the model names
/// keep theirs, since the model refers to them), and the folder is resolved through the
/// project's path gate, so an `assets` link out of the project is refused, not written through.
fn copy_model(project: &Project, file: &Path, imported: &ImportedScene) -> Result<String, InstantiateError> {
    let destination = |error| InstantiateError::Destination { path: file.to_owned(), error };
    let stem = file.file_stem().map_or_else(|| "model".to_owned(), |s| plain_name(&s.to_string_lossy()));
    let name = file.file_name().map_or_else(|| "model".to_owned(), |s| plain_name(&s.to_string_lossy()));
    let mut folder = format!("assets/{stem}");
    let mut n = 2;
    // `symlink_metadata`: a dangling link is taken, not free.
    while project.root.join(&folder).symlink_metadata().is_ok() {
        folder = format!("assets/{stem} {n}");
        n += 1;
    }
    let asset_path = format!("{folder}/{name}");
    let dest_dir = project.resolve(&folder).map_err(|e| match e {
        crate::scene_file::FileError::Path { error, .. } => destination(error),
        other => destination(crate::project_path::PathError::Unresolvable {
            path: folder.clone(),
            message: other.to_string(),
        }),
    })?;
    crate::project_path::check_relative(&asset_path).map_err(destination)?;
    let model_dir = file.parent().and_then(|p| p.canonicalize().ok()).unwrap_or_default();
    let model = file.canonicalize().ok();
    let files: Vec<PathBuf> = imported.files_read.iter().filter_map(|f| f.canonicalize().ok()).collect();
    let others: Vec<PathBuf> = files.iter().filter(|f| Some(*f) != model.as_ref()).cloned().collect();
    copy_into(&others, &model_dir, &dest_dir)?;
    if let Some(model) = &model {
        copy_file(model, &dest_dir.join(&name))?;
    }
    Ok(asset_path)
}

/// `name` with the characters a project path part cannot hold replaced by `_`, and never
/// empty, `.` or `..`.
fn plain_name(name: &str) -> String {
    let plain: String =
        name.chars().map(|c| if matches!(c, '\\' | '/' | '\0' | '\u{FFFD}') { '_' } else { c }).collect();
    match plain.as_str() {
        "" | "." | ".." => "model".to_owned(),
        _ => plain,
    }
}

fn copy_file(from: &Path, to: &Path) -> Result<u64, InstantiateError> {
    if let Some(parent) = to.parent() {
        std::fs::create_dir_all(parent).map_err(|error| InstantiateError::Copy { path: to.to_owned(), error })?;
    }
    if from.canonicalize().ok() == to.canonicalize().ok() {
        return Ok(0);
    }
    std::fs::copy(from, to).map_err(|error| InstantiateError::Copy { path: from.to_owned(), error })
}

/// The quick half of an import, on the thread that owns the world: adds the materials,
/// spawns the entities under `parent` and hands the model to the asset library.
pub fn finish_import(
    world: &mut TrackedWorld,
    assets: &mut AssetLibrary,
    prepared: PreparedImport,
    parent: Option<hecs::Entity>,
) -> Result<ImportSummary, InstantiateError> {
    let PreparedImport { imported, asset_path, started } = prepared;
    let root_name =
        Path::new(&asset_path).file_stem().map_or_else(|| "model".into(), |s| s.to_string_lossy().into_owned());
    let (root, entities) = spawn_imported(world, &imported, &asset_path, &root_name, parent)?;
    let summary = ImportSummary {
        root,
        entities,
        meshes: imported.meshes.len(),
        materials: imported.materials.len(),
        textures: imported.textures.len(),
        file_bytes: imported.stats.bytes_read,
        duration: started.elapsed(),
        image_decode: imported.stats.image_decode_time,
        texture_cache_hits: imported.stats.texture_cache_hits,
        textures_encoded: imported.stats.textures_encoded,
        images_decoded: imported.stats.images_decoded,
        texture_encode: imported.stats.texture_encode_time,
        asset_path: asset_path.clone(),
        warnings: imported.warnings.clone(),
    };
    assets.add_model(&asset_path, Arc::new(imported));
    Ok(summary)
}
