//! What the scene may allocate, and the typed error of a resource that does not fit.
//!
//! Every cap comes from the device's `wgpu::Limits` ([`SceneLimits::of_device`]); a caller may
//! lower them (a memory budget, or a test that wants to reach them cheaply), never raise them.
//! A refused resource returns [`LimitExceeded`] naming what was refused, the container that is
//! full and the limit with its value; everything already in the scene keeps drawing.

use crate::device::MAX_BINDLESS_TEXTURES;
use crate::frame::DRAW_COMMAND_BYTES;
use crate::gpu_types::GpuInstance;
use crate::shadow::CASCADES;

/// Caps on what the scene allocates, in the terms of `wgpu::Limits`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SceneLimits {
    /// Textures the bindless binding array addresses (full tier): the array's length, at most
    /// `max_binding_array_elements_per_shader_stage`.
    pub bindless_textures: u32,
    /// Layers of one portable-tier texture array (`max_texture_array_layers`).
    pub texture_array_layers: u32,
    /// Bytes one storage binding may cover (`max_storage_buffer_binding_size`): the instance,
    /// material and section tables and the per-frame buffers sized by them.
    pub storage_binding_bytes: u64,
    /// Bytes of one buffer (`max_buffer_size`): the vertex and index pools.
    pub buffer_bytes: u64,
}

/// Bytes of per-frame storage one mesh section needs at most: its draw commands for every
/// shadow cascade (single- and double-sided; the camera's four draw lists take less), with the
/// frame's buffers rounded up to a power of two. Sections are capped so that this stays
/// inside one binding.
pub(super) const FRAME_BYTES_PER_SECTION: u64 = 2 * 2 * CASCADES as u64 * DRAW_COMMAND_BYTES;

impl SceneLimits {
    /// The device's own limits.
    pub fn of_device(device: &wgpu::Device) -> Self {
        let limits = device.limits();
        Self {
            bindless_textures: limits.max_binding_array_elements_per_shader_stage.min(MAX_BINDLESS_TEXTURES),
            texture_array_layers: limits.max_texture_array_layers,
            storage_binding_bytes: limits.max_storage_buffer_binding_size.min(limits.max_buffer_size),
            buffer_bytes: limits.max_buffer_size,
        }
    }

    /// Each cap the lower of the two.
    #[must_use]
    pub fn min(self, other: Self) -> Self {
        Self {
            bindless_textures: self.bindless_textures.min(other.bindless_textures),
            texture_array_layers: self.texture_array_layers.min(other.texture_array_layers),
            storage_binding_bytes: self.storage_binding_bytes.min(other.storage_binding_bytes),
            buffer_bytes: self.buffer_bytes.min(other.buffer_bytes),
        }
    }

    /// Slots of a storage table of `stride`-byte records (at least one).
    pub fn table_slots(&self, stride: u64) -> u32 {
        (self.storage_binding_bytes / stride.max(1)).clamp(1, u64::from(u32::MAX)) as u32
    }

    /// Instances (object sections) the instance table may hold.
    pub fn max_instances(&self) -> u32 {
        self.table_slots(std::mem::size_of::<GpuInstance>() as u64)
    }

    /// Mesh sections the scene may hold (bounded by the frame's draw-command buffers).
    pub fn max_sections(&self) -> u32 {
        self.table_slots(FRAME_BYTES_PER_SECTION)
    }
}

/// Which device limit refused a resource.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Limit {
    BindlessTextures,
    TextureArrayLayers,
    StorageBindingSize,
    BufferSize,
}

impl Limit {
    /// The name of the limit in `wgpu::Limits` (what a user can look up for their GPU).
    pub fn wgpu_name(self) -> &'static str {
        match self {
            Self::BindlessTextures => "max_binding_array_elements_per_shader_stage",
            Self::TextureArrayLayers => "max_texture_array_layers",
            Self::StorageBindingSize => "max_storage_buffer_binding_size",
            Self::BufferSize => "max_buffer_size",
        }
    }

    fn unit(self) -> &'static str {
        match self {
            Self::BindlessTextures => "textures",
            Self::TextureArrayLayers => "layers",
            Self::StorageBindingSize | Self::BufferSize => "bytes",
        }
    }
}

/// A resource the scene refused because a container would pass a device limit.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error(
    "{what} refused: {container} would need {needed} {unit}, over the device limit {name} = {value} {unit}",
    unit = limit.unit(),
    name = limit.wgpu_name()
)]
pub struct LimitExceeded {
    /// What was refused, e.g. `texture 'wood'` or `mesh 'hose'`.
    pub what: String,
    /// What is full, e.g. `the bindless texture array`.
    pub container: &'static str,
    pub limit: Limit,
    /// The limit's value in the scene (the device's, or a lower cap).
    pub value: u64,
    /// What accepting the resource would have needed, in the limit's unit.
    pub needed: u64,
}
