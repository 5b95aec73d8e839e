//! Display settings of a frame: exposure override, tonemapper, output encoding, a flat
//! display-referred background, anti-aliasing, and camera overrides (vertical field of view,
//! near and far planes), plus their packed uniform for the tonemap and transparent passes.

use crate::camera::Camera;

/// How linear radiance (times exposure) becomes display values in [0, 1].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Tonemapper {
    /// Clamp only: radiance straight to the display.
    None,
    /// ACES fitted (Stephen Hill's RRT+ODT fit).
    #[default]
    AcesFitted,
    /// Khronos PBR Neutral (keeps base colours under neutral light).
    KhronosPbrNeutral,
    /// AgX (Troy Sobotka), the minimal polynomial fit with the default look.
    Agx,
}

impl Tonemapper {
    pub const ALL: [Self; 4] = [Self::None, Self::AcesFitted, Self::KhronosPbrNeutral, Self::Agx];

    pub fn label(self) -> &'static str {
        match self {
            Self::None => "None",
            Self::AcesFitted => "ACES fitted",
            Self::KhronosPbrNeutral => "Khronos PBR Neutral",
            Self::Agx => "AgX",
        }
    }

    /// Index read by `shaders/common/tonemap.inc.wgsl`.
    pub fn shader_index(self) -> u32 {
        match self {
            Self::None => 0,
            Self::AcesFitted => 1,
            Self::KhronosPbrNeutral => 2,
            Self::Agx => 3,
        }
    }
}

/// The transfer function from display-linear values to the 8-bit output.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum OutputEncoding {
    /// The piecewise sRGB curve (the output texture's hardware encoding).
    #[default]
    Srgb,
    /// A pure power law, `pow(c, 1/2.2)` (what the glTF Sample Viewer writes).
    Gamma22,
}

impl OutputEncoding {
    pub const ALL: [Self; 2] = [Self::Srgb, Self::Gamma22];

    pub fn label(self) -> &'static str {
        match self {
            Self::Srgb => "sRGB",
            Self::Gamma22 => "Gamma 2.2",
        }
    }
}

/// What the display shows, after lighting.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DisplaySettings {
    pub tonemapper: Tonemapper,
    pub encoding: OutputEncoding,
    /// Exposure as EV100 instead of the camera's (`None`: the camera's). The radiance is
    /// scaled by `1 / (1.2 * 2^ev100)`; [`UNIT_EXPOSURE_EV100`] scales by exactly 1.
    pub exposure_ev100: Option<f32>,
    /// A flat background as display values in [0, 1] (8-bit value / 255), written after
    /// encoding; `None` shows the sky or the hemisphere colours.
    pub background: Option<[f32; 3]>,
    /// 2x2 supersampling of headless renders (`render_to_image`); the viewport ignores it.
    pub antialiasing: bool,
}

/// The EV100 whose exposure multiplier is 1 (`1 / (1.2 * 2^ev) = 1`).
pub const UNIT_EXPOSURE_EV100: f32 = -0.263_034_4;

impl Default for DisplaySettings {
    fn default() -> Self {
        Self {
            tonemapper: Tonemapper::AcesFitted,
            encoding: OutputEncoding::Srgb,
            exposure_ev100: None,
            background: None,
            antialiasing: false,
        }
    }
}

/// Overrides of the camera a frame is rendered with (`None`: the camera's own).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ViewSettings {
    pub fov_y_deg: Option<f32>,
    pub near_m: Option<f32>,
    /// A finite far plane (the renderer's default is an infinite one).
    pub far_m: Option<f32>,
}

impl ViewSettings {
    /// `camera` with the overrides and the exposure override applied.
    pub fn apply(&self, camera: &Camera, display: &DisplaySettings) -> Camera {
        let mut c = *camera;
        if let Some(fov) = self.fov_y_deg.filter(|f| f.is_finite() && *f > 0.5 && *f < 179.0) {
            c.fov_y_rad = fov.to_radians();
        }
        if let Some(near) = self.near_m.filter(|n| n.is_finite() && *n > 0.0) {
            c.near_m = near;
        }
        if let Some(far) = self.far_m.filter(|f| f.is_finite() && *f > c.near_m) {
            c.far_m = Some(far);
        }
        if let Some(ev) = display.exposure_ev100.filter(|e| e.is_finite()) {
            c.ev100 = ev;
        }
        c
    }
}

/// Uniform of the display passes (mirrors `Display` in `shaders/common/tonemap.inc.wgsl`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct GpuDisplay {
    /// tonemapper, encoding (0 sRGB, 1 gamma 2.2), flat background (0/1), unused.
    pub config: [u32; 4],
    /// Display-referred background colour.
    pub background: [f32; 4],
}

impl GpuDisplay {
    pub fn new(settings: &DisplaySettings) -> Self {
        let bg = settings.background.unwrap_or([0.0; 3]);
        Self {
            config: [
                settings.tonemapper.shader_index(),
                u32::from(settings.encoding == OutputEncoding::Gamma22),
                u32::from(settings.background.is_some()),
                0,
            ],
            background: [bg[0], bg[1], bg[2], 1.0],
        }
    }
}

/// Box-filters a 2x supersampled image down by two, averaging in linear light.
pub fn downsample_2x(image: &image::RgbaImage) -> image::RgbaImage {
    let (w, h) = (image.width() / 2, image.height() / 2);
    let to_linear = |v: u8| (f32::from(v) / 255.0).powf(2.2);
    let to_display = |v: f32| (v.powf(1.0 / 2.2) * 255.0).round().clamp(0.0, 255.0) as u8;
    image::RgbaImage::from_fn(w.max(1), h.max(1), |x, y| {
        let mut sum = [0.0_f32; 4];
        for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
            let p = image.get_pixel((2 * x + dx).min(image.width() - 1), (2 * y + dy).min(image.height() - 1));
            for c in 0..3 {
                sum[c] += to_linear(p[c]) * 0.25;
            }
            sum[3] += f32::from(p[3]) * 0.25;
        }
        image::Rgba([to_display(sum[0]), to_display(sum[1]), to_display(sum[2]), sum[3].round() as u8])
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unit_exposure_scales_by_one() {
        let c = Camera { ev100: UNIT_EXPOSURE_EV100, ..Camera::default() };
        assert!((c.exposure() - 1.0).abs() < 1e-6);
    }

    #[test]
    fn overrides_apply_and_reject_nonsense() {
        let view = ViewSettings { fov_y_deg: Some(45.0), near_m: Some(0.01), far_m: Some(100.0) };
        let c = view.apply(&Camera::default(), &DisplaySettings::default());
        assert!((c.fov_y_rad - 45f32.to_radians()).abs() < 1e-6);
        assert_eq!((c.near_m, c.far_m), (0.01, Some(100.0)));
        let bad = ViewSettings { fov_y_deg: Some(f32::NAN), near_m: Some(-1.0), far_m: Some(0.0) };
        assert_eq!(bad.apply(&Camera::default(), &DisplaySettings::default()), Camera::default());
    }

    #[test]
    fn downsampling_averages_in_linear_light() {
        let mut img = image::RgbaImage::new(2, 2);
        img.put_pixel(0, 0, image::Rgba([255, 255, 255, 255]));
        let small = downsample_2x(&img);
        assert_eq!(small.dimensions(), (1, 1));
        // A quarter of white in linear light is about 136 after gamma 2.2, not 64.
        assert!((i32::from(small.get_pixel(0, 0)[0]) - 136).abs() <= 1);
    }
}
