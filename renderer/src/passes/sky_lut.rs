//! Sky LUT pass: renders the transmittance, multiple-scattering and sky-view LUTs
//! (`shaders/sky_lut.wgsl`) only when the atmosphere uniform's version changed since the last
//! build; otherwise it records nothing (the graph skips it: zero passes in a steady frame).

use super::{buffer_binding, shader_module};
use crate::graph::{PassContext, PrepareContext, RenderPass};
use crate::reloadable::Reloadable;
use crate::sky::{LUT_FORMAT, lut_sampler};

struct Pipelines {
    transmittance: wgpu::RenderPipeline,
    multi_scattering: wgpu::RenderPipeline,
    sky_view: wgpu::RenderPipeline,
    sampler: wgpu::Sampler,
}

/// A fullscreen pipeline of `entry` with a layout derived from the bindings it uses.
pub fn auto_layout_pipeline(
    device: &wgpu::Device,
    module: &wgpu::ShaderModule,
    entry: &str,
    format: wgpu::TextureFormat,
) -> wgpu::RenderPipeline {
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(entry),
        layout: None,
        vertex: wgpu::VertexState {
            module,
            entry_point: Some("vs_fullscreen"),
            compilation_options: Default::default(),
            buffers: &[],
        },
        fragment: Some(wgpu::FragmentState {
            module,
            entry_point: Some(entry),
            compilation_options: Default::default(),
            targets: &[Some(format.into())],
        }),
        primitive: wgpu::PrimitiveState::default(),
        depth_stencil: None,
        multisample: wgpu::MultisampleState::default(),
        multiview_mask: None,
        cache: None,
    })
}

/// A colour attachment cleared to black and stored.
pub fn color_attachment(view: &wgpu::TextureView) -> wgpu::RenderPassColorAttachment<'_> {
    wgpu::RenderPassColorAttachment {
        view,
        depth_slice: None,
        resolve_target: None,
        ops: wgpu::Operations { load: wgpu::LoadOp::Clear(wgpu::Color::BLACK), store: wgpu::StoreOp::Store },
    }
}

#[derive(Default)]
pub struct SkyLutPass {
    pipelines: Reloadable<Pipelines>,
    /// The bind groups and the pipeline generation they were made for.
    groups: Option<([wgpu::BindGroup; 3], u64)>,
    /// Atmosphere version and pipeline generation the LUTs were drawn with.
    built_version: Option<(u64, u64)>,
    pending: bool,
}

impl RenderPass for SkyLutPass {
    fn name(&self) -> &'static str {
        "sky_lut"
    }

    fn reads(&self) -> &'static [&'static str] {
        &["frame"]
    }

    fn writes(&self) -> &'static [&'static str] {
        &["sky_luts"]
    }

    fn optional(&self) -> bool {
        true
    }

    fn has_work(&self) -> bool {
        self.pending
    }

    fn prepare(&mut self, ctx: &mut PrepareContext<'_>) {
        self.pipelines.prepare(ctx, |ctx| {
            let module = shader_module(ctx, "sky_lut.wgsl")?;
            Some(Pipelines {
                transmittance: auto_layout_pipeline(ctx.device, &module, "fs_transmittance", LUT_FORMAT),
                multi_scattering: auto_layout_pipeline(ctx.device, &module, "fs_multi_scattering", LUT_FORMAT),
                sky_view: auto_layout_pipeline(ctx.device, &module, "fs_sky_view", LUT_FORMAT),
                sampler: lut_sampler(ctx.device),
            })
        });
        let generation = self.pipelines.generation();
        let Some(p) = self.pipelines.get() else { return };
        let sky = &ctx.frame.sky;
        self.pending = self.built_version != Some((sky.version, generation));
        if !self.pending || self.groups.as_ref().is_some_and(|(_, g)| *g == generation) {
            return;
        }
        let sampler = wgpu::BindingResource::Sampler(&p.sampler);
        let transmittance = wgpu::BindingResource::TextureView(&sky.transmittance.view);
        let multi = wgpu::BindingResource::TextureView(&sky.multi_scattering.view);
        let make = |pipeline: &wgpu::RenderPipeline, textures: usize| {
            let mut entries = vec![buffer_binding(0, &sky.uniform)];
            if textures > 0 {
                entries.push(wgpu::BindGroupEntry { binding: 1, resource: sampler.clone() });
                entries.push(wgpu::BindGroupEntry { binding: 2, resource: transmittance.clone() });
            }
            if textures > 1 {
                entries.push(wgpu::BindGroupEntry { binding: 3, resource: multi.clone() });
            }
            ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("sky lut"),
                layout: &pipeline.get_bind_group_layout(0),
                entries: &entries,
            })
        };
        self.groups =
            Some(([make(&p.transmittance, 0), make(&p.multi_scattering, 1), make(&p.sky_view, 2)], generation));
    }

    fn execute(&mut self, ctx: &mut PassContext<'_>) {
        let (Some(p), Some((groups, _))) = (self.pipelines.get(), &self.groups) else {
            return;
        };
        if !self.pending {
            return;
        }
        let frame = ctx.frame;
        let sky = &frame.sky;
        let steps = [
            (&sky.transmittance.view, &p.transmittance, &groups[0]),
            (&sky.multi_scattering.view, &p.multi_scattering, &groups[1]),
            (&sky.sky_view.view, &p.sky_view, &groups[2]),
        ];
        for (index, (view, pipeline, group)) in steps.into_iter().enumerate() {
            let attachments = [Some(color_attachment(view))];
            let mut pass = ctx.begin_render_pass_of(
                wgpu::RenderPassDescriptor {
                    label: Some("sky lut"),
                    color_attachments: &attachments,
                    ..Default::default()
                },
                index,
                3,
            );
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, group, &[]);
            pass.draw(0..3, 0..1);
        }
        self.built_version = Some((sky.version, self.pipelines.generation()));
        self.pending = false;
    }
}
