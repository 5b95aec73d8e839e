//! The default passes and the helpers they share: bind group layout entries, shader module
//! loading, and the geometry bindings (instances, visible list, materials, textures) that the
//! depth prepass and the G-buffer both draw with.

pub mod bucket_draws;
pub mod cull;
pub mod depth_prepass;
pub mod gbuffer;
pub mod gtao;
pub mod hiz;
pub mod ibl;
pub mod lighting;
pub mod overlay;
pub mod picking;
pub mod shadow_atlas;
pub mod sky_lut;
pub mod tonemap;
pub mod transparent;

use std::num::NonZeroU32;

use crate::device::MAX_BINDLESS_TEXTURES;
use crate::frame::CullView;
use crate::graph::PrepareContext;
use crate::scene::PORTABLE_ARRAYS;

pub const HDR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
/// The viewport image: sRGB-encoded, with a linear view for egui.
pub const OUTPUT_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;
/// In `gbuffer::GBUFFER_TARGETS` order: five targets, 48 bytes a pixel. Desktop Vulkan, DX12,
/// Metal (Apple4 and later) and desktop GL allow that; adapters that allow less (GLES with four
/// draw buffers, Apple2/3) are refused at device creation with `DeviceError::GBufferTooLarge`.
pub const GBUFFER_FORMATS: [wgpu::TextureFormat; 5] = [
    wgpu::TextureFormat::Rgba8UnormSrgb,
    wgpu::TextureFormat::Rgba16Float,
    wgpu::TextureFormat::Rgba8Unorm,
    wgpu::TextureFormat::Rgba16Float,
    wgpu::TextureFormat::Rgba32Uint,
];

/// The G-buffer's colour targets and their bytes a pixel, as wgpu counts them against
/// `max_color_attachments` and `max_color_attachment_bytes_per_sample`.
pub fn gbuffer_footprint() -> (u32, u32) {
    let bytes = GBUFFER_FORMATS.iter().fold(0u32, |total, f| {
        let align = f.target_component_alignment().unwrap_or(1);
        total.next_multiple_of(align) + f.target_pixel_byte_cost().unwrap_or(0)
    });
    (GBUFFER_FORMATS.len() as u32, bytes)
}

pub fn uniform_entry(binding: u32, visibility: wgpu::ShaderStages) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

pub fn storage_entry(binding: u32, visibility: wgpu::ShaderStages, read_only: bool) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Storage { read_only },
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

pub fn texture_entry(
    binding: u32,
    sample_type: wgpu::TextureSampleType,
    dimension: wgpu::TextureViewDimension,
) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Texture { sample_type, view_dimension: dimension, multisampled: false },
        count: None,
    }
}

pub fn buffer_binding(binding: u32, buffer: &wgpu::Buffer) -> wgpu::BindGroupEntry<'_> {
    wgpu::BindGroupEntry { binding, resource: buffer.as_entire_binding() }
}

/// Loads a validated shader for the active tier. A failure here is a bug in a shipped shader
/// (they are validated by tests); it is logged with its location and the pass is skipped.
pub fn shader_module(ctx: &PrepareContext<'_>, name: &str) -> Option<wgpu::ShaderModule> {
    match ctx.shaders.load_validated(name, ctx.defines()) {
        Ok(text) => Some(ctx.device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some(name),
            source: wgpu::ShaderSource::Wgsl(text.into()),
        })),
        Err(e) => {
            log::error!("shader {name}: {e}");
            None
        }
    }
}

/// Buffer generations a set of bind groups was built from.
type BindingKey = (u64, u64, u64, u64, u64);

