//! GPU culling passes: clear the per-bucket counters, run `cull` over every instance slot and
//! `compact` over every draw bucket (see `shaders/cull.wgsl`), for the camera (`cull`) or for
//! all shadow cascades at once (`shadow_cull`: `cull_cascades` reads each instance once and
//! tests it against every cascade's frustum, `compact_cascades` writes every cascade's
//! draws). With occlusion culling on, `cull` also tests against last frame's Hi-Z pyramid and
//! `occlusion_cull` (phase 2, after `hiz`) re-tests what it rejected, dispatched indirectly
//! over the rejects, and compacts again (see `crate::occlusion`). The CPU records the same
//! handful of commands per view whatever the scene size.

use super::{buffer_binding, shader_module, storage_entry, uniform_entry};
use crate::frame::{CullView, FrameResources};
use crate::graph::{PassContext, PrepareContext, RenderPass};
use crate::reloadable::Reloadable;

const WORKGROUP: u32 = 64;

struct Pipelines {
    layout: wgpu::BindGroupLayout,
    occlusion_layout: wgpu::BindGroupLayout,
    cull: wgpu::ComputePipeline,
    cull_late: wgpu::ComputePipeline,
    compact: wgpu::ComputePipeline,
    cull_cascades: wgpu::ComputePipeline,
    compact_cascades: wgpu::ComputePipeline,
    /// Writes `cull_late`'s workgroup count from phase 1's reject count into `late_dispatch`.
    late_args: wgpu::ComputePipeline,
    /// Phase 2's indirect dispatch arguments, and the group `late_args` writes them through.
    late_dispatch: (wgpu::Buffer, wgpu::BindGroup),
}

/// Which culling a [`CullPass`] runs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
enum CullKind {
    /// The camera: frustum, then phase 1 of occlusion culling where enabled.
    #[default]
    Camera,
    /// The shadow cascades, together: frustum only.
    Shadow,
    /// Phase 2 of occlusion culling for the camera.
    Late,
}

/// Buffer generations (and the pipelines' generation) the bind groups were built from.
type CullKey = (u64, u64, u64, u64, u64);

#[derive(Default)]
pub struct CullPass {
    kind: CullKind,
    pipelines: Reloadable<Pipelines>,
    /// The culling group and the occlusion group.
    bind_groups: Option<((wgpu::BindGroup, wgpu::BindGroup), CullKey)>,
    /// Occlusion culling is on this frame.
    occlusion: bool,
    /// A light casts shadows this frame (what the shadow cascades' culling waits for).
    shadows: bool,
}

impl CullPass {
    /// The culling pass of the shadow cascades.
    pub fn shadow_cascades() -> Self {
        Self { kind: CullKind::Shadow, ..Self::default() }
    }

    /// Phase 2 of occlusion culling: re-tests what `cull` rejected against this frame's pyramid.
    pub fn occlusion_late() -> Self {
        Self { kind: CullKind::Late, ..Self::default() }
    }

    /// The views this pass binds: the camera's, or the cascades' shared buffers (cascade 0's
    /// view of them; the cascade entries find each cascade's run from `GpuCascadeCull`).
    fn view<'a>(&self, frame: &'a FrameResources) -> CullView<'a> {
        if self.kind == CullKind::Shadow { frame.cascades.view(0) } else { frame.main_view() }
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
        let occlusion_layout = ctx.device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("cull occlusion"),
            entries: &[uniform_entry(0, c), storage_entry(1, c, false), uniform_entry(2, c)],
        });
        let pipeline_layout = ctx.device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("cull"),
            bind_group_layouts: &[Some(&layout), Some(&occlusion_layout)],
            immediate_size: 0,
        });
        let late_args_layout = ctx.device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("cull late args"),
            entries: &[storage_entry(0, c, false)],
        });
        let late_args_pipeline_layout = ctx.device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("cull late args"),
            bind_group_layouts: &[None, Some(&occlusion_layout), Some(&late_args_layout)],
            immediate_size: 0,
        });
        let late_dispatch = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("occlusion_cull dispatch"),
            size: 12,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::INDIRECT,
            mapped_at_creation: false,
        });
        let late_dispatch_group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("cull late args"),
            layout: &late_args_layout,
            entries: &[buffer_binding(0, &late_dispatch)],
        });
        let make_with = |entry: &str, layout: &wgpu::PipelineLayout, constants: &[(&str, f64)]| {
            ctx.device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(entry),
                layout: Some(layout),
                module: &module,
                entry_point: Some(entry),
                compilation_options: wgpu::PipelineCompilationOptions { constants, ..Default::default() },
                cache: None,
            })
        };
        let make = |entry: &str, layout: &wgpu::PipelineLayout| make_with(entry, layout, &[]);
        // The compaction entries write commands the way the geometry passes will draw them.
        let first_instance = [("indirect_first_instance", f64::from(u8::from(ctx.caps.indirect_first_instance)))];
        Some(Pipelines {
            cull: make("cull", &pipeline_layout),
            cull_late: make("cull_late", &pipeline_layout),
            compact: make_with("compact", &pipeline_layout, &first_instance),
            cull_cascades: make("cull_cascades", &pipeline_layout),
            compact_cascades: make_with("compact_cascades", &pipeline_layout, &first_instance),
            late_args: make("late_args", &late_args_pipeline_layout),
            layout,
            occlusion_layout,
            late_dispatch: (late_dispatch, late_dispatch_group),
        })
    }
}

