//! Small scenes that show one lighting feature each, for golden tests and by-eye checks: the
//! sky at a given sun elevation, ambient occlusion in a corner of two walls, and a wall hiding many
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

/// A floor, two walls meeting in a corner, a cube against one wall and a sphere resting on the
/// open floor, lit by a low sun from behind the camera plus the ambient: ambient occlusion shows
/// in the wall-floor creases, the corner, and under the cube and the sphere.
pub fn build_ao_corner_scene(scene: &mut Scene) -> Result<Camera, SceneError> {
    let plane = scene.insert_mesh(&primitives::plane(40.0, 1.0))?;
    let cube = scene.insert_mesh(&primitives::cube(1.0))?;
    let sphere = scene.insert_mesh(&primitives::sphere(0.5, 32, 16))?;
    let floor = material(scene, "floor", Vec4::new(0.7, 0.68, 0.64, 1.0), 0.85, 0.0)?;
    let wall = material(scene, "wall", Vec4::new(0.75, 0.74, 0.72, 1.0), 0.9, 0.0)?;
    let clay = material(scene, "clay", Vec4::new(0.8, 0.45, 0.3, 1.0), 0.7, 0.0)?;
    place(scene, plane, floor, Mat4::IDENTITY)?;
    // Walls along x = -2 and z = -2, 3 m high and 0.2 m thick.
    let wall_x =
        Mat4::from_scale_rotation_translation(Vec3::new(0.2, 3.0, 8.0), Quat::IDENTITY, Vec3::new(-2.1, 1.5, 1.9));
    let wall_z =
        Mat4::from_scale_rotation_translation(Vec3::new(8.0, 3.0, 0.2), Quat::IDENTITY, Vec3::new(1.9, 1.5, -2.1));
    place(scene, cube, wall, wall_x)?;
    place(scene, cube, wall, wall_z)?;
    let cube_at = Mat4::from_scale_rotation_translation(Vec3::splat(0.6), Quat::IDENTITY, Vec3::new(-1.7, 0.3, 0.6));
    place(scene, cube, clay, cube_at)?;
    place(scene, sphere, clay, Mat4::from_translation(Vec3::new(0.9, 0.5, 0.2)))?;
    scene.insert_light(
        LightDesc::directional(Vec3::new(-0.5, -0.6, -0.35), Vec3::new(1.0, 0.96, 0.9), 2.0),
        Movability::Static,
    );
    Ok(Camera::look_at(Vec3::new(2.6, 2.2, 3.2), Vec3::new(-0.9, 0.3, -0.8)))
}

/// Cubes of the occlusion-culling scene hidden behind the wall.
pub const OCCLUDED_CUBES: usize = 1000;
/// Cubes of the occlusion-culling scene standing in front of the wall.
pub const FRONT_CUBES: usize = 5;

/// A wide wall 6 m in front of the camera hiding a 10x10x10 grid of small cubes, with
/// [`FRONT_CUBES`] cubes between the camera and the wall. Returns the camera that sees only the
/// wall and the front cubes, and one moved over the wall that looks down on the grid.
pub fn build_occlusion_scene(scene: &mut Scene) -> Result<(Camera, Camera), SceneError> {
    let plane = scene.insert_mesh(&primitives::plane(200.0, 1.0))?;
    let cube = scene.insert_mesh(&primitives::cube(1.0))?;
    let ground = material(scene, "ground", Vec4::new(0.45, 0.45, 0.42, 1.0), 0.9, 0.0)?;
    let wall = material(scene, "wall", Vec4::new(0.7, 0.7, 0.72, 1.0), 0.8, 0.0)?;
    let red = material(scene, "red", Vec4::new(0.85, 0.2, 0.15, 1.0), 0.5, 0.0)?;
    let blue = material(scene, "blue", Vec4::new(0.2, 0.35, 0.9, 1.0), 0.5, 0.0)?;
    place(scene, plane, ground, Mat4::IDENTITY)?;
    let wall_at =
        Mat4::from_scale_rotation_translation(Vec3::new(60.0, 12.0, 0.5), Quat::IDENTITY, Vec3::new(0.0, 6.0, -6.0));
    place(scene, cube, wall, wall_at)?;
    for i in 0..OCCLUDED_CUBES {
        let (x, y, z) = (i % 10, (i / 10) % 10, i / 100);
        let at = Vec3::new(x as f32 - 4.5, 0.25 + y as f32 * 0.6, -8.0 - z as f32);
        place(scene, cube, red, Mat4::from_scale_rotation_translation(Vec3::splat(0.5), Quat::IDENTITY, at))?;
    }
    for i in 0..FRONT_CUBES {
        let at = Vec3::new(i as f32 * 1.2 - 2.4, 0.3, -3.0);
        place(scene, cube, blue, Mat4::from_scale_rotation_translation(Vec3::splat(0.6), Quat::IDENTITY, at))?;
    }
    scene.insert_light(LightDesc::directional(Vec3::new(-0.3, -0.8, -0.5), Vec3::ONE, 4.0), Movability::Static);
    let hidden = Camera::look_at(Vec3::new(0.0, 1.6, 4.0), Vec3::new(0.0, 1.6, -10.0));
    let revealed = Camera::look_at(Vec3::new(0.0, 7.0, -7.0), Vec3::new(0.0, 2.0, -13.0));
    Ok((hidden, revealed))
}
