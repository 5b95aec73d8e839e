//! Picking: on request only, draws the culled instances again into the `pick_id` target
//! (`R32Uint`, instance slot + 1, 0 where nothing is), depth-tested read-only against this
//! frame's depth so exactly the visible surface wins. The renderer copies the requested pixel
//! out and maps it asynchronously ([`crate::picking`]); a frame without a request records
//! nothing here.

use super::{DEPTH_FORMAT, GeometryBindings, geometry_pipelines_with_depth, shader_module};
use crate::graph::{PassContext, PrepareContext, RenderPass};
use crate::reloadable::Reloadable;

pub const PICK_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R32Uint;

#[derive(Default)]
pub struct PickingPass {
    bindings: Option<GeometryBindings>,
    pipelines: Reloadable<[wgpu::RenderPipeline; 2]>,
    requested: bool,
}

impl RenderPass for PickingPass {
    fn name(&self) -> &'static str {
        "picking"
    }

    fn reads(&self) -> &'static [&'static str] {
        &["scene", "frame", "draws", "depth"]
    }

    fn writes(&self) -> &'static [&'static str] {
        &["pick_id"]
    }

    fn optional(&self) -> bool {
        true
    }

    fn prepare(&mut self, ctx: &mut PrepareContext<'_>) {
        self.requested = ctx.frame.pick_pixel.is_some();
        if !self.requested {
            return;
        }
        let bindings =
            self.bindings.get_or_insert_with(|| GeometryBindings::new(ctx.device, ctx.caps.bindless_textures));
        self.pipelines.prepare(ctx, |ctx| {
            let module = shader_module(ctx, "picking.wgsl")?;
            let depth = wgpu::DepthStencilState {
                format: DEPTH_FORMAT,
                depth_write_enabled: Some(false),
                // Reverse-Z; the same vertex shader as the prepass gives equal depth.
                depth_compare: Some(wgpu::CompareFunction::GreaterEqual),
                stencil: wgpu::StencilState::default(),
                bias: wgpu::DepthBiasState::default(),
            };
            let targets =
                [Some(wgpu::ColorTargetState { format: PICK_FORMAT, blend: None, write_mask: wgpu::ColorWrites::ALL })];
            Some(geometry_pipelines_with_depth(ctx.device, bindings, &module, &targets, depth))
        });
        bindings.prepare(ctx);
    }

    fn has_work(&self) -> bool {
        self.requested && self.pipelines.get().is_some()
    }

    fn execute(&mut self, ctx: &mut PassContext<'_>) {
        let (Some(bindings), Some(pipelines)) = (&self.bindings, self.pipelines.get()) else {
            return;
        };
        let (scene, frame, caps) = (ctx.scene, ctx.frame, ctx.caps);
        let depth = ctx.targets.view("depth").clone();
        let ids = ctx.targets.view("pick_id").clone();
        let attachments = [Some(wgpu::RenderPassColorAttachment {
            view: &ids,
            depth_slice: None,
            resolve_target: None,
            ops: wgpu::Operations { load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT), store: wgpu::StoreOp::Store },
        })];
        let mut pass = ctx.begin_render_pass(wgpu::RenderPassDescriptor {
            label: Some("picking"),
            color_attachments: &attachments,
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &depth,
                depth_ops: None,
                stencil_ops: None,
            }),
            ..Default::default()
        });
        bindings.draw(&mut pass, scene, frame, caps, [&pipelines[0], &pipelines[1]]);
    }
}