/// The material sampler: repeating trilinear, anisotropic (8x) in the full tier only.
///
/// The portable tier fans every material sample out to one sample per texture array (no
/// binding arrays), and the drivers it serves pay dearly for anisotropy: Mesa 22's llvmpipe
/// runs every branch of that fan-out and filters anisotropically with an EWA loop over the
/// footprint's texels, the cost that made the portable tier unusable on textured models there.
pub fn material_sampler_descriptor(bindless: bool) -> wgpu::SamplerDescriptor<'static> {
    wgpu::SamplerDescriptor {
        label: Some("material sampler"),
        address_mode_u: wgpu::AddressMode::Repeat,
        address_mode_v: wgpu::AddressMode::Repeat,
        mag_filter: wgpu::FilterMode::Linear,
        min_filter: wgpu::FilterMode::Linear,
        mipmap_filter: wgpu::MipmapFilterMode::Linear,
        anisotropy_clamp: if bindless { 8 } else { 1 },
        ..Default::default()
    }
}

/// Bind groups 0 (view uniform, instances, the view's visible list, draw base, bucket offsets;
/// one per view)
/// and 1 (materials, sampler, textures) of the geometry passes, rebuilt only when a buffer
/// behind them is replaced.
pub struct GeometryBindings {
    pub layouts: [wgpu::BindGroupLayout; 2],
    sampler: wgpu::Sampler,
    groups: Option<(Vec<wgpu::BindGroup>, wgpu::BindGroup, BindingKey)>,
}

