//! The renderer: owns the device context, the scene, the render graph and the profiler, and
//! turns one `render` call into flush, prepare, record, submit and statistics.

use std::collections::VecDeque;
use std::time::Instant;

use crate::ObjectId;
use crate::ao::{AoSettings, GpuAo};
use crate::camera::{Camera, frustum_planes};
pub use crate::debug_view::DebugView;
use crate::device::{Capabilities, GpuContext, Tier};
use crate::frame::FrameResources;
use crate::gpu_types::{GpuAtmosphere, GpuFrame, GpuShadow};
use crate::graph::{GraphError, PassTiming, RenderGraph, RenderPass, TargetDesc};
use crate::occlusion::GpuOcclusion;
use crate::passes::{
    self, DEPTH_FORMAT, GBUFFER_FORMATS, HDR_FORMAT, OUTPUT_FORMAT, cull::CullPass, depth_prepass::DepthPrepass,
    gbuffer::GBufferPass, gtao::GtaoPass, hiz::HizPass, ibl::IblPass, lighting::LightingPass, overlay::OverlayPass,
    picking::PICK_FORMAT, picking::PickingPass, shadow_atlas::ShadowAtlasPass, sky_lut::SkyLutPass,
    tonemap::TonemapPass, transparent::TransparentPass,
};
use crate::picking::{PickReadback, PickResult};
use crate::scene::{Scene, SceneLimits, SceneMemory};
use crate::shader::ShaderSource;
use crate::shader_library::ShaderLibrary;
use crate::shadow::{self, ShadowSettings};
use crate::sky::{self, SkySettings};

/// How many frames of pass timings are kept.
pub const TIMING_HISTORY: usize = 300;

/// Environment of the frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderSettings {
    /// Linear radiance of the sky hemisphere (and the background).
    pub ambient_sky: glam::Vec3,
    pub ambient_ground: glam::Vec3,
    pub debug_view: DebugView,
    /// Cascaded shadows of the first shadow-casting directional light.
    pub shadows: ShadowSettings,
    /// Physically based sky of the sun (the first shadow-casting directional light).
    pub sky: SkySettings,
    /// Multiplier of the ambient light: image-based from the sky, or the hemisphere colours
    /// when the sky is off.
    pub ambient_intensity: f32,
    /// Screen-space ambient occlusion (GTAO) of the ambient and image-based light.
    pub ao: AoSettings,
    /// Two-phase Hi-Z occlusion culling of the camera's view (the `hiz` and `occlusion_cull`
    /// passes must be enabled too; shadow cascades are always culled by frustum only).
    pub occlusion_culling: bool,
    /// Benchmark baseline: cull on the CPU and draw each visible instance with its own call.
    pub cpu_driven: bool,
    /// The editor's ground grid, depth-tested over the output (off for headless renders).
    pub grid: bool,
    /// Exposure override, tonemapper, output encoding, flat background, anti-aliasing.
    pub display: crate::output::DisplaySettings,
    /// Camera overrides: vertical field of view, near and far planes.
    pub view: crate::output::ViewSettings,
}

impl Default for RenderSettings {
    fn default() -> Self {
        Self {
            cpu_driven: false,
            grid: false,
            ambient_sky: glam::Vec3::new(0.32, 0.45, 0.7) * 0.4,
            ambient_ground: glam::Vec3::new(0.2, 0.17, 0.14) * 0.3,
            debug_view: DebugView::Lit,
            shadows: ShadowSettings::default(),
            sky: SkySettings::default(),
            ambient_intensity: 1.0,
            display: crate::output::DisplaySettings::default(),
            view: crate::output::ViewSettings::default(),
            ao: AoSettings::default(),
            occlusion_culling: true,
        }
    }
}

/// When a frame of the timing history started on the CPU and when its results (GPU times)
/// were taken in: its GPU work ran between the two.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FrameSpan {
    pub started: Instant,
    pub results_at: Instant,
}

impl FrameSpan {
    /// Milliseconds from the frame's start to its results.
    pub fn wall_ms(&self) -> f64 {
        self.results_at.saturating_duration_since(self.started).as_secs_f64() * 1e3
    }
}

