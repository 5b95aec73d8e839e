//! Golden images of the built-in scenes in both tiers, 256x256 on the CPU adapter, and a
//! check that the two tiers agree with each other. `UPDATE_GOLDENS=1` rewrites the goldens.

use renderer::demo::{self, LightCase};
use renderer::{Camera, Renderer, Scene, SceneError};
use workspace_tests::{Tolerance, check_golden, compare, cpu_renderer};

const SIZE: (u32, u32) = (256, 256);

type Builder = fn(&mut Scene) -> Result<Camera, SceneError>;

const SCENES: &[(&str, Builder)] = &[
    ("demo", demo::build_demo_scene),
    ("materials", demo::build_material_scene),
    ("light_directional", |s| demo::build_light_scene(s, LightCase::Directional)),
    ("light_point", |s| demo::build_light_scene(s, LightCase::Point)),
    ("light_spot", |s| demo::build_light_scene(s, LightCase::Spot)),
];

fn render(build: Builder, portable: bool) -> Option<(image::RgbaImage, Renderer)> {
    let mut r = cpu_renderer(portable)?;
    let camera = build(&mut r.scene).expect("scene builds");
    let image = r.render_to_image(&camera, SIZE).expect("render");
    assert_eq!(r.gpu.error_count(), 0, "wgpu validation errors");
    Some((image, r))
}

fn check_tier(portable: bool) {
    let tier = if portable { "portable" } else { "full" };
    let mut failures = Vec::new();
    for (name, build) in SCENES {
        let Some((image, r)) = render(*build, portable) else {
            return;
        };
        println!("{name} rendered on {}", r.gpu.describe());
        if let Err(e) = check_golden(&format!("{name}_{tier}"), &image, &Tolerance::default()) {
            failures.push(e);
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn golden_full_tier() {
    check_tier(false);
}

#[test]
fn golden_portable_tier() {
    check_tier(true);
}

#[test]
fn tiers_agree() {
    for (name, build) in SCENES {
        let Some((full, _)) = render(*build, false) else {
            return;
        };
        let Some((portable, _)) = render(*build, true) else {
            return;
        };
        let tolerance = Tolerance::default();
        let (cmp, _) = compare(&full, &portable, &tolerance);
        assert!(cmp.within(&tolerance), "{name}: tiers differ: {cmp:?}");
    }
}

#[test]
fn lights_and_materials_are_visible() {
    // Guards against a black or flat frame sneaking into the goldens.
    let Some((image, _)) = render(demo::build_demo_scene, false) else {
        return;
    };
    let lum: Vec<f32> = image
        .pixels()
        .map(|p| 0.2126 * f32::from(p[0]) + 0.7152 * f32::from(p[1]) + 0.0722 * f32::from(p[2]))
        .collect();
    let mean = lum.iter().sum::<f32>() / lum.len() as f32;
    let var = lum.iter().map(|l| (l - mean).powi(2)).sum::<f32>() / lum.len() as f32;
    assert!(mean > 40.0 && mean < 220.0, "mean luminance {mean}");
    assert!(var.sqrt() > 20.0, "image has contrast (σ = {})", var.sqrt());
    // The spot light is green: the floor under it has more green than red.
    let greenish = image.pixels().filter(|p| i32::from(p[1]) > i32::from(p[0]) + 25).count();
    assert!(greenish > 200, "green spot light visible ({greenish} px)");
}
