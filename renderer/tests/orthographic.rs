//! Orthographic cameras through the whole frame at 256x256: two identical cubes at different
//! depths are the same size on screen (and where the projection puts them) in orthographic,
//! and the nearer is larger in perspective; with GPU culling and Hi-Z on, both are drawn; the
//! sky behind an orthographic view is one colour (every view ray is the camera's forward),
//! where a perspective view shows its gradient. Both tiers.

use glam::{Mat4, Vec2, Vec3, Vec4};
use renderer::preset::Preset;
use renderer::{Camera, MaterialDesc, Movability, ObjectDesc, Projection, Renderer, ViewSettings, primitives};

const SIZE: (u32, u32) = (256, 256);
const RED: [u8; 3] = [255, 0, 0];
const GREEN: [u8; 3] = [0, 255, 0];
/// The near cube sits at x = -1.5, z = 0; the far one at x = +1.5, z = -8.
const NEAR_CUBE: Vec3 = Vec3::new(-1.5, 0.0, 0.0);
const FAR_CUBE: Vec3 = Vec3::new(1.5, 0.0, -8.0);

fn eye_camera() -> Camera {
    Camera { near_m: 0.1, far_m: Some(60.0), ..Camera::look_at(Vec3::new(0.0, 0.0, 6.0), Vec3::new(0.0, 0.0, -1.0)) }
}

fn orthographic() -> Camera {
    Camera { projection: Projection::Orthographic { half_height_m: 3.0 }, ..eye_camera() }
}

/// Unlit cubes (their pixels are exactly their base colour) under the reference preset.
fn cube_scene(portable: bool) -> Option<Renderer> {
    let mut r = renderer::headless::test_renderer(portable)?;
    r.settings = Preset::Reference.settings();
    r.settings.view = ViewSettings::default();
    r.settings.occlusion_culling = true;
    let mesh = r.scene.insert_mesh(&primitives::cube(1.0)).expect("mesh");
    for (at, color) in [(NEAR_CUBE, Vec3::X), (FAR_CUBE, Vec3::Y)] {
        let material = MaterialDesc { base_color: color.extend(1.0), unlit: true, ..MaterialDesc::default() };
        let material = r.scene.insert_material(material).expect("material");
        let desc = ObjectDesc {
            mesh,
            materials: vec![material],
            world_from_local: Mat4::from_translation(at),
            movability: Movability::Static,
            groups: 1,
        };
        r.scene.insert_object(desc).expect("cube");
    }
    Some(r)
}

/// Bounding box (min, max inclusive, in pixels) of the pixels of `color`.
fn extent(image: &image::RgbaImage, color: [u8; 3]) -> Option<(Vec2, Vec2)> {
    let pixels: Vec<Vec2> = image
        .enumerate_pixels()
        .filter(|(_, _, p)| p.0.iter().zip(color).all(|(&c, want)| c.abs_diff(want) <= 8))
        .map(|(x, y, _)| Vec2::new(x as f32, y as f32))
        .collect();
    let lo = pixels.iter().copied().reduce(Vec2::min)?;
    let hi = pixels.iter().copied().reduce(Vec2::max)?;
    Some((lo, hi + Vec2::ONE))
}

/// Where a world point lands, in pixels.
fn project(camera: &Camera, p: Vec3) -> Vec2 {
    let ndc = camera.clip_from_world(SIZE.0 as f32 / SIZE.1 as f32).project_point3(p);
    Vec2::new((ndc.x * 0.5 + 0.5) * SIZE.0 as f32, (0.5 - ndc.y * 0.5) * SIZE.1 as f32)
}

#[test]
fn identical_cubes_at_different_depths_are_the_same_size_only_in_orthographic() {
    for portable in [false, true] {
        let Some(mut r) = cube_scene(portable) else { return };
        let tier = if portable { "portable" } else { "full" };
        // Two frames: the second culls against the first one's Hi-Z pyramid.
        r.render(&orthographic(), SIZE).expect("frame");
        let ortho = r.render_to_image(&orthographic(), SIZE).expect("frame");
        let perspective = r.render_to_image(&eye_camera(), SIZE).expect("frame");
        assert_eq!(r.gpu.error_count(), 0, "{tier}");

        let (near, far) = (extent(&ortho, RED).expect("near cube"), extent(&ortho, GREEN).expect("far cube"));
        let (near_size, far_size) = (near.1 - near.0, far.1 - far.0);
        // 1 m of 6 m of view height: 42.7 px at any depth.
        let expected_px = SIZE.1 as f32 / 6.0;
        for size in [near_size, far_size] {
            assert!((size - Vec2::splat(expected_px)).abs().max_element() <= 1.5, "{tier}: {size} px, {expected_px}");
        }
        assert!((near_size - far_size).abs().max_element() <= 1.0, "{tier}: {near_size} vs {far_size}");
        for (found, centre) in [(near, NEAR_CUBE), (far, FAR_CUBE)] {
            let at = (found.0 + found.1) * 0.5;
            let want = project(&orthographic(), centre);
            assert!(at.distance(want) <= 1.0, "{tier}: centre {at}, projected {want}");
        }

        let near = extent(&perspective, RED).expect("near cube in perspective");
        let far = extent(&perspective, GREEN).expect("far cube in perspective");
        let ratio = (near.1.y - near.0.y) / (far.1.y - far.0.y);
        // Front faces at 5.5 m and 13.5 m from the eye; the near cube's side shows too.
        assert!(ratio > 2.0, "{tier}: perspective makes the nearer cube larger ({ratio})");
    }
}

#[test]
fn the_sky_behind_an_orthographic_view_is_the_colour_of_its_forward_ray() {
    let Some(mut r) = renderer::headless::test_renderer(false) else { return };
    // The default look: the sky (or hemisphere ambient) behind the scene, varying with height.
    r.settings.view = ViewSettings::default();
    let level = |camera: Camera| Camera { target: camera.position + Vec3::new(0.0, 0.3, -1.0), ..camera };
    let rows = |image: &image::RgbaImage| {
        let mean = |y: u32| {
            let sum: Vec4 = (0..SIZE.0).map(|x| Vec4::from(image.get_pixel(x, y).0.map(f32::from))).sum();
            sum / SIZE.0 as f32
        };
        (mean(0), mean(SIZE.1 - 1))
    };
    let (top, bottom) = rows(&r.render_to_image(&level(orthographic()), SIZE).expect("frame"));
    assert!((top - bottom).abs().max_element() < 1.0, "one colour: top {top}, bottom {bottom}");
    let (top, bottom) = rows(&r.render_to_image(&level(eye_camera()), SIZE).expect("frame"));
    assert!((top - bottom).abs().max_element() >= 3.0, "a gradient in perspective: top {top}, bottom {bottom}");
    assert_eq!(r.gpu.error_count(), 0);
}