/// Statistics of the latest frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FrameStats {
    pub frame: u64,
    /// Bytes written to GPU buffers and textures for this frame (scene flush and inserts).
    pub bytes_uploaded: u64,
    /// Number of `write_buffer` calls of the flush.
    pub upload_writes: u32,
    /// Active instances (object sections) in the scene.
    pub instances: u32,
    /// Visible instances after GPU culling (from the newest readback; may lag a few frames).
    pub visible_instances: u32,
    /// Instances inside the frustum that Hi-Z occlusion culling did not draw (same readback).
    pub occlusion_culled: u32,
    /// Non-empty draw commands after culling (from the same readback).
    pub draw_commands: u32,
    /// Indirect draw calls the CPU recorded (2 per geometry pass, whatever the scene).
    pub draw_calls: u32,
    pub cpu_frame_ms_x1000: u64,
    /// CPU time of the scene flush (dirty-range uploads), microseconds.
    pub flush_us: u64,
    /// CPU time of preparing and recording every pass, microseconds.
    pub encode_us: u64,
    /// CPU time of finishing, submitting and collecting results, microseconds.
    pub submit_us: u64,
}

impl FrameStats {
    pub fn cpu_frame_ms(&self) -> f64 {
        self.cpu_frame_ms_x1000 as f64 / 1000.0
    }
}

#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    #[error(transparent)]
    Graph(#[from] GraphError),
    #[error("invalid viewport size {0}x{1}")]
    Size(u32, u32),
    #[error("reading back the frame failed: {0}")]
    Readback(String),
}

pub struct Renderer {
    pub gpu: GpuContext,
    pub scene: Scene,
    pub settings: RenderSettings,
    graph: RenderGraph,
    frame: FrameResources,
    profiler: wgpu_profiler::GpuProfiler,
    shaders: ShaderLibrary,
    stats: FrameStats,
    timings: VecDeque<Vec<PassTiming>>,
    /// When each frame of `timings` started and when its results arrived, same order.
    timing_spans: VecDeque<FrameSpan>,
    pending_gpu: VecDeque<(u64, Instant, Vec<PassTiming>)>,
    frame_index: u64,
    /// Whether the temporal effects of an unchanged view still change the image.
    convergence: crate::convergence::Convergence,
    last_uniform: Option<GpuFrame>,
    last_shadow: Option<(GpuShadow, [GpuFrame; shadow::CASCADES], u64)>,
    last_atmosphere: Option<GpuAtmosphere>,
    pick: PickReadback,
    last_display: Option<crate::output::GpuDisplay>,
    /// The camera's `clip_from_world` of the previous frame (temporal reprojection).
    prev_clip_from_world: Option<glam::Mat4>,
    /// What the scene may allocate (the device's limits, or lower caps asked for).
    scene_limits: SceneLimits,
}

fn default_graph() -> Result<RenderGraph, GraphError> {
    let sampled = wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING;
    let mut targets = vec![
        TargetDesc { name: "depth", format: DEPTH_FORMAT, usage: sampled, view_format: None },
        TargetDesc { name: "hdr", format: HDR_FORMAT, usage: sampled, view_format: None },
        TargetDesc {
            name: "output",
            format: OUTPUT_FORMAT,
            usage: sampled | wgpu::TextureUsages::COPY_SRC,
            view_format: Some(wgpu::TextureFormat::Rgba8Unorm),
        },
    ];
    for (name, format) in passes::gbuffer::GBUFFER_TARGETS.iter().zip(GBUFFER_FORMATS) {
        targets.push(TargetDesc { name, format, usage: sampled, view_format: None });
    }
    targets.push(TargetDesc {
        name: "pick_id",
        format: PICK_FORMAT,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        view_format: None,
    });
    targets.push(TargetDesc { name: "ao", format: passes::gtao::AO_FORMAT, usage: sampled, view_format: None });
    let passes: Vec<Box<dyn RenderPass>> = vec![
        Box::new(CullPass::shadow_cascades()),
        Box::new(ShadowAtlasPass::default()),
        Box::new(SkyLutPass::default()),
        Box::new(IblPass::default()),
        Box::new(CullPass::default()),
        Box::new(DepthPrepass::default()),
        Box::new(HizPass::default()),
        Box::new(CullPass::occlusion_late()),
        Box::new(GBufferPass::default()),
        Box::new(PickingPass::default()),
        Box::new(GtaoPass::default()),
        Box::new(LightingPass::default()),
        Box::new(TonemapPass::default()),
        Box::new(OverlayPass::default()),
        Box::new(TransparentPass::default()),
    ];
    RenderGraph::new(passes, targets)
}

