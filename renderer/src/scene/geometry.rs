//! Shared vertex and index pools: every mesh lives in one vertex buffer and one index buffer,
//! so a whole pass draws with a single vertex/index binding. Ranges are first-fit allocated
//! and returned on removal; growing a pool copies the old contents on the GPU, never past the
//! pool's byte limit, and a pool whose used part fell to a quarter shrinks back (ranges never
//! move, so only the free tail is given back).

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

    /// End of the last allocated range: everything from here to the capacity is free.
    pub fn high_water(&self) -> u32 {
        match self.free.last() {
            Some(last) if last.end == self.capacity => last.start,
            _ => self.capacity,
        }
    }

    /// Elements in allocated ranges.
    pub fn used(&self) -> u32 {
        self.capacity - self.free.iter().map(|r| r.end - r.start).sum::<u32>()
    }

    /// Gives back the free tail beyond `new_capacity` (which must not be below the high water).
    pub fn shrink(&mut self, new_capacity: u32) {
        if new_capacity < self.high_water() || new_capacity >= self.capacity {
            return;
        }
        if let Some(last) = self.free.last_mut() {
            last.end = new_capacity;
            if last.start == last.end {
                self.free.pop();
            }
        }
        self.capacity = new_capacity;
    }
}

/// A pool that cannot take a range: it would have to grow past its byte limit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PoolFull {
    /// Bytes the pool would need (what it holds plus the refused range).
    pub needed_bytes: u64,
    pub max_bytes: u64,
}

/// One growable GPU buffer of `T`-sized elements with a range allocator.
pub struct Pool {
    label: &'static str,
    usage: wgpu::BufferUsages,
    stride: u64,
    pub buffer: wgpu::Buffer,
    alloc: RangeAllocator,
    /// Elements the pool starts with and never shrinks below.
    initial: u32,
    /// Most elements the pool may hold (its byte limit over the stride).
    max_len: u32,
    pub generation: u64,
}

impl Pool {
    pub fn new(
        device: &wgpu::Device,
        label: &'static str,
        usage: wgpu::BufferUsages,
        stride: u64,
        initial: u32,
        max_bytes: u64,
    ) -> Self {
        let usage = usage | wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::COPY_SRC;
        let max_len = (max_bytes / stride).clamp(1, u64::from(u32::MAX)) as u32;
        let initial = initial.min(max_len);
        let mut alloc = RangeAllocator::default();
        alloc.grow(initial);
        let buffer = Self::create(device, label, usage, stride, initial);
        Self { label, usage, stride, buffer, alloc, initial, max_len, generation: 0 }
    }

    fn create(device: &wgpu::Device, label: &str, usage: wgpu::BufferUsages, stride: u64, len: u32) -> wgpu::Buffer {
        device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: stride * u64::from(len.max(1)),
            usage,
            mapped_at_creation: false,
        })
    }

    /// Allocates a range for `data` (whole elements), growing the pool with a GPU copy when
    /// needed, and uploads it. Refused when the pool would pass its byte limit.
    pub fn insert(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, data: &[u8]) -> Result<Range<u32>, PoolFull> {
        let len = u32::try_from(data.len() as u64 / self.stride).unwrap_or(u32::MAX);
        let full = PoolFull {
            needed_bytes: (u64::from(self.alloc.used()) + u64::from(len)) * self.stride,
            max_bytes: u64::from(self.max_len) * self.stride,
        };
        let range = loop {
            if let Some(r) = self.alloc.allocate(len) {
                break r;
            }
            let old_capacity = self.alloc.capacity();
            if old_capacity >= self.max_len {
                return Err(full);
            }
            let new_capacity = old_capacity.saturating_mul(2).max(old_capacity.saturating_add(len)).min(self.max_len);
            self.reallocate(device, queue, new_capacity, old_capacity);
            self.alloc.grow(new_capacity);
        };
        queue.write_buffer(&self.buffer, u64::from(range.start) * self.stride, data);
        Ok(range)
    }

    /// Replaces the buffer with one of `capacity` elements holding the first `keep` elements.
    fn reallocate(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, capacity: u32, keep: u32) {
        let buffer = Self::create(device, self.label, self.usage, self.stride, capacity);
        if keep > 0 {
            let mut encoder =
                device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("pool resize") });
            encoder.copy_buffer_to_buffer(&self.buffer, 0, &buffer, 0, self.stride * u64::from(keep));
            queue.submit([encoder.finish()]);
        }
        self.buffer = buffer;
        self.generation += 1;
    }

    /// Returns a range; a pool whose allocated part now ends below a quarter of its capacity
    /// shrinks to twice that (not below its initial size), so growth is not repaid at once.
    pub fn release(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, range: Range<u32>) {
        self.alloc.release(range);
        let (capacity, high_water) = (self.alloc.capacity(), self.alloc.high_water());
        let target = high_water.saturating_mul(2).max(self.initial);
        if high_water <= capacity / 4 && target < capacity {
            self.reallocate(device, queue, target, high_water);
            self.alloc.shrink(target);
        }
    }

    /// Bytes in allocated ranges.
    pub fn used_bytes(&self) -> u64 {
        u64::from(self.alloc.used()) * self.stride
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

    #[test]
    fn allocator_shrinks_only_its_free_tail() {
        let mut a = RangeAllocator::default();
        a.grow(100);
        let x = a.allocate(10).expect("x");
        let y = a.allocate(30).expect("y");
        assert_eq!((a.used(), a.high_water()), (40, 40));
        a.release(y);
        assert_eq!((a.used(), a.high_water()), (10, 10));
        a.shrink(5);
        assert_eq!(a.capacity(), 100, "never below the high water");
        a.shrink(20);
        assert_eq!(a.capacity(), 20);
        assert_eq!(a.allocate(11), None);
        assert_eq!(a.allocate(10), Some(10..20));
        a.release(x);
        assert_eq!(a.used(), 10);
    }
}
