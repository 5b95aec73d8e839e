//! Two-phase Hi-Z occlusion culling on the CPU side: the depth pyramid (farthest depth per
//! texel; with reverse-Z that is the *minimum* depth value), the list of instances phase 1
//! rejected, and the uniform that says whether phase 1 may test against last frame's pyramid.
//!
//! Per frame: `cull` tests every instance against the frustum, then (phase 1) against the
//! previous frame's pyramid reprojected with the previous `clip_from_world`; rejected instances
//! go to the occluded list. `depth_prepass` draws the survivors, `hiz` rebuilds the pyramid from
//! that depth, and `occlusion_cull` (phase 2) re-tests the occluded list against the new pyramid
//! with this frame's matrix and appends the ones that pass to the same draw buckets, so the
//! G-buffer draws them in this very frame: nothing pops in a frame late. Shadow cascades bind a
//! uniform that switches the test off, so their culling stays frustum-only.

use bytemuck::{Pod, Zeroable};
use wgpu::util::DeviceExt;

/// Uniform of the culling shader's occlusion test (mirrors `Occlusion` in `shaders/cull.wgsl`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct GpuOcclusion {
    /// The matrix the pyramid was built with (last frame's camera).
    pub prev_clip_from_world: [[f32; 4]; 4],
    /// Pyramid width and height at mip 0, mip count, phase 1 tests (0/1).
    pub config: [u32; 4],
    /// Where the pyramid starts in the buffer (in 4-byte words), unused x3.
    pub buffer_layout: [u32; 4],
}

/// Mip 0 of the pyramid: the largest power of two not above the viewport on each axis, so
/// every further mip halves exactly and a screen rectangle maps onto texels conservatively.
pub fn pyramid_size(viewport: (u32, u32)) -> (u32, u32) {
    let floor_pow2 = |v: u32| if v.is_power_of_two() { v } else { v.next_power_of_two() / 2 };
    (floor_pow2(viewport.0.max(1)), floor_pow2(viewport.1.max(1)))
}

pub fn mip_count(size: (u32, u32)) -> u32 {
    32 - size.0.max(size.1).leading_zeros()
}

/// Size and start (in texels of the pyramid buffer) of each mip, mip 0 first.
pub fn mip_layout(size: (u32, u32)) -> Vec<((u32, u32), u32)> {
    let mut offset = 0;
    (0..mip_count(size))
        .map(|mip| {
            let mip_size = ((size.0 >> mip).max(1), (size.1 >> mip).max(1));
            let start = offset;
            offset += mip_size.0 * mip_size.1;
            (mip_size, start)
        })
        .collect()
}

/// The pyramid, the occluded list and the uniforms (in `FrameResources`).
pub struct HizResources {
    /// One storage buffer (the culling shader is at the 8-storage-buffer limit): a `u32` count
    /// and `occluded_capacity` instance indices that phase 1 rejected, then the pyramid: every
    /// mip's `f32` texels one after the other from word [`Self::pyramid_start`] (a buffer rather
    /// than a mipmapped texture: llvmpipe fetches wrong texels when neighbouring invocations
    /// read different mips).
    pub buffer: wgpu::Buffer,
    pub size: (u32, u32),
    pub occluded_capacity: u32,
    /// The camera's occlusion uniform.
    pub uniform: wgpu::Buffer,
    /// A uniform with the test off, for the shadow cascades.
    pub off_uniform: wgpu::Buffer,
    /// Occlusion culling runs this frame (set by the renderer before the graph runs).
    pub enabled: bool,
    last: Option<GpuOcclusion>,
}

fn hiz_buffer(device: &wgpu::Device, size: (u32, u32), capacity: u32) -> wgpu::Buffer {
    let texels: u32 = mip_layout(size).iter().map(|((w, h), _)| w * h).sum();
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("occluded instances and hi-z pyramid"),
        size: (1 + u64::from(capacity) + u64::from(texels)) * 4,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

impl HizResources {
    pub fn new(device: &wgpu::Device) -> Self {
        let size = (1, 1);
        let uniform = |label, contents: GpuOcclusion| {
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: bytemuck::bytes_of(&contents),
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            })
        };
        Self {
            buffer: hiz_buffer(device, size, 16),
            size,
            occluded_capacity: 16,
            uniform: uniform("occlusion uniform", GpuOcclusion::zeroed()),
            off_uniform: uniform("occlusion off", GpuOcclusion::zeroed()),
            enabled: false,
            last: None,
        }
    }

    /// Takes whether occlusion culling runs this frame and writes the uniform when that or the
    /// previous view changed; returns whether it wrote. A pyramid that is new (zero, the
    /// farthest depth) or stale culls less or wrongly in phase 1, and phase 2 draws whatever
    /// phase 1 wrongly rejected.
    pub fn update(&mut self, queue: &wgpu::Queue, enabled: bool, prev_clip_from_world: glam::Mat4) -> bool {
        self.enabled = enabled;
        let uniform = GpuOcclusion {
            prev_clip_from_world: prev_clip_from_world.to_cols_array_2d(),
            config: [self.size.0, self.size.1, mip_count(self.size), u32::from(enabled)],
            buffer_layout: [self.pyramid_start(), 0, 0, 0],
        };
        if self.last.is_some_and(|last| bytemuck::bytes_of(&last) == bytemuck::bytes_of(&uniform)) {
            return false;
        }
        queue.write_buffer(&self.uniform, 0, bytemuck::bytes_of(&uniform));
        self.last = Some(uniform);
        true
    }

    /// Sizes the pyramid for `viewport` and the occluded list for `instances`; returns whether
    /// anything was replaced (bind groups must be rebuilt and the pyramid's content is gone).
    pub fn ensure(&mut self, device: &wgpu::Device, viewport: (u32, u32), instances: u32) -> bool {
        let size = pyramid_size(viewport);
        if size == self.size && instances <= self.occluded_capacity {
            return false;
        }
        self.size = size;
        self.occluded_capacity = self.occluded_capacity.max(instances.next_power_of_two());
        self.buffer = hiz_buffer(device, size, self.occluded_capacity);
        true
    }

    /// The word at which mip 0 starts.
    pub fn pyramid_start(&self) -> u32 {
        1 + self.occluded_capacity
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pyramid_halves_exactly_from_a_power_of_two() {
        assert_eq!(pyramid_size((256, 256)), (256, 256));
        assert_eq!(pyramid_size((1280, 720)), (1024, 512));
        assert_eq!(mip_count((1024, 512)), 11);
        assert_eq!(mip_count((1, 1)), 1);
        assert_eq!(std::mem::size_of::<GpuOcclusion>(), 96);
        let layout = mip_layout((4, 2));
        assert_eq!(layout, vec![((4, 2), 0), ((2, 1), 8), ((1, 1), 10)]);
    }
}
