//! Quality presets: one choice that sets shadow filtering (PCF or PCSS) and resolution, the
//! cascade range, and the GTAO resolution and sample counts in [`RenderSettings`]. Settings a
//! preset does not name (sky, debug view, occlusion culling...) are left alone.

use crate::ao::AoResolution;
use crate::renderer::RenderSettings;
use crate::shadow::ShadowQuality;

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum QualityPreset {
    /// 1-tap PCF on 512² cascades, no ambient occlusion.
    Low,
    /// 3x3 PCF on 1024² cascades, half-resolution GTAO with one slice of 4 steps.
    Medium,
    /// PCSS (16 samples) on 2048² cascades, half-resolution GTAO with 2 slices of 6 steps.
    #[default]
    High,
    /// PCSS (32 samples) on 2048² cascades reaching farther, full-resolution GTAO with 3 slices
    /// of 8 steps.
    Ultra,
}

impl QualityPreset {
    pub const ALL: [Self; 4] = [Self::Low, Self::Medium, Self::High, Self::Ultra];

    pub fn name(self) -> &'static str {
        match self {
            Self::Low => "Low",
            Self::Medium => "Medium",
            Self::High => "High",
            Self::Ultra => "Ultra",
        }
    }

    /// Sets the settings this preset chooses.
    pub fn apply(self, settings: &mut RenderSettings) {
        let (filter, map_size_px, max_distance_m) = match self {
            Self::Low => (ShadowQuality::Low, 512, 30.0),
            Self::Medium => (ShadowQuality::Medium, 1024, 40.0),
            Self::High => (ShadowQuality::High, 2048, 50.0),
            Self::Ultra => (ShadowQuality::Ultra, 2048, 80.0),
        };
        settings.shadows.quality = filter;
        settings.shadows.map_size_px = map_size_px;
        settings.shadows.max_distance_m = max_distance_m;
        let (ao, resolution, slices, steps) = match self {
            Self::Low => (false, AoResolution::Half, 1, 4),
            Self::Medium => (true, AoResolution::Half, 1, 4),
            Self::High => (true, AoResolution::Half, 2, 6),
            Self::Ultra => (true, AoResolution::Full, 3, 8),
        };
        settings.ao.enabled = ao;
        settings.ao.resolution = resolution;
        settings.ao.slices = slices;
        settings.ao.steps = steps;
    }

    /// The preset the settings match, if any (for showing the current choice).
    pub fn detect(settings: &RenderSettings) -> Option<Self> {
        Self::ALL.into_iter().find(|preset| {
            let mut applied = *settings;
            preset.apply(&mut applied);
            applied == *settings
        })
    }
}

impl std::str::FromStr for QualityPreset {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::ALL
            .into_iter()
            .find(|p| p.name().eq_ignore_ascii_case(s.trim()))
            .ok_or_else(|| format!("'{s}' is not a quality preset (low, medium, high, ultra)"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_choose_the_shadow_filter_and_are_detected() {
        for preset in QualityPreset::ALL {
            let mut settings = RenderSettings::default();
            preset.apply(&mut settings);
            assert_eq!(QualityPreset::detect(&settings), Some(preset));
            assert_eq!(preset.name().parse::<QualityPreset>(), Ok(preset));
        }
        let mut settings = RenderSettings::default();
        QualityPreset::Low.apply(&mut settings);
        assert_eq!(settings.shadows.quality, ShadowQuality::Low);
        assert!(!settings.ao.enabled);
        QualityPreset::Ultra.apply(&mut settings);
        assert_eq!(settings.shadows.quality, ShadowQuality::Ultra);
        assert_eq!(settings.ao.resolution, AoResolution::Full);
        settings.shadows.map_size_px = 300;
        assert_eq!(QualityPreset::detect(&settings), None, "a changed setting is no preset");
        assert!("extreme".parse::<QualityPreset>().is_err());
    }
}
