//! Render settings saved with a scene (`render_settings` in the scene file): tonemapper, output
//! encoding, exposure, ambient/image-based light intensity, sky and shadows on or off, a flat
//! background, camera field of view and clip planes, anti-aliasing, whether the reference
//! preset's light is added, the quality preset and the ambient occlusion switch (the command
//! line's `--quality` and `--ao`). Every field has a serde default, so older files load unchanged.

use renderer::QualityPreset;
use renderer::output::{DisplaySettings, OutputEncoding, Tonemapper, ViewSettings};
use renderer::preset::Preset;
use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum TonemapperDef {
    None,
    #[default]
    AcesFitted,
    KhronosPbrNeutral,
    Agx,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum EncodingDef {
    #[default]
    Srgb,
    Gamma22,
}

/// A render quality preset (`renderer::QualityPreset`): shadow filtering and resolution, GTAO.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum QualityDef {
    Low,
    Medium,
    High,
    Ultra,
}

impl QualityDef {
    pub const ALL: [Self; 4] = [Self::Low, Self::Medium, Self::High, Self::Ultra];

    pub fn preset(self) -> QualityPreset {
        match self {
            Self::Low => QualityPreset::Low,
            Self::Medium => QualityPreset::Medium,
            Self::High => QualityPreset::High,
            Self::Ultra => QualityPreset::Ultra,
        }
    }

    pub fn of(preset: QualityPreset) -> Self {
        match preset {
            QualityPreset::Low => Self::Low,
            QualityPreset::Medium => Self::Medium,
            QualityPreset::High => Self::High,
            QualityPreset::Ultra => Self::Ultra,
        }
    }
}

/// The user-facing render settings of a scene.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct RenderSettingsDef {
    pub tonemapper: TonemapperDef,
    pub encoding: EncodingDef,
    /// Exposure as EV100 instead of the camera's (`None`: the camera's).
    pub exposure_ev100: Option<f32>,
    /// Multiplier of the ambient light (image-based from the sky, or the hemisphere).
    pub ambient_intensity: f32,
    /// The physically based sky (and its image-based light).
    pub sky: bool,
    pub shadows: bool,
    /// A flat background as 8-bit display values; `None` shows the sky.
    pub background: Option<[u8; 3]>,
    pub fov_y_deg: Option<f32>,
    pub near_m: Option<f32>,
    pub far_m: Option<f32>,
    pub antialiasing: bool,
    /// Add the reference preset's one directional light (3 lux along -(1,1,1)).
    pub reference_light: bool,
    /// The quality preset, applied first (`None`: the renderer's shadow and GTAO settings).
    #[serde(default)]
    pub quality: Option<QualityDef>,
    /// Screen-space ambient occlusion (GTAO) on or off after the preset (`None`: as it is).
    #[serde(default)]
    pub ambient_occlusion: Option<bool>,
}

impl Default for RenderSettingsDef {
    fn default() -> Self {
        Self::from_settings(&renderer::RenderSettings::default(), false)
    }
}

impl RenderSettingsDef {
    /// The settings of a named preset (`default`, `reference`).
    pub fn preset(preset: Preset) -> Self {
        Self::from_settings(&preset.settings(), !preset.lights().is_empty())
    }

    pub fn from_settings(s: &renderer::RenderSettings, reference_light: bool) -> Self {
        let to_u8 = |v: f32| (v * 255.0).round().clamp(0.0, 255.0) as u8;
        Self {
            tonemapper: match s.display.tonemapper {
                Tonemapper::None => TonemapperDef::None,
                Tonemapper::AcesFitted => TonemapperDef::AcesFitted,
                Tonemapper::KhronosPbrNeutral => TonemapperDef::KhronosPbrNeutral,
                Tonemapper::Agx => TonemapperDef::Agx,
            },
            encoding: match s.display.encoding {
                OutputEncoding::Srgb => EncodingDef::Srgb,
                OutputEncoding::Gamma22 => EncodingDef::Gamma22,
            },
            exposure_ev100: s.display.exposure_ev100,
            ambient_intensity: s.ambient_intensity,
            sky: s.sky.enabled,
            shadows: s.shadows.enabled,
            background: s.display.background.map(|c| c.map(to_u8)),
            fov_y_deg: s.view.fov_y_deg,
            near_m: s.view.near_m,
            far_m: s.view.far_m,
            antialiasing: s.display.antialiasing,
            reference_light,
            // The look presets leave quality alone, as `--preset` and `--quality` are apart.
            quality: None,
            ambient_occlusion: None,
        }
    }

    /// Writes the covered fields into the renderer's settings (others are left alone).
    pub fn apply(&self, s: &mut renderer::RenderSettings) {
        s.display = DisplaySettings {
            tonemapper: match self.tonemapper {
                TonemapperDef::None => Tonemapper::None,
                TonemapperDef::AcesFitted => Tonemapper::AcesFitted,
                TonemapperDef::KhronosPbrNeutral => Tonemapper::KhronosPbrNeutral,
                TonemapperDef::Agx => Tonemapper::Agx,
            },
            encoding: match self.encoding {
                EncodingDef::Srgb => OutputEncoding::Srgb,
                EncodingDef::Gamma22 => OutputEncoding::Gamma22,
            },
            exposure_ev100: self.exposure_ev100.filter(|e| e.is_finite()),
            background: self.background.map(|c| c.map(|v| f32::from(v) / 255.0)),
            antialiasing: self.antialiasing,
        };
        s.ambient_intensity = if self.ambient_intensity.is_finite() { self.ambient_intensity.max(0.0) } else { 1.0 };
        s.sky.enabled = self.sky;
        s.shadows.enabled = self.shadows;
        s.view = ViewSettings { fov_y_deg: self.fov_y_deg, near_m: self.near_m, far_m: self.far_m };
        if let Some(quality) = self.quality {
            quality.preset().apply(s);
        }
        if let Some(on) = self.ambient_occlusion {
            s.ao.enabled = on;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_round_trip_through_the_def() {
        for preset in Preset::ALL {
            let def = RenderSettingsDef::preset(preset);
            let mut s = renderer::RenderSettings::default();
            def.apply(&mut s);
            assert_eq!(s, preset.settings(), "{preset:?}");
        }
        assert!(RenderSettingsDef::preset(Preset::Reference).reference_light);
    }

    #[test]
    fn missing_fields_take_defaults() {
        let def: RenderSettingsDef = ron::from_str("(tonemapper: Agx, background: Some((51, 51, 51)))").expect("ron");
        assert_eq!(def.tonemapper, TonemapperDef::Agx);
        assert_eq!(def.background, Some([51, 51, 51]));
        assert_eq!(def.encoding, EncodingDef::Srgb);
        assert!(def.sky && def.shadows);
        assert_eq!((def.quality, def.ambient_occlusion), (None, None), "older files keep the renderer's quality");
    }

    #[test]
    fn quality_and_ambient_occlusion_apply_like_the_command_line() {
        let def =
            RenderSettingsDef { quality: Some(QualityDef::Low), ambient_occlusion: Some(true), ..Default::default() };
        let mut s = renderer::RenderSettings::default();
        def.apply(&mut s);
        let mut expected = renderer::RenderSettings::default();
        QualityPreset::Low.apply(&mut expected);
        expected.ao.enabled = true;
        assert_eq!(s, expected, "the preset first, then the switch");
        let text = ron::to_string(&def).expect("ron");
        assert_eq!(ron::from_str::<RenderSettingsDef>(&text).expect("parse"), def);
    }
}
