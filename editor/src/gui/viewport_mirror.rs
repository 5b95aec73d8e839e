//! The viewport's image carried from the renderer's GPU device to the window's, for adapters
//! where the two are kept apart so the UI never waits behind a slow 3D frame.
//!
//! One device has one queue: a window paint submitted after a viewport frame runs only once that
//! frame has finished, so on a software rasteriser (lavapipe, where a textured model can take
//! half a second a frame) the panels would stall with it. On CPU adapters the window therefore
//! draws with a device of its own, and each finished viewport frame is copied into a buffer on
//! the renderer's device, mapped without waiting, and written into a texture on the window's
//! device that egui shows. The buffer lives in host memory there, so the copy is a `memcpy` of
//! the image (3.7 MB at 1280x720). On a hardware GPU, frames take milliseconds and the two share
//! one device and the renderer's output texture directly (no copy).

use std::sync::Arc;
use std::sync::atomic::{AtomicU8, Ordering};

/// How the window and the renderer share the GPU.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DeviceSharing {
    /// One device and queue; egui samples the renderer's output texture.
    Shared,
    /// The window has its own device; finished frames are copied across (see the module doc).
    Separate,
}

impl DeviceSharing {
    /// Separate devices on Vulkan CPU adapters (lavapipe), one shared device elsewhere (a
    /// GPU, or GL, whose contexts serialise anyway); `EDITOR_UI_DEVICE=shared` or `separate`
    /// overrides (a bad value is reported and ignored).
    pub fn choose(info: &wgpu::AdapterInfo, env: Option<&str>) -> Self {
        match env {
            Some("shared") => return Self::Shared,
            Some("separate") => return Self::Separate,
            Some(other) => log::warn!("EDITOR_UI_DEVICE={other:?} is not 'shared' or 'separate'; ignored"),
            None => {}
        }
        if info.device_type == wgpu::DeviceType::Cpu && info.backend == wgpu::Backend::Vulkan {
            Self::Separate
        } else {
            Self::Shared
        }
    }
}

const IDLE: u8 = 0;
const RECORDED: u8 = 1;
const MAPPING: u8 = 2;
const MAPPED: u8 = 3;
const FAILED: u8 = 4;

/// The renderer-side buffer one frame is read back into.
struct Staging {
    buffer: wgpu::Buffer,
    size: (u32, u32),
    padded_bytes_per_row: u32,
    state: Arc<AtomicU8>,
}

/// Finished viewport frames, copied from the renderer's device to a texture on the window's.
#[derive(Default)]
pub struct ViewportMirror {
    staging: Option<Staging>,
    /// The window-device texture egui shows, and its size.
    texture: Option<wgpu::Texture>,
    /// A failed readback was reported (once).
    warned: bool,
}

impl std::fmt::Debug for ViewportMirror {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ViewportMirror")
            .field("staging_size", &self.staging.as_ref().map(|s| s.size))
            .field("copying", &self.copying())
            .finish()
    }
}

