//! Per-view GPU resources shared by the passes: the frame uniform, the culling outputs
//! (per-bucket counts, visible-instance list, indirect commands and counts) of the camera and
//! of each shadow cascade, the shadow atlas, and an asynchronous readback of the culling stats.

use std::sync::Arc;
use std::sync::atomic::{AtomicU8, Ordering};

use crate::ao::AoResources;
use crate::environment::EnvironmentResources;
use crate::gpu_types::{GpuCullStats, GpuFrame, GpuShadow};
use crate::occlusion::HizResources;
use crate::shadow::CASCADES;
use crate::sky::SkyResources;

/// Bytes of one `DrawIndexedIndirect` command.
pub const DRAW_COMMAND_BYTES: u64 = 20;

/// Draw lists of the camera's commands, each drawn with its own pipeline: single-sided
/// triangles, double-sided triangles, lines, points. A bucket's command goes to exactly one
/// list ([`draw_list`]), so lines and points add no command, only the draws of their lists,
/// which are issued only while the scene holds such instances (`Scene::list_instances`).
pub const DRAW_LISTS: usize = 4;
/// The triangle lists: all that the shadow cascades draw (lines and points cast no shadow).
pub const TRIANGLE_LISTS: usize = 2;
/// Word of each list's command count in a view's draw counts (words 2 and 3 hold the
/// visible and the occlusion-culled instance counts; see `shaders/cull.wgsl`).
pub const LIST_COUNT_WORDS: [u64; DRAW_LISTS] = [0, 1, 4, 5];
/// Bytes of the camera's draw counts (`GpuCullStats`).
pub const DRAW_COUNTS_BYTES: u64 = 32;

/// The draw list of bucket `bucket` (`section * 2 + double_sided`) of a `topology` section:
/// its sidedness for triangles; lines and points have a list each (and sidedness 0).
pub fn draw_list(bucket: u32, topology: crate::assets::Topology) -> usize {
    match topology {
        crate::assets::Topology::Triangles => (bucket & 1) as usize,
        crate::assets::Topology::Lines => 2,
        crate::assets::Topology::Points => 3,
    }
}

/// Culling outputs of one view, borrowed: the camera's or a shadow cascade's.
#[derive(Clone, Copy)]
pub struct CullView<'a> {
    /// A `GpuFrame` whose `clip_from_world` and frustum planes are this view's.
    pub uniform: &'a wgpu::Buffer,
    pub bucket_counts: &'a wgpu::Buffer,
    pub visible_instances: &'a wgpu::Buffer,
    /// Where this view's visible list starts in `visible_instances`, bytes, and how long it is
    /// (`None`: to the end). The geometry passes bind just this run, so a command's first
    /// instance counts from the view's own list.
    pub visible_offset: u64,
    pub visible_size: Option<wgpu::BufferSize>,
    pub draw_commands: &'a wgpu::Buffer,
    pub draw_counts: &'a wgpu::Buffer,
    /// Where this view's commands start in `draw_commands`, bytes (cascades share one buffer).
    pub command_offset: u64,
    /// Where this view's counts (`LIST_COUNT_WORDS`) start in `draw_counts`, bytes.
    pub count_offset: u64,
}

impl CullView<'_> {
    /// This view's visible list as a binding (what the geometry passes read by instance).
    pub fn visible_binding(&self) -> wgpu::BindingResource<'_> {
        wgpu::BindingResource::Buffer(wgpu::BufferBinding {
            buffer: self.visible_instances,
            offset: self.visible_offset,
            size: self.visible_size,
        })
    }
}

/// The uniform of `cull_cascades`: every cascade's frustum planes, and where each cascade's
/// run sits in the shared buffers.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct GpuCascadeCull {
    /// Each cascade's six frustum planes.
    pub planes: [[[f32; 4]; 6]; CASCADES],
    /// Words between cascades' bucket counts, slots between their visible lists, section
    /// capacity, 0.
    pub strides: [u32; 4],
}

