//! Blended instances of a frame: the scene keeps the set of instance slots whose material
//! blends; each frame they are sorted back to front by the distance from the camera to their
//! bounding sphere's centre (the centroid; orthographic views: its depth along the view axis), the sorted slots are written to a small list
//! buffer, and the transparent pass draws them one by one with `draw_indexed`. Cost is
//! proportional to the number of blended instances, not to the scene.

use glam::Vec3;

use crate::scene::Scene;

/// One blended instance to draw: its index range and its entry in the sorted list.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TransparentDraw {
    pub first_index: u32,
    pub index_count: u32,
    pub base_vertex: i32,
    pub list_index: u32,
    /// The draw list whose pipeline draws it (`crate::frame::draw_list`): 1 for triangles
    /// drawn without back-face culling (double-sided material or mirrored transform), 2 and 3
    /// for lines and points.
    pub list: usize,
}

/// The sorted list buffer (read as the vertex shader's visible-instance list) and the draws.
pub struct TransparentDraws {
    pub list: wgpu::Buffer,
    pub draws: Vec<TransparentDraw>,
    /// Changes when `list` is replaced.
    pub generation: u64,
    last_slots: Vec<u32>,
}

impl TransparentDraws {
    pub fn new(device: &wgpu::Device) -> Self {
        Self { list: list_buffer(device, 64), draws: Vec::new(), generation: 0, last_slots: Vec::new() }
    }

    /// Sorts the scene's blended instances back to front from `eye` and uploads the list when
    /// it changed; returns the bytes written. `orthographic_forward` (the view axis of an
    /// orthographic camera) sorts by depth along it instead: parallel rays have no eye point.
    pub fn update(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        scene: &Scene,
        eye: Vec3,
        orthographic_forward: Option<Vec3>,
    ) -> u64 {
        let mut sorted: Vec<(f32, u32, TransparentDraw)> = scene
            .blended_instances()
            .iter()
            .filter_map(|&slot| {
                let inst = scene.instances.get(slot)?;
                let section = scene.sections.get(inst.bucket / 2)?;
                if section.index_count == 0 {
                    return None;
                }
                let groups = u64::from(inst.groups_lo) | (u64::from(inst.groups_hi) << 32);
                if !scene.groups_shown(groups) {
                    return None;
                }
                let centre = Vec3::from_slice(&inst.bounding_sphere[..3]);
                let draw = TransparentDraw {
                    first_index: section.first_index,
                    index_count: section.index_count,
                    base_vertex: section.base_vertex,
                    list_index: 0,
                    list: crate::frame::draw_list(inst.bucket, crate::Topology::from_gpu_code(section.topology)),
                };
                let farness = match orthographic_forward {
                    Some(forward) => (centre - eye).dot(forward),
                    None => centre.distance_squared(eye),
                };
                Some((farness, slot, draw))
            })
            .collect();
        // Farthest first; ties by slot so the order is stable.
        sorted.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
        let slots: Vec<u32> = sorted.iter().map(|s| s.1).collect();
        self.draws = sorted.iter().enumerate().map(|(i, s)| TransparentDraw { list_index: i as u32, ..s.2 }).collect();
        if slots == self.last_slots {
            return 0;
        }
        let bytes = (slots.len() * 4) as u64;
        if bytes > self.list.size() {
            self.list = list_buffer(device, bytes.next_power_of_two());
            self.generation += 1;
        }
        if !slots.is_empty() {
            queue.write_buffer(&self.list, 0, bytemuck::cast_slice(&slots));
        }
        self.last_slots = slots;
        bytes
    }
}

fn list_buffer(device: &wgpu::Device, size: u64) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("transparent list"),
        size: size.max(16),
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}
