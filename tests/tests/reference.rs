//! Strict conformance against the Khronos glTF Sample Viewer: every model with a render in
//! `../shared/testdata/reference-renders/<Folder>/` or in the repository's
//! `tests/reference-renders/<Folder>/` (folders the shared set lacks, made the same way) is
//! drawn with the `reference` preset and its Manifest camera and compared with that render by
//! mean FLIP (NVIDIA's perceptual metric, the `nv-flip` crate) and by coverage (a render
//! missing geometry fails). Writes `target/conformance/reference-<tier>.md` (model, FLIP,
//! coverage, pass; then per folder) and `reference-<tier>-worst.png`, a contact sheet of the
//! ten worst (reference | ours | FLIP error map per row). Fails when fewer than
//! [`MIN_PASSING`] of all models pass, or when one of the [`EXPECTED_FAILURES`] passes.
//! Skips with a message when `../shared` is absent (fails under CI).
//!
//! Renders are [`SIZE`] square, the references' own size (a smaller `SIZE` box-filters the
//! references down to it, but shading fine textures at a lower resolution alone costs up to
//! 0.06 of FLIP). The tolerance and the worst cases are discussed in `docs/conformance.md`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use glam::Vec3;
use image::{Rgb, RgbImage, RgbaImage};
use renderer::preset::Preset;
use renderer::{Camera, Movability, Renderer};
use workspace_tests::{artefact_dir, cpu_renderer, workspace_root};

/// Render size: the references' own (both tiers run on lavapipe in CI time at this size).
const SIZE: u32 = 512;
/// Mean FLIP at or under which a render matches its reference (see docs/conformance.md).
const MAX_MEAN_FLIP: f32 = 0.05;
/// Share of the models that must match.
const MIN_PASSING: f32 = 0.95;
/// The references' background pixel (and the preset's).
const BACKGROUND: [u8; 3] = [51, 51, 51];
/// A render that covers less than this share of the pixels its reference covers is missing
/// geometry and fails whatever its FLIP: absent points and lines of a pixel's width cost only
/// 0.02 to 0.03 of mean FLIP, under the tolerance.
const MIN_COVERAGE: f32 = 0.5;

/// Models known to fail today and why. They count in the [`MIN_PASSING`] share like every
/// model; the test prints how each one does and fails if one of them passes, so a fix must
/// take it off the list. See docs/conformance.md.
const EXPECTED_FAILURES: &[(&str, &str)] = &[
    ("Material_SpecularGlossiness_04", SPEC_GLOSS_COLOURED_SPECULAR),
    ("Material_SpecularGlossiness_12", SPEC_GLOSS_GREY_SPECULAR_ON_COLOUR),
    ("Material_SpecularGlossiness_13", SPEC_GLOSS_VERTEX_COLOUR),
];
// The spec-gloss references come from a Sample Viewer patched to read the two spec-gloss
// textures as sRGB, as the extension says (tests/reference-renders/Material_SpecularGlossiness).
// What fails against them is what a metallic-roughness material cannot express.
const SPEC_GLOSS_COLOURED_SPECULAR: &str = "the Sample Viewer weights the diffuse by one minus the \
    Fresnel term of the coloured specular, channel by channel (a red specular leaves a cyan \
    diffuse); metallic-roughness weights it by the colourless 0.04 dielectric's, so ours stays grey";
const SPEC_GLOSS_GREY_SPECULAR_ON_COLOUR: &str = "a grey 0.4 specular over a coloured diffuse: the \
    conversion's metallic (about 0.7) mixes the base colour into F0, so ours reflects the \
    diffuse's red where the Sample Viewer reflects grey";
const SPEC_GLOSS_VERTEX_COLOUR: &str = "as the grey specular over a coloured diffuse, and COLOR_0, \
    which the extension applies to the diffuse alone, multiplies the converted base colour, \
    mostly F0 here (metallic about 0.8), so the vertex colours tint the reflection";

struct Row {
    folder: String,
    model: String,
    flip: f32,
    /// Pixels ours covers over pixels the reference covers (1 when neither covers any).
    coverage: f32,
    reference: RgbImage,
    ours: RgbImage,
    error_map: RgbImage,
}

fn testdata() -> PathBuf {
    workspace_root().join("../shared/testdata")
}

/// The repository's own references (folders the shared set lacks), made the same way; see
/// `tests/reference-renders/README.md`.
fn repo_references() -> PathBuf {
    workspace_root().join("tests/reference-renders")
}

