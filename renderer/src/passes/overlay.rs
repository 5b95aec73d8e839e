//! Editor overlay: the infinite ground grid, drawn after tonemapping over the output with
//! alpha blending and hidden by the scene's depth (read as a texture), so objects occlude it
//! and it never occludes them. Runs only when the frame asks for it (the editor viewport);
//! headless renders and goldens never see it.

use super::{OUTPUT_FORMAT, buffer_binding, fullscreen_pipeline_to, shader_module, texture_entry, uniform_entry};
use crate::graph::{PassContext, PrepareContext, RenderPass};
use crate::reloadable::Reloadable;

struct Pipeline {
    layouts: [wgpu::BindGroupLayout; 2],
    pipeline: wgpu::RenderPipeline,
}

#[derive(Default)]
pub struct OverlayPass {
    pipeline: Reloadable<Pipeline>,
    groups: Option<([wgpu::BindGroup; 2], (u64, u64, u64))>,
    grid: bool,
}

impl RenderPass for OverlayPass {
    fn name(&self) -> &'static str {
        "overlay"
    }

    fn reads(&self) -> &'static [&'static str] {
        &["frame", "depth", "output"]
    }

    fn writes(&self) -> &'static [&'static str] {
        &["output"]
    }

    fn optional(&self) -> bool {
        true
    }

    fn prepare(&mut self, ctx: &mut PrepareContext<'_>) {
        self.grid = ctx.frame.grid;
        if !self.grid {
            return;
        }
        self.pipeline.prepare(ctx, |ctx| {
            let module = shader_module(ctx, "overlay_grid.wgsl")?;
            let frame_layout = ctx.device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("overlay frame"),
                entries: &[uniform_entry(0, wgpu::ShaderStages::FRAGMENT)],
            });
            let depth_layout = ctx.device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("overlay depth"),
                entries: &[texture_entry(
                    0,
                    wgpu::TextureSampleType::Float { filterable: false },
                    wgpu::TextureViewDimension::D2,
                )],
            });
            let target = wgpu::ColorTargetState {
                format: OUTPUT_FORMAT,
                blend: Some(wgpu::BlendState::ALPHA_BLENDING),
                write_mask: wgpu::ColorWrites::COLOR,
            };
            let pipeline = fullscreen_pipeline_to(
                ctx.device,
                "overlay grid",
                &module,
                "fs_main",
                &[&frame_layout, &depth_layout],
                target,
            );
            Some(Pipeline { layouts: [frame_layout, depth_layout], pipeline })
        });
        let Some(p) = self.pipeline.get() else { return };
        let key = (ctx.frame.generation, ctx.targets.generation, self.pipeline.generation());
        if self.groups.as_ref().is_some_and(|(_, k)| *k == key) {
            return;
        }
        let frame_group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("overlay frame"),
            layout: &p.layouts[0],
            entries: &[buffer_binding(0, &ctx.frame.frame_uniform)],
        });
        let depth_group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("overlay depth"),
            layout: &p.layouts[1],
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::TextureView(ctx.targets.view("depth")),
            }],
        });
        self.groups = Some(([frame_group, depth_group], key));
    }

    fn has_work(&self) -> bool {
        self.grid && self.pipeline.get().is_some()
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
            ops: wgpu::Operations { load: wgpu::LoadOp::Load, store: wgpu::StoreOp::Store },
        })];
        let mut pass = ctx.begin_render_pass(wgpu::RenderPassDescriptor {
            label: Some("overlay"),
            color_attachments: &attachments,
            ..Default::default()
        });
        pass.set_pipeline(&p.pipeline);
        pass.set_bind_group(0, &groups[0], &[]);
        pass.set_bind_group(1, &groups[1], &[]);
        pass.draw(0..3, 0..1);
    }
}
