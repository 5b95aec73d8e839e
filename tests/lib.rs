//! Shared helpers of the workspace's integration tests: the one golden-image comparison with a
//! perceptual tolerance, and a headless renderer on the CPU adapter.
//!
//! Images are compared in CIELAB: a pixel *differs* when its ΔE76 exceeds
//! [`Tolerance::pixel_delta_e`] (about 2.3 is a just-noticeable difference; the default of 8
//! ignores rasterisation and filtering noise but not a shading change), and a comparison
//! fails when more than [`Tolerance::max_differing`] of the pixels differ or the mean ΔE
//! exceeds [`Tolerance::max_mean_delta_e`]. On failure the actual image and a difference
//! image are written under `target/golden/`. Set `UPDATE_GOLDENS=1` to (re)write goldens.

use std::path::{Path, PathBuf};

use image::RgbaImage;
use renderer::Renderer;

// The one comparison helper lives in the renderer so scripts' `AssertImage` shares it.
pub use renderer::image_diff::{Comparison, Tolerance, compare, lab};

/// Root of the workspace.
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Where failure artefacts go.
pub fn artefact_dir(kind: &str) -> PathBuf {
    let dir = workspace_root().join("target").join(kind);
    let _ = std::fs::create_dir_all(&dir);
    dir
}

/// Compares `actual` with `tests/golden/<name>.png`, writing artefacts on failure; returns
/// an error message instead of panicking so a test can check several images first.
pub fn check_golden(name: &str, actual: &RgbaImage, tolerance: &Tolerance) -> Result<Comparison, String> {
    let path = workspace_root().join("tests/golden").join(format!("{name}.png"));
    if std::env::var_os("UPDATE_GOLDENS").is_some() {
        std::fs::create_dir_all(path.parent().expect("golden folder")).map_err(|e| e.to_string())?;
        actual.save(&path).map_err(|e| format!("writing {}: {e}", path.display()))?;
        return Ok(Comparison { differing: 0.0, mean_delta_e: 0.0, max_delta_e: 0.0 });
    }
    let expected = image::open(&path)
        .map_err(|e| format!("golden {} missing or unreadable ({e}); run with UPDATE_GOLDENS=1", path.display()))?
        .to_rgba8();
    if expected.dimensions() != actual.dimensions() {
        return Err(format!("{name}: size {:?} but golden is {:?}", actual.dimensions(), expected.dimensions()));
    }
    let (cmp, diff) = compare(actual, &expected, tolerance);
    if cmp.within(tolerance) {
        return Ok(cmp);
    }
    let dir = artefact_dir("golden");
    let _ = actual.save(dir.join(format!("{name}.actual.png")));
    let _ = diff.save(dir.join(format!("{name}.diff.png")));
    Err(format!(
        "{name}: {:.2}% of pixels differ (ΔE > {}), mean ΔE {:.2}, max {:.1}; see {}",
        cmp.differing * 100.0,
        tolerance.pixel_delta_e,
        cmp.mean_delta_e,
        cmp.max_delta_e,
        dir.display()
    ))
}

/// A renderer on the CPU adapter in the requested tier, or `None` with a printed reason when
/// no adapter exists (outside CI; under CI that is a failure).
///
/// Test fixtures pin a studio environment: the physically based sky is *off* (hemisphere
/// ambient and backdrop), so scene goldens and comparisons with external reference images do not
/// depend on the atmosphere. Tests of the sky and of image-based ambient turn it on explicitly
/// (`r.settings.sky.enabled = true`). Screen-space ambient occlusion is off for the same reason;
/// the AO tests turn it on (`r.settings.ao.enabled = true`).
pub fn cpu_renderer(force_portable: bool) -> Option<Renderer> {
    let mut r = renderer::headless::test_renderer(force_portable)?;
    r.settings.sky.enabled = false;
    r.settings.ao.enabled = false;
    Some(r)
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::Rgba;

    #[test]
    fn identical_images_pass_and_a_changed_region_fails() {
        let a = RgbaImage::from_pixel(32, 32, Rgba([120, 80, 40, 255]));
        let t = Tolerance::default();
        assert!(compare(&a, &a, &t).0.within(&t));
        let mut b = a.clone();
        for x in 0..16 {
            for y in 0..16 {
                b.put_pixel(x, y, Rgba([20, 200, 40, 255]));
            }
        }
        let (cmp, _) = compare(&b, &a, &t);
        assert!(!cmp.within(&t));
        assert!((cmp.differing - 0.25).abs() < 1e-6);
        // A one-level change everywhere is invisible.
        let c = RgbaImage::from_pixel(32, 32, Rgba([121, 80, 40, 255]));
        assert!(compare(&c, &a, &t).0.within(&t));
    }
}
