//! The built-in demo scene: a grid of spheres sweeping roughness (left to right) and metallic
//! (front to back), a checkered ground plane, a few cubes, one directional, two point lights
//! and one spot light. Used by `editor render` without a project and by the golden tests.

use glam::{Mat4, Quat, Vec3, Vec4};

use crate::assets::{ColorSpace, LightDesc, MaterialDesc, SamplerDesc, TextureData, TextureRef};
use crate::camera::Camera;
use crate::primitives;
use crate::scene::{Movability, ObjectDesc, Scene, SceneError};

/// Sphere grid size: `SWEEP x SWEEP`.
pub const SWEEP: usize = 5;

/// A checkerboard texture, `cells` squares on a side.
pub fn checker_texture(size: u32, cells: u32, a: [u8; 4], b: [u8; 4]) -> TextureData {
    let cell = (size / cells.max(1)).max(1);
    let mut rgba8 = Vec::with_capacity((size * size * 4) as usize);
    for y in 0..size {
        for x in 0..size {
            let on = ((x / cell) + (y / cell)).is_multiple_of(2);
            rgba8.extend_from_slice(if on { &a } else { &b });
        }
    }
    TextureData {
        label: "checker".into(),
        width: size,
        height: size,
        rgba8,
        color_space: ColorSpace::Srgb,
        sampler: SamplerDesc::default(),
        compressed: None,
    }
}

/// The camera the demo scene is framed for.
pub fn demo_camera() -> Camera {
    Camera::look_at(Vec3::new(0.0, 3.4, 7.6), Vec3::new(0.0, 0.4, 0.0))
}

/// Fills `scene` with the demo content and returns its camera.
pub fn build_demo_scene(scene: &mut Scene) -> Result<Camera, SceneError> {
    let sphere = scene.insert_mesh(&primitives::sphere(0.42, 48, 24))?;
    let cube = scene.insert_mesh(&primitives::cube(1.0))?;
    let plane = scene.insert_mesh(&primitives::plane(20.0, 10.0))?;

    let checker = scene.insert_texture(&checker_texture(256, 8, [200, 200, 200, 255], [90, 90, 95, 255]))?;
    let ground = scene.insert_material(MaterialDesc {
        label: "ground".into(),
        base_color_texture: Some(TextureRef::new(checker)),
        roughness: 0.8,
        ..MaterialDesc::default()
    })?;
    scene.insert_object(ObjectDesc {
        mesh: plane,
        materials: vec![ground],
        world_from_local: Mat4::IDENTITY,
        movability: Movability::Static,
        groups: 1,
    })?;

    let spacing = 1.05;
    for row in 0..SWEEP {
        for col in 0..SWEEP {
            let roughness = 0.05 + 0.95 * col as f32 / (SWEEP - 1) as f32;
            let metallic = row as f32 / (SWEEP - 1) as f32;
            let material = scene.insert_material(MaterialDesc {
                label: format!("sweep r{roughness:.2} m{metallic:.2}"),
                base_color: Vec4::new(0.9, 0.25, 0.12, 1.0).lerp(Vec4::new(0.95, 0.8, 0.4, 1.0), metallic),
                roughness,
                metallic,
                ..MaterialDesc::default()
            })?;
            let x = (col as f32 - (SWEEP - 1) as f32 * 0.5) * spacing;
            let z = (row as f32 - (SWEEP - 1) as f32 * 0.5) * spacing - 0.5;
            scene.insert_object(ObjectDesc {
                mesh: sphere,
                materials: vec![material],
                world_from_local: Mat4::from_translation(Vec3::new(x, 0.42, z)),
                movability: Movability::Movable,
                groups: 1,
            })?;
        }
    }

    let cube_colors = [Vec4::new(0.2, 0.5, 0.9, 1.0), Vec4::new(0.3, 0.8, 0.35, 1.0), Vec4::new(0.85, 0.85, 0.8, 1.0)];
    let cube_places =
        [(Vec3::new(-4.0, 0.5, 0.5), 0.4), (Vec3::new(4.0, 0.6, 0.0), -0.3), (Vec3::new(3.2, 0.35, 2.5), 0.9)];
    for (i, ((pos, yaw), color)) in cube_places.into_iter().zip(cube_colors).enumerate() {
        let material = scene.insert_material(MaterialDesc {
            label: format!("cube {i}"),
            base_color: color,
            roughness: 0.45,
            ..MaterialDesc::default()
        })?;
        let scale = Vec3::splat(pos.y * 2.0);
        scene.insert_object(ObjectDesc {
            mesh: cube,
            materials: vec![material],
            world_from_local: Mat4::from_scale_rotation_translation(scale, Quat::from_rotation_y(yaw), pos),
            movability: Movability::Movable,
            groups: 2,
        })?;
    }

    scene.insert_light(
        LightDesc::directional(Vec3::new(-0.4, -1.0, -0.5), Vec3::new(1.0, 0.96, 0.9), 5.0),
        Movability::Stationary,
    );
    scene.insert_light(
        LightDesc::point(Vec3::new(-2.6, 1.4, 1.6), Vec3::new(1.0, 0.35, 0.1), 25.0, 8.0),
        Movability::Movable,
    );
    scene.insert_light(
        LightDesc::point(Vec3::new(2.6, 1.2, 1.8), Vec3::new(0.15, 0.4, 1.0), 25.0, 8.0),
        Movability::Movable,
    );
    scene.insert_light(
        LightDesc::spot(
            Vec3::new(0.0, 4.0, 3.5),
            Vec3::new(0.0, -1.0, -0.6),
            Vec3::new(0.35, 1.0, 0.3),
            250.0,
            12.0,
            (12f32.to_radians(), 22f32.to_radians()),
        ),
        Movability::Movable,
    );
    Ok(demo_camera())
}

