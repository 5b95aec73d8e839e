//! Two-phase Hi-Z occlusion culling in both tiers: a wall in front of the camera hides 1000
//! cubes (a few more stand in front of it). After a few frames only the front cubes, the wall
//! and the ground are drawn and the read-back `occlusion_culled` counts the hidden cubes; a
//! camera move that reveals the cubes draws them in that very frame (phase 2), so the image
//! equals a render without occlusion culling.

use renderer::feature_scenes::{FRONT_CUBES, OCCLUDED_CUBES, build_occlusion_scene};
use renderer::{Camera, FrameStats, Renderer};
use workspace_tests::{Tolerance, artefact_dir, compare, cpu_renderer};

const SIZE: (u32, u32) = (160, 160);

fn scene(portable: bool, occlusion: bool) -> Option<(Renderer, Camera, Camera)> {
    let mut r = cpu_renderer(portable)?;
    r.settings.occlusion_culling = occlusion;
    let (hidden, revealed) = build_occlusion_scene(&mut r.scene).expect("scene builds");
    Some((r, hidden, revealed))
}

fn frame(r: &mut Renderer, camera: &Camera) -> (image::RgbaImage, FrameStats) {
    let image = r.render_to_image(camera, SIZE).expect("render");
    assert_eq!(r.gpu.error_count(), 0, "wgpu validation errors");
    (image, r.stats())
}

/// Pixels of the hidden cubes' red.
fn red_pixels(image: &image::RgbaImage) -> usize {
    image.pixels().filter(|p| u16::from(p[0]) > 2 * u16::from(p[1]).max(20) && p[0] > 60).count()
}

fn check_tier(portable: bool) {
    let Some((mut r, hidden, revealed)) = scene(portable, true) else {
        return;
    };
    // The ground and the wall are drawn too.
    let in_front = FRONT_CUBES as u32 + 2;
    let mut stats = FrameStats::default();
    for _ in 0..3 {
        stats = frame(&mut r, &hidden).1;
    }
    println!("hidden: {stats:?}");
    assert_eq!(stats.instances, OCCLUDED_CUBES as u32 + in_front);
    assert!(
        (in_front..=in_front + 2).contains(&stats.visible_instances),
        "only what is in front of the wall is drawn: {} visible",
        stats.visible_instances
    );
    assert!(
        stats.occlusion_culled >= OCCLUDED_CUBES as u32 - 2 && stats.occlusion_culled <= OCCLUDED_CUBES as u32,
        "the hidden cubes are occlusion culled: {}",
        stats.occlusion_culled
    );
    assert_eq!(stats.draw_calls, 4 + 8, "still two indirect draws per geometry pass");

    // The revealing frame: phase 1 still rejects the cubes against the old pyramid, phase 2
    // must draw them now.
    let (moved, moved_stats) = frame(&mut r, &revealed);
    println!("revealed: {moved_stats:?}");
    let Some((mut reference, hidden_ref, revealed_ref)) = scene(portable, false) else {
        return;
    };
    let (hidden_image, hidden_stats) = frame(&mut reference, &hidden_ref);
    assert_eq!(hidden_stats.occlusion_culled, 0, "off: nothing is occlusion culled");
    assert_eq!(hidden_stats.visible_instances, OCCLUDED_CUBES as u32 + in_front, "off: frustum culling only");
    let (expected, expected_stats) = frame(&mut reference, &revealed_ref);
    assert!(expected_stats.visible_instances > 500, "the revealed view frames most cubes: {expected_stats:?}");
    // Cubes of the grid may hide others, so phase 2 may still cull a few.
    assert!(
        moved_stats.visible_instances * 10 >= expected_stats.visible_instances * 9,
        "the cubes are drawn in the frame they appear: {} of {} frustum-visible",
        moved_stats.visible_instances,
        expected_stats.visible_instances
    );
    let dir = artefact_dir("occlusion");
    let tier = if portable { "portable" } else { "full" };
    let _ = moved.save(dir.join(format!("revealed_{tier}.png")));
    let _ = expected.save(dir.join(format!("revealed_reference_{tier}.png")));
    let _ = hidden_image.save(dir.join(format!("hidden_{tier}.png")));
    assert!(red_pixels(&expected) > 1500, "the reveal shows the cubes: {} red px", red_pixels(&expected));
    let tolerance = Tolerance { pixel_delta_e: 2.0, max_differing: 0.0005, max_mean_delta_e: 0.05 };
    let (cmp, _) = compare(&moved, &expected, &tolerance);
    assert!(
        cmp.within(&tolerance),
        "no pop-in: the revealing frame equals a render without occlusion culling: {cmp:?}"
    );
}

#[test]
fn occlusion_culling_full_tier() {
    check_tier(false);
}

#[test]
fn occlusion_culling_portable_tier() {
    check_tier(true);
}

