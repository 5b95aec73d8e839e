//! Small scenes that show one lighting feature each, for golden tests and by-eye checks: the
//! sky at a given sun elevation, ambient occlusion in a box corner, and a wall hiding many
//! cubes for occlusion culling.

use glam::{Mat4, Quat, Vec3, Vec4};

use crate::assets::{LightDesc, MaterialDesc};
use crate::camera::Camera;
use crate::primitives;
use crate::scene::{Movability, ObjectDesc, Scene, SceneError};
use crate::{MaterialId, MeshId};

fn place(scene: &mut Scene, mesh: MeshId, material: MaterialId, world_from_local: Mat4) -> Result<(), SceneError> {
    scene.insert_object(ObjectDesc {
        mesh,
        materials: vec![material],
        world_from_local,
        movability: Movability::Static,
        groups: 1,
    })?;
    Ok(())
}

fn material(
    scene: &mut Scene,
    label: &str,
    color: Vec4,
    roughness: f32,
    metallic: f32,
) -> Result<MaterialId, SceneError> {
    scene.insert_material(MaterialDesc {
        label: label.into(),
        base_color: color,
        roughness,
        metallic,
        ..Default::default()
    })
}

/// A ground plane with a few cubes and a chrome sphere under a 5-lux sun at
/// `sun_elevation_deg`, seen from eye height looking toward the sun's azimuth and slightly up,
/// so the frame is mostly sky with the horizon in its lower third.
pub fn build_sky_scene(scene: &mut Scene, sun_elevation_deg: f32) -> Result<Camera, SceneError> {
    let plane = scene.insert_mesh(&primitives::plane(400.0, 1.0))?;
    let cube = scene.insert_mesh(&primitives::cube(1.0))?;
    let sphere = scene.insert_mesh(&primitives::sphere(0.5, 32, 16))?;
    let grey = material(scene, "ground", Vec4::new(0.4, 0.38, 0.35, 1.0), 0.9, 0.0)?;
    let white = material(scene, "white", Vec4::splat(0.8), 0.6, 0.0)?;
    let chrome = material(scene, "chrome", Vec4::splat(0.95), 0.1, 1.0)?;
    place(scene, plane, grey, Mat4::IDENTITY)?;
    let azimuth = Vec3::new(0.3, 0.0, -1.0).normalize();
    let side = azimuth.cross(Vec3::Y);
    for (i, offset) in [-3.0f32, 0.0, 3.0].into_iter().enumerate() {
        let at = azimuth * (8.0 + i as f32 * 2.0) + side * offset + Vec3::Y * 0.5;
        let rotation = Quat::from_rotation_y(0.3 * i as f32);
        place(scene, cube, white, Mat4::from_rotation_translation(rotation, at))?;
    }
    place(scene, sphere, chrome, Mat4::from_translation(azimuth * 5.0 + side * 1.5 + Vec3::Y * 0.5))?;
    let elevation = sun_elevation_deg.to_radians();
    let to_sun = azimuth * elevation.cos() + Vec3::Y * elevation.sin();
    scene.insert_light(LightDesc::directional(-to_sun, Vec3::ONE, 5.0), Movability::Static);
    let eye = Vec3::Y * 1.7;
    Ok(Camera::look_at(eye, eye + azimuth * 10.0 + Vec3::Y * 2.5))
}