/// Culling buffers of the shadow cascades. All cascades are culled by one dispatch that reads
/// each instance once, so their outputs share buffers, one run per cascade: bucket counts
/// `[cascade][bucket]`, visible lists `[cascade][instance capacity]`, commands
/// `[cascade][sidedness][section]` and counts `[cascade][4]`. Each cascade keeps its own
/// `GpuFrame` for the draws.
pub struct CascadeBuffers {
    pub uniforms: Vec<wgpu::Buffer>,
    /// `GpuCascadeCull`, read by `cull_cascades`.
    pub cull_uniform: wgpu::Buffer,
    pub bucket_counts: wgpu::Buffer,
    pub visible_instances: wgpu::Buffer,
    pub draw_commands: wgpu::Buffer,
    pub draw_counts: wgpu::Buffer,
    pub instance_capacity: u32,
    pub section_capacity: u32,
}

impl CascadeBuffers {
    fn new(device: &wgpu::Device, instances: u32, sections: u32) -> Self {
        let cascades = CASCADES as u64;
        let uniform = |label, size| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        };
        Self {
            uniforms: (0..CASCADES)
                .map(|_| uniform("cascade frame uniform", std::mem::size_of::<GpuFrame>() as u64))
                .collect(),
            cull_uniform: uniform("cascade cull uniform", std::mem::size_of::<GpuCascadeCull>() as u64),
            bucket_counts: storage(
                device,
                "cascade bucket counts",
                cascades * u64::from(sections) * 2 * 4,
                wgpu::BufferUsages::empty(),
            ),
            visible_instances: storage(
                device,
                "cascade visible instances",
                cascades * u64::from(instances) * 4,
                wgpu::BufferUsages::empty(),
            ),
            draw_commands: storage(
                device,
                "cascade draw commands",
                cascades * u64::from(sections) * 2 * DRAW_COMMAND_BYTES,
                wgpu::BufferUsages::INDIRECT,
            ),
            draw_counts: storage(device, "cascade draw counts", cascades * 16, wgpu::BufferUsages::INDIRECT),
            instance_capacity: instances,
            section_capacity: sections,
        }
    }

    /// Cascade `index`'s view into the shared buffers.
    pub fn view(&self, index: usize) -> CullView<'_> {
        CullView {
            uniform: &self.uniforms[index],
            bucket_counts: &self.bucket_counts,
            visible_instances: &self.visible_instances,
            // Instance capacities are powers of two of at least 1024: the offset is aligned.
            visible_offset: index as u64 * u64::from(self.instance_capacity) * 4,
            visible_size: wgpu::BufferSize::new(u64::from(self.instance_capacity) * 4),
            draw_commands: &self.draw_commands,
            draw_counts: &self.draw_counts,
            command_offset: index as u64 * u64::from(self.section_capacity) * 2 * DRAW_COMMAND_BYTES,
            count_offset: index as u64 * 16,
        }
    }

    pub fn views(&self) -> Vec<CullView<'_>> {
        (0..CASCADES).map(|i| self.view(i)).collect()
    }

    /// `GpuCascadeCull::strides` for these buffers.
    pub fn strides(&self) -> [u32; 4] {
        [self.section_capacity * 2, self.instance_capacity, self.section_capacity, 0]
    }
}

/// The cascades' depth maps: one `Depth32Float` 2D array, one layer per cascade.
pub struct ShadowAtlas {
    pub texture: wgpu::Texture,
    /// All layers, for sampling.
    pub array_view: wgpu::TextureView,
    /// One view per layer, for drawing.
    pub layer_views: Vec<wgpu::TextureView>,
    pub size_px: u32,
}

impl ShadowAtlas {
    fn new(device: &wgpu::Device, size_px: u32) -> Self {
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("shadow atlas"),
            size: wgpu::Extent3d { width: size_px, height: size_px, depth_or_array_layers: CASCADES as u32 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Depth32Float,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        });
        let array_view = texture.create_view(&wgpu::TextureViewDescriptor {
            label: Some("shadow atlas array"),
            dimension: Some(wgpu::TextureViewDimension::D2Array),
            ..Default::default()
        });
        let layer_views = (0..CASCADES as u32)
            .map(|layer| {
                texture.create_view(&wgpu::TextureViewDescriptor {
                    label: Some("shadow cascade"),
                    dimension: Some(wgpu::TextureViewDimension::D2),
                    base_array_layer: layer,
                    array_layer_count: Some(1),
                    ..Default::default()
                })
            })
            .collect();
        Self { texture, array_view, layer_views, size_px }
    }
}