impl GeometryBindings {
    pub fn new(device: &wgpu::Device, bindless: bool) -> Self {
        let vf = wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT;
        let group0 = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("geometry scene"),
            entries: &[
                uniform_entry(0, vf),
                storage_entry(1, wgpu::ShaderStages::VERTEX, true),
                storage_entry(2, wgpu::ShaderStages::VERTEX, true),
                wgpu::BindGroupLayoutEntry {
                    binding: 3,
                    visibility: wgpu::ShaderStages::VERTEX,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: true,
                        min_binding_size: wgpu::BufferSize::new(bucket_draws::DRAW_BASE_BYTES),
                    },
                    count: None,
                },
                // Read only by the per-bucket draws: the vertex stage's third storage buffer.
                storage_entry(4, wgpu::ShaderStages::VERTEX, true),
            ],
        });
        let float = wgpu::TextureSampleType::Float { filterable: true };
        let mut entries = vec![
            storage_entry(0, wgpu::ShaderStages::FRAGMENT, true),
            wgpu::BindGroupLayoutEntry {
                binding: 1,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                count: None,
            },
        ];
        if bindless {
            entries.push(wgpu::BindGroupLayoutEntry {
                count: NonZeroU32::new(MAX_BINDLESS_TEXTURES),
                ..texture_entry(2, float, wgpu::TextureViewDimension::D2)
            });
        } else {
            for i in 0..PORTABLE_ARRAYS as u32 {
                entries.push(texture_entry(2 + i, float, wgpu::TextureViewDimension::D2Array));
            }
        }
        let group1 = device
            .create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some("materials"), entries: &entries });
        let sampler = device.create_sampler(&material_sampler_descriptor(bindless));
        Self { layouts: [group0, group1], sampler, groups: None }
    }

    /// Builds the bind groups for the camera's view.
    pub fn prepare(&mut self, ctx: &PrepareContext<'_>) {
        self.prepare_views(ctx, &[ctx.frame.main_view()]);
    }

    /// Builds the bind groups for `views` (group 0 of view `i` is used by `draw(.., i, ..)`).
    pub fn prepare_views(&mut self, ctx: &PrepareContext<'_>, views: &[CullView<'_>]) {
        let scene = ctx.scene;
        let key = (
            ctx.frame.generation,
            scene.instances.generation(),
            scene.materials_table.generation(),
            scene.textures.generation,
            scene.bucket_offsets.generation(),
        );
        if self.groups.as_ref().is_some_and(|(_, _, k)| *k == key) {
            return;
        }
        let group0 = views
            .iter()
            .map(|view| {
                ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("geometry scene"),
                    layout: &self.layouts[0],
                    entries: &[
                        buffer_binding(0, view.uniform),
                        buffer_binding(1, scene.instances.buffer()),
                        wgpu::BindGroupEntry { binding: 2, resource: view.visible_binding() },
                        ctx.frame.draw_bases.entry(3),
                        buffer_binding(4, scene.bucket_offsets.buffer()),
                    ],
                })
            })
            .collect();
        let views = scene.textures.views();
        let mut entries = vec![
            buffer_binding(0, scene.materials_table.buffer()),
            wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::Sampler(&self.sampler) },
        ];
        if scene.textures.is_bindless() {
            entries
                .push(wgpu::BindGroupEntry { binding: 2, resource: wgpu::BindingResource::TextureViewArray(&views) });
        } else {
            for (i, view) in views.iter().enumerate() {
                entries.push(wgpu::BindGroupEntry {
                    binding: 2 + i as u32,
                    resource: wgpu::BindingResource::TextureView(view),
                });
            }
        }
        let group1 = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("materials"),
            layout: &self.layouts[1],
            entries: &entries,
        });
        self.groups = Some((group0, group1, key));
    }

    pub fn pipeline_layout(&self, device: &wgpu::Device) -> wgpu::PipelineLayout {
        device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("geometry"),
            bind_group_layouts: &[Some(&self.layouts[0]), Some(&self.layouts[1])],
            immediate_size: 0,
        })
    }

    /// Binds the pools and groups of the camera's view, then draws every culled command with
    /// `pipelines`, one per draw list (`crate::frame::DRAW_LISTS`: single-sided triangles,
    /// double-sided triangles, lines, points); lists past the slice are not drawn.
    pub fn draw(
        &self,
        pass: &mut wgpu::RenderPass<'_>,
        ctx_scene: &crate::scene::Scene,
        frame: &crate::frame::FrameResources,
        caps: &crate::device::Capabilities,
        pipelines: &[wgpu::RenderPipeline],
    ) {
        if let (Some(cpu), Some((group0, group1, _))) = (&frame.cpu_draws, &self.groups) {
            // CPU-driven baseline: one draw call per visible instance.
            let Some(group0) = group0.first() else { return };
            pass.set_bind_group(0, group0, &[0]);
            pass.set_bind_group(1, group1, &[]);
            pass.set_vertex_buffer(0, ctx_scene.vertex_pool.buffer.slice(..));
            pass.set_index_buffer(ctx_scene.index_pool.buffer.slice(..), wgpu::IndexFormat::Uint32);
            for (draws, pipeline) in cpu.draws.iter().zip(pipelines) {
                if draws.is_empty() {
                    continue;
                }
                pass.set_pipeline(pipeline);
                for d in draws {
                    pass.draw_indexed(
                        d.first_index..d.first_index + d.index_count,
                        d.base_vertex,
                        d.visible_index..d.visible_index + 1,
                    );
                }
            }
            return;
        }
        self.draw_view(pass, ctx_scene, frame, 0, frame.main_view(), caps, pipelines);
    }

    /// Binds groups 0 and 1 of view `index` and the pools; false when they are not built.
    pub fn bind_view(&self, pass: &mut wgpu::RenderPass<'_>, ctx_scene: &crate::scene::Scene, index: usize) -> bool {
        let Some((group0, group1, _)) = &self.groups else {
            return false;
        };
        let Some(group0) = group0.get(index) else {
            return false;
        };
        // Draw base 0: first_instance (or a direct draw's instance range) carries the start.
        pass.set_bind_group(0, group0, &[0]);
        pass.set_bind_group(1, group1, &[]);
        pass.set_vertex_buffer(0, ctx_scene.vertex_pool.buffer.slice(..));
        pass.set_index_buffer(ctx_scene.index_pool.buffer.slice(..), wgpu::IndexFormat::Uint32);
        true
    }

    /// Like [`Self::draw`] for view `index` of [`Self::prepare_views`].
    #[allow(clippy::too_many_arguments, reason = "the view's state, passed once")]
    pub fn draw_view(
        &self,
        pass: &mut wgpu::RenderPass<'_>,
        ctx_scene: &crate::scene::Scene,
        frame: &crate::frame::FrameResources,
        index: usize,
        view: CullView<'_>,
        caps: &crate::device::Capabilities,
        pipelines: &[wgpu::RenderPipeline],
    ) {
        if !self.bind_view(pass, ctx_scene, index) {
            return;
        }
        if !caps.indirect_first_instance {
            if let Some(group0) = self.groups.as_ref().and_then(|(g, _, _)| g.get(index)) {
                bucket_draws::draw_each_bucket(pass, ctx_scene, frame, view, group0, pipelines);
            }
            return;
        }
        let sections = ctx_scene.section_capacity();
        for list in drawn_lists(ctx_scene, pipelines.len()) {
            pass.set_pipeline(&pipelines[list]);
            let offset = view.command_offset
                + list as u64 * u64::from(frame.section_capacity) * crate::frame::DRAW_COMMAND_BYTES;
            if caps.indirect_count {
                pass.multi_draw_indexed_indirect_count(
                    view.draw_commands,
                    offset,
                    view.draw_counts,
                    view.count_offset + crate::frame::LIST_COUNT_WORDS[list] * 4,
                    sections,
                );
            } else {
                pass.multi_draw_indexed_indirect(view.draw_commands, offset, sections);
            }
        }
    }
}

