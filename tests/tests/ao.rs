//! GTAO tests in both tiers on the corner scene (two walls, a floor, a cube and a sphere):
//! goldens of the lit image and of the `Ao` debug view, the corner darker than the open floor,
//! occlusion applied to ambient light only (direct light unchanged), and the pass toggle.

use renderer::feature_scenes::build_ao_corner_scene;
use renderer::{AoResolution, Camera, DebugView, Renderer};
use workspace_tests::{Tolerance, artefact_dir, check_golden, cpu_renderer};

const SIZE: (u32, u32) = (192, 192);
/// Frames rendered before reading back, so the temporal accumulation has settled.
const FRAMES: usize = 12;

fn tier_name(portable: bool) -> &'static str {
    if portable { "portable" } else { "full" }
}

fn corner(portable: bool) -> Option<(Renderer, Camera)> {
    let mut r = cpu_renderer(portable)?;
    r.settings.ao.enabled = true;
    let camera = build_ao_corner_scene(&mut r.scene).expect("scene builds");
    Some((r, camera))
}

fn settled(r: &mut Renderer, camera: &Camera) -> image::RgbaImage {
    for _ in 1..FRAMES {
        r.render(camera, SIZE).expect("render");
    }
    let image = r.render_to_image(camera, SIZE).expect("render");
    assert_eq!(r.gpu.error_count(), 0, "wgpu validation errors");
    image
}

/// Mean red channel over a square of `half` pixels around (x, y).
fn mean(image: &image::RgbaImage, x: u32, y: u32, half: u32) -> f32 {
    let mut sum = 0.0;
    let mut n = 0.0;
    for py in y - half..=y + half {
        for px in x - half..=x + half {
            sum += f32::from(image.get_pixel(px, py)[0]);
            n += 1.0;
        }
    }
    sum / n
}