impl Renderer {
    pub fn new(gpu: GpuContext) -> Result<Self, RenderError> {
        let limits = SceneLimits::of_device(&gpu.device);
        Self::with_scene_limits(gpu, limits)
    }

    /// A renderer whose scene allocates within `limits` (a memory budget, or a test that
    /// reaches the caps cheaply); each cap is lowered to the device's, never raised.
    pub fn with_scene_limits(gpu: GpuContext, limits: SceneLimits) -> Result<Self, RenderError> {
        let scene_limits = SceneLimits::of_device(&gpu.device).min(limits);
        let scene = Scene::new(&gpu.device, &gpu.queue, gpu.caps.bindless_textures, scene_limits);
        let frame = FrameResources::new(&gpu.device);
        let profiler = wgpu_profiler::GpuProfiler::new(&gpu.device, wgpu_profiler::GpuProfilerSettings::default())
            .map_err(|e| RenderError::Readback(format!("profiler: {e}")))?;
        Ok(Self {
            scene,
            settings: RenderSettings::default(),
            graph: default_graph()?,
            frame,
            profiler,
            shaders: ShaderLibrary::new(ShaderSource::from_env_or_source_tree(), crate::graph::tier_defines(&gpu.caps)),
            stats: FrameStats::default(),
            timings: VecDeque::new(),
            timing_spans: VecDeque::new(),
            pending_gpu: VecDeque::new(),
            frame_index: 0,
            convergence: crate::convergence::Convergence::default(),
            last_uniform: None,
            last_shadow: None,
            last_atmosphere: None,
            pick: PickReadback::new(&gpu.device),
            last_display: None,
            prev_clip_from_world: None,
            scene_limits,
            gpu,
        })
    }

    /// Drops every mesh, texture, material, object and light, keeping the device (so a
    /// window's surface and egui stay valid). Pipelines and bind groups are rebuilt.
    pub fn clear_scene(&mut self) -> Result<(), RenderError> {
        self.scene = Scene::new(&self.gpu.device, &self.gpu.queue, self.gpu.caps.bindless_textures, self.scene_limits);
        self.graph = default_graph()?;
        self.frame = FrameResources::new(&self.gpu.device);
        self.last_uniform = None;
        self.last_shadow = None;
        self.last_atmosphere = None;
        self.last_display = None;
        self.prev_clip_from_world = None;
        // A pick in flight names a slot of the old scene: drop it with its readback buffers.
        self.pick = PickReadback::new(&self.gpu.device);
        Ok(())
    }

    /// Reads shaders from `source` from now on (pipelines are rebuilt; hot reload is off until
    /// [`ShaderLibrary::enable_hot_reload`]).
    pub fn set_shader_source(&mut self, source: ShaderSource) -> Result<(), RenderError> {
        self.shaders = ShaderLibrary::new(source, crate::graph::tier_defines(&self.gpu.caps));
        self.graph = default_graph()?;
        Ok(())
    }

    /// The shaders: states for a Shaders panel, hot reload, forced reloads.
    pub fn shaders(&self) -> &ShaderLibrary {
        &self.shaders
    }

    pub fn shaders_mut(&mut self) -> &mut ShaderLibrary {
        &mut self.shaders
    }

    pub fn caps(&self) -> &Capabilities {
        &self.gpu.caps
    }

    /// GPU memory the scene holds (pools, tables and material textures).
    pub fn scene_memory(&self) -> SceneMemory {
        self.scene.memory()
    }

    pub fn tier(&self) -> Tier {
        self.gpu.caps.tier
    }

    /// Passes in order: (name, enabled, may be disabled).
    pub fn passes(&self) -> Vec<(&'static str, bool, bool)> {
        self.graph.passes()
    }

    pub fn set_pass_enabled(&mut self, name: &str, enabled: bool) -> Result<(), GraphError> {
        self.graph.set_enabled(name, enabled)
    }

    pub fn stats(&self) -> FrameStats {
        self.stats
    }

    /// Per-pass timings of the last frames, oldest first. GPU times fill in a few frames late.
    pub fn pass_timings(&self) -> &VecDeque<Vec<PassTiming>> {
        &self.timings
    }

