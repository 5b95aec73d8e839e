//! Picking: on request only, draws the culled instances again into the `pick_id` target
//! (`R32Uint`, instance slot + 1, 0 where nothing is), with a depth buffer of its own so that
//! the nearest surface the user can see wins, blended ones included (they are absent from the
//! prepass depth): masked materials are alpha-tested like the prepass and blended ones count
//! only where their alpha is visible (`shaders/picking.wgsl`). Only the requested pixel is
//! rasterised (a 1x1 scissor). The renderer copies that pixel out and maps it asynchronously
//! ([`crate::picking`]); a frame without a request records nothing here.

use super::{DEPTH_FORMAT, GeometryBindings, geometry_pipelines_with_depth, shader_module};
use crate::graph::{PassContext, PrepareContext, RenderPass};
use crate::reloadable::Reloadable;

pub const PICK_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R32Uint;

/// The picking pass's own depth buffer, the size of the `pick_id` target.
struct PickDepth {
    view: wgpu::TextureView,
    size: (u32, u32),
}

#[derive(Default)]
pub struct PickingPass {
    bindings: Option<GeometryBindings>,
    pipelines: Reloadable<Vec<wgpu::RenderPipeline>>,
    depth: Option<PickDepth>,
    requested: bool,
}

impl RenderPass for PickingPass {
    fn name(&self) -> &'static str {
        "picking"
    }

    fn reads(&self) -> &'static [&'static str] {
        &["scene", "frame", "draws"]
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
                depth_write_enabled: Some(true),
                // Reverse-Z: nearer is greater.
                depth_compare: Some(wgpu::CompareFunction::Greater),
                stencil: wgpu::StencilState::default(),
                bias: wgpu::DepthBiasState::default(),
            };
            let targets =
                [Some(wgpu::ColorTargetState { format: PICK_FORMAT, blend: None, write_mask: wgpu::ColorWrites::ALL })];
            Some(geometry_pipelines_with_depth(
                ctx.device,
                bindings,
                &module,
                &targets,
                depth,
                crate::frame::DRAW_LISTS,
            ))
        });
        bindings.prepare(ctx);
        let size = ctx.targets.size;
        if self.depth.as_ref().is_none_or(|d| d.size != size) {
            let texture = ctx.device.create_texture(&wgpu::TextureDescriptor {
                label: Some("pick depth"),
                size: wgpu::Extent3d { width: size.0.max(1), height: size.1.max(1), depth_or_array_layers: 1 },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: DEPTH_FORMAT,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
                view_formats: &[],
            });
            let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
            self.depth = Some(PickDepth { view, size });
        }
    }

    fn has_work(&self) -> bool {
        self.requested && self.pipelines.get().is_some()
    }

    fn execute(&mut self, ctx: &mut PassContext<'_>) {
        let (Some(bindings), Some(pipelines), Some(depth), Some(pixel)) =
            (&self.bindings, self.pipelines.get(), &self.depth, ctx.frame.pick_pixel)
        else {
            return;
        };
        let (scene, frame, caps) = (ctx.scene, ctx.frame, ctx.caps);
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
                view: &depth.view,
                depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(0.0), store: wgpu::StoreOp::Discard }),
                stencil_ops: None,
            }),
            ..Default::default()
        });
        // Only the copied texel matters; the request was checked to lie inside the frame.
        if pixel[0] < depth.size.0 && pixel[1] < depth.size.1 {
            pass.set_scissor_rect(pixel[0], pixel[1], 1, 1);
        }
        bindings.draw(&mut pass, scene, frame, caps, pipelines);
    }
}