/// A light type for [`build_light_scene`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LightCase {
    Directional,
    Point,
    Spot,
}

/// A ground plane, a sphere and a cube lit by one light of the given type (no ambient is
/// added here; the caller's settings decide).
pub fn build_light_scene(scene: &mut Scene, case: LightCase) -> Result<Camera, SceneError> {
    let plane = scene.insert_mesh(&primitives::plane(8.0, 1.0))?;
    let sphere = scene.insert_mesh(&primitives::sphere(0.6, 48, 24))?;
    let cube = scene.insert_mesh(&primitives::cube(0.9))?;
    let grey = scene.insert_material(MaterialDesc {
        label: "grey".into(),
        base_color: Vec4::splat(0.7),
        roughness: 0.7,
        ..Default::default()
    })?;
    let red = scene.insert_material(MaterialDesc {
        label: "red".into(),
        base_color: Vec4::new(0.8, 0.15, 0.1, 1.0),
        roughness: 0.3,
        ..Default::default()
    })?;
    let place = |scene: &mut Scene, mesh, material, world_from_local| {
        scene.insert_object(ObjectDesc {
            mesh,
            materials: vec![material],
            world_from_local,
            movability: Movability::Static,
            groups: 1,
        })
    };
    place(scene, plane, grey, Mat4::IDENTITY)?;
    place(scene, sphere, red, Mat4::from_translation(Vec3::new(-0.8, 0.6, 0.0)))?;
    place(
        scene,
        cube,
        grey,
        Mat4::from_scale_rotation_translation(Vec3::ONE, Quat::from_rotation_y(0.5), Vec3::new(1.0, 0.45, -0.2)),
    )?;
    let light = match case {
        LightCase::Directional => LightDesc::directional(Vec3::new(-0.5, -1.0, -0.3), Vec3::new(1.0, 0.95, 0.85), 6.0),
        LightCase::Point => LightDesc::point(Vec3::new(0.1, 1.6, 1.2), Vec3::new(1.0, 0.6, 0.3), 20.0, 10.0),
        LightCase::Spot => LightDesc::spot(
            Vec3::new(0.0, 3.0, 1.5),
            Vec3::new(0.0, -1.0, -0.5),
            Vec3::new(0.4, 0.8, 1.0),
            120.0,
            10.0,
            (15f32.to_radians(), 25f32.to_radians()),
        ),
    };
    scene.insert_light(light, Movability::Movable);
    Ok(Camera::look_at(Vec3::new(0.0, 2.6, 4.6), Vec3::new(0.0, 0.4, 0.0)))
}

