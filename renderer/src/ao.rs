//! Ground-truth ambient occlusion (GTAO, Jimenez et al. 2016) on the CPU side: settings, the
//! uniform the `gtao` pass reads (view matrices, the previous frame's view-projection for
//! temporal reprojection, radius and sample counts) and the buffer it lives in.
//!
//! The occlusion darkens ambient and image-based light only (`shaders/lighting.wgsl`), never
//! direct light; specular occlusion is derived from it together with the material's occlusion.

use bytemuck::{Pod, Zeroable};
use glam::Mat4;

use crate::camera::Camera;

/// Resolution the occlusion is computed at; the result is upsampled to full resolution with a
/// depth-aware filter.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum AoResolution {
    /// Half width and height: a quarter of the pixels.
    #[default]
    Half,
    Full,
}

impl AoResolution {
    pub const ALL: [Self; 2] = [Self::Half, Self::Full];

    /// Full-resolution pixels per occlusion pixel along each axis.
    pub fn divisor(self) -> u32 {
        match self {
            Self::Half => 2,
            Self::Full => 1,
        }
    }
}

/// GTAO settings (part of `RenderSettings`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AoSettings {
    /// Off: the `gtao` pass records nothing and lighting uses the material occlusion alone.
    pub enabled: bool,
    pub resolution: AoResolution,
    /// World-space radius of the horizon search.
    pub radius_m: f32,
    /// Exponent applied to the visibility (1 is the physically based integral).
    pub intensity: f32,
    /// Slice directions per pixel (each searched on both sides).
    pub slices: u32,
    /// Depth samples per side of each slice.
    pub steps: u32,
    /// Accumulate over frames with reprojection (rejected where the depth disagrees).
    pub temporal: bool,
}

impl Default for AoSettings {
    fn default() -> Self {
        Self {
            enabled: true,
            resolution: AoResolution::Half,
            radius_m: 0.75,
            intensity: 1.0,
            slices: 2,
            steps: 6,
            temporal: true,
        }
    }
}

/// Most frames the temporal filter averages (an exponential average after that).
pub const MAX_ACCUMULATED_FRAMES: u32 = 16;

/// Uniform of the `gtao` pass (mirrors `Ao` in `shaders/gtao.wgsl`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct GpuAo {
    pub view_from_world: [[f32; 4]; 4],
    pub view_from_clip: [[f32; 4]; 4],
    pub world_from_clip: [[f32; 4]; 4],
    /// The previous frame's `clip_from_world`, for reprojecting the history.
    pub prev_clip_from_world: [[f32; 4]; 4],
    /// radius (m), intensity, pixels per metre at 1 m of depth (full resolution; orthographic:
    /// at every depth), 1 for an orthographic view.
    pub params: [f32; 4],
    /// slices, steps per side, temporal (0/1), frames averaged at most.
    pub config: [u32; 4],
    /// occlusion width, height, divisor, unused.
    pub size: [u32; 4],
}

/// Occlusion target size for a viewport.
pub fn ao_size(viewport: (u32, u32), resolution: AoResolution) -> (u32, u32) {
    let d = resolution.divisor();
    (viewport.0.div_ceil(d).max(1), viewport.1.div_ceil(d).max(1))
}

/// The pass uniform for this frame's camera.
pub fn ao_uniform(settings: &AoSettings, camera: &Camera, viewport: (u32, u32), prev_clip_from_world: Mat4) -> GpuAo {
    let aspect = viewport.0 as f32 / viewport.1 as f32;
    let clip_from_view = camera.clip_from_view(aspect);
    let view_from_world = camera.view_from_world();
    let size = ao_size(viewport, settings.resolution);
    // Perspective: pixels per metre at 1 m of depth (the shader divides by the depth);
    // orthographic: at every depth.
    let orthographic = camera.orthographic_half_height_m();
    let pixels_per_m = 0.5 * viewport.1 as f32 / orthographic.unwrap_or_else(|| (camera.fov_y_rad * 0.5).tan());
    GpuAo {
        view_from_world: view_from_world.to_cols_array_2d(),
        view_from_clip: clip_from_view.inverse().to_cols_array_2d(),
        world_from_clip: (clip_from_view * view_from_world).inverse().to_cols_array_2d(),
        prev_clip_from_world: prev_clip_from_world.to_cols_array_2d(),
        params: [
            settings.radius_m.max(0.01),
            settings.intensity.max(0.0),
            pixels_per_m,
            if orthographic.is_some() { 1.0 } else { 0.0 },
        ],
        config: [
            settings.slices.clamp(1, 8),
            settings.steps.clamp(1, 32),
            u32::from(settings.temporal),
            MAX_ACCUMULATED_FRAMES,
        ],
        size: [size.0, size.1, settings.resolution.divisor(), 0],
    }
}

/// What the renderer hands the `gtao` and lighting passes: the uniform, whether occlusion is
/// on this frame and at which resolution.
pub struct AoResources {
    pub uniform: wgpu::Buffer,
    /// `AoSettings::enabled` this frame (the pass also has to be enabled in the graph).
    pub enabled: bool,
    pub resolution: AoResolution,
    last: Option<GpuAo>,
}

impl AoResources {
    pub fn new(device: &wgpu::Device) -> Self {
        Self {
            uniform: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("gtao uniform"),
                size: std::mem::size_of::<GpuAo>() as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }),
            enabled: false,
            resolution: AoResolution::Half,
            last: None,
        }
    }

    /// Takes this frame's settings and writes the uniform when the view or the settings
    /// changed; returns whether it wrote.
    pub fn update(
        &mut self,
        queue: &wgpu::Queue,
        settings: &AoSettings,
        enabled: bool,
        camera: &Camera,
        viewport: (u32, u32),
        prev_clip_from_world: Mat4,
    ) -> bool {
        self.enabled = enabled;
        self.resolution = settings.resolution;
        if !enabled {
            return false;
        }
        let uniform = ao_uniform(settings, camera, viewport, prev_clip_from_world);
        if self.last.is_some_and(|last| bytemuck::bytes_of(&last) == bytemuck::bytes_of(&uniform)) {
            return false;
        }
        queue.write_buffer(&self.uniform, 0, bytemuck::bytes_of(&uniform));
        self.last = Some(uniform);
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniform_is_a_multiple_of_16_bytes() {
        assert_eq!(std::mem::size_of::<GpuAo>() % 16, 0);
        assert_eq!(std::mem::size_of::<GpuAo>(), 4 * 64 + 3 * 16);
    }

    #[test]
    fn half_resolution_rounds_up() {
        assert_eq!(ao_size((255, 128), AoResolution::Half), (128, 64));
        assert_eq!(ao_size((255, 128), AoResolution::Full), (255, 128));
    }
}
