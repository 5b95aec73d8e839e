//! Indirect draws where a command's `first_instance` cannot be used: without
//! `INDIRECT_FIRST_INSTANCE` it is undefined on Vulkan and makes the draw a no-op under WebGPU's
//! rules (wgpu's indirect validation skips it). The culling then writes every draw bucket's
//! command in place with a first instance of 0 (`shaders/cull.wgsl`), and the geometry passes
//! issue one `draw_indexed_indirect` per non-empty bucket (mesh section x sidedness: a handful,
//! whatever the object count), binding that bucket's start in the visible list through a
//! dynamic-offset uniform (`draw_base` in `shaders/common/geometry.inc.wgsl`). Where the feature
//! exists the uniform's slot 0, which holds 0, stays bound and `first_instance` carries the start.

use crate::frame::{CullView, DRAW_COMMAND_BYTES, FrameResources};
use crate::scene::Scene;

/// Bytes of one draw base as the shader reads it (`vec4<u32>`, the start in `x`).
pub const DRAW_BASE_BYTES: u64 = 16;

/// The uniform of bucket starts: slot 0 is 0, slot `1 + b` holds bucket `b`'s start.
pub struct DrawBases {
    buffer: wgpu::Buffer,
    /// Bytes between slots: the device's dynamic uniform offset alignment.
    stride: u64,
    /// The bucket starts the buffer holds (empty where the feature makes them unneeded).
    starts: Vec<u32>,
    /// Changes whenever the buffer is replaced (bind groups that hold it are rebuilt).
    pub generation: u64,
}

impl DrawBases {
    pub fn new(device: &wgpu::Device) -> Self {
        let stride = u64::from(device.limits().min_uniform_buffer_offset_alignment).max(DRAW_BASE_BYTES);
        Self { buffer: Self::allocate(device, stride, 1), stride, starts: Vec::new(), generation: 0 }
    }

    fn allocate(device: &wgpu::Device, stride: u64, slots: u64) -> wgpu::Buffer {
        // Created zeroed: slot 0 is the base of every draw that carries its own first instance.
        device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("draw bases"),
            size: stride * slots,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        })
    }

    /// The bind group entry: one slot, moved by the dynamic offset of each draw.
    pub fn entry(&self, binding: u32) -> wgpu::BindGroupEntry<'_> {
        wgpu::BindGroupEntry {
            binding,
            resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                buffer: &self.buffer,
                offset: 0,
                size: wgpu::BufferSize::new(DRAW_BASE_BYTES),
            }),
        }
    }

    /// Keeps slot `1 + b` equal to bucket `b`'s start in the scene's visible-list layout.
    /// Compares the starts (a few words per mesh section) and writes only when they changed,
    /// which is when objects are added or removed.
    pub fn sync(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, bucket_starts: &[u32]) {
        if self.starts == bucket_starts {
            return;
        }
        let slots = bucket_starts.len() as u64 + 1;
        if slots * self.stride > self.buffer.size() {
            self.buffer = Self::allocate(device, self.stride, slots.next_power_of_two());
            self.generation += 1;
        }
        let stride = self.stride as usize;
        let mut bytes = vec![0_u8; slots as usize * stride];
        for (slot, start) in bytes.chunks_exact_mut(stride).skip(1).zip(bucket_starts) {
            slot[..4].copy_from_slice(&start.to_le_bytes());
        }
        queue.write_buffer(&self.buffer, 0, &bytes);
        self.starts.clear();
        self.starts.extend_from_slice(bucket_starts);
    }

    /// The dynamic offset that binds bucket `bucket`'s start.
    fn offset(&self, bucket: u32) -> u32 {
        ((u64::from(bucket) + 1) * self.stride) as u32
    }
}

/// Draws `view`'s culled commands one bucket at a time (single-sided buckets with
/// `pipelines[0]`, double-sided with `pipelines[1]`); buckets that hold no instance at all are
/// skipped. `group0` is the view's group 0, whose draw-base binding each draw moves.
pub fn draw_each_bucket(
    pass: &mut wgpu::RenderPass<'_>,
    scene: &Scene,
    frame: &FrameResources,
    view: CullView<'_>,
    group0: &wgpu::BindGroup,
    bases: &DrawBases,
    pipelines: [&wgpu::RenderPipeline; 2],
) {
    let counts = scene.bucket_instance_counts();
    for (double_sided, pipeline) in pipelines.into_iter().enumerate() {
        pass.set_pipeline(pipeline);
        let commands =
            view.command_offset + double_sided as u64 * u64::from(frame.section_capacity) * DRAW_COMMAND_BYTES;
        for section in 0..scene.section_capacity().min(frame.section_capacity) {
            let bucket = section * 2 + double_sided as u32;
            if counts.get(bucket as usize).is_none_or(|&c| c == 0) {
                continue;
            }
            pass.set_bind_group(0, group0, &[bases.offset(bucket)]);
            pass.draw_indexed_indirect(view.draw_commands, commands + u64::from(section) * DRAW_COMMAND_BYTES);
        }
    }
}
