//! Shadow atlas: draws each cascade's culled casters (the same indirect draws as the camera,
//! from `shadow_cull`) into its layer of the `Depth32Float` array. Forward Z (cleared to 1,
//! compare Less) with a slope-scaled rasteriser bias; masked materials alpha-test.

use super::{GeometryBindings, geometry_pipelines_biased, shader_module};
use crate::graph::{PassContext, PrepareContext, RenderPass};
use crate::reloadable::Reloadable;

#[derive(Default)]
pub struct ShadowAtlasPass {
    bindings: Option<GeometryBindings>,
    pipelines: Reloadable<Vec<wgpu::RenderPipeline>>,
    /// A light casts shadows this frame.
    active: bool,
}

impl RenderPass for ShadowAtlasPass {
    fn name(&self) -> &'static str {
        "shadow_atlas"
    }

    fn reads(&self) -> &'static [&'static str] {
        &["scene", "frame", "shadow_draws"]
    }

    fn writes(&self) -> &'static [&'static str] {
        &["shadow_atlas"]
    }

    fn optional(&self) -> bool {
        true
    }

    fn has_work(&self) -> bool {
        self.active
    }

    fn prepare(&mut self, ctx: &mut PrepareContext<'_>) {
        self.active = ctx.frame.shadows;
        let bindings =
            self.bindings.get_or_insert_with(|| GeometryBindings::new(ctx.device, ctx.caps.bindless_textures));
        self.pipelines.prepare(ctx, |ctx| {
            let module = shader_module(ctx, "depth_prepass.wgsl")?;
            Some(geometry_pipelines_biased(
                ctx.device,
                bindings,
                &module,
                &[],
                wgpu::CompareFunction::Less,
                wgpu::DepthBiasState { constant: 0, slope_scale: 1.5, clamp: 0.0 },
            ))
        });
        let views = ctx.frame.cascades.views();
        bindings.prepare_views(ctx, &views);
    }

    fn execute(&mut self, ctx: &mut PassContext<'_>) {
        let (Some(bindings), Some(pipelines)) = (&self.bindings, self.pipelines.get()) else {
            return;
        };
        let (scene, frame, caps) = (ctx.scene, ctx.frame, ctx.caps);
        for (index, layer) in frame.shadow_atlas.layer_views.iter().enumerate() {
            let mut pass = ctx.begin_render_pass(wgpu::RenderPassDescriptor {
                label: Some("shadow cascade"),
                color_attachments: &[],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: layer,
                    depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(1.0), store: wgpu::StoreOp::Store }),
                    stencil_ops: None,
                }),
                ..Default::default()
            });
            let view = frame.cascades.view(index);
            bindings.draw_view(&mut pass, scene, frame, index, view, caps, pipelines);
        }
    }
}