pub struct FrameResources {
    pub frame_uniform: wgpu::Buffer,
    pub bucket_counts: wgpu::Buffer,
    pub visible_instances: wgpu::Buffer,
    pub draw_commands: wgpu::Buffer,
    /// `GpuCullStats`: [single-sided draws, double-sided draws, visible instances, occlusion
    /// culled, line draws, point draws, 0, 0].
    pub draw_counts: wgpu::Buffer,
    pub instance_capacity: u32,
    pub section_capacity: u32,
    /// Culling outputs of the shadow cascades.
    pub cascades: CascadeBuffers,
    /// `GpuShadow` for the lighting pass.
    pub shadow_uniform: wgpu::Buffer,
    pub shadow_atlas: ShadowAtlas,
    /// The atmosphere uniform and the sky LUTs.
    pub sky: SkyResources,
    /// Image-based ambient maps made from the sky.
    pub environment: EnvironmentResources,
    /// The GTAO uniform and this frame's occlusion settings.
    pub ao: AoResources,
    /// The Hi-Z pyramid and the occlusion-culling list and uniforms.
    pub hiz: HizResources,
    /// Changes whenever a buffer or texture above is replaced.
    pub generation: u64,
    /// Set in the CPU-driven baseline: the main view's culling was done on the CPU.
    pub cpu_draws: Option<crate::baseline::CpuDraws>,
    /// This frame's pick request (viewport pixel); the picking pass runs only when set.
    pub pick_pixel: Option<[u32; 2]>,
    /// Whether the editor overlay (ground grid) is drawn over the output.
    pub grid: bool,
    /// Whether a light casts shadows this frame. Without one, `shadow_cull` and
    /// `shadow_atlas` record nothing: no instance is culled for cascades nobody samples.
    pub shadows: bool,
    /// `GpuDisplay` of the tonemap and transparent passes.
    pub display_uniform: wgpu::Buffer,
    /// Blended instances of this frame, back to front.
    pub transparent: crate::transparent::TransparentDraws,
    /// Names each bucket for the per-bucket draws of devices without an indirect first
    /// instance (slot 0 only elsewhere).
    pub draw_bases: crate::passes::bucket_draws::DrawBases,
    readback: StatsReadback,
}