    /// When each frame of [`Self::pass_timings`] started and its results arrived, same order:
    /// wall times between frames, and a bound no real GPU time of the frame can exceed.
    pub fn pass_timing_spans(&self) -> &VecDeque<FrameSpan> {
        &self.timing_spans
    }

    /// Whether rendering the same view again would still change the image (temporal ambient
    /// occlusion converging, occlusion culling catching up after a change). A window renders
    /// while this is true and may sleep once it is false.
    pub fn needs_more_frames(&self) -> bool {
        self.convergence.needs_more_frames()
    }

    /// Whether results of submitted frames (culling stats, GPU times, a pick) are still on
    /// their way; [`Self::poll_results`] takes them in without rendering.
    pub fn results_pending(&self) -> bool {
        self.frame.stats_in_flight()
            || (self.gpu.caps.timestamps && !self.pending_gpu.is_empty())
            || self.pick.pending()
    }

    /// Takes in the results that have arrived (never blocks); true when new stats or GPU times
    /// came in (a panel showing them should draw again).
    pub fn poll_results(&mut self) -> bool {
        let _ = self.gpu.device.poll(wgpu::PollType::Poll);
        let (stats, pending) = (self.stats, self.pending_gpu.len());
        self.collect_results(None);
        self.stats != stats || self.pending_gpu.len() < pending
    }

    /// The sRGB output texture of the last frame (create a `Rgba8Unorm` view of it for egui).
    pub fn output_texture(&self) -> Option<&wgpu::Texture> {
        (self.graph.targets.size != (0, 0)).then(|| &self.graph.targets.get("output").texture)
    }

    fn frame_uniform(&self, camera: &Camera, size: (u32, u32)) -> GpuFrame {
        let aspect = size.0 as f32 / size.1 as f32;
        let clip_from_world = camera.clip_from_world(aspect);
        let planes = frustum_planes(clip_from_world);
        let (hidden, solo) = (self.scene.hidden_groups(), self.scene.solo_groups());
        let s = &self.settings;
        GpuFrame {
            clip_from_world: clip_from_world.to_cols_array_2d(),
            world_from_clip: clip_from_world.inverse().to_cols_array_2d(),
            camera_position: camera.position.extend(camera.exposure()).into(),
            frustum_planes: planes.map(Into::into),
            viewport: [size.0 as f32, size.1 as f32, 1.0 / size.0 as f32, 1.0 / size.1 as f32],
            counts: [hidden as u32, (hidden >> 32) as u32, self.scene.instance_slots(), self.scene.light_count()],
            ambient_sky: s.ambient_sky.extend(s.ambient_intensity.max(0.0)).into(),
            ambient_ground: s.ambient_ground.extend(1.0).into(),
            debug: [
                s.debug_view.shader_index(),
                u32::from(self.gpu.caps.bindless_textures),
                // The culling shader and the draws must agree on where double-sided commands start.
                self.frame.section_capacity,
                // The projection (`view_is_orthographic` in camera.inc.wgsl): 1 orthographic.
                u32::from(camera.orthographic_half_height_m().is_some()),
            ],
            solo: [solo as u32, (solo >> 32) as u32, u32::from(solo != 0), 0],
        }
    }

    /// Renders one frame into the output target at `size`.
    pub fn render(&mut self, camera: &Camera, size: (u32, u32)) -> Result<FrameStats, RenderError> {
        self.render_then(camera, size, |_, _| {})
    }

