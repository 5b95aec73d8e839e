//! Per-bucket indirect draws for devices without `INDIRECT_FIRST_INSTANCE`: the culling writes
//! every command with a first instance of 0, and each non-empty bucket (mesh section x
//! sidedness; lines and points use one bucket a section) is drawn on its own, its start read from the bucket offsets through `draw_base`.

use crate::frame::{CullView, DRAW_COMMAND_BYTES, FrameResources};
use crate::scene::Scene;
use wgpu::util::DeviceExt;

/// Bytes of one draw base as the shader reads it (`vec4<u32>`, `1 + bucket` in `x`).
pub const DRAW_BASE_BYTES: u64 = 16;

/// The uniform that names each draw's bucket: slot 0 holds 0 (the draw carries its own first
/// instance), slot `1 + b` holds `1 + b`; the vertex shader reads bucket `b`'s start from the
/// scene's bucket offsets. The slots never change, so the buffer is written only when it grows.
pub struct DrawBases {
    buffer: wgpu::Buffer,
    /// Bytes between slots: the device's dynamic uniform offset alignment.
    stride: u64,
    /// How many buckets the buffer names (0: slot 0 only).
    buckets: u32,
}

impl DrawBases {
    pub fn new(device: &wgpu::Device) -> Self {
        let stride = u64::from(device.limits().min_uniform_buffer_offset_alignment).max(DRAW_BASE_BYTES);
        let (buffer, _) = Self::allocate(device, stride, 0);
        Self { buffer, stride, buckets: 0 }
    }

    /// A buffer naming `buckets` buckets, filled at creation; returns it and its bytes.
    fn allocate(device: &wgpu::Device, stride: u64, buckets: u32) -> (wgpu::Buffer, u64) {
        let stride_bytes = stride as usize;
        let mut contents = vec![0_u8; stride_bytes * (buckets as usize + 1)];
        for (slot, name) in contents.chunks_exact_mut(stride_bytes).zip(0_u32..).skip(1) {
            slot[..4].copy_from_slice(&name.to_le_bytes());
        }
        let buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("draw bases"),
            contents: &contents,
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let size = contents.len() as u64;
        (buffer, size)
    }

    /// Names at least `buckets` buckets; returns the bytes written (0 unless the buffer was
    /// replaced, when the bind groups that hold it must be rebuilt).
    pub fn ensure(&mut self, device: &wgpu::Device, buckets: u32) -> u64 {
        if buckets <= self.buckets {
            return 0;
        }
        let buckets = buckets.next_power_of_two();
        let (buffer, bytes) = Self::allocate(device, self.stride, buckets);
        self.buffer = buffer;
        self.buckets = buckets;
        bytes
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

    /// The dynamic offset that names bucket `bucket`; `None` past the buckets the buffer names.
    fn offset(&self, bucket: u32) -> Option<u32> {
        if bucket >= self.buckets {
            return None;
        }
        u32::try_from((u64::from(bucket) + 1) * self.stride).ok()
    }
}

/// How many draw calls [`draw_each_bucket`] issues for one view drawing the first `lists`
/// draw lists: one per non-empty bucket whose list it draws.
pub fn bucket_draw_count(scene: &Scene, frame: &FrameResources, lists: usize) -> u32 {
    let buckets = 2 * scene.section_capacity().min(frame.section_capacity) as usize;
    let counts = scene.bucket_instance_counts().iter().take(buckets);
    counts.zip(0_u32..).filter(|&(&count, bucket)| count > 0 && scene.bucket_list(bucket) < lists).count() as u32
}

/// Draws `view`'s culled commands one bucket at a time, each with the pipeline of its draw
/// list (`pipelines[list]`; buckets of lists past the slice are skipped, as are buckets that
/// hold no instance at all). `group0` is the view's group 0, whose draw-base binding each
/// draw moves.
pub fn draw_each_bucket(
    pass: &mut wgpu::RenderPass<'_>,
    scene: &Scene,
    frame: &FrameResources,
    view: CullView<'_>,
    group0: &wgpu::BindGroup,
    pipelines: &[wgpu::RenderPipeline],
) {
    let counts = scene.bucket_instance_counts();
    let list_stride = u64::from(frame.section_capacity) * DRAW_COMMAND_BYTES;
    for (list, pipeline) in pipelines.iter().enumerate() {
        if list >= crate::frame::TRIANGLE_LISTS && scene.list_instances(list) == 0 {
            continue;
        }
        pass.set_pipeline(pipeline);
        let commands = view.command_offset + list as u64 * list_stride;
        for section in 0..scene.section_capacity().min(frame.section_capacity) {
            // Triangle lists hold one sidedness each; lines and points use bucket 0.
            let bucket = section * 2 + u32::from(list == 1);
            if counts.get(bucket as usize).is_none_or(|&c| c == 0) || scene.bucket_list(bucket) != list {
                continue;
            }
            let Some(offset) = frame.draw_bases.offset(bucket) else { continue };
            pass.set_bind_group(0, group0, &[offset]);
            pass.draw_indexed_indirect(view.draw_commands, commands + u64::from(section) * DRAW_COMMAND_BYTES);
        }
    }
}
