//! Image-based ambient from the sky: a prefiltered specular cubemap (GGX, one mip per roughness
//! step), a small diffuse irradiance cubemap and the split-sum BRDF LUT, filled by the `ibl`
//! pass (`shaders/ibl.wgsl`) whenever the sky LUTs change; the BRDF LUT is computed once.

use crate::sky::LUT_FORMAT;

/// Side of the specular cubemap's top mip (roughness 0).
pub const SPECULAR_SIZE: u32 = 64;
/// Specular mips: roughness `mip / (SPECULAR_MIPS - 1)`.
pub const SPECULAR_MIPS: u32 = 6;
pub const IRRADIANCE_SIZE: u32 = 16;
pub const BRDF_LUT_SIZE: u32 = 64;
/// Bytes between the per-draw parameter records (the minimum uniform offset alignment).
pub const PARAMS_STRIDE: u64 = 256;

/// One cubemap with a sampling view and a render view per (mip, face).
pub struct CubeTarget {
    pub texture: wgpu::Texture,
    pub cube_view: wgpu::TextureView,
    /// Index `mip * 6 + face`.
    pub face_views: Vec<wgpu::TextureView>,
}

impl CubeTarget {
    fn new(device: &wgpu::Device, label: &str, size: u32, mips: u32) -> Self {
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some(label),
            size: wgpu::Extent3d { width: size, height: size, depth_or_array_layers: 6 },
            mip_level_count: mips,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: LUT_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        });
        let cube_view = texture.create_view(&wgpu::TextureViewDescriptor {
            label: Some(label),
            dimension: Some(wgpu::TextureViewDimension::Cube),
            ..Default::default()
        });
        let face_views = (0..mips)
            .flat_map(|mip| (0..6).map(move |face| (mip, face)))
            .map(|(mip, face)| {
                texture.create_view(&wgpu::TextureViewDescriptor {
                    label: Some(label),
                    dimension: Some(wgpu::TextureViewDimension::D2),
                    base_mip_level: mip,
                    mip_level_count: Some(1),
                    base_array_layer: face,
                    array_layer_count: Some(1),
                    ..Default::default()
                })
            })
            .collect();
        Self { texture, cube_view, face_views }
    }
}

pub struct EnvironmentResources {
    pub specular: CubeTarget,
    pub irradiance: CubeTarget,
    pub brdf_lut: crate::sky::LutTexture,
    /// Per draw `[face, mip, roughness, samples]`, [`PARAMS_STRIDE`] apart: the specular
    /// draws first (`mip * 6 + face`), then the six irradiance faces.
    pub params: wgpu::Buffer,
}

impl EnvironmentResources {
    pub fn new(device: &wgpu::Device) -> Self {
        let draws = (SPECULAR_MIPS * 6 + 6) as usize;
        let mut bytes = vec![0u8; draws * PARAMS_STRIDE as usize];
        for draw in 0..draws {
            let (face, mip) = (draw as u32 % 6, draw as u32 / 6);
            let irradiance = mip >= SPECULAR_MIPS;
            let roughness = if irradiance { 1.0 } else { mip as f32 / (SPECULAR_MIPS - 1) as f32 };
            let samples: u32 = if irradiance {
                256
            } else if mip == 0 {
                1
            } else {
                96
            };
            let record: [u32; 4] = [face, mip, roughness.to_bits(), samples];
            let at = draw * PARAMS_STRIDE as usize;
            bytes[at..at + 16].copy_from_slice(bytemuck::cast_slice(&record));
        }
        let params = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("ibl draw params"),
            size: bytes.len() as u64,
            usage: wgpu::BufferUsages::UNIFORM,
            mapped_at_creation: true,
        });
        if let Ok(mut view) = params.slice(..).get_mapped_range_mut() {
            view.copy_from_slice(&bytes);
        }
        params.unmap();
        Self {
            specular: CubeTarget::new(device, "ibl specular", SPECULAR_SIZE, SPECULAR_MIPS),
            irradiance: CubeTarget::new(device, "ibl irradiance", IRRADIANCE_SIZE, 1),
            brdf_lut: crate::sky::LutTexture::new(device, "split-sum BRDF LUT", (BRDF_LUT_SIZE, BRDF_LUT_SIZE)),
            params,
        }
    }
}
