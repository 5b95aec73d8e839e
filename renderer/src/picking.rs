//! GPU picking's readback: a pick request names a pixel of the next frame; the picking pass
//! draws instance ids there, this copies the one texel into a small mappable buffer after the
//! graph runs and maps it once the frame is submitted. Results arrive a frame or two later
//! through [`crate::Renderer::poll_pick`], so a click never stalls the GPU; tests and scripts
//! that want the answer now use [`crate::Renderer::pick_now`].

use std::sync::Arc;
use std::sync::atomic::{AtomicU8, Ordering};

use crate::ObjectId;

const IDLE: u8 = 0;
const MAPPING: u8 = 1;
const MAPPED: u8 = 2;
const FAILED: u8 = 3;

/// What is under a picked pixel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PickResult {
    /// The pixel of the request, in the frame's pixels (top-left origin).
    pub pixel: [u32; 2],
    /// The object drawn there, `None` for background (or an object removed since).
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
