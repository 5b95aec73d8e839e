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

use image::{Rgba, RgbaImage};
use renderer::{AdapterPreference, GpuContext, Renderer};

/// How different two images may be.
#[derive(Clone, Copy, Debug)]
pub struct Tolerance {
    pub pixel_delta_e: f32,
    /// Fraction of pixels (0..1) allowed above `pixel_delta_e`.
    pub max_differing: f32,
    pub max_mean_delta_e: f32,
}

impl Default for Tolerance {
    fn default() -> Self {
        Self { pixel_delta_e: 8.0, max_differing: 0.01, max_mean_delta_e: 1.5 }
    }
}

/// The result of comparing two images.
#[derive(Clone, Copy, Debug)]
pub struct Comparison {
    pub differing: f32,
    pub mean_delta_e: f32,
    pub max_delta_e: f32,
}

impl Comparison {
    pub fn within(&self, t: &Tolerance) -> bool {
        self.differing <= t.max_differing && self.mean_delta_e <= t.max_mean_delta_e
    }
}

fn srgb_to_linear(c: u8) -> f32 {
    let c = f32::from(c) / 255.0;
    if c <= 0.04045 { c / 12.92 } else { ((c + 0.055) / 1.055).powf(2.4) }
}

/// sRGB (D65) to CIELAB.
pub fn lab(p: Rgba<u8>) -> [f32; 3] {
    let [r, g, b] = [srgb_to_linear(p[0]), srgb_to_linear(p[1]), srgb_to_linear(p[2])];
    let x = (0.4124 * r + 0.3576 * g + 0.1805 * b) / 0.950_47;
    let y = 0.2126 * r + 0.7152 * g + 0.0722 * b;
    let z = (0.0193 * r + 0.1192 * g + 0.9505 * b) / 1.088_83;
    let f = |t: f32| {
        if t > 0.008_856 { t.cbrt() } else { 7.787 * t + 16.0 / 116.0 }
    };
    let (fx, fy, fz) = (f(x), f(y), f(z));
    [116.0 * fy - 16.0, 500.0 * (fx - fy), 200.0 * (fy - fz)]
}

/// Compares two equally sized images; also returns a difference image (red = differs).
pub fn compare(actual: &RgbaImage, expected: &RgbaImage, t: &Tolerance) -> (Comparison, RgbaImage) {
    assert_eq!(actual.dimensions(), expected.dimensions(), "image sizes differ");
    let mut diff = RgbaImage::new(actual.width(), actual.height());
    let (mut differing, mut sum, mut max) = (0usize, 0f64, 0f32);
    for (x, y, a) in actual.enumerate_pixels() {
        let e = expected.get_pixel(x, y);
        let (la, le) = (lab(*a), lab(*e));
        let de = ((la[0] - le[0]).powi(2) + (la[1] - le[1]).powi(2) + (la[2] - le[2]).powi(2)).sqrt();
        sum += f64::from(de);
        max = max.max(de);
        let grey = (f32::from(e[0]) * 0.3 + f32::from(e[1]) * 0.59 + f32::from(e[2]) * 0.11) as u8 / 3;
        if de > t.pixel_delta_e {
            differing += 1;
            diff.put_pixel(x, y, Rgba([255, grey, grey, 255]));
        } else {
            diff.put_pixel(x, y, Rgba([grey, grey, grey, 255]));
        }
    }
    let n = (actual.width() * actual.height()).max(1) as f32;
    (Comparison { differing: differing as f32 / n, mean_delta_e: (sum / f64::from(n)) as f32, max_delta_e: max }, diff)
}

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
/// (`r.settings.sky.enabled = true`).
pub fn cpu_renderer(force_portable: bool) -> Option<Renderer> {
    match GpuContext::new_headless_with_tier(AdapterPreference::Cpu, force_portable) {
        Ok(gpu) => {
            let mut r = Renderer::new(gpu).expect("renderer");
            r.settings.sky.enabled = false;
            Some(r)
        }
        Err(e) if std::env::var_os("CI").is_none() => {
            eprintln!("skipping: no GPU adapter ({e})");
            None
        }
        Err(e) => panic!("CI needs a GPU adapter (lavapipe): {e}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