/// Every reference folder under `roots` as (folder name, path), sorted by name. A folder name
/// found under two roots is an error: each model has exactly one reference.
fn reference_folders(roots: &[PathBuf]) -> Result<Vec<(String, PathBuf)>, String> {
    let mut folders: BTreeMap<String, PathBuf> = BTreeMap::new();
    for root in roots {
        let entries = std::fs::read_dir(root).map_err(|e| format!("reading {}: {e}", root.display()))?;
        for path in entries.flatten().map(|e| e.path()).filter(|p| p.is_dir()) {
            let name = path.file_name().expect("name").to_string_lossy().into_owned();
            if let Some(earlier) = folders.insert(name.clone(), path.clone()) {
                return Err(format!("reference folder {name} is in both {} and {}", earlier.display(), path.display()));
            }
        }
    }
    Ok(folders.into_iter().collect())
}

/// Manifest cameras by model file stem.
fn manifest_eyes(root: &Path) -> BTreeMap<String, Vec3> {
    let text = std::fs::read_to_string(root.join("Manifest.json")).expect("manifest");
    let manifest: serde_json::Value = serde_json::from_str(&text).expect("manifest parses");
    let mut eyes = BTreeMap::new();
    for folder in manifest.as_array().expect("manifest is a list") {
        for model in folder["models"].as_array().expect("models") {
            let name = model["fileName"].as_str().expect("file name");
            let t: Vec<f32> = model["camera"]["translation"]
                .as_array()
                .expect("camera")
                .iter()
                .filter_map(serde_json::Value::as_f64)
                .map(|v| v as f32)
                .collect();
            let stem = Path::new(name).file_stem().expect("stem").to_string_lossy().into_owned();
            eyes.insert(stem, Vec3::new(t[0], t[1], t[2]));
        }
    }
    eyes
}

/// Imports as the editor does: textures block-compressed into a cache (under `target/`), so
/// the table measures the BC7/BC5/BC4 path; `EDITOR_TEXTURE_COMPRESSION=off` gives the RGBA8 one.
fn import_limits() -> ecs_bridge::import::ImportLimits {
    let mut limits = ecs_bridge::import::ImportLimits::default();
    limits.textures.cache_dir = Some(artefact_dir("reference-texture-cache"));
    limits
}

/// Renders `model` with the reference preset from `eye`, looking at the origin.
fn render_reference(r: &mut Renderer, model: &Path, eye: Vec3, size: u32) -> RgbaImage {
    r.clear_scene().expect("clear");
    r.settings = Preset::Reference.settings();
    let loaded = ecs_bridge::model_view::load_model(&mut r.scene, model, &import_limits()).expect("model imports");
    for light in Preset::Reference.lights() {
        r.scene.insert_light(light, Movability::Static);
    }
    let camera = Camera::look_at(eye, Vec3::ZERO);
    let image = r.render_to_image(&camera, (size, size)).expect("render");
    drop(loaded);
    image
}

fn to_rgb(image: &RgbaImage) -> RgbImage {
    image::DynamicImage::ImageRgba8(image.clone()).to_rgb8()
}

/// Box filter down to `size` (an integer factor), averaging encoded values like a browser's
/// downscale would; identity at equal size.
fn box_down(image: &RgbImage, size: u32) -> RgbImage {
    let factor = image.width() / size;
    if factor <= 1 {
        return image.clone();
    }
    RgbImage::from_fn(size, size, |x, y| {
        let mut sum = [0u32; 3];
        for dy in 0..factor {
            for dx in 0..factor {
                let p = image.get_pixel(x * factor + dx, y * factor + dy);
                for c in 0..3 {
                    sum[c] += u32::from(p[c]);
                }
            }
        }
        let n = factor * factor;
        Rgb(sum.map(|s| ((s + n / 2) / n) as u8))
    })
}

fn flip(reference: &RgbImage, ours: &RgbImage) -> (f32, RgbImage) {
    let (w, h) = reference.dimensions();
    let a = nv_flip::FlipImageRgb8::with_data(w, h, reference.as_raw());
    let b = nv_flip::FlipImageRgb8::with_data(w, h, ours.as_raw());
    let error = nv_flip::flip(a, b, nv_flip::DEFAULT_PIXELS_PER_DEGREE);
    let mean = nv_flip::FlipPool::from_image(&error).mean();
    let map = error.apply_color_lut(&nv_flip::magma_lut());
    (mean, RgbImage::from_raw(w, h, map.to_vec()).expect("error map size"))
}

