//! Turning an imported model into entities: copy the model (and every file it read) into the
//! project's `assets/`, add its materials to the world's table, and spawn one entity per node
//! under a root entity named after the file.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

use crate::assets::{AssetLibrary, mesh_sub, texture_sub};
use crate::components::{AssetRef, Light};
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
            r.mesh = Some(AssetRef::new(asset_path, mesh_sub(mesh)));
            r.materials = node
                .materials
                .iter()
                .map(|m| m.and_then(|m| material_keys.get(m).cloned()).unwrap_or_else(|| default_key.clone()))
                .collect();
        }
        r.light = node
            .light
            .map(|l| LightRecord::from(&Light { kind: l.kind, color: l.color, casts_shadows: l.casts_shadows }));
        r.camera = node.camera.map(|c| CameraRecord { yfov_deg: c.yfov_rad.to_degrees(), znear_m: c.znear });
        let e = world.spawn(r)?;
        ids.push(world.id_of(e).unwrap_or_default());
    }
    Ok((root, imported.nodes.len() + 1))
}

/// Copies `files` (all inside `model_dir`) to `dest_dir`, keeping relative paths.
fn copy_into(files: &[PathBuf], model_dir: &Path, dest_dir: &Path) -> Result<u64, InstantiateError> {
    let mut bytes = 0;
    for file in files {
        let rel = file.strip_prefix(model_dir).unwrap_or(file.as_path());
        let dest = dest_dir.join(rel);
        if let Some(parent) = dest.parent() {
            std::fs::create_dir_all(parent).map_err(|error| InstantiateError::Copy { path: dest.clone(), error })?;
        }
        if file.canonicalize().ok() != dest.canonicalize().ok() {
            bytes +=
                std::fs::copy(file, &dest).map_err(|error| InstantiateError::Copy { path: file.clone(), error })?;
        }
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
    let asset_path = match project.relative(file) {
        Some(rel) => rel,
        None => {
            let stem = file.file_stem().map_or_else(|| "model".to_owned(), |s| s.to_string_lossy().into_owned());
            let mut folder = format!("assets/{stem}");
            let mut n = 2;
            while project.root.join(&folder).exists() {
                folder = format!("assets/{stem} {n}");
                n += 1;
            }
            let model_dir = file.parent().and_then(|p| p.canonicalize().ok()).unwrap_or_default();
            let files: Vec<PathBuf> = imported.files_read.iter().filter_map(|f| f.canonicalize().ok()).collect();
            copy_into(&files, &model_dir, &project.root.join(&folder))?;
            let name = file.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
            format!("{folder}/{name}")
        }
    };
    Ok(PreparedImport { imported, asset_path, started })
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
        asset_path: asset_path.clone(),
        warnings: imported.warnings.clone(),
    };
    assets.add_model(&asset_path, Arc::new(imported));
    Ok(summary)
}
