//! Transparent pass: after tonemapping, draws the frame's blended instances (sorted back to
//! front on the CPU, see `crate::transparent`) one `draw_indexed` each, lit forward and
//! encoded per fragment, blended onto the encoded output with depth tested against the opaque
//! depth but not written (see `shaders/transparent.wgsl`). Blending acts on encoded values
//! through the output's linear view, as the glTF Sample Viewer does; on the GL backend, which
//! has no second view format, it blends in the sRGB view (linear light) instead.

use super::{
    DEPTH_FORMAT, GeometryBindings, OUTPUT_FORMAT, buffer_binding, shader_module, storage_entry, uniform_entry,
};
use crate::frame::CullView;
use crate::graph::{PassContext, PrepareContext, RenderPass};
use crate::reloadable::Reloadable;

struct Pipeline {
    display_layout: wgpu::BindGroupLayout,
    /// One per draw list: culled single-sided, double-sided, lines, points.
    pipelines: Vec<wgpu::RenderPipeline>,
    /// Whether the pipelines write the output's linear `Rgba8Unorm` view.
    linear_view: bool,
}

#[derive(Default)]
pub struct TransparentPass {
    bindings: Option<GeometryBindings>,
    pipeline: Reloadable<Pipeline>,
    display_group: Option<(wgpu::BindGroup, (u64, u64, u64))>,
    output_view: Option<(wgpu::TextureView, u64)>,
    has_draws: bool,
}

impl TransparentPass {
    fn create(ctx: &PrepareContext<'_>, bindings: &GeometryBindings) -> Option<Pipeline> {
        let module = shader_module(ctx, "transparent.wgsl")?;
        let f = wgpu::ShaderStages::FRAGMENT;
        let display_layout = ctx.device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("transparent lights"),
            entries: &[storage_entry(0, f, true), uniform_entry(1, f)],
        });
        let layout = ctx.device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("transparent"),
            bind_group_layouts: &[Some(&bindings.layouts[0]), Some(&bindings.layouts[1]), Some(&display_layout)],
            immediate_size: 0,
        });
        let linear_view = ctx.device.adapter_info().backend != wgpu::Backend::Gl;
        let (format, entry) =
            if linear_view { (wgpu::TextureFormat::Rgba8Unorm, "fs_main") } else { (OUTPUT_FORMAT, "fs_main_srgb") };
        let make = |list: usize| {
            let (primitive, code) = super::list_primitive(list);
            let constants = [("primitive_topology", code)];
            let compilation_options =
                || wgpu::PipelineCompilationOptions { constants: &constants, ..Default::default() };
            ctx.device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some("transparent"),
                layout: Some(&layout),
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some("vs_main"),
                    compilation_options: compilation_options(),
                    buffers: &[Some(crate::gpu_types::PackedVertex::layout())],
                },
                fragment: Some(wgpu::FragmentState {
                    module: &module,
                    entry_point: Some(entry),
                    compilation_options: compilation_options(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format,
                        blend: Some(wgpu::BlendState::ALPHA_BLENDING),
                        write_mask: wgpu::ColorWrites::COLOR,
                    })],
                }),
                primitive,
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: DEPTH_FORMAT,
                    depth_write_enabled: Some(false),
                    depth_compare: Some(wgpu::CompareFunction::GreaterEqual),
                    stencil: wgpu::StencilState::default(),
                    bias: wgpu::DepthBiasState::default(),
                }),
                multisample: wgpu::MultisampleState::default(),
                multiview_mask: None,
                cache: None,
            })
        };
        Some(Pipeline { display_layout, pipelines: (0..crate::frame::DRAW_LISTS).map(make).collect(), linear_view })
    }
}

impl RenderPass for TransparentPass {
    fn name(&self) -> &'static str {
        "transparent"
    }

    fn reads(&self) -> &'static [&'static str] {
        &["scene", "frame", "depth", "output"]
    }

    fn writes(&self) -> &'static [&'static str] {
        &["output"]
    }

    fn optional(&self) -> bool {
        true
    }

    fn has_work(&self) -> bool {
        self.has_draws
    }

    fn prepare(&mut self, ctx: &mut PrepareContext<'_>) {
        // Frames without blended instances record nothing.
        self.has_draws = !ctx.frame.transparent.draws.is_empty();
        let bindings =
            self.bindings.get_or_insert_with(|| GeometryBindings::new(ctx.device, ctx.caps.bindless_textures));
        self.pipeline.prepare(ctx, |ctx| Self::create(ctx, bindings));
        let Some(p) = self.pipeline.get() else { return };
        // The vertex shader reads the sorted list where the opaque passes read the culled one.
        let main = ctx.frame.main_view();
        let view = CullView { visible_instances: &ctx.frame.transparent.list, ..main };
        bindings.prepare_views(ctx, &[view]);
        let key = (ctx.frame.generation, ctx.scene.lights_table.generation(), self.pipeline.generation());
        if self.display_group.as_ref().is_none_or(|(_, k)| *k != key) {
            let group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("transparent lights"),
                layout: &p.display_layout,
                entries: &[
                    buffer_binding(0, ctx.scene.lights_table.buffer()),
                    buffer_binding(1, &ctx.frame.display_uniform),
                ],
            });
            self.display_group = Some((group, key));
        }
        if self.output_view.as_ref().is_none_or(|(_, g)| *g != ctx.targets.generation) {
            let texture = &ctx.targets.get("output").texture;
            let format = p.linear_view.then_some(wgpu::TextureFormat::Rgba8Unorm);
            let view = texture.create_view(&wgpu::TextureViewDescriptor { format, ..Default::default() });
            self.output_view = Some((view, ctx.targets.generation));
        }
    }

    fn execute(&mut self, ctx: &mut PassContext<'_>) {
        let draws = &ctx.frame.transparent.draws;
        if draws.is_empty() {
            return;
        }
        let (Some(bindings), Some(p), Some((group, _)), Some((output, _))) =
            (&self.bindings, self.pipeline.get(), &self.display_group, &self.output_view)
        else {
            return;
        };
        let depth = ctx.targets.view("depth").clone();
        let output = output.clone();
        let attachments = [Some(wgpu::RenderPassColorAttachment {
            view: &output,
            depth_slice: None,
            resolve_target: None,
            ops: wgpu::Operations { load: wgpu::LoadOp::Load, store: wgpu::StoreOp::Store },
        })];
        let (scene, frame) = (ctx.scene, ctx.frame);
        let mut pass = ctx.begin_render_pass(wgpu::RenderPassDescriptor {
            label: Some("transparent"),
            color_attachments: &attachments,
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &depth,
                depth_ops: None,
                stencil_ops: None,
            }),
            ..Default::default()
        });
        if !bindings.bind_view(&mut pass, scene, 0) {
            return;
        }
        pass.set_bind_group(2, group, &[]);
        for draw in &frame.transparent.draws {
            let Some(pipeline) = p.pipelines.get(draw.list) else { continue };
            pass.set_pipeline(pipeline);
            pass.draw_indexed(
                draw.first_index..draw.first_index + draw.index_count,
                draw.base_vertex,
                draw.list_index..draw.list_index + 1,
            );
        }
    }
}
