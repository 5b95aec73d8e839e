//! A model file shown without a project: import it, spawn it into a fresh world and sync that
//! into the renderer's scene, and report its bounds for framing (or the view of one of its
//! cameras). Used by `editor render
//! MODEL.gltf` and by the conformance tests, so both draw a model the same way.

use std::path::Path;
use std::sync::Arc;

use glam::Vec3;
use renderer::Scene;

use crate::import::{ImportError, ImportLimits, import_file};
use crate::instantiate::spawn_imported;
use crate::{AssetLibrary, CameraComponent, MeshRef, SyncSystem, TrackedWorld};

#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    #[error(transparent)]
    Import(#[from] ImportError),
    #[error("{path}: {message}")]
    Spawn { path: String, message: String },
}

/// The world a model was spawned into, kept alive while the renderer draws it.
pub struct LoadedModel {
    pub world: TrackedWorld,
    pub assets: AssetLibrary,
    pub sync: SyncSystem,
    /// Import warnings and sync problems.
    pub warnings: Vec<String>,
    /// World-space bounding box of every mesh, if there is one.
    pub bounds: Option<(Vec3, Vec3)>,
}

/// Imports `path` and syncs it into `scene` (which should be empty).
pub fn load_model(scene: &mut Scene, path: &Path, limits: &ImportLimits) -> Result<LoadedModel, ModelError> {
    let imported = import_file(path, limits)?;
    let mut warnings = imported.warnings.clone();
    let mut world = TrackedWorld::new();
    let asset_path = path.to_string_lossy().into_owned();
    let root_name = path.file_stem().map_or_else(|| "model".to_owned(), |s| s.to_string_lossy().into_owned());
    spawn_imported(&mut world, &imported, &asset_path, &root_name, None)
        .map_err(|e| ModelError::Spawn { path: asset_path.clone(), message: e.to_string() })?;
    // Absolute asset paths: the library's root is never joined to them.
    let mut assets = AssetLibrary::new("/");
    assets.add_model(&asset_path, Arc::new(imported));
    let mut sync = SyncSystem::new();
    let report = sync.sync(&mut world, scene, &mut assets);
    warnings.extend(report.errors);
    let bounds = world_bounds(&world, &assets, world.hierarchy_order(), None);
    Ok(LoadedModel { world, assets, sync, warnings, bounds })
}

/// The view through the camera entity named `name` (the first in hierarchy order): its world
/// position, -Z as forward and +Y as up, with its projection; `None` if there is none.
pub fn named_camera(world: &TrackedWorld, name: &str) -> Option<renderer::Camera> {
    let (e, camera) = world
        .hierarchy_order()
        .into_iter()
        .filter(|e| world.name(*e) == name)
        .find_map(|e| Some((e, world.get::<CameraComponent>(e)?)))?;
    let m = world.compute_world_transform(e);
    let eye = m.transform_point3(Vec3::ZERO);
    let forward = m.transform_vector3(Vec3::NEG_Z).normalize_or(Vec3::NEG_Z);
    let up = m.transform_vector3(Vec3::Y).normalize_or(Vec3::Y);
    Some(camera.renderer_camera(eye, eye + forward, up))
}

/// World-space box around the bounding spheres of `entities` (from the assets' mesh bounds);
/// an entity without a mesh counts as a sphere of `meshless_radius_m` at its origin, or not at
/// all when that is `None`. `None` when nothing counted.
pub fn world_bounds(
    world: &TrackedWorld,
    assets: &AssetLibrary,
    entities: impl IntoIterator<Item = hecs::Entity>,
    meshless_radius_m: Option<f32>,
) -> Option<(Vec3, Vec3)> {
    let mut lo = Vec3::splat(f32::MAX);
    let mut hi = Vec3::splat(f32::MIN);
    let mut any = false;
    for e in entities {
        let sphere = world.get::<MeshRef>(e).and_then(|m| assets.mesh_bounds(&m.0));
        let Some((centre, radius)) = sphere.or_else(|| meshless_radius_m.map(|r| (Vec3::ZERO, r))) else {
            continue;
        };
        let m = world.global_transform(e);
        let scale = m.to_scale_rotation_translation().0.abs().max_element();
        let c = m.transform_point3(centre);
        lo = lo.min(c - Vec3::splat(radius * scale));
        hi = hi.max(c + Vec3::splat(radius * scale));
        any = true;
    }
    any.then_some((lo, hi))
}

/// An eye that sees the whole box from the +Z side, slightly above, at vertical FOV `fov_y_rad`.
pub fn framing_eye(bounds: (Vec3, Vec3), fov_y_rad: f32) -> (Vec3, Vec3) {
    let centre = (bounds.0 + bounds.1) * 0.5;
    // The box is made of bounding spheres: its largest half extent is the enclosing radius.
    let radius = ((bounds.1 - bounds.0).max_element() * 0.5).max(1e-3);
    let distance = radius / (fov_y_rad * 0.5).sin().max(1e-3);
    (centre + Vec3::new(0.0, 0.35, 1.0).normalize() * distance, centre)
}
