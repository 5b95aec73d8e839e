//! Physically based sky (Hillaire 2020) on the CPU side: settings, the atmosphere uniform and
//! the look-up textures the `sky_lut` pass fills (transmittance, multiple scattering, sky view).
//!
//! Radiance scale: the LUTs hold radiance for a sun of *unit* illuminance (1 lux at the top of
//! the atmosphere); the shaders multiply by the sun light's `colour * illuminance_lux`. A 5-lux
//! sun therefore gives a zenith of about 0.1-0.3 (cd/m²), which reads as a sky at EV100 0, in
//! the same units as every other light. The sun's illuminance is taken as the value above the
//! atmosphere: the light reaching the scene is attenuated by the transmittance toward the sun.

use glam::Vec3;

use crate::gpu_types::GpuAtmosphere;

pub const TRANSMITTANCE_SIZE: (u32, u32) = (256, 64);
pub const MULTI_SCATTERING_SIZE: (u32, u32) = (32, 32);
pub const SKY_VIEW_SIZE: (u32, u32) = (192, 108);
/// Every LUT and the environment maps use this format.
pub const LUT_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;
/// The sun used when the scene has no shadow-casting directional light.
pub const DEFAULT_SUN_DIRECTION: Vec3 = Vec3::new(-0.4, -1.0, -0.5);
pub const DEFAULT_SUN_ILLUMINANCE_LUX: f32 = 5.0;

/// Atmosphere settings (part of `RenderSettings`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SkySettings {
    /// Off: the background and the ambient use the hemisphere colours.
    pub enabled: bool,
    /// Linear albedo of the planet's surface (bounce light into the sky).
    pub ground_albedo: Vec3,
    /// Multiplier of the Rayleigh (air molecule) scattering; 1 is Earth.
    pub rayleigh_scale: f32,
    /// Multiplier of the Mie (aerosol) scattering and extinction; 1 is a clear day.
    pub mie_scale: f32,
    /// Mie phase asymmetry (0.8 on Earth).
    pub mie_anisotropy: f32,
    /// Draw the sun disk in the background.
    pub sun_disk: bool,
    /// Angular radius of the drawn disk (the real sun is 0.00465).
    pub sun_disk_angular_radius_rad: f32,
    /// Height of the viewer above the ground; the camera's height is added in 50 m steps.
    pub observer_altitude_m: f32,
}

impl Default for SkySettings {
    fn default() -> Self {
        Self {
            enabled: true,
            ground_albedo: Vec3::splat(0.3),
            rayleigh_scale: 1.0,
            mie_scale: 1.0,
            mie_anisotropy: 0.8,
            sun_disk: true,
            sun_disk_angular_radius_rad: 0.01,
            observer_altitude_m: 200.0,
        }
    }
}

/// The sun the sky is computed for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sun {
    /// Direction the light travels (from the sun toward the scene).
    pub direction: Vec3,
    /// Linear colour times illuminance in lux, above the atmosphere.
    pub illuminance_lux: Vec3,
    /// Index in the light array, if the sun is a scene light.
    pub light_index: Option<u32>,
}

impl Default for Sun {
    fn default() -> Self {
        Self {
            direction: DEFAULT_SUN_DIRECTION.normalize(),
            illuminance_lux: Vec3::splat(DEFAULT_SUN_ILLUMINANCE_LUX),
            light_index: None,
        }
    }
}