fn check_tier(portable: bool) {
    let tier = tier_name(portable);
    let Some((mut r, camera)) = corner(portable) else {
        return;
    };
    let mut failures = Vec::new();
    let lit = settled(&mut r, &camera);
    r.settings.debug_view = DebugView::Ao;
    let ao = settled(&mut r, &camera);
    let dir = artefact_dir("ao");
    let _ = ao.save(dir.join(format!("ao_view_{tier}.png")));
    let _ = lit.save(dir.join(format!("ao_lit_{tier}.png")));
    for (name, image) in [("ao_corner_lit", &lit), ("ao_corner_view", &ao)] {
        if let Err(e) = check_golden(&format!("{name}_{tier}"), image, &Tolerance::default()) {
            failures.push(e);
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn ao_goldens_full_tier() {
    check_tier(false);
}

#[test]
fn ao_goldens_portable_tier() {
    check_tier(true);
}

/// Mean red level of the `Ao` view in the wall-floor corner and on the open floor.
fn corner_and_floor(ao: &image::RgbaImage) -> (f32, f32) {
    let (w, h) = (ao.width() as f32, ao.height() as f32);
    let at = |u: f32, v: f32| mean(ao, (u * w) as u32, (v * h) as u32, 2);
    (at(0.497, 0.468), at(0.2, 0.85))
}

#[test]
fn the_corner_is_darker_than_the_open_floor() {
    let Some((mut r, camera)) = corner(false) else {
        return;
    };
    r.settings.debug_view = DebugView::Ao;
    let ao = settled(&mut r, &camera);
    let (corner, floor) = corner_and_floor(&ao);
    println!("corner {corner:.1}, open floor {floor:.1}");
    assert!(floor > 245.0, "the open floor is unoccluded: {floor}");
    assert!(corner < floor - 40.0, "the corner is occluded: {corner} vs {floor}");
}

#[test]
fn occlusion_darkens_ambient_light_only() {
    let Some((mut r, camera)) = corner(true) else {
        return;
    };
    let with_ao = settled(&mut r, &camera);
    r.settings.ao.enabled = false;
    let without = settled(&mut r, &camera);
    let (corner_on, _) = corner_and_floor(&with_ao);
    let (corner_off, _) = corner_and_floor(&without);
    assert!(corner_on < corner_off - 3.0, "GTAO darkens the corner's ambient: {corner_on} vs {corner_off}");
    // Without ambient light only direct light is left, and GTAO must not touch it.
    r.settings.ambient_intensity = 0.0;
    let direct_off = settled(&mut r, &camera);
    r.settings.ao.enabled = true;
    let direct_on = settled(&mut r, &camera);
    let changed = direct_on.pixels().zip(direct_off.pixels()).filter(|(a, b)| a != b).count();
    assert_eq!(changed, 0, "direct-lit pixels are unchanged by GTAO");
    // Switching the pass off in the graph is the same as the setting.
    r.settings.ambient_intensity = 1.0;
    r.set_pass_enabled("gtao", false).expect("optional pass");
    let pass_off = settled(&mut r, &camera);
    assert_eq!(pass_off, without, "the graph toggle and the setting agree");
    r.settings.debug_view = DebugView::Ao;
    let view = settled(&mut r, &camera);
    assert!(view.pixels().all(|p| p[0] == 255 || p[0] == 0), "no occlusion while the pass is off");
}

#[test]
fn half_and_full_resolution_agree() {
    let Some((mut r, camera)) = corner(false) else {
        return;
    };
    r.settings.debug_view = DebugView::Ao;
    r.settings.ao.resolution = AoResolution::Half;
    let half = settled(&mut r, &camera);
    r.settings.ao.resolution = AoResolution::Full;
    let full = settled(&mut r, &camera);
    let dir = artefact_dir("ao");
    let _ = half.save(dir.join("ao_half.png"));
    let _ = full.save(dir.join("ao_full.png"));
    let t = Tolerance { pixel_delta_e: 10.0, max_differing: 0.08, max_mean_delta_e: 2.5 };
    let (cmp, _) = workspace_tests::compare(&half, &full, &t);
    assert!(cmp.within(&t), "half vs full resolution: {cmp:?}");
}

/// By-eye check (not run by default): larger renders of the corner and of the sky scene at noon
/// and at sunset with GTAO on and off, written under `target/ao/`.
#[test]
#[ignore = "writes images for a by-eye check"]
fn ao_look() {
    let Some((mut r, camera)) = corner(false) else {
        return;
    };
    let size = (512, 512);
    let dir = artefact_dir("ao");
    for view in [DebugView::Ao, DebugView::Lit] {
        r.settings.debug_view = view;
        for _ in 0..FRAMES {
            r.render(&camera, size).expect("render");
        }
        let image = r.render_to_image(&camera, size).expect("render");
        let _ = image.save(dir.join(format!("look_corner_{view:?}.png").to_lowercase()));
    }
    for elevation in [60.0, 4.0] {
        let mut r = cpu_renderer(false).expect("renderer");
        r.settings.sky.enabled = true;
        let camera = renderer::feature_scenes::build_sky_scene(&mut r.scene, elevation).expect("scene");
        for on in [true, false] {
            r.settings.ao.enabled = on;
            for _ in 0..FRAMES {
                r.render(&camera, size).expect("render");
            }
            let image = r.render_to_image(&camera, size).expect("render");
            let _ = image.save(dir.join(format!("look_sky_{elevation}_{}.png", if on { "on" } else { "off" })));
        }
    }
}

/// Timings (not run by default): the corner scene at 256x256 without GTAO, at half and at full
/// resolution; median GPU ms of the `gtao` and `lighting` passes on this device.
#[test]
#[ignore = "prints timings"]
fn ao_timings() {
    for (enabled, resolution) in [(false, AoResolution::Half), (true, AoResolution::Half), (true, AoResolution::Full)] {
        let Some((mut r, camera)) = corner(false) else { return };
        r.settings.ao.enabled = enabled;
        r.settings.ao.resolution = resolution;
        for _ in 0..25 {
            r.render(&camera, (256, 256)).expect("render");
        }
        r.wait_idle();
        let history = r.pass_timings();
        for name in ["gtao", "lighting"] {
            let mut v: Vec<f64> = history
                .iter()
                .rev()
                .take(20)
                .filter_map(|f| f.iter().find(|t| t.name == name).and_then(|t| t.gpu_ms))
                .collect();
            v.sort_by(f64::total_cmp);
            println!("ao {enabled} {resolution:?}: {name} median {:?} ms", v.get(v.len() / 2));
        }
    }
}