#[test]
fn occlusion_passes_toggle() {
    let Some((mut r, hidden, _)) = scene(true, true) else {
        return;
    };
    for _ in 0..2 {
        frame(&mut r, &hidden);
    }
    assert!(frame(&mut r, &hidden).1.occlusion_culled > 900);
    assert!(r.set_pass_enabled("hiz", false).is_err(), "phase 2 reads the pyramid");
    assert!(r.set_pass_enabled("depth_prepass", false).is_err(), "the pyramid is built from the prepass");
    r.set_pass_enabled("occlusion_cull", false).expect("optional");
    r.set_pass_enabled("hiz", false).expect("optional");
    let stats = frame(&mut r, &hidden).1;
    assert_eq!(stats.occlusion_culled, 0, "off with its passes");
    assert_eq!(stats.visible_instances, OCCLUDED_CUBES as u32 + FRONT_CUBES as u32 + 2);
    let names: Vec<&str> = r.pass_timings().back().expect("timings").iter().map(|t| t.name).collect();
    assert!(!names.contains(&"hiz") && !names.contains(&"occlusion_cull"), "{names:?}");
    r.set_pass_enabled("hiz", true).expect("on");
    r.set_pass_enabled("occlusion_cull", true).expect("on");
    for _ in 0..2 {
        frame(&mut r, &hidden);
    }
    let names: Vec<&str> = r.pass_timings().back().expect("timings").iter().map(|t| t.name).collect();
    assert!(names.contains(&"hiz") && names.contains(&"occlusion_cull"), "{names:?}");
    assert!(frame(&mut r, &hidden).1.occlusion_culled > 900, "back on");
}

/// A floating block hidden from the camera behind a low beam casts a shadow onto the visible
/// ground: the camera's occlusion culling drops the block, the cascades' frustum-only culling
/// keeps it, so the shadow is still there.
#[test]
fn shadow_casters_hidden_from_the_camera_still_cast() {
    use glam::{Mat4, Quat, Vec3, Vec4};
    use renderer::{LightDesc, MaterialDesc, Movability, ObjectDesc, primitives};
    let build = |r: &mut Renderer| {
        let plane = r.scene.insert_mesh(&primitives::plane(100.0, 1.0)).expect("mesh");
        let cube = r.scene.insert_mesh(&primitives::cube(1.0)).expect("mesh");
        let grey = r.scene.insert_material(MaterialDesc { base_color: Vec4::splat(0.7), ..Default::default() });
        let grey = grey.expect("material");
        let mut place = |mesh, world_from_local| {
            r.scene
                .insert_object(ObjectDesc {
                    mesh,
                    materials: vec![grey],
                    world_from_local,
                    movability: Movability::Static,
                    groups: 1,
                })
                .expect("object");
        };
        place(plane, Mat4::IDENTITY);
        // The beam hides everything more than about 8 degrees above the view direction.
        place(
            cube,
            Mat4::from_scale_rotation_translation(Vec3::new(40.0, 4.7, 0.3), Quat::IDENTITY, Vec3::new(0.0, 3.65, 3.0)),
        );
        // A block floating 4.5 m up, 10 m ahead.
        let block = Mat4::from_scale_rotation_translation(Vec3::splat(0.8), Quat::IDENTITY, Vec3::new(0.0, 4.5, -5.0));
        place(cube, block);
        r.scene.insert_light(LightDesc::directional(Vec3::new(0.25, -1.0, 0.15), Vec3::ONE, 5.0), Movability::Static);
        Camera::look_at(Vec3::new(0.0, 1.0, 5.0), Vec3::new(0.0, 0.6, -5.0))
    };
    let Some(mut r) = cpu_renderer(false) else { return };
    let camera = build(&mut r);
    for _ in 0..2 {
        frame(&mut r, &camera);
    }
    let (with_occlusion, stats) = frame(&mut r, &camera);
    let _ = with_occlusion.save(artefact_dir("occlusion").join("hidden_caster.png"));
    assert_eq!(stats.occlusion_culled, 1, "the camera does not draw the hidden block: {stats:?}");
    let Some(mut reference) = cpu_renderer(false) else { return };
    reference.settings.occlusion_culling = false;
    let camera = build(&mut reference);
    let (expected, _) = frame(&mut reference, &camera);
    let _ = with_occlusion.save(artefact_dir("occlusion").join("hidden_caster.png"));
    let tolerance = Tolerance { pixel_delta_e: 2.0, max_differing: 0.0005, max_mean_delta_e: 0.05 };
    let (cmp, _) = compare(&with_occlusion, &expected, &tolerance);
    assert!(cmp.within(&tolerance), "its shadow is unchanged: {cmp:?}");
    // And its shadow is in view on the lit ground.
    let shadow = |image: &image::RgbaImage| {
        (80..160).flat_map(|y| (0..160).map(move |x| (x, y))).filter(|&(x, y)| image.get_pixel(x, y)[0] < 120).count()
    };
    assert!(shadow(&expected) > 10, "the block's shadow is in view ({} px)", shadow(&expected));
}

/// Median GPU milliseconds per pass over the last `frames` frames.
fn median_gpu_ms(r: &Renderer, frames: usize) -> Vec<(&'static str, f64)> {
    let history = r.pass_timings();
    let recent: Vec<_> = history.iter().rev().take(frames).collect();
    let names: Vec<&'static str> = recent.first().map(|f| f.iter().map(|t| t.name).collect()).unwrap_or_default();
    names
        .into_iter()
        .map(|name| {
            let mut v: Vec<f64> =
                recent.iter().filter_map(|f| f.iter().find(|t| t.name == name).and_then(|t| t.gpu_ms)).collect();
            v.sort_by(f64::total_cmp);
            (name, v.get(v.len() / 2).copied().unwrap_or(f64::NAN))
        })
        .collect()
}

/// Timings (not run by default): the hidden view of the wall scene at 256x256 with occlusion
/// culling on and off, median GPU ms per pass on this device.
#[test]
#[ignore = "prints timings"]
fn occlusion_timings() {
    for on in [true, false] {
        let Some((mut r, hidden, _)) = scene(false, on) else { return };
        for _ in 0..25 {
            r.render(&hidden, (256, 256)).expect("render");
        }
        r.wait_idle();
        println!("occlusion {on}: {:?} {:?}", r.stats(), median_gpu_ms(&r, 20));
    }
}
