//! A GPU storage buffer with a CPU mirror and dirty tracking.
//!
//! Writes touch the mirror and mark slots dirty; `flush` coalesces dirty slots into runs and
//! uploads one `write_buffer` per run. A frame with no writes uploads nothing. Growth
//! reallocates the buffer and uploads the whole mirror once (the `generation` changes so bind
//! groups that point at the old buffer are rebuilt). A table never holds more than `max_len`
//! slots (what one storage binding may cover): a push past it is refused.

use bytemuck::Pod;

/// Slots closer than this are merged into one upload run (fewer, slightly larger writes).
const MERGE_GAP_SLOTS: u32 = 4;

pub struct GpuTable<T: Pod> {
    label: &'static str,
    usage: wgpu::BufferUsages,
    mirror: Vec<T>,
    buffer: wgpu::Buffer,
    capacity: u32,
    /// Most slots the table may hold.
    max_len: u32,
    dirty: Vec<u32>,
    dirty_flags: Vec<bool>,
    realloc: bool,
    generation: u64,
}

/// What a flush did, for frame statistics.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FlushReport {
    pub bytes: u64,
    pub writes: u32,
}

impl std::ops::AddAssign for FlushReport {
    fn add_assign(&mut self, rhs: Self) {
        self.bytes += rhs.bytes;
        self.writes += rhs.writes;
    }
}

/// A push into a table that holds `max_len` slots already.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TableFull {
    pub max_len: u32,
}

impl<T: Pod> GpuTable<T> {
    /// A table of `initial` slots that may grow to `max_len` (both at least one).
    pub fn new(
        device: &wgpu::Device,
        label: &'static str,
        usage: wgpu::BufferUsages,
        initial: u32,
        max_len: u32,
    ) -> Self {
        let max_len = max_len.max(1);
        let capacity = initial.clamp(1, max_len);
        Self {
            label,
            usage: usage | wgpu::BufferUsages::COPY_DST,
            mirror: Vec::new(),
            buffer: Self::create(device, label, usage | wgpu::BufferUsages::COPY_DST, capacity),
            capacity,
            max_len,
            dirty: Vec::new(),
            dirty_flags: Vec::new(),
            realloc: false,
            generation: 0,
        }
    }

    fn create(device: &wgpu::Device, label: &str, usage: wgpu::BufferUsages, capacity: u32) -> wgpu::Buffer {
        device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: u64::from(capacity) * std::mem::size_of::<T>() as u64,
            usage,
            mapped_at_creation: false,
        })
    }

    pub fn len(&self) -> u32 {
        self.mirror.len() as u32
    }

    /// Slots that may still be pushed.
    pub fn room(&self) -> u32 {
        self.max_len - self.len()
    }

    pub fn max_len(&self) -> u32 {
        self.max_len
    }

    pub fn buffer(&self) -> &wgpu::Buffer {
        &self.buffer
    }

    /// Changes whenever the buffer object is replaced.
    pub fn generation(&self) -> u64 {
        self.generation
    }

    /// The CPU mirror of every slot.
    pub fn as_slice(&self) -> &[T] {
        &self.mirror
    }

    pub fn get(&self, slot: u32) -> Option<&T> {
        self.mirror.get(slot as usize)
    }

    /// Appends a value at the end and returns its slot; refused when the table is full.
    pub fn push(&mut self, value: T) -> Result<u32, TableFull> {
        let slot = self.len();
        if slot >= self.max_len {
            return Err(TableFull { max_len: self.max_len });
        }
        self.mirror.push(value);
        self.dirty_flags.push(false);
        self.mark(slot);
        Ok(slot)
    }

    /// Grows the mirror to `len` slots (at most `max_len`) filled with `fill`.
    pub fn resize(&mut self, len: u32, fill: T) {
        while self.len() < len.min(self.max_len) {
            let _ = self.push(fill);
        }
    }

    pub fn set(&mut self, slot: u32, value: T) {
        if let Some(entry) = self.mirror.get_mut(slot as usize) {
            *entry = value;
            self.mark(slot);
        }
    }

    /// Mutable access to a slot; marks it dirty.
    pub fn get_mut(&mut self, slot: u32) -> Option<&mut T> {
        if (slot as usize) < self.mirror.len() {
            self.mark(slot);
        }
        self.mirror.get_mut(slot as usize)
    }

    fn mark(&mut self, slot: u32) {
        if let Some(flag) = self.dirty_flags.get_mut(slot as usize)
            && !*flag
        {
            *flag = true;
            self.dirty.push(slot);
        }
    }

    /// Uploads dirty slots (or everything after a reallocation).
    pub fn flush(&mut self, device: &wgpu::Device, queue: &wgpu::Queue) -> FlushReport {
        let mut report = FlushReport::default();
        if self.len() > self.capacity {
            let mut capacity = self.capacity;
            while capacity < self.len() {
                capacity = capacity.saturating_mul(2);
            }
            // Never past what one binding may cover (pushes stop at `max_len`).
            capacity = capacity.min(self.max_len);
            self.buffer = Self::create(device, self.label, self.usage, capacity);
            self.capacity = capacity;
            self.generation += 1;
            self.realloc = true;
        }
        let stride = std::mem::size_of::<T>() as u64;
        if self.realloc {
            self.realloc = false;
            for slot in self.dirty.drain(..) {
                self.dirty_flags[slot as usize] = false;
            }
            if !self.mirror.is_empty() {
                queue.write_buffer(&self.buffer, 0, bytemuck::cast_slice(&self.mirror));
                report.bytes += stride * u64::from(self.len());
                report.writes += 1;
            }
            return report;
        }
        if self.dirty.is_empty() {
            return report;
        }
        self.dirty.sort_unstable();
        let mut runs: Vec<(u32, u32)> = Vec::new();
        for &slot in &self.dirty {
            self.dirty_flags[slot as usize] = false;
            match runs.last_mut() {
                Some((_, end)) if slot <= *end + MERGE_GAP_SLOTS => *end = slot,
                _ => runs.push((slot, slot)),
            }
        }
        self.dirty.clear();
        for (start, end) in runs {
            let data = &self.mirror[start as usize..=end as usize];
            queue.write_buffer(&self.buffer, u64::from(start) * stride, bytemuck::cast_slice(data));
            report.bytes += stride * u64::from(end - start + 1);
            report.writes += 1;
        }
        report
    }
}
