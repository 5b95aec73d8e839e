//! Cascaded shadow tests in both tiers: goldens of a cube and a pillar on a plane seen from
//! distances that fall in different cascades, each filter quality (PCSS contact hardening),
//! shadow stability under sub-texel camera motion, and the pass toggles.

use glam::Vec3;
use renderer::demo;
use renderer::{Camera, DebugView, Renderer, ShadowQuality};
use workspace_tests::{Tolerance, check_golden, cpu_renderer};

const SIZE: (u32, u32) = (256, 256);

fn tier_name(portable: bool) -> &'static str {
    if portable { "portable" } else { "full" }
}

fn shadow_renderer(portable: bool, distance_m: f32) -> Option<(Renderer, Camera)> {
    let mut r = cpu_renderer(portable)?;
    let camera = demo::build_shadow_scene(&mut r.scene, distance_m).expect("scene builds");
    Some((r, camera))
}

fn render(r: &mut Renderer, camera: &Camera) -> image::RgbaImage {
    let image = r.render_to_image(camera, SIZE).expect("render");
    assert_eq!(r.gpu.error_count(), 0, "wgpu validation errors");
    image
}

fn check_tier(portable: bool) {
    let tier = tier_name(portable);
    let mut failures = Vec::new();
    // Near (cascade 0), middle (cascades 1-2) and far (cascade 3).
    for distance in [4.0, 12.0, 30.0] {
        let Some((mut r, camera)) = shadow_renderer(portable, distance) else {
            return;
        };
        let image = render(&mut r, &camera);
        let name = format!("shadow_distance_{distance}_{tier}");
        if let Err(e) = check_golden(&name, &image, &Tolerance::default()) {
            failures.push(e);
        }
    }
    // Each filter at the same view: Low/Medium PCF, High/Ultra PCSS (sharp at the pillar's
    // foot, wider penumbra towards its tip).
    let Some((mut r, camera)) = shadow_renderer(portable, 6.0) else {
        return;
    };
    for quality in ShadowQuality::ALL {
        r.settings.shadows.quality = quality;
        let image = render(&mut r, &camera);
        let name = format!("shadow_quality_{quality:?}_{tier}").to_lowercase();
        if let Err(e) = check_golden(&name, &image, &Tolerance::default()) {
            failures.push(e);
        }
    }
    r.settings.shadows.quality = ShadowQuality::High;
    r.settings.debug_view = DebugView::ShadowCascades;
    let image = render(&mut r, &camera);
    if let Err(e) = check_golden(&format!("shadow_cascades_{tier}"), &image, &Tolerance::default()) {
        failures.push(e);
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn shadow_goldens_full_tier() {
    check_tier(false);
}

#[test]
fn shadow_goldens_portable_tier() {
    check_tier(true);
}

/// Penumbra width across a row of the shadow factor: pixels strictly between lit and dark.
fn penumbra_pixels(image: &image::RgbaImage, y: u32) -> usize {
    (0..image.width()).filter(|&x| (40..215).contains(&image.get_pixel(x, y)[0])).count()
}

#[test]
fn pcss_penumbra_widens_away_from_the_contact() {
    let Some((mut r, camera)) = shadow_renderer(false, 6.0) else {
        return;
    };
    r.settings.debug_view = DebugView::Shadow;
    r.settings.shadows.quality = ShadowQuality::Low;
    let hard = render(&mut r, &camera);
    r.settings.shadows.quality = ShadowQuality::Ultra;
    let soft = render(&mut r, &camera);
    let count = |image: &image::RgbaImage| (0..SIZE.1).map(|y| penumbra_pixels(image, y)).sum::<usize>();
    let (hard_px, soft_px) = (count(&hard), count(&soft));
    assert!(soft_px > hard_px * 2, "PCSS has wider penumbrae than 1-tap PCF: {soft_px} vs {hard_px} px");
}

/// Mean ΔE between `after` and `before` shifted by `dx` pixels, over the interior.
fn shifted_difference(before: &image::RgbaImage, after: &image::RgbaImage, dx: i32) -> (f32, f32) {
    let (w, h) = before.dimensions();
    let (mut sum, mut differing, mut n) = (0.0, 0usize, 0usize);
    for y in 2..h - 2 {
        for x in 4..w - 4 {
            let a = workspace_tests::lab(*after.get_pixel(x.saturating_add_signed(dx), y));
            let b = workspace_tests::lab(*before.get_pixel(x, y));
            let de = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
            sum += de;
            differing += usize::from(de > 20.0);
            n += 1;
        }
    }
    (sum / n as f32, differing as f32 / n as f32)
}

/// The shadow factor of a top-down view of the pillar's and the cube's shadows (the casters
/// themselves out of frame), before and after moving the camera sideways by exactly one pixel
/// on the ground, which is less than a shadow texel. Returns the smaller of the two one-pixel
/// shifted differences (mean ΔE, fraction over 20).
fn one_pixel_move(snapping: bool) -> Option<(f32, f32)> {
    let (mut r, _) = shadow_renderer(false, 6.0)?;
    r.settings.debug_view = DebugView::Shadow;
    r.settings.shadows.quality = ShadowQuality::Low;
    r.settings.shadows.map_size_px = 256;
    r.settings.shadows.texel_snapping = snapping;
    let height_m = 3.0;
    let focus = Vec3::new(-1.05, 0.0, -1.9);
    let camera = Camera::look_at(focus + Vec3::Y * height_m, focus);
    let pixel_m = 2.0 * height_m * (camera.fov_y_rad * 0.5).tan() / SIZE.1 as f32;
    let before = render(&mut r, &camera);
    let mut moved = camera;
    moved.position.x += pixel_m;
    moved.target.x += pixel_m;
    let after = render(&mut r, &moved);
    let dark = before.pixels().filter(|p| p[0] < 128).count();
    assert!(dark > 2000, "the view shows shadow ({dark} px)");
    let a = shifted_difference(&before, &after, 1);
    let b = shifted_difference(&before, &after, -1);
    Some(if a.0 < b.0 { a } else { b })
}

#[test]
fn shadow_edges_hold_still_under_sub_texel_camera_motion() {
    let Some(snapped) = one_pixel_move(true) else {
        return;
    };
    let Some(unsnapped) = one_pixel_move(false) else {
        return;
    };
    println!("snapped {snapped:?}, unsnapped {unsnapped:?}");
    assert!(snapped.0 < 0.3 && snapped.1 < 0.002, "shadow edges moved with snapping: {snapped:?}");
    assert!(snapped.0 < unsnapped.0, "snapping is what holds them: {snapped:?} vs {unsnapped:?}");
}

#[test]
fn shadow_passes_toggle_off() {
    let Some((mut r, camera)) = shadow_renderer(true, 6.0) else {
        return;
    };
    let shadowed = render(&mut r, &camera);
    assert!(r.set_pass_enabled("shadow_cull", false).is_err(), "the atlas needs the cascade culling");
    r.set_pass_enabled("shadow_atlas", false).expect("optional");
    r.set_pass_enabled("shadow_cull", false).expect("optional");
    let unshadowed = render(&mut r, &camera);
    let dark = |image: &image::RgbaImage| image.pixels().filter(|p| p[0] < 90).count();
    assert!(
        dark(&unshadowed) * 2 < dark(&shadowed),
        "shadows disappear: {} vs {} dark px",
        dark(&unshadowed),
        dark(&shadowed)
    );
}
