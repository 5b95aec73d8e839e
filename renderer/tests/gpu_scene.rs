//! GPU scene behaviour on a real (software) device: stale handles, dirty tracking read from
//! the upload counters, GPU culling read back from the GPU, visibility groups, pass timing, and
//! the GPU-driven path against the CPU-driven baseline.

use glam::{Mat4, Vec3};
use renderer::{
    Camera, LightDesc, MaterialDesc, Movability, ObjectDesc, Renderer, SceneActor, SceneActorId, SceneError, primitives,
};

/// A renderer on the CPU adapter (see `renderer::headless::test_renderer`).
fn renderer() -> Option<Renderer> {
    renderer::headless::test_renderer(false)
}

const SIZE: (u32, u32) = (64, 64);

/// A camera at the origin looking down -Z.
fn camera() -> Camera {
    Camera::look_at(Vec3::ZERO, Vec3::new(0.0, 0.0, -1.0))
}

/// Inserts `count` cubes at `z`, spread along x, and returns their handles.
fn cubes(r: &mut Renderer, count: usize, z: f32, groups: u64) -> Vec<renderer::ObjectId> {
    let mesh = r.scene.insert_mesh(&primitives::cube(0.2)).expect("mesh");
    let material = r.scene.insert_material(MaterialDesc::default()).expect("material");
    (0..count)
        .map(|i| {
            let x = (i as f32 - count as f32 * 0.5) * 0.05;
            r.scene
                .insert_object(ObjectDesc {
                    mesh,
                    materials: vec![material],
                    world_from_local: Mat4::from_translation(Vec3::new(x, 0.0, z)),
                    movability: Movability::Movable,
                    groups,
                })
                .expect("object")
        })
        .collect()
}

#[test]
fn stale_handles_are_errors_not_panics() {
    let Some(mut r) = renderer() else { return };
    let ids = cubes(&mut r, 2, -5.0, 1);
    r.scene.remove_object(ids[0]).expect("first removal");
    assert!(matches!(r.scene.remove_object(ids[0]), Err(SceneError::Stale(_))), "removing twice");
    assert!(matches!(r.scene.update_object_transform(ids[0], Mat4::IDENTITY), Err(SceneError::Stale(_))));
    // The slot is reused by the next object; the old handle still fails.
    let again = cubes(&mut r, 1, -5.0, 1)[0];
    assert_ne!(again, ids[0]);
    assert!(r.scene.set_object_groups(ids[0], 2).is_err());
    assert!(r.scene.set_object_groups(again, 2).is_ok());
    // The generic API reports the same.
    let light =
        r.scene.insert_actor(SceneActor::Light(LightDesc::point(Vec3::ZERO, Vec3::ONE, 1.0, 1.0), Movability::Movable));
    let light = light.expect("light");
    assert!(r.scene.remove_actor(light).is_ok());
    assert!(r.scene.remove_actor(light).is_err());
    assert!(matches!(light, SceneActorId::Light(_)));
}

#[test]
fn meshes_in_use_cannot_be_removed() {
    let Some(mut r) = renderer() else { return };
    let mesh = r.scene.insert_mesh(&primitives::cube(1.0)).expect("mesh");
    let object = r
        .scene
        .insert_object(ObjectDesc {
            mesh,
            materials: vec![],
            world_from_local: Mat4::IDENTITY,
            movability: Movability::Static,
            groups: 1,
        })
        .expect("object");
    assert!(matches!(r.scene.remove_mesh(mesh), Err(SceneError::InUse { .. })));
    r.scene.remove_object(object).expect("remove object");
    r.scene.remove_mesh(mesh).expect("remove mesh once unused");
}

#[test]
fn steady_frames_upload_nothing_and_changes_upload_their_bytes() {
    let Some(mut r) = renderer() else { return };
    let ids = cubes(&mut r, 1000, -5.0, 1);
    let first = r.render(&camera(), SIZE).expect("frame");
    assert!(first.bytes_uploaded >= 1000 * 128, "first frame uploads the scene");
    for _ in 0..3 {
        let steady = r.render(&camera(), SIZE).expect("frame");
        assert_eq!(steady.bytes_uploaded, 0, "a frame with no change uploads nothing");
        assert_eq!(steady.upload_writes, 0);
    }
    // k contiguous changes upload exactly k instances.
    for id in &ids[100..110] {
        r.scene.update_object_transform(*id, Mat4::from_translation(Vec3::new(0.0, 0.1, -5.0))).expect("move");
    }
    let stats = r.render(&camera(), SIZE).expect("frame");
    assert_eq!(stats.bytes_uploaded, 10 * 128);
    assert_eq!(stats.upload_writes, 1, "contiguous slots coalesce into one write");
    // k scattered changes upload about k instances, one write each.
    for id in ids.iter().step_by(100) {
        r.scene.update_object_transform(*id, Mat4::from_translation(Vec3::new(0.0, -0.1, -5.0))).expect("move");
    }
    let stats = r.render(&camera(), SIZE).expect("frame");
    assert_eq!(stats.bytes_uploaded, 10 * 128);
    assert_eq!(stats.upload_writes, 10);
    // Moving the camera writes only the view uniforms: the frame, the shadow uniform, the
    // four cascades' views, their shared culling uniform and the GTAO uniform; the
    // occlusion-culling uniform holds the previous view, so it follows a frame later (with the
    // GTAO one again).
    let moved_camera = Camera::look_at(Vec3::new(0.0, 0.0, 0.1), Vec3::new(0.0, 0.0, -1.0));
    let moved = r.render(&moved_camera, SIZE).expect("frame");
    assert_eq!(moved.upload_writes, 8);
    assert_eq!(r.render(&moved_camera, SIZE).expect("frame").upload_writes, 2);
    assert_eq!(r.render(&moved_camera, SIZE).expect("frame").upload_writes, 0);
    assert!(moved.bytes_uploaded < 4096);
}