/// Splits a 1D dispatch over x and y so it stays within the per-dimension limit.
pub fn dispatch_size(items: u32, workgroup: u32, max_per_dimension: u32) -> (u32, u32) {
    let groups = items.div_ceil(workgroup).max(1);
    if groups <= max_per_dimension { (groups, 1) } else { (max_per_dimension, groups.div_ceil(max_per_dimension)) }
}

impl RenderPass for CullPass {
    fn name(&self) -> &'static str {
        match self.kind {
            CullKind::Camera => "cull",
            CullKind::Shadow => "shadow_cull",
            CullKind::Late => "occlusion_cull",
        }
    }

    fn reads(&self) -> &'static [&'static str] {
        match self.kind {
            CullKind::Late => &["scene", "frame", "draws", "hiz"],
            _ => &["scene", "frame"],
        }
    }

    fn writes(&self) -> &'static [&'static str] {
        if self.kind == CullKind::Shadow { &["shadow_draws"] } else { &["draws"] }
    }

    fn optional(&self) -> bool {
        self.kind != CullKind::Camera
    }

    fn has_work(&self) -> bool {
        match self.kind {
            CullKind::Camera => true,
            CullKind::Shadow => self.shadows,
            CullKind::Late => self.occlusion,
        }
    }

    fn prepare(&mut self, ctx: &mut PrepareContext<'_>) {
        self.occlusion = ctx.frame.hiz.enabled && ctx.frame.cpu_draws.is_none();
        self.shadows = ctx.frame.shadows;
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
        let hiz = &ctx.frame.hiz;
        let occlusion_uniform = if self.kind == CullKind::Shadow { &hiz.off_uniform } else { &hiz.uniform };
        let view = self.view(ctx.frame);
        let occlusion = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("cull occlusion"),
            layout: &pipelines.occlusion_layout,
            entries: &[
                buffer_binding(0, occlusion_uniform),
                buffer_binding(1, &hiz.buffer),
                buffer_binding(2, &ctx.frame.cascades.cull_uniform),
            ],
        });
        let cull = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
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
        });
        self.bind_groups = Some(((cull, occlusion), key));
    }

    fn execute(&mut self, ctx: &mut PassContext<'_>) {
        let (Some(pipelines), Some(((group, occlusion), _))) = (self.pipelines.get(), &self.bind_groups) else {
            return;
        };
        if self.kind != CullKind::Shadow && ctx.frame.cpu_draws.is_some() {
            // CPU-driven baseline: the main view was culled on the CPU.
            return;
        }
        let slots = ctx.scene.instance_slots();
        let buckets = ctx.scene.section_capacity() * 2;
        let max_dim = 65_535;
        let view = self.view(ctx.frame);
        if self.kind == CullKind::Late {
            let (args, args_group) = &pipelines.late_dispatch;
            // Bucket counts carry on from phase 1; the commands and their counts are rebuilt.
            ctx.encoder.clear_buffer(view.draw_counts, 0, Some(12));
            ctx.encoder.clear_buffer(view.draw_counts, 16, Some(8));
            let mut pass = ctx.begin_compute_pass("occlusion_cull");
            pass.set_bind_group(1, occlusion, &[]);
            pass.set_bind_group(2, args_group, &[]);
            pass.set_pipeline(&pipelines.late_args);
            pass.dispatch_workgroups(1, 1, 1);
            // Phase 2 runs over phase 1's rejects only.
            pass.set_bind_group(0, group, &[]);
            pass.set_pipeline(&pipelines.cull_late);
            pass.dispatch_workgroups_indirect(args, 0);
            pass.set_pipeline(&pipelines.compact);
            pass.dispatch_workgroups(buckets.div_ceil(WORKGROUP).max(1), 1, 1);
            return;
        }
        if self.kind == CullKind::Camera {
            ctx.encoder.clear_buffer(&ctx.frame.hiz.buffer, 0, Some(4));
        }
        ctx.encoder.clear_buffer(view.bucket_counts, 0, None);
        ctx.encoder.clear_buffer(view.draw_counts, 0, None);
        if !ctx.caps.indirect_count {
            // Buckets without a compacted command keep zero instance counts.
            ctx.encoder.clear_buffer(view.draw_commands, 0, None);
        }
        let (cull, compact, compact_items) = if self.kind == CullKind::Shadow {
            let cascade_buckets = crate::shadow::CASCADES as u32 * ctx.frame.cascades.section_capacity * 2;
            (&pipelines.cull_cascades, &pipelines.compact_cascades, cascade_buckets)
        } else {
            (&pipelines.cull, &pipelines.compact, buckets)
        };
        let mut pass = ctx.begin_compute_pass(self.name());
        pass.set_bind_group(0, group, &[]);
        pass.set_bind_group(1, occlusion, &[]);
        pass.set_pipeline(cull);
        let (x, y) = dispatch_size(slots, WORKGROUP, max_dim);
        pass.dispatch_workgroups(x, y, 1);
        pass.set_pipeline(compact);
        pass.dispatch_workgroups(compact_items.div_ceil(WORKGROUP).max(1), 1, 1);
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
