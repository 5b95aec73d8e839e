//! Depth prepass: draws every culled instance into reverse-Z `Depth32Float` (cleared to 0,
//! compare Greater) so the G-buffer shades each pixel once. Masked materials alpha-test here.

use super::{GeometryBindings, geometry_pipelines, shader_module};
use crate::graph::{PassContext, PrepareContext, RenderPass};
use crate::reloadable::Reloadable;

#[derive(Default)]
pub struct DepthPrepass {
    bindings: Option<GeometryBindings>,
    pipelines: Reloadable<Vec<wgpu::RenderPipeline>>,
}

impl RenderPass for DepthPrepass {
    fn name(&self) -> &'static str {
        "depth_prepass"
    }

    fn reads(&self) -> &'static [&'static str] {
        &["scene", "frame", "draws"]
    }

    fn writes(&self) -> &'static [&'static str] {
        &["depth"]
    }

    fn optional(&self) -> bool {
        true
    }

    fn prepare(&mut self, ctx: &mut PrepareContext<'_>) {
        let bindings =
            self.bindings.get_or_insert_with(|| GeometryBindings::new(ctx.device, ctx.caps.bindless_textures));
        self.pipelines.prepare(ctx, |ctx| {
            let module = shader_module(ctx, "depth_prepass.wgsl")?;
            Some(geometry_pipelines(ctx.device, bindings, &module, &[], wgpu::CompareFunction::Greater))
        });
        bindings.prepare(ctx);
    }

    fn execute(&mut self, ctx: &mut PassContext<'_>) {
        let (Some(bindings), Some(pipelines)) = (&self.bindings, self.pipelines.get()) else {
            return;
        };
        let (scene, frame, caps) = (ctx.scene, ctx.frame, ctx.caps);
        let depth = ctx.targets.view("depth").clone();
        let mut pass = ctx.begin_render_pass(wgpu::RenderPassDescriptor {
            label: Some("depth prepass"),
            color_attachments: &[],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &depth,
                depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(0.0), store: wgpu::StoreOp::Store }),
                stencil_ops: None,
            }),
            ..Default::default()
        });
        bindings.draw(&mut pass, scene, frame, caps, pipelines);
    }
}
