//! Loose conformance over the glTF Asset Generator models: every model imports (or fails with
//! a clear, expected error), renders with its Manifest camera, and is compared loosely with
//! its sample image. The sample images were rendered over a photographic environment, so the
//! comparison is structural: normalised cross-correlation of 32x32 luminance. A table of
//! results by folder is printed and written to `target/conformance/loose.md`.
//! The strict, per-pixel comparison against reference renders is another test.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use ecs_bridge::import::{ImportError, ImportLimits, import_file};
use ecs_bridge::instantiate::spawn_imported;
use ecs_bridge::{AssetLibrary, SyncSystem, TrackedWorld};
use glam::Vec3;
use renderer::{Camera, LightDesc, Movability};
use workspace_tests::{artefact_dir, cpu_renderer, workspace_root};

const SIZE: u32 = 128;
/// Correlation at or above which a render counts as matching its sample image.
const MIN_CORRELATION: f32 = 0.3;

fn corpus() -> PathBuf {
    workspace_root().join("../shared/testdata/gltf-asset-generator")
}

fn luminance_grid(image: &image::RgbaImage) -> Vec<f32> {
    let small = image::imageops::resize(image, 32, 32, image::imageops::FilterType::Triangle);
    small.pixels().map(|p| 0.2126 * f32::from(p[0]) + 0.7152 * f32::from(p[1]) + 0.0722 * f32::from(p[2])).collect()
}

/// Normalised cross-correlation of two equally long signals (1 = same pattern).
fn correlation(a: &[f32], b: &[f32]) -> f32 {
    let mean = |v: &[f32]| v.iter().sum::<f32>() / v.len() as f32;
    let (ma, mb) = (mean(a), mean(b));
    let (mut num, mut da, mut db) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        num += (x - ma) * (y - mb);
        da += (x - ma).powi(2);
        db += (y - mb).powi(2);
    }
    if da < 1e-6 || db < 1e-6 { if (da < 1e-6) == (db < 1e-6) { 1.0 } else { 0.0 } } else { num / (da * db).sqrt() }
}

#[derive(Default)]
struct FolderRow {
    models: usize,
    imported: usize,
    expected_errors: usize,
    passed: usize,
    worst: Option<(f32, String)>,
}

#[test]
fn asset_generator_models_import_and_render_recognisably() {
    let root = corpus();
    if !renderer::headless::test_data_present(&root.join("Manifest.json")) {
        return;
    }
    let manifest = std::fs::read_to_string(root.join("Manifest.json")).expect("read the manifest");
    let Some(mut r) = cpu_renderer(false) else {
        return;
    };
    let manifest: serde_json::Value = serde_json::from_str(&manifest).expect("manifest parses");
    let mut rows: BTreeMap<String, FolderRow> = BTreeMap::new();
    let mut failures = Vec::new();
    for folder in manifest.as_array().expect("manifest is a list") {
        let name = folder["folder"].as_str().expect("folder name").to_owned();
        let row = rows.entry(name.clone()).or_default();
        for model in folder["models"].as_array().expect("models") {
            row.models += 1;
            let file = root.join(&name).join(model["fileName"].as_str().expect("file name"));
            let imported = match import_file(&file, &ImportLimits::default()) {
                Ok(s) => s,
                Err(ImportError::UnsupportedExtension { .. }) => {
                    row.expected_errors += 1;
                    continue;
                }
                Err(e) => {
                    failures.push(format!("{}: {e}", file.display()));
                    continue;
                }
            };
            row.imported += 1;
            let eye: Vec<f32> = model["camera"]["translation"]
                .as_array()
                .expect("camera")
                .iter()
                .filter_map(serde_json::Value::as_f64)
                .map(|v| v as f32)
                .collect();
            let image = render_model(&mut r, &file, imported, Vec3::new(eye[0], eye[1], eye[2]));
            let sample_path = root.join(&name).join(model["sampleImageName"].as_str().expect("sample"));
            let Ok(sample) = image::open(&sample_path) else {
                failures.push(format!("{}: sample image unreadable", sample_path.display()));
                continue;
            };
            let c = correlation(&luminance_grid(&image), &luminance_grid(&sample.to_rgba8()));
            if c >= MIN_CORRELATION {
                row.passed += 1;
            }
            if row.worst.as_ref().is_none_or(|(w, _)| c < *w) {
                row.worst = Some((c, file.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default()));
            }
            let _ = image.save(
                artefact_dir("conformance/loose")
                    .join(format!("{}.png", file.file_stem().map(|s| s.to_string_lossy()).unwrap_or_default())),
            );
        }
    }
    let mut table = String::from(
        "| folder | models | imported | unsupported | passed | worst (correlation) |\n|---|---|---|---|---|---|\n",
    );
    let (mut total, mut passed, mut imported) = (0, 0, 0);
    for (folder, row) in &rows {
        total += row.models;
        passed += row.passed;
        imported += row.imported;
        let worst = row.worst.as_ref().map_or_else(|| "-".into(), |(c, m)| format!("{c:.2} {m}"));
        table.push_str(&format!(
            "| {folder} | {} | {} | {} | {} | {worst} |\n",
            row.models, row.imported, row.expected_errors, row.passed
        ));
    }
    table.push_str(&format!("| **total** | {total} | {imported} | | {passed} | |\n"));
    println!("{table}");
    let _ = std::fs::write(artefact_dir("conformance").join("loose.md"), &table);
    assert!(failures.is_empty(), "unexpected import failures:\n{}", failures.join("\n"));
    assert_eq!(r.gpu.error_count(), 0, "wgpu validation errors");
    // KHR_materials_pbrSpecularGlossiness is converted on import; before, its fallback
    // texture (an "X") was drawn and 5 of 14 resembled their sample.
    let spec_gloss = rows.get("Material_SpecularGlossiness").map_or(0, |r| r.passed);
    assert!(spec_gloss >= 12, "only {spec_gloss} of 14 specular-glossiness models resemble their sample");
    let rate = passed as f32 / imported.max(1) as f32;
    assert!(rate >= 0.75, "only {passed} of {imported} renders resemble their sample image");
}

fn render_model(
    r: &mut renderer::Renderer,
    file: &Path,
    imported: ecs_bridge::import::ImportedScene,
    eye: Vec3,
) -> image::RgbaImage {
    r.clear_scene().expect("clear");
    // The sample viewer's conventions: one directional light, no sky behind the model.
    r.settings.sky.enabled = false;
    let mut world = TrackedWorld::new();
    let path = file.to_string_lossy().into_owned();
    spawn_imported(&mut world, &imported, &path, "model", None).expect("spawn");
    let mut assets = AssetLibrary::new("/");
    assets.add_model(&path, Arc::new(imported));
    let report = SyncSystem::new().sync(&mut world, &mut r.scene, &mut assets);
    assert!(report.errors.is_empty(), "{}: {:?}", file.display(), report.errors);
    r.scene.insert_light(LightDesc::directional(-Vec3::ONE, Vec3::ONE, 3.0), Movability::Static);
    let camera =
        Camera { position: eye, target: Vec3::ZERO, fov_y_rad: 45f32.to_radians(), near_m: 0.01, ..Camera::default() };
    r.render_to_image(&camera, (SIZE, SIZE)).expect("render")
}
