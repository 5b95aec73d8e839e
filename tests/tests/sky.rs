//! Physically based sky tests in both tiers: goldens at noon and at sunset, sunset warmer than
//! noon, the LUTs rebuilt only when the sun or the atmosphere changes (a steady frame records
//! no sky pass), and the hemisphere fallback when the sky is off; image-based ambient from the
//! sky: a golden of the ambient term, its intensity setting and its pass toggle.

use renderer::feature_scenes::build_sky_scene;
use renderer::{Camera, DebugView, Renderer};
use workspace_tests::{Tolerance, check_golden, cpu_renderer};

const SIZE: (u32, u32) = (256, 256);
const NOON_DEG: f32 = 60.0;
const SUNSET_DEG: f32 = 3.0;

fn sky_renderer(portable: bool, elevation_deg: f32) -> Option<(Renderer, Camera)> {
    let mut r = cpu_renderer(portable)?;
    r.settings.sky.enabled = true;
    let camera = build_sky_scene(&mut r.scene, elevation_deg).expect("scene builds");
    Some((r, camera))
}

fn render(r: &mut Renderer, camera: &Camera) -> image::RgbaImage {
    let image = r.render_to_image(camera, SIZE).expect("render");
    assert_eq!(r.gpu.error_count(), 0, "wgpu validation errors");
    image
}

/// Mean sRGB colour of a rectangle of rows `y0..y1` (all columns).
fn mean_rgb(image: &image::RgbaImage, y0: u32, y1: u32) -> [f32; 3] {
    let mut sum = [0.0f32; 3];
    let mut n = 0.0;
    for y in y0..y1 {
        for x in 0..image.width() {
            let p = image.get_pixel(x, y);
            for c in 0..3 {
                sum[c] += f32::from(p[c]);
            }
            n += 1.0;
        }
    }
    sum.map(|s| s / n)
}

fn check_tier(portable: bool) {
    let tier = if portable { "portable" } else { "full" };
    let mut failures = Vec::new();
    for (name, elevation) in [("noon", NOON_DEG), ("sunset", SUNSET_DEG)] {
        let Some((mut r, camera)) = sky_renderer(portable, elevation) else {
            return;
        };
        let image = render(&mut r, &camera);
        if name == "noon" {
            r.settings.debug_view = DebugView::Ambient;
            let ambient = render(&mut r, &camera);
            if let Err(e) = check_golden(&format!("ibl_ambient_noon_{tier}"), &ambient, &Tolerance::default()) {
                failures.push(e);
            }
        }
        if let Err(e) = check_golden(&format!("sky_{name}_{tier}"), &image, &Tolerance::default()) {
            failures.push(e);
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn sky_goldens_full_tier() {
    check_tier(false);
}

#[test]
fn sky_goldens_portable_tier() {
    check_tier(true);
}

#[test]
fn noon_is_blue_and_sunset_is_warm_near_the_horizon() {
    let Some((mut noon, camera)) = sky_renderer(true, NOON_DEG) else {
        return;
    };
    let noon_image = render(&mut noon, &camera);
    let Some((mut sunset, camera)) = sky_renderer(true, SUNSET_DEG) else {
        return;
    };
    let sunset_image = render(&mut sunset, &camera);
    let zenith = mean_rgb(&noon_image, 0, 40);
    assert!(zenith[2] > zenith[0] + 40.0 && zenith[2] > 90.0, "blue sky at noon: {zenith:?}");
    // Just above the horizon, around the setting sun.
    let horizon = mean_rgb(&sunset_image, 150, 175);
    assert!(horizon[0] > horizon[2] + 20.0, "warm sunset: {horizon:?}");
    let top = mean_rgb(&sunset_image, 0, 40);
    assert!(
        top.iter().sum::<f32>() < zenith.iter().sum::<f32>() * 0.6,
        "the sky darkens at sunset: {top:?} vs {zenith:?}"
    );
}

#[test]
fn sky_luts_rebuild_only_when_the_sun_or_atmosphere_changes() {
    let Some((mut r, camera)) = sky_renderer(true, NOON_DEG) else {
        return;
    };
    let ran_sky = |r: &Renderer| r.pass_timings().back().is_some_and(|frame| frame.iter().any(|t| t.name == "sky_lut"));
    render(&mut r, &camera);
    assert!(ran_sky(&r), "the first frame builds the LUTs");
    render(&mut r, &camera);
    assert!(!ran_sky(&r), "a steady frame records no sky pass");
    assert_eq!(r.stats().bytes_uploaded, 0, "and uploads nothing");
    r.settings.sky.mie_scale = 3.0;
    render(&mut r, &camera);
    assert!(ran_sky(&r), "an atmosphere change rebuilds");
    render(&mut r, &camera);
    assert!(!ran_sky(&r));
}

#[test]
fn sky_off_falls_back_to_the_hemisphere() {
    let Some((mut r, camera)) = sky_renderer(false, NOON_DEG) else {
        return;
    };
    let with_sky = render(&mut r, &camera);
    r.settings.sky.enabled = false;
    let hemisphere = render(&mut r, &camera);
    r.settings.sky.enabled = true;
    assert!(r.set_pass_enabled("sky_lut", false).is_err(), "the environment pass reads the LUTs");
    r.set_pass_enabled("ibl", false).expect("optional");
    r.set_pass_enabled("sky_lut", false).expect("optional");
    let pass_off = render(&mut r, &camera);
    let (a, b) = (mean_rgb(&with_sky, 0, 40), mean_rgb(&hemisphere, 0, 40));
    assert!((a[2] - b[2]).abs() > 5.0 || (a[0] - b[0]).abs() > 5.0, "{a:?} vs {b:?}");
    assert_eq!(hemisphere.as_raw(), pass_off.as_raw(), "disabling the pass is the same fallback");
}

/// Mean luminance of the rows below the horizon (the ground and the objects).
fn ground_luminance(image: &image::RgbaImage) -> f32 {
    let [r, g, b] = mean_rgb(image, 200, 256);
    0.2126 * r + 0.7152 * g + 0.0722 * b
}

#[test]
fn image_based_ambient_follows_its_intensity_and_pass_toggle() {
    let Some((mut r, camera)) = sky_renderer(true, NOON_DEG) else {
        return;
    };
    r.settings.debug_view = DebugView::Ambient;
    let normal = ground_luminance(&render(&mut r, &camera));
    let ran = |r: &Renderer, name: &str| r.pass_timings().back().is_some_and(|f| f.iter().any(|t| t.name == name));
    render(&mut r, &camera);
    assert!(!ran(&r, "ibl"), "a steady frame records no environment pass");
    r.settings.ambient_intensity = 0.0;
    let off = ground_luminance(&render(&mut r, &camera));
    r.settings.ambient_intensity = 2.0;
    let double = ground_luminance(&render(&mut r, &camera));
    assert!(normal > 20.0, "the sky lights the ground: {normal}");
    assert!(off < 1.0, "intensity 0 removes the ambient: {off}");
    assert!(double > normal * 1.2, "intensity 2 brightens it: {double} vs {normal}");
    r.settings.ambient_intensity = 1.0;
    r.set_pass_enabled("ibl", false).expect("optional");
    let hemisphere = ground_luminance(&render(&mut r, &camera));
    assert!(
        (hemisphere - normal).abs() > 2.0,
        "without the maps the hemisphere ambient is used: {hemisphere} vs {normal}"
    );
    r.set_pass_enabled("ibl", true).expect("back on");
    r.render(&camera, SIZE).expect("render");
    r.wait_idle();
    assert!(ran(&r, "ibl"), "turned back on, the maps are rebuilt");
}
