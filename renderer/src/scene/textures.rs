//! Material textures in both tiers.
//!
//! Full tier: each texture is its own mipmapped `wgpu::Texture`, addressed through one binding
//! array by slot. Portable tier: textures are resampled into square 2D arrays of four sizes
//! (256..2048), one set for sRGB and one for linear data; a reference is `(array << 16) | layer`.
//! Mipmaps are generated on the CPU with a triangle filter (`crate::mips`). A block-compressed
//! texture ([`TextureData::compressed`]) keeps its own BC format and cached mips in the full
//! tier where the device has `TEXTURE_COMPRESSION_BC`; elsewhere (no BC feature, the portable
//! tier's RGBA8 arrays, or a texture over the size limit) its blocks are decoded to RGBA8
//! (the cached levels as they are, or level 0 resampled). The binding array holds
//! [`SceneLimits::bindless_textures`] textures and an array at most
//! [`SceneLimits::texture_array_layers`] layers: a texture past either is refused. Removed
//! textures free their slot or layer for the next one; an array with no layer in use is dropped.

use image::{RgbaImage, imageops::FilterType};

use super::limits::{Limit, LimitExceeded, SceneLimits};
use crate::assets::{ColorSpace, TextureData};
use crate::block_texture::{self, BlockTexture};
use crate::device::MAX_BINDLESS_TEXTURES;
use crate::mips::{mip_chain, resized_square};

const ARRAY_SIZES: [u32; 4] = [256, 512, 1024, 2048];
/// Number of portable arrays: four sizes times two colour spaces.
pub const PORTABLE_ARRAYS: usize = 8;

/// The RGBA8 levels of a texture, `size` x `size` when given: its pixels and their mip chain,
/// or, for a block-compressed texture without pixels, its blocks decoded (every cached level
/// when no resampling is asked for, so no mip is made again).
fn rgba_levels(data: &TextureData, size: Option<u32>) -> Vec<RgbaImage> {
    let mipmaps = data.sampler.mipmaps;
    if data.rgba8.is_empty()
        && let Some(blocks) = &data.compressed
    {
        return match size {
            None => block_texture::cpu::decode_all(blocks),
            Some(s) => mip_chain(resized_square(block_texture::cpu::decode_level(blocks, 0), s), mipmaps),
        };
    }
    let base = RgbaImage::from_raw(data.width, data.height, data.rgba8.clone()).unwrap_or_else(|| RgbaImage::new(1, 1));
    let base = match size {
        Some(s) if base.width() != s || base.height() != s => {
            image::imageops::resize(&base, s, s, FilterType::Triangle)
        }
        _ => base,
    };
    mip_chain(base, mipmaps)
}