fn storage(device: &wgpu::Device, label: &str, size: u64, extra: wgpu::BufferUsages) -> wgpu::Buffer {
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
            DRAW_COUNTS_BYTES,
            wgpu::BufferUsages::INDIRECT | wgpu::BufferUsages::COPY_SRC,
        );
        let mut this = Self {
            frame_uniform,
            bucket_counts: storage(device, "bucket counts", 16, wgpu::BufferUsages::empty()),
            visible_instances: storage(device, "visible instances", 16, wgpu::BufferUsages::empty()),
            draw_commands: storage(device, "draw commands", 16, wgpu::BufferUsages::INDIRECT),
            draw_counts,
            instance_capacity: 0,
            section_capacity: 0,
            cascades: CascadeBuffers::new(device, 0, 0),
            shadow_uniform: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("shadow uniform"),
                size: std::mem::size_of::<GpuShadow>() as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }),
            shadow_atlas: ShadowAtlas::new(device, 16),
            sky: SkyResources::new(device),
            environment: EnvironmentResources::new(device),
            ao: AoResources::new(device),
            hiz: HizResources::new(device),
            generation: 0,
            cpu_draws: None,
            pick_pixel: None,
            grid: false,
            shadows: false,
            display_uniform: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("display uniform"),
                size: std::mem::size_of::<crate::output::GpuDisplay>() as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }),
            transparent: crate::transparent::TransparentDraws::new(device),
            draw_bases: crate::passes::bucket_draws::DrawBases::new(device),
            readback: StatsReadback::new(device),
        };
        this.ensure_capacity(device, 1024, 64);
        this
    }

    /// Where indirect draws cannot start at an instance offset, names every bucket of the
    /// section capacity for the per-bucket draws; returns the bytes that took (0 unless grown).
    pub fn ensure_draw_bases(&mut self, device: &wgpu::Device, per_bucket_draws: bool) -> u64 {
        if !per_bucket_draws {
            return 0;
        }
        let bytes = self.draw_bases.ensure(device, 2 * self.section_capacity);
        if bytes > 0 {
            self.generation += 1;
        }
        bytes
    }

    /// Grows the culling buffers to hold `instances` slots and `sections` sections.
    pub fn ensure_capacity(&mut self, device: &wgpu::Device, instances: u32, sections: u32) {
        if instances > self.instance_capacity {
            let capacity = instances.next_power_of_two();
            self.visible_instances =
                storage(device, "visible instances", u64::from(capacity) * 4, wgpu::BufferUsages::empty());
            self.instance_capacity = capacity;
            self.generation += 1;
        }
        if sections > self.section_capacity {
            let capacity = sections.next_power_of_two();
            self.bucket_counts =
                storage(device, "bucket counts", u64::from(capacity) * 2 * 4, wgpu::BufferUsages::empty());
            self.draw_commands = storage(
                device,
                "draw commands",
                u64::from(capacity) * DRAW_LISTS as u64 * DRAW_COMMAND_BYTES,
                wgpu::BufferUsages::INDIRECT,
            );
            self.section_capacity = capacity;
            self.generation += 1;
        }
        if (self.cascades.instance_capacity, self.cascades.section_capacity)
            != (self.instance_capacity, self.section_capacity)
        {
            self.cascades = CascadeBuffers::new(device, self.instance_capacity, self.section_capacity);
            self.generation += 1;
        }
    }

    /// Sizes the Hi-Z pyramid for the viewport; returns whether it was replaced (its content,
    /// last frame's depth, is then gone).
    pub fn ensure_hiz(&mut self, device: &wgpu::Device, viewport: (u32, u32)) -> bool {
        let replaced = self.hiz.ensure(device, viewport, self.instance_capacity);
        if replaced {
            self.generation += 1;
        }
        replaced
    }

    /// Reallocates the shadow atlas when the cascade map size changes.
    pub fn ensure_shadow_atlas(&mut self, device: &wgpu::Device, size_px: u32) {
        if self.shadow_atlas.size_px != size_px {
            self.shadow_atlas = ShadowAtlas::new(device, size_px);
            self.generation += 1;
        }
    }

    /// The camera's culling outputs.
    pub fn main_view(&self) -> CullView<'_> {
        CullView {
            uniform: &self.frame_uniform,
            bucket_counts: &self.bucket_counts,
            visible_instances: &self.visible_instances,
            visible_offset: 0,
            visible_size: None,
            draw_commands: &self.draw_commands,
            draw_counts: &self.draw_counts,
            command_offset: 0,
            count_offset: 0,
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

    /// Whether a culling stats copy is on its way back (submitted, not yet taken in).
    pub fn stats_in_flight(&self) -> bool {
        self.readback.slots.iter().any(|s| s.state.load(Ordering::Acquire) != FREE)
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
                    size: DRAW_COUNTS_BYTES,
                    usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                }),
                state: Arc::new(AtomicU8::new(FREE)),
                frame: 0,
            })
            .collect();
        Self { slots, frame: 0, newest_frame: 0 }
    }

    fn record(&mut self, encoder: &mut wgpu::CommandEncoder, source: &wgpu::Buffer) -> Option<usize> {
        self.frame += 1;
        let index = self.slots.iter().position(|s| s.state.load(Ordering::Acquire) == FREE)?;
        let slot = &mut self.slots[index];
        encoder.copy_buffer_to_buffer(source, 0, &slot.buffer, 0, DRAW_COUNTS_BYTES);
        slot.state.store(COPIED, Ordering::Release);
        slot.frame = self.frame;
        Some(index)
    }

    fn map(&mut self, index: usize) {
        let slot = &self.slots[index];
        slot.state.store(MAPPING, Ordering::Release);
        let state = slot.state.clone();
        slot.buffer.slice(..).map_async(wgpu::MapMode::Read, move |result| {
            state.store(if result.is_ok() { MAPPED } else { FREE }, Ordering::Release);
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
                .map(|view| *bytemuck::from_bytes::<GpuCullStats>(&view[..DRAW_COUNTS_BYTES as usize]));
            slot.buffer.unmap();
            slot.state.store(FREE, Ordering::Release);
            if let Some(stats) = stats
                && slot.frame > self.newest_frame
                && newest.is_none_or(|(f, _)| slot.frame > f)
            {
                newest = Some((slot.frame, stats));
            }
        }
        newest.map(|(frame, stats)| {
            self.newest_frame = frame;
            stats
        })
    }
}
