//! Shared vertex and index pools: every mesh lives in one vertex buffer and one index buffer,
//! so a whole pass draws with a single vertex/index binding. Ranges are first-fit allocated
//! and returned on removal; growing a pool copies the old contents on the GPU.

use std::ops::Range;

/// First-fit allocator over `[0, capacity)` with coalescing frees.
#[derive(Debug, Default)]
pub struct RangeAllocator {
    free: Vec<Range<u32>>,
    capacity: u32,
}

impl RangeAllocator {
    pub fn allocate(&mut self, len: u32) -> Option<Range<u32>> {
        let index = self.free.iter().position(|r| r.end - r.start >= len)?;
        let range = &mut self.free[index];
        let out = range.start..range.start + len;
        range.start += len;
        if range.start == range.end {
            self.free.remove(index);
        }
        Some(out)
    }

    pub fn grow(&mut self, new_capacity: u32) {
        if new_capacity > self.capacity {
            self.release(self.capacity..new_capacity);
            self.capacity = new_capacity;
        }
    }

    pub fn release(&mut self, range: Range<u32>) {
        if range.is_empty() {
            return;
        }
        let at = self.free.partition_point(|r| r.start < range.start);
        self.free.insert(at, range);
        // Merge with neighbours.
        if at + 1 < self.free.len() && self.free[at].end == self.free[at + 1].start {
            self.free[at].end = self.free[at + 1].end;
            self.free.remove(at + 1);
        }
        if at > 0 && self.free[at - 1].end == self.free[at].start {
            self.free[at - 1].end = self.free[at].end;
            self.free.remove(at);
        }
    }

    pub fn capacity(&self) -> u32 {
        self.capacity
    }
}

/// One growable GPU buffer of `T`-sized elements with a range allocator.
pub struct Pool {
    label: &'static str,
    usage: wgpu::BufferUsages,
    stride: u64,
    pub buffer: wgpu::Buffer,
    alloc: RangeAllocator,
    pub generation: u64,
}

impl Pool {
    pub fn new(
        device: &wgpu::Device,
        label: &'static str,
        usage: wgpu::BufferUsages,
        stride: u64,
        initial: u32,
    ) -> Self {
        let usage = usage | wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::COPY_SRC;
        let mut alloc = RangeAllocator::default();
        alloc.grow(initial);
        Self { label, usage, stride, buffer: Self::create(device, label, usage, stride, initial), alloc, generation: 0 }
    }

    fn create(device: &wgpu::Device, label: &str, usage: wgpu::BufferUsages, stride: u64, len: u32) -> wgpu::Buffer {
        device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: stride * u64::from(len.max(1)),
            usage,
            mapped_at_creation: false,
        })
    }

    /// Allocates `len` elements, growing (with a GPU copy) when needed, and uploads `data`.
    pub fn insert(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, data: &[u8]) -> Range<u32> {
        let len = (data.len() as u64 / self.stride) as u32;
        let range = loop {
            if let Some(r) = self.alloc.allocate(len) {
                break r;
            }
            let old_capacity = self.alloc.capacity();
            let new_capacity = (old_capacity.saturating_mul(2)).max(old_capacity + len);
            let buffer = Self::create(device, self.label, self.usage, self.stride, new_capacity);
            let mut encoder =
                device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("pool grow") });
            encoder.copy_buffer_to_buffer(&self.buffer, 0, &buffer, 0, self.stride * u64::from(old_capacity));
            queue.submit([encoder.finish()]);
            self.buffer = buffer;
            self.generation += 1;
            self.alloc.grow(new_capacity);
        };
        queue.write_buffer(&self.buffer, u64::from(range.start) * self.stride, data);
        range
    }

    pub fn release(&mut self, range: Range<u32>) {
        self.alloc.release(range);
    }

    pub fn size_bytes(&self) -> u64 {
        self.buffer.size()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn allocator_reuses_and_merges() {
        let mut a = RangeAllocator::default();
        a.grow(10);
        let x = a.allocate(4).expect("x");
        let y = a.allocate(4).expect("y");
        assert_eq!((x.clone(), y.clone()), (0..4, 4..8));
        assert!(a.allocate(4).is_none());
        a.release(x);
        a.release(y);
        assert_eq!(a.allocate(10), Some(0..10));
    }
}