/// The draw lists a pass with `lists` pipelines draws: both triangle lists always (one
/// indirect draw each, whatever the scene holds), lines and points only while the scene holds
/// instances of them, so a scene without any costs no extra draw.
pub fn drawn_lists(scene: &crate::scene::Scene, lists: usize) -> impl Iterator<Item = usize> + '_ {
    (0..lists.min(crate::frame::DRAW_LISTS))
        .filter(move |&list| list < crate::frame::TRIANGLE_LISTS || scene.list_instances(list) > 0)
}

/// A fullscreen-triangle render pipeline for post passes.
pub fn fullscreen_pipeline(
    device: &wgpu::Device,
    label: &str,
    module: &wgpu::ShaderModule,
    layouts: &[&wgpu::BindGroupLayout],
    format: wgpu::TextureFormat,
) -> wgpu::RenderPipeline {
    fullscreen_pipeline_entry(device, label, module, "fs_main", layouts, format)
}

/// [`fullscreen_pipeline`] with a named fragment entry point.
pub fn fullscreen_pipeline_entry(
    device: &wgpu::Device,
    label: &str,
    module: &wgpu::ShaderModule,
    fragment_entry: &str,
    layouts: &[&wgpu::BindGroupLayout],
    format: wgpu::TextureFormat,
) -> wgpu::RenderPipeline {
    fullscreen_pipeline_to(device, label, module, fragment_entry, layouts, format.into())
}

/// [`fullscreen_pipeline_entry`] into a target with its own blend state (overlays).
pub fn fullscreen_pipeline_to(
    device: &wgpu::Device,
    label: &str,
    module: &wgpu::ShaderModule,
    fragment_entry: &str,
    layouts: &[&wgpu::BindGroupLayout],
    target: wgpu::ColorTargetState,
) -> wgpu::RenderPipeline {
    let layouts: Vec<Option<&wgpu::BindGroupLayout>> = layouts.iter().copied().map(Some).collect();
    let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some(label),
        bind_group_layouts: &layouts,
        immediate_size: 0,
    });
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(label),
        layout: Some(&layout),
        vertex: wgpu::VertexState {
            module,
            entry_point: Some("vs_fullscreen"),
            compilation_options: Default::default(),
            buffers: &[],
        },
        fragment: Some(wgpu::FragmentState {
            module,
            entry_point: Some(fragment_entry),
            compilation_options: Default::default(),
            targets: &[Some(target)],
        }),
        primitive: wgpu::PrimitiveState::default(),
        depth_stencil: None,
        multisample: wgpu::MultisampleState::default(),
        multiview_mask: None,
        cache: None,
    })
}

