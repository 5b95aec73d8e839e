//! The GPU block encoder: `block_compression`'s WGSL compute kernels, one task per mip level
//! into one storage buffer, read back as a [`BlockTexture`]. Mip levels are made on the CPU
//! ([`crate::mips::mip_chain`]) exactly as for the CPU encoder, so the two paths differ only
//! in the block search.

use block_compression::GpuBlockCompressor;
use image::RgbaImage;

use super::cpu::padded_to_blocks;
use super::{BlockFormat, BlockTexture};
use crate::mips::mip_chain;

/// Encodes textures on a device; pipelines are built once per encoder.
pub struct GpuEncoder {
    compressor: GpuBlockCompressor,
    device: wgpu::Device,
    queue: wgpu::Queue,
}

impl GpuEncoder {
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue) -> Self {
        Self {
            compressor: GpuBlockCompressor::new(device.clone(), queue.clone()),
            device: device.clone(),
            queue: queue.clone(),
        }
    }

    /// Encodes `base` (sides multiples of 4) and, when `mipmaps`, its mip chain; blocks until
    /// the GPU is done. The blocks of all levels must fit one storage binding.
    pub fn encode(&mut self, base: RgbaImage, format: BlockFormat, mipmaps: bool) -> Result<BlockTexture, String> {
        let (width, height) = base.dimensions();
        let has_alpha = base.pixels().any(|p| p.0[3] != 255);
        let variant = format.variant(has_alpha);
        let levels = mip_chain(base, mipmaps);
        let sizes: Vec<usize> = levels.iter().map(|l| format.level_bytes(l.width(), l.height())).collect();
        let total: usize = sizes.iter().sum();
        let max_binding = self.device.limits().max_storage_buffer_binding_size;
        if total as u64 > max_binding {
            return Err(format!("{total} bytes of blocks exceed the storage binding limit of {max_binding}"));
        }
        let blocks = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("block encoder output"),
            size: total as u64,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let readback = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("block encoder readback"),
            size: total as u64,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut offset = 0_usize;
        let mut sources = Vec::with_capacity(levels.len());
        for (level, size) in levels.iter().zip(&sizes) {
            let padded = padded_to_blocks(level);
            let image = padded.as_ref().unwrap_or(level);
            let texture = self.source_texture(image);
            let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
            let blocks_offset = u32::try_from(offset).map_err(|e| e.to_string())?;
            self.compressor.add_compression_task(
                variant,
                &view,
                image.width(),
                image.height(),
                &blocks,
                None,
                Some(blocks_offset),
            );
            sources.push(texture);
            offset += size;
        }
        let mut encoder =
            self.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("block encoder") });
        {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("block compression"),
                timestamp_writes: None,
            });
            self.compressor.compress(&mut pass);
        }
        encoder.copy_buffer_to_buffer(&blocks, 0, &readback, 0, total as u64);
        self.queue.submit([encoder.finish()]);
        let (tx, rx) = std::sync::mpsc::channel();
        readback.slice(..).map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        self.device.poll(wgpu::PollType::wait_indefinitely()).map_err(|e| e.to_string())?;
        rx.recv().map_err(|e| e.to_string())?.map_err(|e| e.to_string())?;
        let view = readback.slice(..).get_mapped_range().map_err(|e| e.to_string())?;
        let mut levels_out = Vec::with_capacity(sizes.len());
        let mut start = 0;
        for size in sizes {
            levels_out.push(view[start..start + size].to_vec());
            start += size;
        }
        drop(view);
        readback.unmap();
        drop(sources);
        Ok(BlockTexture { format, width, height, levels: levels_out })
    }

    fn source_texture(&self, image: &RgbaImage) -> wgpu::Texture {
        let size = wgpu::Extent3d { width: image.width(), height: image.height(), depth_or_array_layers: 1 };
        let texture = self.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("block encoder source"),
            size,
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            // The encoder sees the stored bytes: sRGB colour is encoded as it is stored.
            format: wgpu::TextureFormat::Rgba8Unorm,
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        });
        self.queue.write_texture(
            texture.as_image_copy(),
            image.as_raw(),
            wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(4 * image.width()),
                rows_per_image: Some(image.height()),
            },
            size,
        );
        texture
    }
}
