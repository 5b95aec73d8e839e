//! Tonemapping: HDR radiance times exposure through the selected tonemapper and output encoding
//! into the sRGB output target (see `shaders/tonemap.wgsl`).

use super::{OUTPUT_FORMAT, buffer_binding, fullscreen_pipeline, shader_module, texture_entry, uniform_entry};
use crate::graph::{PassContext, PrepareContext, RenderPass};
use crate::reloadable::Reloadable;

struct Pipeline {
    layouts: [wgpu::BindGroupLayout; 2],
    pipeline: wgpu::RenderPipeline,
}

#[derive(Default)]
pub struct TonemapPass {
    pipeline: Reloadable<Pipeline>,
    groups: Option<([wgpu::BindGroup; 2], (u64, u64, u64))>,
}

impl RenderPass for TonemapPass {
    fn name(&self) -> &'static str {
        "tonemap"
    }

    fn reads(&self) -> &'static [&'static str] {
        &["frame", "hdr"]
    }

    fn writes(&self) -> &'static [&'static str] {
        &["output"]
    }

    fn prepare(&mut self, ctx: &mut PrepareContext<'_>) {
        self.pipeline.prepare(ctx, |ctx| {
            let module = shader_module(ctx, "tonemap.wgsl")?;
            let frame_layout = ctx.device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("tonemap frame"),
                entries: &[
                    uniform_entry(0, wgpu::ShaderStages::FRAGMENT),
                    uniform_entry(1, wgpu::ShaderStages::FRAGMENT),
                ],
            });
            let hdr_layout = ctx.device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("tonemap input"),
                entries: &[texture_entry(
                    0,
                    wgpu::TextureSampleType::Float { filterable: false },
                    wgpu::TextureViewDimension::D2,
                )],
            });
            let pipeline =
                fullscreen_pipeline(ctx.device, "tonemap", &module, &[&frame_layout, &hdr_layout], OUTPUT_FORMAT);
            Some(Pipeline { layouts: [frame_layout, hdr_layout], pipeline })
        });
        let Some(p) = self.pipeline.get() else { return };
        let key = (ctx.frame.generation, ctx.targets.generation, self.pipeline.generation());
        if self.groups.as_ref().is_some_and(|(_, k)| *k == key) {
            return;
        }
        let frame_group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("tonemap frame"),
            layout: &p.layouts[0],
            entries: &[buffer_binding(0, &ctx.frame.frame_uniform), buffer_binding(1, &ctx.frame.display_uniform)],
        });
        let hdr_group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("tonemap input"),
            layout: &p.layouts[1],
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::TextureView(ctx.targets.view("hdr")),
            }],
        });
        self.groups = Some(([frame_group, hdr_group], key));
    }

    fn execute(&mut self, ctx: &mut PassContext<'_>) {
        let (Some(p), Some((groups, _))) = (self.pipeline.get(), &self.groups) else {
            return;
        };
        let output = ctx.targets.view("output").clone();
        let attachments = [Some(wgpu::RenderPassColorAttachment {
            view: &output,
            depth_slice: None,
            resolve_target: None,
            ops: wgpu::Operations { load: wgpu::LoadOp::Clear(wgpu::Color::BLACK), store: wgpu::StoreOp::Store },
        })];
        let mut pass = ctx.begin_render_pass(wgpu::RenderPassDescriptor {
            label: Some("tonemap"),
            color_attachments: &attachments,
            ..Default::default()
        });
        pass.set_pipeline(&p.pipeline);
        pass.set_bind_group(0, &groups[0], &[]);
        pass.set_bind_group(1, &groups[1], &[]);
        pass.draw(0..3, 0..1);
    }
}