/// Pixels that differ from [`BACKGROUND`] by more than 2 in some channel.
fn covered_pixels(image: &RgbImage) -> usize {
    image.pixels().filter(|p| p.0.iter().zip(BACKGROUND).any(|(&c, b)| c.abs_diff(b) > 2)).count()
}

fn coverage(reference: &RgbImage, ours: &RgbImage) -> f32 {
    let covered = covered_pixels(reference);
    if covered == 0 { 1.0 } else { covered_pixels(ours) as f32 / covered as f32 }
}

impl Row {
    fn passes(&self) -> bool {
        self.flip <= MAX_MEAN_FLIP && self.coverage >= MIN_COVERAGE
    }
}

fn expected_failure(model: &str) -> Option<&'static str> {
    EXPECTED_FAILURES.iter().find(|(m, _)| *m == model).map(|(_, why)| *why)
}

fn contact_sheet(rows: &[&Row]) -> RgbImage {
    let cell = SIZE;
    let mut sheet = RgbImage::from_pixel(cell * 3, cell * rows.len().max(1) as u32, Rgb([0, 0, 0]));
    for (i, row) in rows.iter().enumerate() {
        let y = i as u32 * cell;
        for (j, img) in [&row.reference, &row.ours, &row.error_map].into_iter().enumerate() {
            image::imageops::overlay(&mut sheet, img, i64::from(j as u32 * cell), i64::from(y));
        }
    }
    sheet
}

#[test]
fn reference_preset_matches_the_sample_viewer() {
    let data = testdata();
    let references = data.join("reference-renders");
    if !renderer::headless::test_data_present(&references) {
        return;
    }
    let portable = std::env::var("RENDERER_TIER").is_ok_and(|t| t == "portable");
    let Some(mut r) = cpu_renderer(portable) else {
        return;
    };
    let tier = format!("{:?}", r.tier()).to_lowercase();
    let models_root = data.join("gltf-asset-generator");
    let eyes = manifest_eyes(&models_root);
    let folders = reference_folders(&[references.clone(), repo_references()]).unwrap_or_else(|e| panic!("{e}"));
    let only = std::env::var("CONFORMANCE_ONLY").ok();
    let started = std::time::Instant::now();
    let mut rows = Vec::new();
    for (folder_name, folder) in &folders {
        let mut pngs: Vec<PathBuf> = std::fs::read_dir(folder)
            .expect("folder")
            .flatten()
            .map(|e| e.path())
            .filter(|p| p.extension().is_some_and(|e| e == "png"))
            .collect();
        pngs.sort();
        for png in pngs {
            let stem = png.file_stem().expect("stem").to_string_lossy().into_owned();
            if only.as_deref().is_some_and(|o| !stem.contains(o)) {
                continue;
            }
            let model = models_root.join(folder_name).join(format!("{stem}.gltf"));
            let eye = *eyes.get(&stem).unwrap_or_else(|| panic!("{stem} has no Manifest camera"));
            let ours = to_rgb(&render_reference(&mut r, &model, eye, SIZE));
            let reference = box_down(&image::open(&png).expect("reference png").to_rgb8(), SIZE);
            let (mean, error_map) = flip(&reference, &ours);
            let coverage = coverage(&reference, &ours);
            let _ = ours.save(artefact_dir(&format!("conformance/reference-{tier}")).join(format!("{stem}.png")));
            rows.push(Row {
                folder: folder_name.clone(),
                model: stem,
                flip: mean,
                coverage,
                reference,
                ours,
                error_map,
            });
        }
    }
    let elapsed_s = started.elapsed().as_secs_f32();
    assert!(!rows.is_empty(), "no reference renders found under {}", references.display());

    let mut table = format!(
        "# Reference conformance ({tier} tier, {SIZE}x{SIZE}, mean FLIP <= {MAX_MEAN_FLIP})\n\n\
         Coverage: pixels ours covers over pixels the reference covers (under {MIN_COVERAGE} fails).\n\n\
         | model | mean FLIP | coverage | pass |\n|---|---|---|---|\n"
    );
    for row in &rows {
        let pass = match (row.passes(), expected_failure(&row.model)) {
            (true, _) => "yes",
            (false, None) => "**no**",
            (false, Some(_)) => "**no** (expected)",
        };
        table.push_str(&format!("| {} | {:.4} | {:.2} | {pass} |\n", row.model, row.flip, row.coverage));
    }
    table.push_str("\n| folder | models | passing | worst (mean FLIP) |\n|---|---|---|---|\n");
    let mut by_folder: BTreeMap<&str, Vec<&Row>> = BTreeMap::new();
    for row in &rows {
        by_folder.entry(row.folder.as_str()).or_default().push(row);
    }
    for (folder, list) in &by_folder {
        let passing = list.iter().filter(|r| r.passes()).count();
        let worst = list.iter().max_by(|a, b| a.flip.total_cmp(&b.flip)).expect("non-empty");
        table.push_str(&format!("| {folder} | {} | {passing} | {:.4} {} |\n", list.len(), worst.flip, worst.model));
    }
    let passing = rows.iter().filter(|r| r.passes()).count();
    table.push_str(&format!(
        "| **total** | {} | {passing} ({:.1}%) | |\n\nRendered and compared in {elapsed_s:.1} s.\n",
        rows.len(),
        100.0 * passing as f32 / rows.len() as f32
    ));
    println!("{table}");
    let dir = artefact_dir("conformance");
    std::fs::write(dir.join(format!("reference-{tier}.md")), &table).expect("write table");
    let mut worst: Vec<&Row> = rows.iter().collect();
    worst.sort_by(|a, b| b.flip.total_cmp(&a.flip));
    worst.truncate(10);
    println!("worst, top to bottom: {}", worst.iter().map(|r| r.model.as_str()).collect::<Vec<_>>().join(", "));
    contact_sheet(&worst).save(dir.join(format!("reference-{tier}-worst.png"))).expect("write contact sheet");

    let mut now_passing = Vec::new();
    for (model, why) in EXPECTED_FAILURES {
        match rows.iter().find(|r| r.model == *model) {
            Some(row) if row.passes() => now_passing.push(*model),
            Some(row) => {
                println!("expected failure {model}: FLIP {:.4}, coverage {:.2}: {why}", row.flip, row.coverage)
            }
            None => assert!(only.is_some(), "expected failure {model} has no reference render"),
        }
    }

    assert_eq!(r.gpu.error_count(), 0, "wgpu validation errors");
    assert!(now_passing.is_empty(), "expected failures now pass, take them off EXPECTED_FAILURES: {now_passing:?}");
    let rate = passing as f32 / rows.len() as f32;
    assert!(
        only.is_some() || rate >= MIN_PASSING,
        "only {passing} of {} models within mean FLIP {MAX_MEAN_FLIP}; see {}",
        rows.len(),
        dir.display()
    );
}

