//! Local check of the 8 point and line models of Mesh_PrimitiveMode (00-03, 07-10) against the
//! glTF Sample Viewer's renders, the way `reference.rs` compares (mean FLIP <= 0.05 and a
//! coverage of at least half the reference's non-background pixels). Those renders live on the
//! `conformance` branch, not here, so the test is ignored and reads them from the folder named
//! by `PRIMITIVE_MODE_REFERENCES` (files `Mesh_PrimitiveMode_NN.png`), e.g.
//!
//! ```text
//! for i in 00 01 02 03 07 08 09 10; do git show conformance:tests/reference-renders/\
//! Mesh_PrimitiveMode/Mesh_PrimitiveMode_$i.png > /tmp/refs/Mesh_PrimitiveMode_$i.png; done
//! PRIMITIVE_MODE_REFERENCES=/tmp/refs cargo test -p workspace_tests --test primitive_mode_reference -- --ignored --nocapture
//! ```
//!
//! Once the conformance branch is merged, `reference.rs` covers these models and this file can go.

use std::path::PathBuf;

use glam::Vec3;
use image::RgbImage;
use renderer::Movability;
use renderer::preset::Preset;
use workspace_tests::{artefact_dir, cpu_renderer, workspace_root};

const MODELS: [&str; 8] = ["00", "01", "02", "03", "07", "08", "09", "10"];
const BACKGROUND: [u8; 3] = [51, 51, 51];
const MAX_MEAN_FLIP: f32 = 0.05;
const MIN_COVERAGE: f32 = 0.5;
const SIZE: u32 = 512;
/// Every model's Manifest camera.
const EYE: Vec3 = Vec3::new(0.0, 0.0, 1.3);

fn covered_pixels(image: &RgbImage) -> usize {
    image.pixels().filter(|p| p.0.iter().zip(BACKGROUND).any(|(&c, b)| c.abs_diff(b) > 2)).count()
}

fn mean_flip(reference: &RgbImage, ours: &RgbImage) -> f32 {
    let (w, h) = reference.dimensions();
    let a = nv_flip::FlipImageRgb8::with_data(w, h, reference.as_raw());
    let b = nv_flip::FlipImageRgb8::with_data(w, h, ours.as_raw());
    nv_flip::FlipPool::from_image(&nv_flip::flip(a, b, nv_flip::DEFAULT_PIXELS_PER_DEGREE)).mean()
}

#[test]
#[ignore = "needs the conformance branch's references in PRIMITIVE_MODE_REFERENCES"]
fn point_and_line_models_match_the_sample_viewer() {
    let Some(references) = std::env::var_os("PRIMITIVE_MODE_REFERENCES").map(PathBuf::from) else {
        panic!("set PRIMITIVE_MODE_REFERENCES to a folder of the conformance branch's Mesh_PrimitiveMode PNGs");
    };
    let portable = std::env::var("RENDERER_TIER").is_ok_and(|t| t == "portable");
    let Some(mut r) = cpu_renderer(portable) else {
        return;
    };
    let tier = format!("{:?}", r.tier()).to_lowercase();
    let models = workspace_root().join("../shared/testdata/gltf-asset-generator/Mesh_PrimitiveMode");
    let mut failures = Vec::new();
    println!("| model | mean FLIP | coverage | pass |\n|---|---|---|---|");
    for n in MODELS {
        let stem = format!("Mesh_PrimitiveMode_{n}");
        r.clear_scene().expect("clear");
        r.settings = Preset::Reference.settings();
        let loaded =
            ecs_bridge::model_view::load_model(&mut r.scene, &models.join(format!("{stem}.gltf")), &Default::default())
                .expect("model imports");
        for light in Preset::Reference.lights() {
            r.scene.insert_light(light, Movability::Static);
        }
        let image = r.render_to_image(&renderer::Camera::look_at(EYE, Vec3::ZERO), (SIZE, SIZE)).expect("render");
        drop(loaded);
        let ours = image::DynamicImage::ImageRgba8(image).to_rgb8();
        let reference = image::open(references.join(format!("{stem}.png"))).expect("reference png").to_rgb8();
        let flip = mean_flip(&reference, &ours);
        let coverage = covered_pixels(&ours) as f32 / covered_pixels(&reference).max(1) as f32;
        let pass = flip <= MAX_MEAN_FLIP && coverage >= MIN_COVERAGE;
        println!("| {stem} | {flip:.4} | {coverage:.3} | {pass} |");
        let _ = ours.save(artefact_dir(&format!("conformance/primitive-mode-{tier}")).join(format!("{stem}.png")));
        if !pass {
            failures.push(stem);
        }
    }
    assert!(failures.is_empty(), "{tier} tier: {failures:?} do not match the Sample Viewer");
}
