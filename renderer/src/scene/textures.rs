//! Material textures in both tiers.
//!
//! Full tier: each texture is its own mipmapped `wgpu::Texture`, addressed through one binding
//! array by slot. Portable tier: textures are resampled into square 2D arrays of four sizes
//! (256..2048), one set for sRGB and one for linear data; a reference is `(array << 16) | layer`.
//! Mipmaps are generated on the CPU with a triangle filter.

use image::{RgbaImage, imageops::FilterType};

use crate::assets::{ColorSpace, TextureData};
use crate::device::MAX_BINDLESS_TEXTURES;

const ARRAY_SIZES: [u32; 4] = [256, 512, 1024, 2048];
/// Number of portable arrays: four sizes times two colour spaces.
pub const PORTABLE_ARRAYS: usize = 8;

fn mip_chain(data: &TextureData, size: Option<u32>) -> Vec<RgbaImage> {
    let base = RgbaImage::from_raw(data.width, data.height, data.rgba8.clone()).unwrap_or_else(|| RgbaImage::new(1, 1));
    let base = match size {
        Some(s) if base.width() != s || base.height() != s => {
            image::imageops::resize(&base, s, s, FilterType::Triangle)
        }
        _ => base,
    };
    let mut levels = vec![base];
    if data.sampler.mipmaps {
        loop {
            let last = &levels[levels.len() - 1];
            if last.width() == 1 && last.height() == 1 {
                break;
            }
            let (w, h) = ((last.width() / 2).max(1), (last.height() / 2).max(1));
            let next = image::imageops::resize(last, w, h, FilterType::Triangle);
            levels.push(next);
        }
    }
    levels
}

fn format_for(space: ColorSpace) -> wgpu::TextureFormat {
    match space {
        ColorSpace::Srgb => wgpu::TextureFormat::Rgba8UnormSrgb,
        ColorSpace::Linear => wgpu::TextureFormat::Rgba8Unorm,
    }
}

fn write_level(queue: &wgpu::Queue, texture: &wgpu::Texture, level: u32, layer: u32, img: &RgbaImage) {
    queue.write_texture(
        wgpu::TexelCopyTextureInfo {
            texture,
            mip_level: level,
            origin: wgpu::Origin3d { x: 0, y: 0, z: layer },
            aspect: wgpu::TextureAspect::All,
        },
        img.as_raw(),
        wgpu::TexelCopyBufferLayout {
            offset: 0,
            bytes_per_row: Some(4 * img.width()),
            rows_per_image: Some(img.height()),
        },
        wgpu::Extent3d { width: img.width(), height: img.height(), depth_or_array_layers: 1 },
    );
}

struct LayerArray {
    texture: wgpu::Texture,
    view: wgpu::TextureView,
    size: u32,
    mips: u32,
    used: Vec<bool>,
}

enum Storage {
    Bindless { views: Vec<Option<wgpu::TextureView>>, default_view: wgpu::TextureView },
    Arrays { arrays: Vec<Option<LayerArray>>, default_view: wgpu::TextureView },
}

/// All material textures of a scene.
pub struct TextureStore {
    storage: Storage,
    max_size: u32,
    /// Changes whenever the set of bound views changes.
    pub generation: u64,
    pub bytes: u64,
}

