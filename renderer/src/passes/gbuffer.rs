//! G-buffer pass: albedo (sRGB), world normal + F0, occlusion/roughness/metallic, emissive and
//! the material layers (specular tint and strength, clear coat, sheen: packed integers, see
//! `shaders/common/gbuffer_layers.inc.wgsl`).
//! Depth is tested GreaterEqual against the prepass; when the prepass is disabled this pass
//! clears depth and writes it itself.

use super::{GBUFFER_FORMATS, GeometryBindings, geometry_pipelines, shader_module};
use crate::graph::{PassContext, PrepareContext, RenderPass};
use crate::reloadable::Reloadable;

pub const GBUFFER_TARGETS: [&str; 5] =
    ["gbuffer_albedo", "gbuffer_normal", "gbuffer_orm", "gbuffer_emissive", "gbuffer_layers"];

#[derive(Default)]
pub struct GBufferPass {
    bindings: Option<GeometryBindings>,
    pipelines: Reloadable<Vec<wgpu::RenderPipeline>>,
}

impl RenderPass for GBufferPass {
    fn name(&self) -> &'static str {
        "gbuffer"
    }

    fn reads(&self) -> &'static [&'static str] {
        &["scene", "frame", "draws"]
    }

    fn writes(&self) -> &'static [&'static str] {
        &["gbuffer_albedo", "gbuffer_normal", "gbuffer_orm", "gbuffer_emissive", "gbuffer_layers", "depth"]
    }

    fn prepare(&mut self, ctx: &mut PrepareContext<'_>) {
        let bindings =
            self.bindings.get_or_insert_with(|| GeometryBindings::new(ctx.device, ctx.caps.bindless_textures));
        self.pipelines.prepare(ctx, |ctx| {
            let module = shader_module(ctx, "gbuffer.wgsl")?;
            let targets: Vec<Option<wgpu::ColorTargetState>> =
                GBUFFER_FORMATS.iter().map(|f| Some((*f).into())).collect();
            Some(geometry_pipelines(ctx.device, bindings, &module, &targets, wgpu::CompareFunction::GreaterEqual))
        });
        bindings.prepare(ctx);
    }

    fn execute(&mut self, ctx: &mut PassContext<'_>) {
        let (Some(bindings), Some(pipelines)) = (&self.bindings, self.pipelines.get()) else {
            return;
        };
        let (scene, frame, caps) = (ctx.scene, ctx.frame, ctx.caps);
        let depth_load = if (ctx.written_before)("depth") { wgpu::LoadOp::Load } else { wgpu::LoadOp::Clear(0.0) };
        let views: Vec<wgpu::TextureView> = GBUFFER_TARGETS.iter().map(|t| ctx.targets.view(t).clone()).collect();
        let depth = ctx.targets.view("depth").clone();
        let attachments: Vec<Option<wgpu::RenderPassColorAttachment<'_>>> = views
            .iter()
            .map(|view| {
                Some(wgpu::RenderPassColorAttachment {
                    view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT),
                        store: wgpu::StoreOp::Store,
                    },
                })
            })
            .collect();
        let mut pass = ctx.begin_render_pass(wgpu::RenderPassDescriptor {
            label: Some("gbuffer"),
            color_attachments: &attachments,
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &depth,
                depth_ops: Some(wgpu::Operations { load: depth_load, store: wgpu::StoreOp::Store }),
                stencil_ops: None,
            }),
            ..Default::default()
        });
        bindings.draw(&mut pass, scene, frame, caps, pipelines);
    }
}
