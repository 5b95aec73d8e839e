//! Render presets: named sets of render settings (and the lights they bring). `reference`
//! matches the Khronos glTF Sample Viewer renders in `testdata/reference-renders` (see its
//! README): vertical FOV 45 degrees, near 0.01, far 100, one directional light of 3 lux
//! travelling along -(1,1,1), no ambient, image-based light, sky or shadows, no tonemapping,
//! exposure 1, gamma 2.2, a flat (51, 51, 51) background and no anti-aliasing.

use glam::Vec3;

use crate::assets::LightDesc;
use crate::output::{DisplaySettings, OutputEncoding, Tonemapper, UNIT_EXPOSURE_EV100, ViewSettings};
use crate::renderer::RenderSettings;

/// A named preset.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Preset {
    /// The renderer's defaults (ACES, sRGB, the sky, shadows, the camera's own exposure).
    Default,
    /// The glTF Sample Viewer's conventions of the reference renders.
    Reference,
}

impl Preset {
    pub const ALL: [Self; 2] = [Self::Default, Self::Reference];

    pub fn name(self) -> &'static str {
        match self {
            Self::Default => "default",
            Self::Reference => "reference",
        }
    }

    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|p| p.name().eq_ignore_ascii_case(name))
    }

    /// The settings of the preset.
    pub fn settings(self) -> RenderSettings {
        match self {
            Self::Default => RenderSettings::default(),
            Self::Reference => reference_settings(),
        }
    }

    /// The lights the preset brings (the reference's one directional light).
    pub fn lights(self) -> Vec<LightDesc> {
        match self {
            Self::Default => Vec::new(),
            Self::Reference => vec![reference_light()],
        }
    }
}

/// Background of the reference renders: the 8-bit pixel (51, 51, 51).
pub const REFERENCE_BACKGROUND: [f32; 3] = [51.0 / 255.0; 3];

pub fn reference_settings() -> RenderSettings {
    let defaults = RenderSettings::default();
    RenderSettings {
        ambient_intensity: 0.0,
        sky: crate::sky::SkySettings { enabled: false, ..defaults.sky },
        shadows: crate::shadow::ShadowSettings { enabled: false, ..defaults.shadows },
        display: DisplaySettings {
            tonemapper: Tonemapper::None,
            encoding: OutputEncoding::Gamma22,
            exposure_ev100: Some(UNIT_EXPOSURE_EV100),
            background: Some(REFERENCE_BACKGROUND),
            antialiasing: false,
        },
        view: ViewSettings { fov_y_deg: Some(45.0), near_m: Some(0.01), far_m: Some(100.0) },
        ..defaults
    }
}

/// Colour (1, 1, 1), 3 lux, travelling along -(1,1,1)/sqrt(3); casts no shadow.
pub fn reference_light() -> LightDesc {
    let mut light = LightDesc::directional(-Vec3::ONE, Vec3::ONE, 3.0);
    light.casts_shadows = false;
    light
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_round_trip_by_name_and_reference_is_the_readme() {
        for p in Preset::ALL {
            assert_eq!(Preset::from_name(p.name()), Some(p));
        }
        assert_eq!(Preset::from_name("nope"), None);
        let s = Preset::Reference.settings();
        assert_eq!(s.display.tonemapper, Tonemapper::None);
        assert_eq!(s.display.encoding, OutputEncoding::Gamma22);
        assert_eq!(s.ambient_intensity, 0.0);
        assert!(!s.sky.enabled && !s.shadows.enabled && !s.display.antialiasing);
        assert_eq!(Preset::Reference.lights().len(), 1);
        assert_eq!(Preset::Default.settings(), RenderSettings::default());
    }
}
