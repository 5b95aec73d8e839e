//! GPU culling passes: clear the per-bucket counters, run `cull` over every instance slot and
//! `compact` over every draw bucket (see `shaders/cull.wgsl`), for the camera (`cull`) or for
//! each shadow cascade with its own planes (`shadow_cull`). The CPU records the same handful
//! of commands per view whatever the scene size.

use super::{buffer_binding, shader_module, storage_entry, uniform_entry};
use crate::frame::{CullView, FrameResources};
use crate::graph::{PassContext, PrepareContext, RenderPass};
use crate::reloadable::Reloadable;

const WORKGROUP: u32 = 64;

struct Pipelines {
    layout: wgpu::BindGroupLayout,
    cull: wgpu::ComputePipeline,
    compact: wgpu::ComputePipeline,
}

/// Buffer generations (and the pipelines' generation) the bind groups were built from.
type CullKey = (u64, u64, u64, u64, u64);

#[derive(Default)]
pub struct CullPass {
    /// Culls for the shadow cascades instead of the camera.
    shadow: bool,
    pipelines: Reloadable<Pipelines>,
    bind_groups: Option<(Vec<wgpu::BindGroup>, CullKey)>,
}

impl CullPass {
    /// The culling pass of the shadow cascades.
    pub fn shadow_cascades() -> Self {
        Self { shadow: true, ..Self::default() }
    }

    fn views<'a>(&self, frame: &'a FrameResources) -> Vec<CullView<'a>> {
        if self.shadow {
            frame.cascades.iter().map(crate::frame::CascadeBuffers::view).collect()
        } else {
            vec![frame.main_view()]
        }
    }

    fn create_pipelines(ctx: &PrepareContext<'_>) -> Option<Pipelines> {
        let module = shader_module(ctx, "cull.wgsl")?;
        let c = wgpu::ShaderStages::COMPUTE;
        let layout = ctx.device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("cull"),
            entries: &[
                uniform_entry(0, c),
                storage_entry(1, c, true),
                storage_entry(2, c, true),
                storage_entry(3, c, false),
                storage_entry(4, c, true),
                storage_entry(5, c, false),
                storage_entry(6, c, false),
                storage_entry(7, c, false),
                uniform_entry(8, c),
            ],
        });
        let pipeline_layout = ctx.device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("cull"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let make = |entry: &str| {
            ctx.device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(entry),
                layout: Some(&pipeline_layout),
                module: &module,
                entry_point: Some(entry),
                compilation_options: Default::default(),
                cache: None,
            })
        };
        Some(Pipelines { cull: make("cull"), compact: make("compact"), layout })
    }
}

/// Splits a 1D dispatch over x and y so it stays within the per-dimension limit.
pub fn dispatch_size(items: u32, workgroup: u32, max_per_dimension: u32) -> (u32, u32) {
    let groups = items.div_ceil(workgroup).max(1);
    if groups <= max_per_dimension { (groups, 1) } else { (max_per_dimension, groups.div_ceil(max_per_dimension)) }
}

impl RenderPass for CullPass {
    fn name(&self) -> &'static str {
        if self.shadow { "shadow_cull" } else { "cull" }
    }

    fn reads(&self) -> &'static [&'static str] {
        &["scene", "frame"]
    }

    fn writes(&self) -> &'static [&'static str] {
        if self.shadow { &["shadow_draws"] } else { &["draws"] }
    }

    fn optional(&self) -> bool {
        self.shadow
    }

    fn prepare(&mut self, ctx: &mut PrepareContext<'_>) {
        self.pipelines.prepare(ctx, Self::create_pipelines);
        let Some(pipelines) = self.pipelines.get() else {
            return;
        };
        let scene = ctx.scene;
        let key = (
            ctx.frame.generation,
            scene.instances.generation(),
            scene.sections.generation(),
            scene.bucket_offsets.generation(),
            self.pipelines.generation(),
        );
        if self.bind_groups.as_ref().is_some_and(|(_, k)| *k == key) {
            return;
        }
        let groups = self
            .views(ctx.frame)
            .iter()
            .map(|view| {
                ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("cull"),
                    layout: &pipelines.layout,
                    entries: &[
                        buffer_binding(0, &ctx.frame.frame_uniform),
                        buffer_binding(1, scene.instances.buffer()),
                        buffer_binding(2, scene.sections.buffer()),
                        buffer_binding(3, view.bucket_counts),
                        buffer_binding(4, scene.bucket_offsets.buffer()),
                        buffer_binding(5, view.visible_instances),
                        buffer_binding(6, view.draw_commands),
                        buffer_binding(7, view.draw_counts),
                        buffer_binding(8, view.uniform),
                    ],
                })
            })
            .collect();
        self.bind_groups = Some((groups, key));
    }

    fn execute(&mut self, ctx: &mut PassContext<'_>) {
        let (Some(pipelines), Some((groups, _))) = (self.pipelines.get(), &self.bind_groups) else {
            return;
        };
        if self.name() == "cull" && ctx.frame.cpu_draws.is_some() {
            // CPU-driven baseline: the main view was culled on the CPU.
            return;
        }
        let views = self.views(ctx.frame);
        for view in &views {
            ctx.encoder.clear_buffer(view.bucket_counts, 0, None);
            ctx.encoder.clear_buffer(view.draw_counts, 0, None);
            if !ctx.caps.indirect_count {
                // Buckets without a compacted command keep zero instance counts.
                ctx.encoder.clear_buffer(view.draw_commands, 0, None);
            }
        }
        let slots = ctx.scene.instance_slots();
        let buckets = ctx.scene.section_capacity() * 2;
        let max_dim = 65_535;
        let label = self.name();
        let mut pass = ctx.begin_compute_pass(label);
        for group in groups {
            pass.set_bind_group(0, group, &[]);
            pass.set_pipeline(&pipelines.cull);
            let (x, y) = dispatch_size(slots, WORKGROUP, max_dim);
            pass.dispatch_workgroups(x, y, 1);
            pass.set_pipeline(&pipelines.compact);
            pass.dispatch_workgroups(buckets.div_ceil(WORKGROUP).max(1), 1, 1);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::dispatch_size;

    #[test]
    fn large_dispatches_split_into_two_dimensions() {
        assert_eq!(dispatch_size(100, 64, 65_535), (2, 1));
        let (x, y) = dispatch_size(10_000_000, 64, 65_535);
        assert!(x <= 65_535 && u64::from(x) * u64::from(y) * 64 >= 10_000_000);
    }
}
