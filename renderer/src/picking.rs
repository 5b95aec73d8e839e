//! GPU picking's readback: a pick request names a pixel of the next frame; the picking pass
//! draws instance ids there, this copies the one texel into a small mappable buffer after the
//! graph runs and maps it once the frame is submitted. Results arrive a frame or two later
//! through [`crate::Renderer::poll_pick`], so a click never stalls the GPU; tests and scripts
//! that want the answer now use [`crate::Renderer::pick_now`].
//!
//! The texel names an instance *slot*, and slots are reused. [`SlotOwnersAtPick`] keeps, from
//! the pick frame until its answer, the object that owned each slot released meanwhile, so the
//! answer names the object that was drawn there (or nothing, when it is gone), never a newer
//! object that took the slot over.

use std::collections::HashMap;
use std::sync::Arc;
use std::sync::atomic::{AtomicU8, Ordering};

use crate::ObjectId;

/// Most released slots remembered while a pick is in flight; past it an answer through a
/// slot released meanwhile is "nothing" (honest, if less helpful).
const MAX_REMEMBERED_SLOTS: usize = 1 << 16;

/// Owners of the instance slots released between a pick frame and its answer.
#[derive(Debug, Default)]
pub(crate) struct SlotOwnersAtPick {
    /// A pick frame was recorded and its answer has not been read.
    watching: bool,
    /// Slot -> the object that owned it in the pick frame (the first release wins).
    owners: HashMap<u32, ObjectId>,
    /// More slots were released than remembered.
    overflowed: bool,
}

impl SlotOwnersAtPick {
    /// Starts remembering (the frame being recorded draws the pick).
    pub fn begin(&mut self) {
        self.end();
        self.watching = true;
    }

    /// Notes that `owner` gives up `slots` (removed, or its instances rebuilt elsewhere).
    pub fn released(&mut self, owner: ObjectId, slots: &[u32]) {
        if !self.watching {
            return;
        }
        for &slot in slots {
            if self.owners.len() >= MAX_REMEMBERED_SLOTS && !self.owners.contains_key(&slot) {
                self.overflowed = true;
                continue;
            }
            self.owners.entry(slot).or_insert(owner);
        }
    }

    /// The object that owned `slot` in the pick frame: a remembered owner, else the owner now
    /// (`current`), which held it all along; `None` when that cannot be known.
    pub fn owner_then(&self, slot: u32, current: impl FnOnce() -> Option<ObjectId>) -> Option<ObjectId> {
        match self.owners.get(&slot) {
            Some(owner) => Some(*owner),
            None if self.overflowed => None,
            None => current(),
        }
    }

    /// Stops remembering (the answer was read).
    pub fn end(&mut self) {
        self.watching = false;
        self.overflowed = false;
        self.owners.clear();
        if self.owners.capacity() > 1024 {
            self.owners.shrink_to(1024);
        }
    }
}

const IDLE: u8 = 0;
const MAPPING: u8 = 1;
const MAPPED: u8 = 2;
const FAILED: u8 = 3;

/// What is under a picked pixel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PickResult {
    /// The pixel of the request, in the frame's pixels (top-left origin).
    pub pixel: [u32; 2],
    /// The object drawn there in the pick frame, `None` for background or an object removed
    /// since (never another object that took its slot over).
    pub object: Option<ObjectId>,
}

/// The pick request state machine: requested → copied → mapping → mapped → read.
pub(crate) struct PickReadback {
    buffer: wgpu::Buffer,
    state: Arc<AtomicU8>,
    /// Waiting for the next frame.
    requested: Option<[u32; 2]>,
    /// Copied in the submitted frame (or being mapped).
    in_flight: Option<[u32; 2]>,
}

impl PickReadback {
    pub fn new(device: &wgpu::Device) -> Self {
        Self {
            buffer: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("pick readback"),
                size: 256,
                usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }),
            state: Arc::new(AtomicU8::new(IDLE)),
            requested: None,
            in_flight: None,
        }
    }

    /// Asks for `pixel` of the next frame; a newer request replaces one not yet rendered.
    pub fn request(&mut self, pixel: [u32; 2]) {
        self.requested = Some(pixel);
    }

    /// The pixel the coming frame should pick, when one is requested, inside `size` and the
    /// buffer is free. A pixel outside the frame is answered with "nothing" right away.
    pub fn take_for_frame(&mut self, size: (u32, u32)) -> Option<[u32; 2]> {
        if self.in_flight.is_some() {
            return None;
        }
        let pixel = self.requested.take()?;
        if pixel[0] >= size.0 || pixel[1] >= size.1 {
            log::debug!("pick at {pixel:?} is outside the {size:?} frame");
            return None;
        }
        Some(pixel)
    }

    /// Records the copy of `pixel` of `ids` (the `pick_id` target) into the readback buffer.
    pub fn record_copy(&mut self, encoder: &mut wgpu::CommandEncoder, ids: &wgpu::Texture, pixel: [u32; 2]) {
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: ids,
                mip_level: 0,
                origin: wgpu::Origin3d { x: pixel[0], y: pixel[1], z: 0 },
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &self.buffer,
                layout: wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(256), rows_per_image: None },
            },
            wgpu::Extent3d { width: 1, height: 1, depth_or_array_layers: 1 },
        );
        self.in_flight = Some(pixel);
    }

    /// Starts mapping after the frame with the copy was submitted.
    pub fn after_submit(&mut self) {
        if self.in_flight.is_none() || self.state.load(Ordering::Acquire) != IDLE {
            return;
        }
        self.state.store(MAPPING, Ordering::Release);
        let state = self.state.clone();
        self.buffer.slice(..).map_async(wgpu::MapMode::Read, move |result| {
            state.store(if result.is_ok() { MAPPED } else { FAILED }, Ordering::Release);
        });
    }

    /// Whether a request is waiting for a frame or for its readback.
    pub fn pending(&self) -> bool {
        self.requested.is_some() || self.in_flight.is_some()
    }

    /// The picked pixel and its raw id (instance slot + 1, 0 for nothing) once mapped.
    pub fn poll(&mut self) -> Option<([u32; 2], u32)> {
        let pixel = self.in_flight?;
        match self.state.load(Ordering::Acquire) {
            MAPPED => {
                let id = self
                    .buffer
                    .slice(..)
                    .get_mapped_range()
                    .ok()
                    .map(|view| u32::from_le_bytes([view[0], view[1], view[2], view[3]]));
                self.buffer.unmap();
                self.state.store(IDLE, Ordering::Release);
                self.in_flight = None;
                Some((pixel, id.unwrap_or(0)))
            }
            FAILED => {
                log::warn!("pick readback failed to map");
                self.state.store(IDLE, Ordering::Release);
                self.in_flight = None;
                Some((pixel, 0))
            }
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::handles::Handle;

    #[test]
    fn released_slots_answer_with_their_owner_in_the_pick_frame() {
        let (a, b) = (Handle::from_raw(3, 0), Handle::from_raw(4, 0));
        let mut owners = SlotOwnersAtPick::default();
        owners.released(a, &[7]);
        assert_eq!(owners.owner_then(7, || Some(b)), Some(b), "not watching: the owner now");
        owners.begin();
        owners.released(a, &[7]);
        owners.released(b, &[7]);
        assert_eq!(owners.owner_then(7, || Some(b)), Some(a), "the first release names the pick frame's owner");
        assert_eq!(owners.owner_then(8, || Some(b)), Some(b), "untouched slots keep their owner");
        owners.end();
        assert_eq!(owners.owner_then(7, || None), None);
    }
}