/// Uploads a block-compressed mip chain into a texture of its own; returns it and its bytes.
fn upload_blocks(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    label: &str,
    blocks: &BlockTexture,
) -> (wgpu::Texture, u64) {
    let format = blocks.format.wgpu_format();
    let texture = device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d { width: blocks.width, height: blocks.height, depth_or_array_layers: 1 },
        mip_level_count: blocks.levels.len() as u32,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    let mut bytes = 0;
    for (level, data) in blocks.levels.iter().enumerate() {
        let (w, h) = blocks.level_size(level);
        // Whole blocks: a level under 4 texels is copied at its physical (padded) size.
        let (bw, bh) = (w.div_ceil(4), h.div_ceil(4));
        queue.write_texture(
            wgpu::TexelCopyTextureInfo {
                texture: &texture,
                mip_level: level as u32,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            data,
            wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(bw * blocks.format.block_bytes()),
                rows_per_image: Some(bh),
            },
            wgpu::Extent3d { width: bw * 4, height: bh * 4, depth_or_array_layers: 1 },
        );
        bytes += data.len() as u64;
    }
    (texture, bytes)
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

/// Bytes of a square RGBA8 image of `size` texels with `mips` levels.
fn mip_chain_bytes(size: u32, mips: u32) -> u64 {
    (0..mips).map(|level| u64::from((size >> level).max(1)).pow(2) * 4).sum()
}

struct LayerArray {
    texture: wgpu::Texture,
    view: wgpu::TextureView,
    size: u32,
    mips: u32,
    used: Vec<bool>,
}

/// A bindless slot: the texture's view and the bytes its mip chain occupies.
struct BindlessTexture {
    view: wgpu::TextureView,
    bytes: u64,
}

enum Storage {
    Bindless { textures: Vec<Option<BindlessTexture>>, default_view: wgpu::TextureView },
    Arrays { arrays: Vec<Option<LayerArray>>, default_view: wgpu::TextureView },
}

/// A texture taken in: the reference materials use, the bytes its upload wrote and the
/// format it is sampled from.
pub struct InsertedTexture {
    pub reference: u32,
    pub uploaded_bytes: u64,
    pub format: wgpu::TextureFormat,
}

/// All material textures of a scene.
pub struct TextureStore {
    storage: Storage,
    max_size: u32,
    limits: SceneLimits,
    /// The device samples BC formats (`TEXTURE_COMPRESSION_BC`): block-compressed textures are
    /// uploaded as blocks in the full tier; otherwise they are decoded to RGBA8.
    block_compression: bool,
    /// Changes whenever the set of bound views changes.
    pub generation: u64,
}

impl TextureStore {
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue, bindless: bool, limits: SceneLimits) -> Self {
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
                write_level(queue, &tex, 0, layer, &rgba_levels(&white, None)[0]);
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
            Storage::Bindless { textures: Vec::new(), default_view: make_default(false) }
        } else {
            Storage::Arrays { arrays: (0..PORTABLE_ARRAYS).map(|_| None).collect(), default_view: make_default(true) }
        };
        let max_size = device.limits().max_texture_dimension_2d;
        let block_compression = device.features().contains(wgpu::Features::TEXTURE_COMPRESSION_BC);
        Self { storage, max_size, limits, block_compression, generation: 0 }
    }

    /// Bytes of the textures allocated for materials: every bindless texture's mip chain, or
    /// every layer of every portable array (used or free).
    pub fn allocated_bytes(&self) -> u64 {
        match &self.storage {
            Storage::Bindless { textures, .. } => textures.iter().flatten().map(|t| t.bytes).sum(),
            Storage::Arrays { arrays, .. } => {
                arrays.iter().flatten().map(|a| mip_chain_bytes(a.size, a.mips) * a.used.len() as u64).sum()
            }
        }
    }

    /// Uploads a texture and returns the reference materials use; refused (nothing uploaded)
    /// when the binding array or the texture's portable array is full.
    pub fn insert(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        data: &TextureData,
    ) -> Result<InsertedTexture, LimitExceeded> {
        let max_size = self.max_size;
        let limits = self.limits;
        let refused = |container, limit, value: u32, needed: usize| LimitExceeded {
            what: format!("texture '{}'", data.label),
            container,
            limit,
            value: u64::from(value),
            needed: needed as u64,
        };
        let mut uploaded_bytes = 0;
        let mut format = format_for(data.color_space);
        let block_compression = self.block_compression;
        let reference = match &mut self.storage {
            Storage::Bindless { textures, .. } => {
                let slot = textures.iter().position(Option::is_none).unwrap_or(textures.len());
                if slot >= limits.bindless_textures as usize {
                    let needed = textures.len() + 1;
                    return Err(refused(
                        "the bindless texture array",
                        Limit::BindlessTextures,
                        limits.bindless_textures,
                        needed,
                    ));
                }
                let scale = (f64::from(max_size) / f64::from(data.width.max(data.height))).min(1.0);
                let target = (scale < 1.0).then(|| (f64::from(data.width.max(data.height)) * scale) as u32);
                if let Some(blocks) = data.compressed.as_deref().filter(|_| block_compression && target.is_none()) {
                    let (texture, bytes) = upload_blocks(device, queue, &data.label, blocks);
                    let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
                    if slot == textures.len() {
                        textures.push(None);
                    }
                    textures[slot] = Some(BindlessTexture { view, bytes });
                    self.generation += 1;
                    let format = blocks.format.wgpu_format();
                    return Ok(InsertedTexture { reference: slot as u32, uploaded_bytes: bytes, format });
                }
                if let Some(blocks) = &data.compressed {
                    format = format_for(blocks.format.color_space());
                }
                let levels = rgba_levels(data, target);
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
                    format,
                    usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
                    view_formats: &[],
                });
                for (level, img) in levels.iter().enumerate() {
                    write_level(queue, &texture, level as u32, 0, img);
                    uploaded_bytes += img.as_raw().len() as u64;
                }
                let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
                if slot == textures.len() {
                    textures.push(None);
                }
                textures[slot] = Some(BindlessTexture { view, bytes: uploaded_bytes });
                slot as u32
            }
            Storage::Arrays { arrays, .. } => {
                let longest = data.width.max(data.height);
                let size_index = ARRAY_SIZES.iter().position(|&s| s >= longest).unwrap_or(ARRAY_SIZES.len() - 1);
                let size = ARRAY_SIZES[size_index].min(max_size);
                let array_index = size_index * 2 + usize::from(data.color_space == ColorSpace::Linear);
                let max_layers = limits.texture_array_layers.max(1);
                if let Some(array) = &arrays[array_index]
                    && !array.used.contains(&false)
                    && array.used.len() as u32 >= max_layers
                {
                    let needed = array.used.len() + 1;
                    let container = "the portable texture array of its size";
                    return Err(refused(container, Limit::TextureArrayLayers, max_layers, needed));
                }
                let levels = rgba_levels(data, Some(size));
                let array = arrays[array_index].get_or_insert_with(|| {
                    LayerArray::new(device, size, levels.len() as u32, format_for(data.color_space), 2.min(max_layers))
                });
                let layer = match array.used.iter().position(|u| !u) {
                    Some(l) => l as u32,
                    None => array.grow(device, queue, format_for(data.color_space), max_layers),
                };
                array.used[layer as usize] = true;
                for (level, img) in levels.iter().enumerate().take(array.mips as usize) {
                    write_level(queue, &array.texture, level as u32, layer, img);
                    uploaded_bytes += img.as_raw().len() as u64;
                }
                ((array_index as u32) << 16) | layer
            }
        };
        self.generation += 1;
        Ok(InsertedTexture { reference, uploaded_bytes, format })
    }

    /// Frees a texture's slot or layer; an array left with no layer in use is dropped.
    pub fn remove(&mut self, reference: u32) {
        self.generation += 1;
        match &mut self.storage {
            Storage::Bindless { textures, .. } => {
                if let Some(t) = textures.get_mut(reference as usize) {
                    *t = None;
                }
                while textures.last().is_some_and(Option::is_none) {
                    textures.pop();
                }
            }
            Storage::Arrays { arrays, .. } => {
                let array = (reference >> 16) as usize;
                let layer = (reference & 0xffff) as usize;
                if let Some(slot) = arrays.get_mut(array)
                    && let Some(a) = slot
                    && let Some(u) = a.used.get_mut(layer)
                {
                    *u = false;
                    if !a.used.contains(&true) {
                        *slot = None;
                    }
                }
            }
        }
    }

    /// Bind group entries starting at `first_binding`: one binding array (full tier) or eight
    /// arrays (portable tier).
    pub fn views(&self) -> Vec<&wgpu::TextureView> {
        match &self.storage {
            Storage::Bindless { textures, default_view } => (0..MAX_BINDLESS_TEXTURES as usize)
                .map(|i| textures.get(i).and_then(Option::as_ref).map_or(default_view, |t| &t.view))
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

    /// Doubles the layer count (at most `max_layers`, which must be above the current count),
    /// copying existing layers on the GPU; returns the first new layer.
    fn grow(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        format: wgpu::TextureFormat,
        max_layers: u32,
    ) -> u32 {
        let old_layers = self.used.len() as u32;
        let new_layers = (old_layers * 2).min(max_layers).max(old_layers + 1);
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