#[test]
fn static_objects_ignore_transform_updates() {
    let Some(mut r) = renderer() else { return };
    let mesh = r.scene.insert_mesh(&primitives::cube(1.0)).expect("mesh");
    let id = r
        .scene
        .insert_object(ObjectDesc {
            mesh,
            materials: vec![],
            world_from_local: Mat4::IDENTITY,
            movability: Movability::Static,
            groups: 1,
        })
        .expect("object");
    r.render(&camera(), SIZE).expect("frame");
    r.scene.update_object_transform(id, Mat4::from_translation(Vec3::X)).expect("warned no-op");
    assert_eq!(r.scene.object_transform(id).expect("alive"), Mat4::IDENTITY);
    assert_eq!(r.render(&camera(), SIZE).expect("frame").bytes_uploaded, 0);
}

#[test]
fn culling_drops_objects_behind_the_camera() {
    let Some(mut r) = renderer() else { return };
    cubes(&mut r, 30, -5.0, 1);
    cubes(&mut r, 20, 5.0, 1);
    r.render(&camera(), SIZE).expect("frame");
    r.wait_idle();
    let stats = r.stats();
    assert_eq!(stats.instances, 50);
    assert_eq!(stats.visible_instances, 30, "visible count read back from the GPU");
    assert!(
        stats.draw_commands >= 1 && stats.draw_commands <= 2,
        "one command per mesh section: {}",
        stats.draw_commands
    );
}

#[test]
fn hiding_a_group_removes_exactly_its_objects() {
    let Some(mut r) = renderer() else { return };
    cubes(&mut r, 12, -5.0, 0b01);
    cubes(&mut r, 7, -5.0, 0b10);
    r.render(&camera(), SIZE).expect("frame");
    r.wait_idle();
    assert_eq!(r.stats().visible_instances, 19);
    r.scene.hide_groups(0b10);
    let stats = r.render(&camera(), SIZE).expect("frame");
    assert_eq!(stats.upload_writes, 1, "hiding a group is one uniform write");
    r.wait_idle();
    assert_eq!(r.stats().visible_instances, 12);
    r.scene.show_groups(0b10);
    r.render(&camera(), SIZE).expect("frame");
    r.wait_idle();
    assert_eq!(r.stats().visible_instances, 19);
}

#[test]
fn every_pass_reports_timings() {
    let Some(mut r) = renderer() else { return };
    cubes(&mut r, 10, -5.0, 1);
    // Without a shadow-casting light the cascades are neither culled nor drawn.
    for _ in 0..3 {
        r.render(&camera(), SIZE).expect("frame");
    }
    r.wait_idle();
    let frame = r.pass_timings().back().expect("timings recorded").clone();
    let names: Vec<&str> = frame.iter().map(|t| t.name).collect();
    assert_eq!(names, ["cull", "depth_prepass", "hiz", "occlusion_cull", "gbuffer", "gtao", "lighting", "tonemap"]);
    let sun = LightDesc::directional(Vec3::new(0.3, -1.0, -0.2), Vec3::ONE, 5.0);
    r.scene.insert_actor(SceneActor::Light(sun, Movability::Movable)).expect("sun");
    for _ in 0..6 {
        r.render(&camera(), SIZE).expect("frame");
    }
    r.wait_idle();
    let frame = r.pass_timings().back().expect("timings recorded").clone();
    let names: Vec<&str> = frame.iter().map(|t| t.name).collect();
    assert_eq!(
        names,
        [
            "shadow_cull",
            "shadow_atlas",
            "cull",
            "depth_prepass",
            "hiz",
            "occlusion_cull",
            "gbuffer",
            "gtao",
            "lighting",
            "tonemap"
        ]
    );
    for t in &frame {
        assert!(t.cpu_ms > 0.0, "{} has a CPU time", t.name);
        if r.caps().timestamps {
            assert!(t.gpu_ms.is_some_and(|ms| ms >= 0.0), "{} has a GPU time", t.name);
        }
    }
    // The depth prepass may be switched off (after the Hi-Z passes that read its depth); the
    // G-buffer then writes depth itself.
    assert!(r.set_pass_enabled("depth_prepass", false).is_err(), "the Hi-Z pyramid reads the prepass depth");
    r.set_pass_enabled("occlusion_cull", false).expect("optional pass");
    r.set_pass_enabled("hiz", false).expect("optional pass");
    r.set_pass_enabled("depth_prepass", false).expect("optional pass");
    assert!(r.set_pass_enabled("lighting", false).is_err(), "tonemap needs lighting's output");
    r.render(&camera(), SIZE).expect("frame without prepass");
    r.wait_idle();
    assert_eq!(r.stats().visible_instances, 10);
    assert_eq!(r.gpu.error_count(), 0, "no wgpu validation errors");
}

