//! Hi-Z pass: builds the depth pyramid of `crate::occlusion` from the depth prepass with one
//! compute dispatch per mip (`shaders/hiz.wgsl`, farthest = minimum reverse-Z depth). Phase 2
//! of occlusion culling tests against it this frame, phase 1 next frame.

use wgpu::util::DeviceExt;

use super::{shader_module, storage_entry, texture_entry, uniform_entry};
use crate::graph::{PassContext, PrepareContext, RenderPass};
use crate::occlusion::mip_layout;
use crate::reloadable::Reloadable;

const WORKGROUP: u32 = 8;

struct Pipeline {
    layout: wgpu::BindGroupLayout,
    reduce: wgpu::ComputePipeline,
}

/// One bind group per mip with the size it writes.
type MipGroups = Vec<(wgpu::BindGroup, (u32, u32))>;

#[derive(Default)]
pub struct HizPass {
    pipeline: Reloadable<Pipeline>,
    groups: Option<(MipGroups, (u64, u64, u64))>,
    active: bool,
}

impl HizPass {
    fn create(ctx: &PrepareContext<'_>) -> Option<Pipeline> {
        let module = shader_module(ctx, "hiz.wgsl")?;
        let c = wgpu::ShaderStages::COMPUTE;
        let depth = wgpu::BindGroupLayoutEntry {
            visibility: c,
            ..texture_entry(0, wgpu::TextureSampleType::Float { filterable: false }, wgpu::TextureViewDimension::D2)
        };
        let layout = ctx.device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("hiz"),
            entries: &[depth, storage_entry(1, c, false), uniform_entry(2, c)],
        });
        let pipeline_layout = ctx.device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("hiz"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let reduce = ctx.device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("hiz reduce"),
            layout: Some(&pipeline_layout),
            module: &module,
            entry_point: Some("reduce"),
            compilation_options: Default::default(),
            cache: None,
        });
        Some(Pipeline { layout, reduce })
    }
}

impl RenderPass for HizPass {
    fn name(&self) -> &'static str {
        "hiz"
    }

    fn reads(&self) -> &'static [&'static str] {
        &["frame", "depth"]
    }

    fn writes(&self) -> &'static [&'static str] {
        &["hiz"]
    }

    fn optional(&self) -> bool {
        true
    }

    fn prepare(&mut self, ctx: &mut PrepareContext<'_>) {
        self.active = ctx.frame.hiz.enabled && ctx.frame.cpu_draws.is_none();
        if !self.active {
            return;
        }
        self.pipeline.prepare(ctx, Self::create);
        let Some(p) = self.pipeline.get() else { return };
        let key = (ctx.targets.generation, ctx.frame.generation, self.pipeline.generation());
        if self.groups.as_ref().is_some_and(|(_, k)| *k == key) {
            return;
        }
        let hiz = &ctx.frame.hiz;
        let mips = mip_layout(hiz.size);
        let start = hiz.pyramid_start();
        let groups = mips
            .iter()
            .enumerate()
            .map(|(mip, &(size, offset))| {
                let (source_size, source_offset) = if mip == 0 { (ctx.targets.size, 0) } else { mips[mip - 1] };
                let params: [u32; 8] = [
                    source_size.0,
                    source_size.1,
                    size.0,
                    size.1,
                    start + source_offset,
                    start + offset,
                    u32::from(mip == 0),
                    0,
                ];
                // Written once per pyramid size, not per frame.
                let uniform = ctx.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("hiz mip"),
                    contents: bytemuck::cast_slice(&params),
                    usage: wgpu::BufferUsages::UNIFORM,
                });
                let group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("hiz mip"),
                    layout: &p.layout,
                    entries: &[
                        wgpu::BindGroupEntry {
                            binding: 0,
                            resource: wgpu::BindingResource::TextureView(ctx.targets.view("depth")),
                        },
                        super::buffer_binding(1, &hiz.buffer),
                        super::buffer_binding(2, &uniform),
                    ],
                });
                (group, size)
            })
            .collect();
        self.groups = Some((groups, key));
    }

    fn has_work(&self) -> bool {
        self.active && self.groups.is_some()
    }

    fn execute(&mut self, ctx: &mut PassContext<'_>) {
        let (Some(p), Some((groups, _))) = (self.pipeline.get(), &self.groups) else {
            return;
        };
        let mut pass = ctx.begin_compute_pass("hiz");
        pass.set_pipeline(&p.reduce);
        // Each dispatch reads the mip the one before wrote: wgpu orders storage writes between
        // dispatches of a pass.
        for (group, size) in groups {
            pass.set_bind_group(0, group, &[]);
            pass.dispatch_workgroups(size.0.div_ceil(WORKGROUP), size.1.div_ceil(WORKGROUP), 1);
        }
    }
}