#[test]
fn a_reference_folder_in_both_places_is_an_error() {
    let root = std::env::temp_dir().join(format!("reference-folders-{}", std::process::id()));
    let (shared, repo) = (root.join("shared"), root.join("repo"));
    for dir in [shared.join("Material"), shared.join("Texture_Sampler"), repo.join("Mesh_Primitives")] {
        std::fs::create_dir_all(dir).expect("temp folder");
    }
    let names: Vec<String> =
        reference_folders(&[shared.clone(), repo.clone()]).expect("disjoint").into_iter().map(|(n, _)| n).collect();
    assert_eq!(names, ["Material", "Mesh_Primitives", "Texture_Sampler"]);
    std::fs::create_dir_all(repo.join("Material")).expect("temp folder");
    let error = reference_folders(&[shared, repo]).expect_err("Material is in both");
    assert!(error.contains("Material"), "{error}");
    let _ = std::fs::remove_dir_all(root);
}

#[test]
fn a_render_missing_the_references_lines_fails_on_coverage_not_flip() {
    let background = RgbImage::from_pixel(64, 64, Rgb(BACKGROUND));
    let mut lines = background.clone();
    for i in 0..64 {
        lines.put_pixel(i, 10, Rgb([200, 200, 200]));
        lines.put_pixel(10, i, Rgb([200, 200, 200]));
    }
    assert_eq!(coverage(&lines, &background), 0.0);
    assert_eq!(coverage(&lines, &lines), 1.0);
    assert_eq!(coverage(&background, &background), 1.0, "nothing to cover, nothing missing");
    let row = |flip, coverage| Row {
        folder: String::new(),
        model: String::new(),
        flip,
        coverage,
        reference: background.clone(),
        ours: background.clone(),
        error_map: background.clone(),
    };
    assert!(!row(0.02, 0.0).passes(), "low FLIP with nothing drawn is not a match");
    assert!(row(0.02, 0.9).passes());
    assert!(!row(0.06, 1.0).passes());
}
