//! Per-view GPU resources shared by the passes: the frame uniform, the culling outputs
//! (per-bucket counts, visible-instance list, indirect commands and counts) and an
//! asynchronous readback of the culling statistics.

use std::sync::Arc;
use std::sync::atomic::{AtomicU8, Ordering};

use crate::gpu_types::{GpuCullStats, GpuFrame};

/// Bytes of one `DrawIndexedIndirect` command.
pub const DRAW_COMMAND_BYTES: u64 = 20;

pub struct FrameResources {
    pub frame_uniform: wgpu::Buffer,
    pub bucket_counts: wgpu::Buffer,
    pub visible_instances: wgpu::Buffer,
    pub draw_commands: wgpu::Buffer,
    /// [single-sided draws, double-sided draws, visible instances, 0].
    pub draw_counts: wgpu::Buffer,
    pub instance_capacity: u32,
    pub section_capacity: u32,
    /// Changes whenever a buffer above is replaced.
    pub generation: u64,
    readback: StatsReadback,
}

fn storage(
    device: &wgpu::Device,
    label: &str,
    size: u64,
    extra: wgpu::BufferUsages,
) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: size.max(16),
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST | extra,
        mapped_at_creation: false,
    })
}

impl FrameResources {
    pub fn new(device: &wgpu::Device) -> Self {
        let frame_uniform = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("frame uniform"),
            size: std::mem::size_of::<GpuFrame>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let draw_counts = storage(
            device,
            "draw counts",
            16,
            wgpu::BufferUsages::INDIRECT | wgpu::BufferUsages::COPY_SRC,
        );
        let mut this = Self {
            frame_uniform,
            bucket_counts: storage(device, "bucket counts", 16, wgpu::BufferUsages::empty()),
            visible_instances: storage(
                device,
                "visible instances",
                16,
                wgpu::BufferUsages::empty(),
            ),
            draw_commands: storage(device, "draw commands", 16, wgpu::BufferUsages::INDIRECT),
            draw_counts,
            instance_capacity: 0,
            section_capacity: 0,
            generation: 0,
            readback: StatsReadback::new(device),
        };
        this.ensure_capacity(device, 1024, 64);
        this
    }

    /// Grows the culling buffers to hold `instances` slots and `sections` sections.
    pub fn ensure_capacity(&mut self, device: &wgpu::Device, instances: u32, sections: u32) {
        if instances > self.instance_capacity {
            let capacity = instances.next_power_of_two();
            self.visible_instances = storage(
                device,
                "visible instances",
                u64::from(capacity) * 4,
                wgpu::BufferUsages::empty(),
            );
            self.instance_capacity = capacity;
            self.generation += 1;
        }
        if sections > self.section_capacity {
            let capacity = sections.next_power_of_two();
            self.bucket_counts = storage(
                device,
                "bucket counts",
                u64::from(capacity) * 2 * 4,
                wgpu::BufferUsages::empty(),
            );
            self.draw_commands = storage(
                device,
                "draw commands",
                u64::from(capacity) * 2 * DRAW_COMMAND_BYTES,
                wgpu::BufferUsages::INDIRECT,
            );
            self.section_capacity = capacity;
            self.generation += 1;
        }
    }

    /// Records the copy of this frame's culling stats into a free readback buffer.
    pub fn record_stats_copy(&mut self, encoder: &mut wgpu::CommandEncoder) -> Option<usize> {
        self.readback.record(encoder, &self.draw_counts)
    }

    /// Starts mapping after submit.
    pub fn after_submit(&mut self, slot: Option<usize>) {
        if let Some(slot) = slot {
            self.readback.map(slot);
        }
    }

    /// The newest culling stats that have arrived, if any.
    pub fn poll_stats(&mut self) -> Option<GpuCullStats> {
        self.readback.poll()
    }
}

const FREE: u8 = 0;
const COPIED: u8 = 1;
const MAPPING: u8 = 2;
const MAPPED: u8 = 3;

struct ReadbackSlot {
    buffer: wgpu::Buffer,
    state: Arc<AtomicU8>,
    frame: u64,
}

/// A small ring of mappable buffers so reading stats never stalls the GPU.
struct StatsReadback {
    slots: Vec<ReadbackSlot>,
    frame: u64,
    newest_frame: u64,
}

impl StatsReadback {
    fn new(device: &wgpu::Device) -> Self {
        let slots = (0..3)
            .map(|i| ReadbackSlot {
                buffer: device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some(&format!("cull stats readback {i}")),
                    size: 16,
                    usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                }),
                state: Arc::new(AtomicU8::new(FREE)),
                frame: 0,
            })
            .collect();
        Self {
            slots,
            frame: 0,
            newest_frame: 0,
        }
    }

    fn record(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        source: &wgpu::Buffer,
    ) -> Option<usize> {
        self.frame += 1;
        let index = self
            .slots
            .iter()
            .position(|s| s.state.load(Ordering::Acquire) == FREE)?;
        let slot = &mut self.slots[index];
        encoder.copy_buffer_to_buffer(source, 0, &slot.buffer, 0, 16);
        slot.state.store(COPIED, Ordering::Release);
        slot.frame = self.frame;
        Some(index)
    }

    fn map(&mut self, index: usize) {
        let slot = &self.slots[index];
        slot.state.store(MAPPING, Ordering::Release);
        let state = slot.state.clone();
        slot.buffer
            .slice(..)
            .map_async(wgpu::MapMode::Read, move |result| {
                state.store(
                    if result.is_ok() { MAPPED } else { FREE },
                    Ordering::Release,
                );
            });
    }

    fn poll(&mut self) -> Option<GpuCullStats> {
        let mut newest: Option<(u64, GpuCullStats)> = None;
        for slot in &self.slots {
            if slot.state.load(Ordering::Acquire) != MAPPED {
                continue;
            }
            let stats = slot
                .buffer
                .slice(..)
                .get_mapped_range()
                .ok()
                .map(|view| *bytemuck::from_bytes::<GpuCullStats>(&view[..16]));
            slot.buffer.unmap();
            slot.state.store(FREE, Ordering::Release);
            if let Some(stats) = stats
                && slot.frame > self.newest_frame && newest.is_none_or(|(f, _)| slot.frame > f) {
                    newest = Some((slot.frame, stats));
                }
        }
        newest.map(|(frame, stats)| {
            self.newest_frame = frame;
            stats
        })
    }
}