impl TextureStore {
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue, bindless: bool) -> Self {
        let white = TextureData::solid("default white", [255; 4], ColorSpace::Linear);
        let make_default = |layers: bool| {
            let tex = device.create_texture(&wgpu::TextureDescriptor {
                label: Some("default texture"),
                // Two layers for the array flavour: the GL backend infers a view's dimension
                // from the layer count.
                size: wgpu::Extent3d { width: 1, height: 1, depth_or_array_layers: if layers { 2 } else { 1 } },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: wgpu::TextureFormat::Rgba8Unorm,
                usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
                view_formats: &[],
            });
            for layer in 0..if layers { 2 } else { 1 } {
                write_level(queue, &tex, 0, layer, &mip_chain(&white, None)[0]);
            }
            tex.create_view(&wgpu::TextureViewDescriptor {
                dimension: Some(if layers {
                    wgpu::TextureViewDimension::D2Array
                } else {
                    wgpu::TextureViewDimension::D2
                }),
                ..Default::default()
            })
        };
        let storage = if bindless {
            Storage::Bindless { views: Vec::new(), default_view: make_default(false) }
        } else {
            Storage::Arrays { arrays: (0..PORTABLE_ARRAYS).map(|_| None).collect(), default_view: make_default(true) }
        };
        let max_size = device.limits().max_texture_dimension_2d;
        Self { storage, max_size, generation: 0, bytes: 0 }
    }

    /// Uploads a texture and returns the reference materials use.
    pub fn insert(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, data: &TextureData) -> u32 {
        self.generation += 1;
        let max_size = self.max_size;
        match &mut self.storage {
            Storage::Bindless { views, .. } => {
                let scale = (f64::from(max_size) / f64::from(data.width.max(data.height))).min(1.0);
                let target = (scale < 1.0).then(|| (f64::from(data.width.max(data.height)) * scale) as u32);
                let levels = mip_chain(data, target);
                let texture = device.create_texture(&wgpu::TextureDescriptor {
                    label: Some(&data.label),
                    size: wgpu::Extent3d {
                        width: levels[0].width(),
                        height: levels[0].height(),
                        depth_or_array_layers: 1,
                    },
                    mip_level_count: levels.len() as u32,
                    sample_count: 1,
                    dimension: wgpu::TextureDimension::D2,
                    format: format_for(data.color_space),
                    usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
                    view_formats: &[],
                });
                for (level, img) in levels.iter().enumerate() {
                    write_level(queue, &texture, level as u32, 0, img);
                    self.bytes += img.as_raw().len() as u64;
                }
                let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
                let slot = views.iter().position(Option::is_none).unwrap_or(views.len());
                if slot == views.len() {
                    views.push(None);
                }
                views[slot] = Some(view);
                slot as u32
            }
            Storage::Arrays { arrays, .. } => {
                let longest = data.width.max(data.height);
                let size_index = ARRAY_SIZES.iter().position(|&s| s >= longest).unwrap_or(ARRAY_SIZES.len() - 1);
                let size = ARRAY_SIZES[size_index].min(max_size);
                let array_index = size_index * 2 + usize::from(data.color_space == ColorSpace::Linear);
                let levels = mip_chain(data, Some(size));
                let array = arrays[array_index].get_or_insert_with(|| {
                    LayerArray::new(device, size, levels.len() as u32, format_for(data.color_space), 2)
                });
                let layer = match array.used.iter().position(|u| !u) {
                    Some(l) => l as u32,
                    None => array.grow(device, queue, format_for(data.color_space)),
                };
                array.used[layer as usize] = true;
                for (level, img) in levels.iter().enumerate().take(array.mips as usize) {
                    write_level(queue, &array.texture, level as u32, layer, img);
                    self.bytes += img.as_raw().len() as u64;
                }
                ((array_index as u32) << 16) | layer
            }
        }
    }

    pub fn remove(&mut self, reference: u32) {
        self.generation += 1;
        match &mut self.storage {
            Storage::Bindless { views, .. } => {
                if let Some(v) = views.get_mut(reference as usize) {
                    *v = None;
                }
            }
            Storage::Arrays { arrays, .. } => {
                let array = (reference >> 16) as usize;
                let layer = (reference & 0xffff) as usize;
                if let Some(Some(a)) = arrays.get_mut(array)
                    && let Some(u) = a.used.get_mut(layer)
                {
                    *u = false;
                }
            }
        }
    }

    /// Bind group entries starting at `first_binding`: one binding array (full tier) or eight
    /// arrays (portable tier).
    pub fn views(&self) -> Vec<&wgpu::TextureView> {
        match &self.storage {
            Storage::Bindless { views, default_view } => (0..MAX_BINDLESS_TEXTURES as usize)
                .map(|i| views.get(i).and_then(Option::as_ref).unwrap_or(default_view))
                .collect(),
            Storage::Arrays { arrays, default_view } => {
                arrays.iter().map(|a| a.as_ref().map_or(default_view, |a| &a.view)).collect()
            }
        }
    }

    pub fn is_bindless(&self) -> bool {
        matches!(self.storage, Storage::Bindless { .. })
    }
}

impl LayerArray {
    fn new(device: &wgpu::Device, size: u32, mips: u32, format: wgpu::TextureFormat, layers: u32) -> Self {
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("material texture array"),
            size: wgpu::Extent3d { width: size, height: size, depth_or_array_layers: layers },
            mip_level_count: mips,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let view = texture.create_view(&wgpu::TextureViewDescriptor {
            dimension: Some(wgpu::TextureViewDimension::D2Array),
            ..Default::default()
        });
        Self { texture, view, size, mips, used: vec![false; layers as usize] }
    }

    /// Doubles the layer count, copying existing layers on the GPU; returns the first new layer.
    fn grow(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, format: wgpu::TextureFormat) -> u32 {
        let old_layers = self.used.len() as u32;
        let limit = device.limits().max_texture_array_layers;
        let new_layers = (old_layers * 2).min(limit).max(old_layers + 1);
        let bigger = Self::new(device, self.size, self.mips, format, new_layers);
        let mut encoder =
            device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("texture array grow") });
        for level in 0..self.mips {
            let s = (self.size >> level).max(1);
            encoder.copy_texture_to_texture(
                wgpu::TexelCopyTextureInfo {
                    texture: &self.texture,
                    mip_level: level,
                    origin: wgpu::Origin3d::ZERO,
                    aspect: wgpu::TextureAspect::All,
                },
                wgpu::TexelCopyTextureInfo {
                    texture: &bigger.texture,
                    mip_level: level,
                    origin: wgpu::Origin3d::ZERO,
                    aspect: wgpu::TextureAspect::All,
                },
                wgpu::Extent3d { width: s, height: s, depth_or_array_layers: old_layers },
            );
        }
        queue.submit([encoder.finish()]);
        let mut used = std::mem::take(&mut self.used);
        used.resize(new_layers as usize, false);
        *self = Self { used, ..bigger };
        old_layers
    }
}