impl ViewportMirror {
    /// Records the copy of `output` (the renderer's frame, `Rgba8UnormSrgb`) into `encoder`,
    /// the frame's own (see `Renderer::render_then`: a submission of its own would wait for the
    /// frame on lavapipe); call [`Self::start_map`] once it is submitted. Records nothing while
    /// the previous copy is still on its way (at most one frame is in flight).
    pub fn record_copy(&mut self, device: &wgpu::Device, encoder: &mut wgpu::CommandEncoder, output: &wgpu::Texture) {
        // A mapped buffer cannot be copied into: the last frame must be taken first.
        if self.copying() || self.frame_ready() {
            return;
        }
        let size = (output.width(), output.height());
        if self.staging.as_ref().is_none_or(|s| s.size != size) {
            let padded_bytes_per_row = (size.0 * 4).next_multiple_of(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT);
            let buffer = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("viewport mirror"),
                size: u64::from(padded_bytes_per_row) * u64::from(size.1),
                usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
                mapped_at_creation: false,
            });
            self.staging = Some(Staging { buffer, size, padded_bytes_per_row, state: Arc::new(AtomicU8::new(IDLE)) });
        }
        let Some(staging) = &self.staging else { return };
        encoder.copy_texture_to_buffer(
            output.as_image_copy(),
            wgpu::TexelCopyBufferInfo {
                buffer: &staging.buffer,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(staging.padded_bytes_per_row),
                    rows_per_image: Some(size.1),
                },
            },
            wgpu::Extent3d { width: size.0, height: size.1, depth_or_array_layers: 1 },
        );
        staging.state.store(RECORDED, Ordering::Release);
    }

    /// Starts mapping a recorded copy; call right after the submission that holds it.
    pub fn start_map(&mut self) {
        let Some(staging) = &self.staging else { return };
        if staging.state.load(Ordering::Acquire) != RECORDED {
            return;
        }
        staging.state.store(MAPPING, Ordering::Release);
        let state = staging.state.clone();
        staging.buffer.slice(..).map_async(wgpu::MapMode::Read, move |result| {
            state.store(if result.is_ok() { MAPPED } else { FAILED }, Ordering::Release);
        });
    }

    /// Whether a frame is being copied (recorded, or its map callback has not run yet).
    pub fn copying(&self) -> bool {
        self.staging.as_ref().is_some_and(|s| matches!(s.state.load(Ordering::Acquire), RECORDED | MAPPING))
    }

    /// Whether a copied frame waits for [`Self::take_frame`] (the window should draw now).
    pub fn frame_ready(&self) -> bool {
        self.staging.as_ref().is_some_and(|s| s.state.load(Ordering::Acquire) == MAPPED)
    }

    /// Writes a frame whose copy has arrived into the window-device texture; returns that
    /// texture when it is new (created or resized: egui must be told), else `None`. Call after a
    /// poll of the renderer's device ran the map callback.
    pub fn take_frame(&mut self, device: &wgpu::Device, queue: &wgpu::Queue) -> Option<&wgpu::Texture> {
        let state = self.staging.as_ref()?.state.load(Ordering::Acquire);
        if state == FAILED {
            // The buffer never mapped: a fresh one takes the next frame.
            self.staging = None;
            if !self.warned {
                self.warned = true;
                log::warn!("the viewport image could not be read back; showing the previous one");
            }
            return None;
        }
        if state != MAPPED {
            return None;
        }
        let staging = self.staging.as_ref()?;
        let (width, height) = staging.size;
        let mapped = staging.buffer.slice(..).get_mapped_range();
        let Ok(bytes) = mapped else {
            staging.buffer.unmap();
            staging.state.store(IDLE, Ordering::Release);
            return None;
        };
        let new_texture = self.texture.as_ref().is_none_or(|t| (t.width(), t.height()) != staging.size);
        if new_texture {
            self.texture = Some(device.create_texture(&wgpu::TextureDescriptor {
                label: Some("viewport (window device)"),
                size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                // The bytes are sRGB-encoded; egui-wgpu wants them as plain unorm.
                format: wgpu::TextureFormat::Rgba8Unorm,
                // COPY_SRC: tests and screenshots read it back.
                usage: wgpu::TextureUsages::TEXTURE_BINDING
                    | wgpu::TextureUsages::COPY_DST
                    | wgpu::TextureUsages::COPY_SRC,
                view_formats: &[],
            }));
        }
        let texture = self.texture.as_ref()?;
        queue.write_texture(
            texture.as_image_copy(),
            &bytes,
            wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(staging.padded_bytes_per_row),
                rows_per_image: Some(height),
            },
            wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
        );
        drop(bytes);
        staging.buffer.unmap();
        staging.state.store(IDLE, Ordering::Release);
        new_texture.then_some(texture)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::{CreateKind, Editor, EditorCommand};
    use crate::gui::redraw::SubmittedWork;

    /// A second device on the adapter `renderer` runs on, as the window gets one.
    fn window_device(renderer: &renderer::Renderer) -> (wgpu::Device, wgpu::Queue) {
        let info = renderer.gpu.adapter.get_info();
        let adapters = pollster::block_on(renderer.gpu.instance.enumerate_adapters(wgpu::Backends::all()));
        let adapter = adapters
            .into_iter()
            .find(|a| {
                let other = a.get_info();
                (other.name.as_str(), other.backend) == (info.name.as_str(), info.backend)
            })
            .expect("the renderer's adapter is listed");
        pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor::default())).expect("a window device")
    }

    #[test]
    fn a_frame_copied_to_the_window_device_matches_the_renderers_output() {
        let Some(renderer) = renderer::headless::test_renderer(false) else { return };
        let (device, queue) = window_device(&renderer);
        let mut ed = Editor::new(renderer);
        ed.execute(EditorCommand::Create { kind: CreateKind::Cube, parent: None, position: Some([0.0, 0.5, 0.0]) })
            .expect("cube");
        ed.sync_now();
        ed.frame_all();
        ed.frame((96, 64)).expect("frame");
        let renderer = ed.renderer_mut().expect("a renderer");
        let expected = renderer.read_output().expect("the renderer's image");
        let mut mirror = ViewportMirror::default();
        let output = renderer.output_texture().expect("an output");
        let mut encoder = renderer.gpu.device.create_command_encoder(&wgpu::CommandEncoderDescriptor::default());
        mirror.record_copy(&renderer.gpu.device, &mut encoder, output);
        assert!(mirror.copying());
        renderer.gpu.queue.submit([encoder.finish()]);
        mirror.start_map();
        assert!(mirror.take_frame(&device, &queue).is_none(), "nothing to show before the copy has arrived");
        let _ = renderer.gpu.device.poll(wgpu::PollType::wait_indefinitely());
        assert!(!mirror.copying());
        let texture = mirror.take_frame(&device, &queue).expect("a new window texture").clone();
        let shown = renderer::headless::read_texture(&device, &queue, &texture).expect("window readback");
        assert_eq!(shown.dimensions(), (96, 64));
        assert!(shown.as_raw() == expected.as_raw(), "the window shows exactly the rendered pixels");
        assert!(expected.pixels().any(|p| p.0 != expected.get_pixel(0, 0).0), "the frame is not blank");
        assert!(mirror.take_frame(&device, &queue).is_none(), "one frame is written once");
    }

    /// A compute dispatch that keeps the renderer's device busy for a good fraction of a second
    /// on lavapipe (a dependent chain of multiply-adds).
    fn submit_slow_work(device: &wgpu::Device, queue: &wgpu::Queue) {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("slow"),
            source: wgpu::ShaderSource::Wgsl(
                "@group(0) @binding(0) var<storage, read_write> out: array<f32>;
                 @compute @workgroup_size(1) fn main() {
                     var x = out[0];
                     for (var i = 0u; i < 300000000u; i++) { x = x * 0.9999 + out[1]; }
                     out[0] = x;
                 }"
                .into(),
            ),
        });
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("slow"),
            layout: None,
            module: &module,
            entry_point: Some("main"),
            compilation_options: Default::default(),
            cache: None,
        });
        let buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("slow"),
            size: 16,
            usage: wgpu::BufferUsages::STORAGE,
            mapped_at_creation: false,
        });
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("slow"),
            layout: &pipeline.get_bind_group_layout(0),
            entries: &[wgpu::BindGroupEntry { binding: 0, resource: buffer.as_entire_binding() }],
        });
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("slow") });
        {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor::default());
            pass.set_pipeline(&pipeline);
            pass.set_bind_group(0, &bind_group, &[]);
            pass.dispatch_workgroups(1, 1, 1);
        }
        queue.submit([encoder.finish()]);
    }

    /// A window-sized paint: a cleared render target, as egui's pass is.
    fn submit_paint(device: &wgpu::Device, queue: &wgpu::Queue) {
        let target = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("window"),
            size: wgpu::Extent3d { width: 320, height: 200, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Rgba8Unorm,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
            view_formats: &[],
        });
        let view = target.create_view(&wgpu::TextureViewDescriptor::default());
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("paint") });
        drop(encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("paint"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations { load: wgpu::LoadOp::Clear(wgpu::Color::BLACK), store: wgpu::StoreOp::Store },
            })],
            ..Default::default()
        }));
        queue.submit([encoder.finish()]);
    }

    #[test]
    fn the_window_paints_while_a_slow_viewport_frame_runs_on_the_renderers_device() {
        let Some(renderer) = renderer::headless::test_renderer(false) else { return };
        let (device, queue) = window_device(&renderer);
        let (render_device, render_queue) = (&renderer.gpu.device, &renderer.gpu.queue);
        let (mut viewport, mut window) = (SubmittedWork::default(), SubmittedWork::default());
        submit_slow_work(render_device, render_queue);
        viewport.submitted(render_queue);
        for _ in 0..3 {
            submit_paint(&device, &queue);
            window.submitted(&queue);
            let _ = device.poll(wgpu::PollType::wait_indefinitely());
        }
        let _ = render_device.poll(wgpu::PollType::Poll);
        assert_eq!(window.in_flight(), 0, "three window paints finished");
        assert_eq!(viewport.in_flight(), 1, "while the viewport's work still runs");
        let _ = render_device.poll(wgpu::PollType::wait_indefinitely());
        assert_eq!(viewport.in_flight(), 0);
    }

    #[test]
    fn vulkan_cpu_adapters_get_a_window_device_of_their_own() {
        let adapter = wgpu::AdapterInfo::new;
        let (lavapipe, gpu) = (
            adapter(wgpu::DeviceType::Cpu, wgpu::Backend::Vulkan),
            adapter(wgpu::DeviceType::DiscreteGpu, wgpu::Backend::Vulkan),
        );
        assert_eq!(DeviceSharing::choose(&lavapipe, None), DeviceSharing::Separate);
        assert_eq!(DeviceSharing::choose(&gpu, None), DeviceSharing::Shared);
        assert_eq!(
            DeviceSharing::choose(&adapter(wgpu::DeviceType::Cpu, wgpu::Backend::Gl), None),
            DeviceSharing::Shared
        );
        assert_eq!(DeviceSharing::choose(&lavapipe, Some("shared")), DeviceSharing::Shared);
        assert_eq!(DeviceSharing::choose(&gpu, Some("separate")), DeviceSharing::Separate);
        assert_eq!(DeviceSharing::choose(&lavapipe, Some("both")), DeviceSharing::Separate);
    }

    #[test]
    fn a_ready_frame_is_taken_before_the_next_copy_is_recorded() {
        let Some(renderer) = renderer::headless::test_renderer(false) else { return };
        let (device, queue) = window_device(&renderer);
        let mut ed = Editor::new(renderer);
        ed.frame((32, 32)).expect("frame");
        let renderer = ed.renderer_mut().expect("a renderer");
        let (rd, rq) = (renderer.gpu.device.clone(), renderer.gpu.queue.clone());
        let output = renderer.output_texture().expect("an output").clone();
        let mut mirror = ViewportMirror::default();
        let copy = |mirror: &mut ViewportMirror| {
            let mut encoder = rd.create_command_encoder(&wgpu::CommandEncoderDescriptor::default());
            mirror.record_copy(&rd, &mut encoder, &output);
            rq.submit([encoder.finish()]);
            mirror.start_map();
            let _ = rd.poll(wgpu::PollType::wait_indefinitely());
        };
        copy(&mut mirror);
        assert!(mirror.frame_ready() && !mirror.copying());
        // A second frame while the first waits mapped: no copy into the mapped buffer (that
        // failed validation and froze the viewport), and the ready frame is still there.
        copy(&mut mirror);
        assert_eq!(rd_errors(&ed), 0, "no validation error");
        assert!(mirror.frame_ready());
        assert!(mirror.take_frame(&device, &queue).is_some());
        assert!(!mirror.frame_ready());
        copy(&mut mirror);
        assert!(mirror.frame_ready(), "the next frame copies once the last was taken");
    }

    fn rd_errors(ed: &Editor) -> usize {
        ed.renderer().map_or(0, |r| r.gpu.error_count())
    }
}