    /// Like [`Self::render`], with `after` recording more commands into the frame's own
    /// encoder once every pass has run (given the output texture): a copy of the image that
    /// runs in the same submission, never queued behind it (on lavapipe a second submission
    /// waits in `vkQueueSubmit` for the first to finish).
    pub fn render_then(
        &mut self,
        camera: &Camera,
        size: (u32, u32),
        after: impl FnOnce(&mut wgpu::CommandEncoder, &wgpu::Texture),
    ) -> Result<FrameStats, RenderError> {
        let max = self.gpu.device.limits().max_texture_dimension_2d;
        if size.0 == 0 || size.1 == 0 || size.0 > max || size.1 > max {
            return Err(RenderError::Size(size.0, size.1));
        }
        let start = Instant::now();
        // Reloaded shaders are validated already; the passes rebuild their pipelines below.
        self.shaders.poll();
        let camera = &self.settings.view.apply(camera, &self.settings.display);
        self.frame_index += 1;
        let device = self.gpu.device.clone();
        let queue = self.gpu.queue.clone();
        let upload = self.scene.flush();
        let flushed = Instant::now();
        self.frame.ensure_capacity(&device, self.scene.instance_slots(), self.scene.section_capacity());
        let draw_base_bytes = self.frame.ensure_draw_bases(&device, !self.gpu.caps.indirect_first_instance);
        // Before the uniforms that remember the frame generation.
        self.frame.ensure_hiz(&device, size);
        self.graph.resize(&device, size);
        let uniform = self.frame_uniform(camera, size);
        let mut cpu_bytes = 0;
        if self.settings.cpu_driven {
            let mut draws = self.frame.cpu_draws.take().unwrap_or_default();
            let clip_from_world = camera.clip_from_world(size.0 as f32 / size.1 as f32);
            crate::baseline::cpu_cull(&self.scene, clip_from_world, &mut draws);
            queue.write_buffer(&self.frame.visible_instances, 0, bytemuck::cast_slice(&draws.visible));
            cpu_bytes = draws.visible.len() as u64 * 4;
            self.frame.cpu_draws = Some(draws);
        } else {
            self.frame.cpu_draws = None;
        }
        let mut uniform_bytes = cpu_bytes;
        if self.last_uniform.is_none_or(|last| bytemuck::bytes_of(&last) != bytemuck::bytes_of(&uniform)) {
            // Written only when the view, settings or hidden groups change.
            queue.write_buffer(&self.frame.frame_uniform, 0, bytemuck::bytes_of(&uniform));
            self.last_uniform = Some(uniform);
            uniform_bytes += std::mem::size_of::<GpuFrame>() as u64;
        }

        let mut uniform_writes = u32::from(uniform_bytes > 0);
        let display = crate::output::GpuDisplay::new(&self.settings.display);
        if self.last_display != Some(display) {
            queue.write_buffer(&self.frame.display_uniform, 0, bytemuck::bytes_of(&display));
            self.last_display = Some(display);
            uniform_bytes += std::mem::size_of::<crate::output::GpuDisplay>() as u64;
            uniform_writes += 1;
        }
        let list_generation = self.frame.transparent.generation;
        let list_bytes = self.frame.transparent.update(
            &device,
            &queue,
            &self.scene,
            camera.position,
            camera.orthographic_half_height_m().map(|_| camera.forward()),
        );
        if self.frame.transparent.generation != list_generation {
            // The list buffer was replaced: bind groups that read it are rebuilt.
            self.frame.generation += 1;
        }
        uniform_bytes += list_bytes;
        uniform_writes += u32::from(list_bytes > 0);
        let (mut shadow_bytes, mut shadow_writes) = self.write_shadow_uniforms(camera, size);
        if self.write_atmosphere_uniform(camera) {
            shadow_bytes += std::mem::size_of::<GpuAtmosphere>() as u64;
            shadow_writes += 1;
        }
        let clip_from_world = camera.clip_from_world(size.0 as f32 / size.1 as f32);
        let prev_clip_from_world = self.prev_clip_from_world.replace(clip_from_world).unwrap_or(clip_from_world);
        let ao_enabled = self.settings.ao.enabled && self.graph.is_enabled("gtao");
        let ao_written =
            self.frame.ao.update(&queue, &self.settings.ao, ao_enabled, camera, size, prev_clip_from_world);
        if ao_written {
            shadow_bytes += std::mem::size_of::<GpuAo>() as u64;
            shadow_writes += 1;
        }
        let graph = &self.graph;
        let occlusion = self.settings.occlusion_culling
            && !self.settings.cpu_driven
            && ["depth_prepass", "hiz", "occlusion_cull"].iter().all(|p| graph.is_enabled(p));
        if self.frame.hiz.update(&queue, occlusion, prev_clip_from_world) {
            shadow_bytes += std::mem::size_of::<GpuOcclusion>() as u64;
            shadow_writes += 1;
        }

        // A request while the picking pass is off is dropped (answered by nothing).
        self.frame.pick_pixel = self.pick.take_for_frame(size).filter(|_| self.graph.is_enabled("picking"));
        self.frame.grid = self.settings.grid && self.graph.is_enabled("overlay");

        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("frame") });
        let timings = self.graph.run(
            &device,
            &queue,
            &self.gpu.caps,
            &self.scene,
            &self.frame,
            &self.shaders,
            &mut encoder,
            &self.profiler,
        );
        let encoded = Instant::now();
        let readback = self.frame.record_stats_copy(&mut encoder);
        if let Some(pixel) = self.frame.pick_pixel {
            self.pick.record_copy(&mut encoder, &self.graph.targets.get("pick_id").texture, pixel);
            self.scene.pick_slot_owners.begin();
        }
        self.profiler.resolve_queries(&mut encoder);
        after(&mut encoder, &self.graph.targets.get("output").texture);
        queue.submit([encoder.finish()]);
        self.frame.after_submit(readback);
        self.pick.after_submit();
        if let Err(e) = self.profiler.end_frame() {
            log::debug!("profiler: {e}");
        }
        let _ = device.poll(wgpu::PollType::Poll);
        self.collect_results(Some((start, timings)));

        self.stats.frame = self.frame_index;
        // The draw bases are filled when created (the buffer grew): one upload.
        self.stats.bytes_uploaded = upload.bytes + uniform_bytes + shadow_bytes + draw_base_bytes;
        // A moved view (the occlusion uniform holds the previous view), new GTAO settings or size,
        // or a changed scene restart the temporal accumulation.
        let settle = crate::convergence::frames_to_settle(ao_enabled && self.settings.ao.temporal, occlusion);
        let view_moved = prev_clip_from_world != clip_from_world;
        self.convergence.frame_rendered(view_moved || ao_written || upload.bytes > 0, settle);
        log::debug!(
            "frame {}: uploaded scene {} B, uniforms {uniform_bytes} B, shadows and GTAO {shadow_bytes} B, draw bases {draw_base_bytes} B",
            self.frame_index,
            upload.bytes
        );
        self.stats.upload_writes = upload.writes + uniform_writes + shadow_writes + u32::from(draw_base_bytes > 0);
        self.stats.instances = self.scene.instance_count();
        // Per geometry pass (depth prepass, G-buffer): one indirect draw per draw list (the two
        // triangle lists, and lines and points where the scene has any); per shadow cascade
        // the triangle lists. Without an indirect first instance, one per non-empty bucket.
        let shadow_views = if self.frame.shadows { shadow::CASCADES as u32 } else { 0 };
        let per_view = |lists: usize| {
            if self.gpu.caps.indirect_first_instance {
                crate::passes::drawn_lists(&self.scene, lists).count() as u32
            } else {
                crate::passes::bucket_draws::bucket_draw_count(&self.scene, &self.frame, lists)
            }
        };
        self.stats.draw_calls =
            2 * per_view(crate::frame::DRAW_LISTS) + shadow_views * per_view(crate::frame::TRIANGLE_LISTS);
        let end = Instant::now();
        self.stats.cpu_frame_ms_x1000 = (end.duration_since(start).as_secs_f64() * 1e6) as u64;
        self.stats.flush_us = flushed.duration_since(start).as_micros() as u64;
        self.stats.encode_us = encoded.duration_since(flushed).as_micros() as u64;
        self.stats.submit_us = end.duration_since(encoded).as_micros() as u64;
        Ok(self.stats)
    }

    /// Fits the cascades and writes their culling uniforms and the lighting's shadow uniform
    /// when they changed; returns the bytes and the number of writes.
    fn write_shadow_uniforms(&mut self, camera: &Camera, size: (u32, u32)) -> (u64, u32) {
        let settings = self.settings.shadows;
        let max = self.gpu.device.limits().max_texture_dimension_2d;
        let map_size = settings.map_size_px.clamp(16, max);
        self.frame.ensure_shadow_atlas(&self.gpu.device, map_size);
        let light =
            self.scene.shadow_casting_light().filter(|_| settings.enabled && self.graph.is_enabled("shadow_atlas"));
        self.frame.shadows = light.is_some();
        let aspect = size.0 as f32 / size.1 as f32;
        let direction = light.map_or(glam::Vec3::NEG_Y, |(_, d)| d);
        let settings = ShadowSettings { map_size_px: map_size, ..settings };
        let cascades = shadow::fit_cascades(camera, aspect, direction, &settings);
        // Only the matrices and planes: hidden groups and counts are read from the camera's
        // frame, so hiding a group stays one uniform write.
        let views = cascades.map(|c| {
            let mut view: GpuFrame = bytemuck::Zeroable::zeroed();
            view.clip_from_world = c.light_clip_from_world.to_cols_array_2d();
            view.world_from_clip = c.light_clip_from_world.inverse().to_cols_array_2d();
            view.frustum_planes = shadow::cascade_planes(&c).map(Into::into);
            if light.is_none() {
                // Nothing is drawn: an empty frustum culls everything.
                view.frustum_planes[0] = [0.0, 0.0, 0.0, -1.0];
            }
            view
        });
        let uniform = shadow::shadow_uniform(&cascades, camera, &settings, light.map(|(i, _)| i));
        // The frame generation changes when the cascade buffers are replaced.
        let new = (uniform, views, self.frame.generation);
        if self.last_shadow.as_ref().is_some_and(|last| {
            last.2 == new.2
                && bytemuck::bytes_of(&last.0) == bytemuck::bytes_of(&new.0)
                && bytemuck::cast_slice::<GpuFrame, u8>(&last.1) == bytemuck::cast_slice::<GpuFrame, u8>(&new.1)
        }) {
            return (0, 0);
        }
        let queue = &self.gpu.queue;
        queue.write_buffer(&self.frame.shadow_uniform, 0, bytemuck::bytes_of(&new.0));
        for (buffer, view) in self.frame.cascades.uniforms.iter().zip(&new.1) {
            queue.write_buffer(buffer, 0, bytemuck::bytes_of(view));
        }
        let cull = crate::frame::GpuCascadeCull {
            planes: new.1.map(|view| view.frustum_planes),
            strides: self.frame.cascades.strides(),
        };
        queue.write_buffer(&self.frame.cascades.cull_uniform, 0, bytemuck::bytes_of(&cull));
        self.last_shadow = Some(new);
        let bytes = std::mem::size_of::<GpuShadow>()
            + shadow::CASCADES * std::mem::size_of::<GpuFrame>()
            + std::mem::size_of::<crate::frame::GpuCascadeCull>();
        (bytes as u64, 2 + shadow::CASCADES as u32)
    }

    /// Writes the atmosphere uniform when the sun or the sky settings changed and bumps the
    /// sky version so the LUTs are rebuilt; returns whether it wrote.
    fn write_atmosphere_uniform(&mut self, camera: &Camera) -> bool {
        let sun = self.scene.sun_light().map_or_else(sky::Sun::default, |(i, d, lux)| sky::Sun {
            direction: d,
            illuminance_lux: lux,
            light_index: Some(i),
        });
        let enabled = self.settings.sky.enabled && self.graph.is_enabled("sky_lut");
        // Image-based ambient needs the maps: without the pass the hemisphere is used.
        let image_based = enabled && self.graph.is_enabled("ibl");
        let mut uniform = sky::atmosphere_uniform(&self.settings.sky, enabled, &sun, camera.position.y);
        uniform.config[2] = u32::from(image_based);
        if self.last_atmosphere.is_some_and(|last| bytemuck::bytes_of(&last) == bytemuck::bytes_of(&uniform)) {
            return false;
        }
        self.gpu.queue.write_buffer(&self.frame.sky.uniform, 0, bytemuck::bytes_of(&uniform));
        self.frame.sky.version += 1;
        self.last_atmosphere = Some(uniform);
        true
    }

    /// Takes in whatever results have arrived: culling stats and GPU pass times.
    fn collect_results(&mut self, timings: Option<(Instant, Vec<PassTiming>)>) {
        if let Some(stats) = self.frame.poll_stats() {
            self.stats.visible_instances = stats.visible_instances;
            self.stats.occlusion_culled = stats.occlusion_culled;
            self.stats.draw_commands =
                stats.single_sided_draws + stats.double_sided_draws + stats.line_draws + stats.point_draws;
        }
        if let Some(cpu) = &self.frame.cpu_draws {
            // The baseline culled on the CPU: its counts are known now.
            self.stats.visible_instances = cpu.visible.len() as u32;
            self.stats.occlusion_culled = 0;
            self.stats.draw_commands = cpu.visible.len() as u32;
        }
        if let Some((start, timings)) = timings {
            self.pending_gpu.push_back((self.frame_index, start, timings));
        }
        let period = self.gpu.queue.get_timestamp_period();
        while let Some(results) = self.profiler.process_finished_frame(period) {
            let Some((_, start, mut frame)) = self.pending_gpu.pop_front() else {
                break;
            };
            for timing in &mut frame {
                timing.gpu_ms = results
                    .iter()
                    .find(|r| r.label == timing.name)
                    .and_then(|r| r.time.as_ref())
                    .map(|t| (t.end - t.start) * 1e3);
            }
            self.push_timings(start, frame);
        }
        // Without timestamps nothing comes back from the profiler: keep CPU times flowing.
        let max_pending = if self.gpu.caps.timestamps { 8 } else { 0 };
        while self.pending_gpu.len() > max_pending {
            if let Some((_, start, frame)) = self.pending_gpu.pop_front() {
                self.push_timings(start, frame);
            }
        }
    }

    fn push_timings(&mut self, started: Instant, frame: Vec<PassTiming>) {
        self.timings.push_back(frame);
        self.timing_spans.push_back(FrameSpan { started, results_at: Instant::now() });
        while self.timings.len() > TIMING_HISTORY {
            self.timings.pop_front();
            self.timing_spans.pop_front();
        }
    }

    /// Blocks until the GPU is idle and every pending result (stats, timings) has arrived.
    /// Asks what is drawn at `pixel` (top-left origin, in the pixels of the frames rendered);
    /// the answer comes from [`Self::poll_pick`] after the next frame. The GPU picking pass
    /// runs only in frames that carry a request.
    pub fn request_pick(&mut self, pixel: [u32; 2]) {
        self.pick.request(pixel);
    }

    /// Whether a pick is waiting for a frame or for its readback (keep rendering until not).
    pub fn pick_pending(&self) -> bool {
        self.pick.pending()
    }

    /// The answer to the latest pick request once it has been read back; never blocks.
    pub fn poll_pick(&mut self) -> Option<PickResult> {
        let _ = self.gpu.device.poll(wgpu::PollType::Poll);
        let (pixel, id) = self.pick.poll()?;
        // The slot's owner in the pick frame, if it still exists: a slot released and reused
        // since never names the object that took it over.
        let scene = &self.scene;
        let object = id
            .checked_sub(1)
            .and_then(|slot| scene.pick_slot_owners.owner_then(slot, || scene.object_of_instance(slot)))
            .filter(|object| scene.object_transform(*object).is_ok());
        self.scene.pick_slot_owners.end();
        Some(PickResult { pixel, object })
    }

    /// Renders a frame with a pick at `pixel` and waits for the answer (tests, scripts).
    pub fn pick_now(
        &mut self,
        camera: &Camera,
        size: (u32, u32),
        pixel: [u32; 2],
    ) -> Result<Option<ObjectId>, RenderError> {
        // A pick of an earlier frame still in flight is answered first.
        while self.pick.pending() && self.poll_pick().is_none() {
            self.render(camera, size)?;
            self.wait_idle();
        }
        self.request_pick(pixel);
        self.render(camera, size)?;
        self.wait_idle();
        Ok(self.poll_pick().and_then(|r| r.object))
    }

    pub fn wait_idle(&mut self) {
        let _ = self.gpu.device.poll(wgpu::PollType::wait_indefinitely());
        self.collect_results(None);
    }

    /// Copies the last frame's output into an image (blocking).
    pub fn read_output(&mut self) -> Result<image::RgbaImage, RenderError> {
        let target = self.graph.targets.get("output");
        crate::headless::read_texture(&self.gpu.device, &self.gpu.queue, &target.texture).map_err(RenderError::Readback)
    }

    /// Renders one frame and reads it back.
    /// With `settings.display.antialiasing` it renders at twice the size and filters down.
    pub fn render_to_image(&mut self, camera: &Camera, size: (u32, u32)) -> Result<image::RgbaImage, RenderError> {
        let supersample = self.settings.display.antialiasing;
        self.render(camera, if supersample { (size.0 * 2, size.1 * 2) } else { size })?;
        let image = self.read_output()?;
        self.wait_idle();
        Ok(if supersample { crate::output::downsample_2x(&image) } else { image })
    }
}
