//! What the viewport shows: the lit image or one debug view of a pass (G-buffer channels,
//! culling, shadow cascades, sky LUTs, the ambient term), and the index the shaders switch on.

/// What the viewport shows.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum DebugView {
    #[default]
    Lit,
    Albedo,
    Normals,
    Roughness,
    Metallic,
    Occlusion,
    /// Each drawn instance in its own colour: what survived culling.
    Culling,
    Emissive,
    Depth,
    /// The lit image tinted by shadow cascade (red, green, blue, yellow).
    ShadowCascades,
    /// The directional light's shadow factor alone.
    Shadow,
    /// The sky LUTs: sky view (top), transmittance (bottom left), multiple scattering
    /// (bottom right), times the sun's illuminance.
    SkyLuts,
    /// The ambient term alone (image-based from the sky, else the hemisphere), with the
    /// prefiltered specular cubemap as the background.
    Ambient,
    /// The screen-space ambient occlusion (GTAO) alone, white where the pass is off.
    Ao,
}

impl DebugView {
    pub const ALL: [Self; 14] = [
        Self::Lit,
        Self::Albedo,
        Self::Normals,
        Self::Roughness,
        Self::Metallic,
        Self::Occlusion,
        Self::Culling,
        Self::Emissive,
        Self::Depth,
        Self::ShadowCascades,
        Self::Shadow,
        Self::SkyLuts,
        Self::Ambient,
        Self::Ao,
    ];

    /// The index the lighting and tonemap shaders switch on (`frame.debug.x`).
    pub(crate) fn shader_index(self) -> u32 {
        match self {
            Self::Lit => 0,
            Self::Albedo => 1,
            Self::Normals => 2,
            Self::Roughness => 3,
            Self::Metallic => 4,
            Self::Occlusion => 5,
            Self::Culling => 7,
            Self::Emissive => 8,
            Self::Depth => 9,
            Self::ShadowCascades => 10,
            Self::Shadow => 11,
            Self::SkyLuts => 12,
            Self::Ambient => 13,
            Self::Ao => 14,
        }
    }
}
