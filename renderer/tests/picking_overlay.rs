//! The editor-facing passes on a real (software) device: GPU picking answers with the object
//! whose surface is visible at a pixel (read back from the `pick_id` target), and the ground
//! grid overlay is drawn over the ground but hidden by geometry in front of it.

use glam::{Mat4, Vec3};
use renderer::{Camera, LightDesc, MaterialDesc, Movability, ObjectDesc, ObjectId, Renderer, primitives};

/// A renderer on the CPU adapter (see `renderer::headless::test_renderer`).
fn renderer() -> Option<Renderer> {
    renderer::headless::test_renderer(false)
}

const SIZE: (u32, u32) = (96, 64);

fn object(r: &mut Renderer, mesh: renderer::MeshId, at: Vec3, scale: f32) -> ObjectId {
    let material = r.scene.insert_material(MaterialDesc::default()).expect("material");
    r.scene
        .insert_object(ObjectDesc {
            mesh,
            materials: vec![material],
            world_from_local: Mat4::from_scale_rotation_translation(Vec3::splat(scale), glam::Quat::IDENTITY, at),
            movability: Movability::Movable,
            groups: 1,
        })
        .expect("object")
}

fn light(r: &mut Renderer) {
    r.scene.insert_light(LightDesc::directional(Vec3::new(-0.4, -1.0, -0.3), Vec3::ONE, 5.0), Movability::Movable);
}

/// Pixel of a world point for `camera` at `SIZE`.
fn pixel_of(camera: &Camera, world: Vec3) -> [u32; 2] {
    let clip = camera.clip_from_world(SIZE.0 as f32 / SIZE.1 as f32) * world.extend(1.0);
    let ndc = clip.truncate() / clip.w;
    [((ndc.x * 0.5 + 0.5) * SIZE.0 as f32) as u32, ((0.5 - ndc.y * 0.5) * SIZE.1 as f32) as u32]
}

#[test]
fn picking_returns_the_visible_object_under_the_pixel() {
    let Some(mut r) = renderer() else { return };
    light(&mut r);
    let cube = r.scene.insert_mesh(&primitives::cube(1.0)).expect("cube");
    let sphere = r.scene.insert_mesh(&primitives::sphere(0.5, 24, 16)).expect("sphere");
    let left = object(&mut r, cube, Vec3::new(-1.2, 0.0, -5.0), 1.0);
    let right = object(&mut r, sphere, Vec3::new(1.2, 0.0, -5.0), 1.0);
    // A big cube behind the left one: the nearer surface must win.
    let behind = object(&mut r, cube, Vec3::new(-1.2, 0.0, -9.0), 3.0);
    let camera = Camera::look_at(Vec3::ZERO, Vec3::new(0.0, 0.0, -1.0));

    let at = |p: Vec3| pixel_of(&camera, p);
    assert_eq!(r.pick_now(&camera, SIZE, at(Vec3::new(-1.2, 0.0, -5.0))).expect("pick"), Some(left));
    assert_eq!(r.pick_now(&camera, SIZE, at(Vec3::new(1.2, 0.0, -5.0))).expect("pick"), Some(right));
    // Beside the left cube but inside the big one behind it.
    assert_eq!(r.pick_now(&camera, SIZE, at(Vec3::new(-2.6, 1.3, -9.0))).expect("pick"), Some(behind));
    // The sphere's bounding box corner is empty space: picking is by surface, not by bounds.
    assert_eq!(r.pick_now(&camera, SIZE, at(Vec3::new(1.2 + 0.46, 0.46, -5.0))).expect("pick"), None);
    // Above everything: background.
    assert_eq!(r.pick_now(&camera, SIZE, [SIZE.0 / 2, 1]).expect("pick"), None);
    // Outside the frame: nothing, and no request is left hanging.
    assert_eq!(r.pick_now(&camera, SIZE, [SIZE.0 + 5, 3]).expect("pick"), None);
    assert!(!r.pick_pending());

    // A removed object is never reported.
    r.scene.remove_object(left).expect("remove");
    let hit = r.pick_now(&camera, SIZE, at(Vec3::new(-1.2, 0.0, -5.0))).expect("pick");
    assert_eq!(hit, Some(behind), "the cube behind shows through where the removed one was");
}

#[test]
fn picking_is_asynchronous_and_only_runs_when_asked() {
    let Some(mut r) = renderer() else { return };
    light(&mut r);
    let cube = r.scene.insert_mesh(&primitives::cube(1.0)).expect("cube");
    let target = object(&mut r, cube, Vec3::new(0.0, 0.0, -4.0), 1.0);
    let camera = Camera::look_at(Vec3::ZERO, Vec3::new(0.0, 0.0, -1.0));
    r.render(&camera, SIZE).expect("frame");
    r.wait_idle();
    assert!(r.poll_pick().is_none(), "no request, no answer");

    r.request_pick([SIZE.0 / 2, SIZE.1 / 2]);
    assert!(r.pick_pending());
    let mut answer = None;
    for _ in 0..20 {
        r.render(&camera, SIZE).expect("frame");
        if let Some(result) = r.poll_pick() {
            answer = Some(result);
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    let answer = answer.expect("the pick arrives within a few frames without blocking");
    assert_eq!(answer.pixel, [SIZE.0 / 2, SIZE.1 / 2]);
    assert_eq!(answer.object, Some(target));
    assert!(!r.pick_pending());

    // With the pass switched off a request is dropped rather than left pending forever.
    r.set_pass_enabled("picking", false).expect("picking is optional");
    assert_eq!(r.pick_now(&camera, SIZE, [SIZE.0 / 2, SIZE.1 / 2]).expect("pick"), None);
}

#[test]
fn the_grid_covers_the_ground_but_not_objects_in_front() {
    let Some(mut r) = renderer() else { return };
    r.settings.sky.enabled = false;
    light(&mut r);
    let cube = r.scene.insert_mesh(&primitives::cube(1.0)).expect("cube");
    let _box = object(&mut r, cube, Vec3::new(0.0, 0.5, 0.0), 1.0);
    let camera = Camera::look_at(Vec3::new(0.0, 3.0, 6.0), Vec3::new(0.0, 0.5, 0.0));
    let plain = r.render_to_image(&camera, SIZE).expect("render");
    r.settings.grid = true;
    let grid = r.render_to_image(&camera, SIZE).expect("render");

    let changed = |p: [u32; 2]| plain.get_pixel(p[0], p[1]) != grid.get_pixel(p[0], p[1]);
    let ground_changed = plain.pixels().zip(grid.pixels()).filter(|(a, b)| a != b).count();
    assert!(ground_changed > 100, "grid lines and axes drawn over the ground: {ground_changed} pixels changed");
    // The X axis (red) crosses the ground in front of the box.
    let axis = pixel_of(&camera, Vec3::new(2.0, 0.0, 0.0));
    let px = grid.get_pixel(axis[0], axis[1]).0;
    assert!(px[0] > px[2] + 40, "the X axis is red at {axis:?}: {px:?}");
    // The box's front face occludes the grid.
    let face = pixel_of(&camera, Vec3::new(0.0, 0.5, 0.5));
    assert!(!changed(face), "the grid is hidden by the box at {face:?}");
    // Above the horizon nothing changes.
    assert!(!changed([SIZE.0 / 2, 0]));
}