/// Earth's atmosphere (Hillaire 2020, in kilometres) scaled by `settings`.
pub fn atmosphere_uniform(settings: &SkySettings, enabled: bool, sun: &Sun, camera_height_m: f32) -> GpuAtmosphere {
    let bottom_km = 6360.0;
    let top_km = 6460.0;
    // Quantised so small camera moves do not rebuild the LUTs.
    let camera_km = (camera_height_m.max(0.0) / 50.0).round() * 0.05;
    let altitude_km = (settings.observer_altitude_m.max(1.0) * 1e-3 + camera_km).min(90.0);
    let rayleigh = Vec3::new(5.802, 13.558, 33.1) * 1e-3 * settings.rayleigh_scale.max(0.0);
    let mie_scale = settings.mie_scale.max(0.0);
    let to_sun = (-sun.direction).normalize_or(Vec3::Y);
    GpuAtmosphere {
        radii: [bottom_km, top_km, bottom_km + altitude_km, settings.mie_anisotropy.clamp(-0.99, 0.99)],
        rayleigh_scattering: rayleigh.extend(8.0).into(),
        mie: [3.996e-3 * mie_scale, 4.40e-3 * mie_scale, 1.2, 0.0],
        ozone_absorption: (Vec3::new(0.650, 1.881, 0.085) * 1e-3).extend(25.0).into(),
        ground_albedo: settings.ground_albedo.clamp(Vec3::ZERO, Vec3::ONE).extend(15.0).into(),
        sun_direction: to_sun.extend(settings.sun_disk_angular_radius_rad.clamp(1e-4, 0.2).cos()).into(),
        sun_illuminance: sun.illuminance_lux.max(Vec3::ZERO).extend(f32::from(u8::from(settings.sun_disk))).into(),
        config: [u32::from(enabled), sun.light_index.unwrap_or(u32::MAX), 0, 0],
    }
}

/// The LUT textures and the atmosphere uniform, shared by the sky pass and the lighting pass.
pub struct SkyResources {
    pub uniform: wgpu::Buffer,
    pub transmittance: LutTexture,
    pub multi_scattering: LutTexture,
    pub sky_view: LutTexture,
    /// Bumped whenever the uniform changes: the LUTs are rebuilt when it differs from the
    /// version they were built for.
    pub version: u64,
}

/// One render-target LUT with its view.
pub struct LutTexture {
    pub texture: wgpu::Texture,
    pub view: wgpu::TextureView,
}

impl LutTexture {
    pub fn new(device: &wgpu::Device, label: &str, size: (u32, u32)) -> Self {
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some(label),
            size: wgpu::Extent3d { width: size.0, height: size.1, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: LUT_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        });
        let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
        Self { texture, view }
    }
}

impl SkyResources {
    pub fn new(device: &wgpu::Device) -> Self {
        Self {
            uniform: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("atmosphere uniform"),
                size: std::mem::size_of::<GpuAtmosphere>() as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }),
            transmittance: LutTexture::new(device, "sky transmittance LUT", TRANSMITTANCE_SIZE),
            multi_scattering: LutTexture::new(device, "sky multiple scattering LUT", MULTI_SCATTERING_SIZE),
            sky_view: LutTexture::new(device, "sky view LUT", SKY_VIEW_SIZE),
            version: 0,
        }
    }
}

/// A bilinear clamp-to-edge sampler for LUTs and environment maps.
pub fn lut_sampler(device: &wgpu::Device) -> wgpu::Sampler {
    device.create_sampler(&wgpu::SamplerDescriptor {
        label: Some("lut sampler"),
        address_mode_u: wgpu::AddressMode::ClampToEdge,
        address_mode_v: wgpu::AddressMode::ClampToEdge,
        address_mode_w: wgpu::AddressMode::ClampToEdge,
        mag_filter: wgpu::FilterMode::Linear,
        min_filter: wgpu::FilterMode::Linear,
        mipmap_filter: wgpu::MipmapFilterMode::Linear,
        ..Default::default()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_camera_moves_keep_the_uniform() {
        let s = SkySettings::default();
        let sun = Sun::default();
        let a = atmosphere_uniform(&s, true, &sun, 1.0);
        let b = atmosphere_uniform(&s, true, &sun, 20.0);
        assert_eq!(bytemuck::bytes_of(&a), bytemuck::bytes_of(&b));
        let c = atmosphere_uniform(&s, true, &sun, 400.0);
        assert_ne!(bytemuck::bytes_of(&a), bytemuck::bytes_of(&c));
        assert!((a.sun_direction[1] - 0.8).abs() < 0.1, "to the sun, upward");
    }
}