/// The GPU-driven path and the CPU-driven baseline draw the same image of a scene whose every
/// culling workgroup mixes several draw buckets (three meshes, one of them double-sided), and
/// between them account for the same frustum survivors: the GPU's visible count plus what
/// occlusion culling dropped equals the CPU's count, so no instance is appended twice or lost.
#[test]
fn gpu_driven_and_cpu_driven_paths_draw_the_same_image() {
    for portable in [false, true] {
        let Some(mut r) = renderer::headless::test_renderer(portable) else { return };
        r.settings.ao.enabled = false;
        let meshes = [
            r.scene.insert_mesh(&primitives::cube(0.3)).expect("cube"),
            r.scene.insert_mesh(&primitives::sphere(0.2, 12, 8)).expect("sphere"),
            r.scene.insert_mesh(&primitives::plane(0.35, 1.0)).expect("plane"),
        ];
        let colors = [Vec3::new(0.8, 0.2, 0.1), Vec3::new(0.1, 0.7, 0.2), Vec3::new(0.2, 0.3, 0.9)];
        let materials: Vec<_> = colors
            .iter()
            .enumerate()
            .map(|(i, c)| {
                let desc = MaterialDesc { base_color: c.extend(1.0), double_sided: i == 2, ..MaterialDesc::default() };
                r.scene.insert_material(desc).expect("material")
            })
            .collect();
        let sun = LightDesc::directional(Vec3::new(0.3, -1.0, -0.4), Vec3::ONE, 5.0);
        r.scene.insert_actor(SceneActor::Light(sun, Movability::Movable)).expect("sun");
        // A 40 x 25 grid in front of the camera, and a block of 200 behind it.
        let mut count = 0;
        for (row, z) in
            (0..25).map(|row| (row, -3.0 - row as f32 * 0.6)).chain((0..5).map(|row| (row, 4.0 + row as f32)))
        {
            for column in 0..40 {
                let i = count;
                count += 1;
                let x = (column as f32 - 20.0) * 0.5 + if row % 2 == 0 { 0.0 } else { 0.25 };
                let y = ((column * 7 + row * 3) % 5) as f32 * 0.3 - 0.6;
                r.scene
                    .insert_object(ObjectDesc {
                        mesh: meshes[i % 3],
                        materials: vec![materials[(i / 3) % 3]],
                        world_from_local: Mat4::from_translation(Vec3::new(x, y, z))
                            * Mat4::from_rotation_x(if i % 3 == 2 { 1.2 } else { 0.3 }),
                        movability: Movability::Static,
                        groups: 1,
                    })
                    .expect("object");
            }
        }
        let camera = Camera::look_at(Vec3::new(0.0, 1.5, 0.0), Vec3::new(0.0, -0.5, -8.0));
        let size = (128, 96);
        let render = |r: &mut Renderer, cpu_driven: bool| {
            r.settings.cpu_driven = cpu_driven;
            for _ in 0..2 {
                r.render(&camera, size).expect("frame");
            }
            let image = r.render_to_image(&camera, size).expect("image");
            r.wait_idle();
            (image, r.stats())
        };
        let (gpu_image, gpu) = render(&mut r, false);
        let (cpu_image, cpu) = render(&mut r, true);
        let tier = if portable { "portable" } else { "full" };
        println!("{tier}: GPU-driven {gpu:?}, CPU-driven {cpu:?}");
        assert_eq!(gpu.instances, 1200, "{tier}");
        assert!(cpu.visible_instances > 500 && cpu.visible_instances < 1000, "{tier}: {cpu:?}");
        assert_eq!(
            gpu.visible_instances + gpu.occlusion_culled,
            cpu.visible_instances,
            "{tier}: the GPU's frustum survivors are the CPU's"
        );
        let differing = gpu_image.pixels().zip(cpu_image.pixels()).filter(|(a, b)| a != b).count();
        assert_eq!(differing, 0, "{tier}: {differing} pixels differ between the GPU-driven and CPU-driven images");
        assert_eq!(r.gpu.error_count(), 0, "{tier}: no wgpu validation errors");
    }
}
