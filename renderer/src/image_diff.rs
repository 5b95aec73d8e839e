//! Perceptual image comparison, shared by the golden-image tests and script assertions.
//!
//! Images are compared in CIELAB: a pixel *differs* when its ΔE76 exceeds
//! [`Tolerance::pixel_delta_e`] (about 2.3 is a just-noticeable difference; the default of 8
//! ignores rasterisation and filtering noise but not a shading change), and a comparison
//! fails when more than [`Tolerance::max_differing`] of the pixels differ or the mean ΔE
//! exceeds [`Tolerance::max_mean_delta_e`].

use image::{Rgba, RgbaImage};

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