/// The roughness/metallic sphere grid close up, plus a row of textured cubes: checker base
/// colour, checker emissive and an alpha-masked checker.
pub fn build_material_scene(scene: &mut Scene) -> Result<Camera, SceneError> {
    let sphere = scene.insert_mesh(&primitives::sphere(0.4, 48, 24))?;
    let cube = scene.insert_mesh(&primitives::cube(0.7))?;
    for row in 0..SWEEP {
        for col in 0..SWEEP {
            let material = scene.insert_material(MaterialDesc {
                base_color: Vec4::new(0.95, 0.65, 0.3, 1.0),
                roughness: 0.05 + 0.95 * col as f32 / (SWEEP - 1) as f32,
                metallic: row as f32 / (SWEEP - 1) as f32,
                ..Default::default()
            })?;
            let pos = Vec3::new((col as f32 - 2.0) * 0.9, (2.0 - row as f32) * 0.9 + 0.5, 0.0);
            scene.insert_object(ObjectDesc {
                mesh: sphere,
                materials: vec![material],
                world_from_local: Mat4::from_translation(pos),
                movability: Movability::Static,
                groups: 1,
            })?;
        }
    }
    let checker = scene.insert_texture(&checker_texture(64, 4, [230, 230, 230, 255], [40, 60, 200, 0]))?;
    let textured = [
        MaterialDesc {
            label: "checker".into(),
            base_color_texture: Some(TextureRef::new(checker)),
            ..Default::default()
        },
        MaterialDesc {
            label: "emissive".into(),
            base_color: Vec4::new(0.1, 0.1, 0.1, 1.0),
            emissive: Vec3::new(1.0, 0.4, 0.1),
            emissive_strength: 2.0,
            emissive_texture: Some(TextureRef::new(checker)),
            ..Default::default()
        },
        MaterialDesc {
            label: "masked".into(),
            base_color_texture: Some(TextureRef::new(checker)),
            alpha_mode: crate::assets::AlphaMode::Mask { cutoff: 0.5 },
            double_sided: true,
            ..Default::default()
        },
    ];
    for (i, desc) in textured.into_iter().enumerate() {
        let material = scene.insert_material(desc)?;
        let pos = Vec3::new((i as f32 - 1.0) * 1.4, -2.2, 0.3);
        let world = Mat4::from_scale_rotation_translation(
            Vec3::ONE,
            Quat::from_rotation_y(0.6) * Quat::from_rotation_x(0.4),
            pos,
        );
        scene.insert_object(ObjectDesc {
            mesh: cube,
            materials: vec![material],
            world_from_local: world,
            movability: Movability::Static,
            groups: 1,
        })?;
    }
    scene.insert_light(LightDesc::directional(Vec3::new(-0.3, -0.6, -1.0), Vec3::ONE, 5.0), Movability::Static);
    scene.insert_light(
        LightDesc::point(Vec3::new(2.5, 2.5, 2.5), Vec3::new(1.0, 0.9, 0.8), 30.0, 12.0),
        Movability::Static,
    );
    Ok(Camera::look_at(Vec3::new(0.0, -0.2, 7.5), Vec3::new(0.0, -0.2, 0.0)))
}

/// A large grey plane with a cube and a thin pillar under a low sun, seen from
/// `camera_distance_m` away: the shadows fall in a nearer or farther cascade with the distance,
/// and the pillar's long shadow shows PCSS contact hardening (sharp at its foot, soft at its tip).
pub fn build_shadow_scene(scene: &mut Scene, camera_distance_m: f32) -> Result<Camera, SceneError> {
    let plane = scene.insert_mesh(&primitives::plane(200.0, 1.0))?;
    let cube = scene.insert_mesh(&primitives::cube(1.0))?;
    let grey = scene.insert_material(MaterialDesc {
        label: "grey".into(),
        base_color: Vec4::splat(0.75),
        roughness: 0.8,
        ..Default::default()
    })?;
    let orange = scene.insert_material(MaterialDesc {
        label: "orange".into(),
        base_color: Vec4::new(0.9, 0.45, 0.15, 1.0),
        roughness: 0.5,
        ..Default::default()
    })?;
    let place = |scene: &mut Scene, material, world_from_local| {
        scene.insert_object(ObjectDesc {
            mesh: cube,
            materials: vec![material],
            world_from_local,
            movability: Movability::Static,
            groups: 1,
        })
    };
    scene.insert_object(ObjectDesc {
        mesh: plane,
        materials: vec![grey],
        world_from_local: Mat4::IDENTITY,
        movability: Movability::Static,
        groups: 1,
    })?;
    place(
        scene,
        orange,
        Mat4::from_scale_rotation_translation(Vec3::ONE, Quat::from_rotation_y(0.4), Vec3::new(-0.8, 0.5, 0.0)),
    )?;
    place(
        scene,
        orange,
        Mat4::from_scale_rotation_translation(Vec3::new(0.15, 2.5, 0.15), Quat::IDENTITY, Vec3::new(1.0, 1.25, 0.3)),
    )?;
    scene.insert_light(
        LightDesc::directional(Vec3::new(-0.6, -0.45, -0.65), Vec3::new(1.0, 0.95, 0.85), 6.0),
        Movability::Static,
    );
    let dir = Vec3::new(0.15, 0.55, 1.0).normalize();
    Ok(Camera::look_at(Vec3::new(-0.8, 0.0, -1.0) + dir * camera_distance_m, Vec3::new(-0.8, 0.0, -1.0)))
}