/// The geometry pipelines of a pass, one per draw list (`crate::frame::DRAW_LISTS`):
/// back-face culled triangles, double-sided triangles, line lists and point lists.
pub fn geometry_pipelines(
    device: &wgpu::Device,
    bindings: &GeometryBindings,
    module: &wgpu::ShaderModule,
    targets: &[Option<wgpu::ColorTargetState>],
    depth_compare: wgpu::CompareFunction,
) -> Vec<wgpu::RenderPipeline> {
    let depth = wgpu::DepthStencilState {
        format: DEPTH_FORMAT,
        depth_write_enabled: Some(true),
        depth_compare: Some(depth_compare),
        stencil: wgpu::StencilState::default(),
        bias: wgpu::DepthBiasState::default(),
    };
    geometry_pipelines_with_depth(device, bindings, module, targets, depth, crate::frame::DRAW_LISTS)
}

/// The triangle pipelines only (single- and double-sided) with a rasteriser depth bias: the
/// shadow casters (lines and points cast no shadow).
pub fn geometry_pipelines_biased(
    device: &wgpu::Device,
    bindings: &GeometryBindings,
    module: &wgpu::ShaderModule,
    targets: &[Option<wgpu::ColorTargetState>],
    depth_compare: wgpu::CompareFunction,
    bias: wgpu::DepthBiasState,
) -> Vec<wgpu::RenderPipeline> {
    let depth = wgpu::DepthStencilState {
        format: DEPTH_FORMAT,
        depth_write_enabled: Some(true),
        depth_compare: Some(depth_compare),
        stencil: wgpu::StencilState::default(),
        bias,
    };
    geometry_pipelines_with_depth(device, bindings, module, targets, depth, crate::frame::TRIANGLE_LISTS)
}

/// The primitive state of draw list `list`, and the `primitive_topology` override its shaders
/// get (`shaders/common/geometry.inc.wgsl`: 0 triangles, 1 lines, 2 points).
pub fn list_primitive(list: usize) -> (wgpu::PrimitiveState, f64) {
    let (topology, cull_mode, code) = match list {
        0 => (wgpu::PrimitiveTopology::TriangleList, Some(wgpu::Face::Back), 0.0),
        1 => (wgpu::PrimitiveTopology::TriangleList, None, 0.0),
        2 => (wgpu::PrimitiveTopology::LineList, None, 1.0),
        _ => (wgpu::PrimitiveTopology::PointList, None, 2.0),
    };
    (wgpu::PrimitiveState { topology, cull_mode, front_face: wgpu::FrontFace::Ccw, ..Default::default() }, code)
}

/// The first `lists` geometry pipelines (draw lists in order) with any depth state (e.g.
/// read-only depth for picking).
pub fn geometry_pipelines_with_depth(
    device: &wgpu::Device,
    bindings: &GeometryBindings,
    module: &wgpu::ShaderModule,
    targets: &[Option<wgpu::ColorTargetState>],
    depth: wgpu::DepthStencilState,
    lists: usize,
) -> Vec<wgpu::RenderPipeline> {
    const LABELS: [&str; crate::frame::DRAW_LISTS] =
        ["geometry single-sided", "geometry double-sided", "geometry lines", "geometry points"];
    let layout = bindings.pipeline_layout(device);
    (0..lists.min(crate::frame::DRAW_LISTS))
        .map(|list| {
            let (primitive, code) = list_primitive(list);
            let constants = [("primitive_topology", code)];
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(LABELS[list]),
                layout: Some(&layout),
                vertex: wgpu::VertexState {
                    module,
                    entry_point: Some("vs_main"),
                    compilation_options: wgpu::PipelineCompilationOptions {
                        constants: &constants,
                        ..Default::default()
                    },
                    buffers: &[Some(crate::gpu_types::PackedVertex::layout())],
                },
                fragment: Some(wgpu::FragmentState {
                    module,
                    entry_point: Some("fs_main"),
                    compilation_options: wgpu::PipelineCompilationOptions {
                        constants: &constants,
                        ..Default::default()
                    },
                    targets,
                }),
                primitive,
                depth_stencil: Some(depth.clone()),
                multisample: wgpu::MultisampleState::default(),
                multiview_mask: None,
                cache: None,
            })
        })
        .collect()
}
