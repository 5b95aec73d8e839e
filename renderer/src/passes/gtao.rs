//! GTAO pass: horizon-based ambient occlusion from depth and G-buffer normals at half or full
//! resolution, a depth-aware denoise, temporal accumulation into a ping-pong history and a
//! depth-aware upsample into the full-resolution `ao` target (see `shaders/gtao.wgsl`). Four
//! fullscreen render passes, timed as one graph pass.

use super::{buffer_binding, fullscreen_pipeline_entry, shader_module, texture_entry, uniform_entry};
use crate::ao::{AoResolution, ao_size};
use crate::graph::{PassContext, PrepareContext, RenderPass};
use crate::reloadable::Reloadable;

/// Format of the full-resolution occlusion the lighting pass reads (16-bit: 8 bits showed
/// faint contour steps in bright ambient).
pub const AO_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R16Float;
/// Raw and denoised occlusion: visibility and linear depth.
const WORK_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rg16Float;
/// History: visibility, linear depth, frame counter, frames averaged.
const HISTORY_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;

struct Pipelines {
    layout: wgpu::BindGroupLayout,
    gtao: wgpu::RenderPipeline,
    denoise: wgpu::RenderPipeline,
    temporal: wgpu::RenderPipeline,
    resolve: wgpu::RenderPipeline,
}

/// Occlusion-resolution textures, reallocated with the viewport or the resolution setting.
struct WorkTextures {
    raw: wgpu::TextureView,
    denoised: wgpu::TextureView,
    history: [wgpu::TextureView; 2],
}

/// Bind groups of one frame parity (which history is read, which written).
struct Groups {
    gtao: wgpu::BindGroup,
    denoise: wgpu::BindGroup,
    temporal: wgpu::BindGroup,
    resolve: wgpu::BindGroup,
}

type Key = (u64, u64, AoResolution, u64);

#[derive(Default)]
pub struct GtaoPass {
    pipelines: Reloadable<Pipelines>,
    textures: Option<(WorkTextures, Key)>,
    groups: Option<([Groups; 2], Key)>,
    /// History written last frame (0 or 1).
    parity: usize,
    active: bool,
}

fn work_texture(
    device: &wgpu::Device,
    label: &str,
    size: (u32, u32),
    format: wgpu::TextureFormat,
) -> wgpu::TextureView {
    device
        .create_texture(&wgpu::TextureDescriptor {
            label: Some(label),
            size: wgpu::Extent3d { width: size.0, height: size.1, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        })
        .create_view(&wgpu::TextureViewDescriptor::default())
}

impl GtaoPass {
    fn create(ctx: &PrepareContext<'_>) -> Option<Pipelines> {
        let module = shader_module(ctx, "gtao.wgsl")?;
        let unfilterable = wgpu::TextureSampleType::Float { filterable: false };
        let d2 = wgpu::TextureViewDimension::D2;
        let layout = ctx.device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("gtao"),
            entries: &[
                uniform_entry(0, wgpu::ShaderStages::FRAGMENT),
                texture_entry(1, unfilterable, d2),
                texture_entry(2, unfilterable, d2),
                texture_entry(3, unfilterable, d2),
                texture_entry(4, unfilterable, d2),
            ],
        });
        let make =
            |entry: &str, format| fullscreen_pipeline_entry(ctx.device, entry, &module, entry, &[&layout], format);
        Some(Pipelines {
            gtao: make("fs_gtao", WORK_FORMAT),
            denoise: make("fs_denoise", WORK_FORMAT),
            temporal: make("fs_temporal", HISTORY_FORMAT),
            resolve: make("fs_resolve", AO_FORMAT),
            layout,
        })
    }

    fn bind(
        ctx: &PrepareContext<'_>,
        p: &Pipelines,
        input: &wgpu::TextureView,
        history: &wgpu::TextureView,
    ) -> wgpu::BindGroup {
        let view = |binding, view| wgpu::BindGroupEntry { binding, resource: wgpu::BindingResource::TextureView(view) };
        ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("gtao"),
            layout: &p.layout,
            entries: &[
                buffer_binding(0, &ctx.frame.ao.uniform),
                view(1, ctx.targets.view("depth")),
                view(2, ctx.targets.view("gbuffer_normal")),
                view(3, input),
                view(4, history),
            ],
        })
    }
}

impl RenderPass for GtaoPass {
    fn name(&self) -> &'static str {
        "gtao"
    }

    fn reads(&self) -> &'static [&'static str] {
        &["frame", "depth", "gbuffer_normal"]
    }

    fn writes(&self) -> &'static [&'static str] {
        &["ao"]
    }

    fn optional(&self) -> bool {
        true
    }

    fn prepare(&mut self, ctx: &mut PrepareContext<'_>) {
        self.active = ctx.frame.ao.enabled;
        if !self.active {
            return;
        }
        self.pipelines.prepare(ctx, Self::create);
        let Some(p) = self.pipelines.get() else { return };
        let key = (ctx.targets.generation, ctx.frame.generation, ctx.frame.ao.resolution, self.pipelines.generation());
        if self.textures.as_ref().is_none_or(|(_, k)| k.0 != key.0 || k.2 != key.2) {
            let size = ao_size(ctx.targets.size, key.2);
            let textures = WorkTextures {
                raw: work_texture(ctx.device, "gtao raw", size, WORK_FORMAT),
                denoised: work_texture(ctx.device, "gtao denoised", size, WORK_FORMAT),
                history: [
                    work_texture(ctx.device, "gtao history 0", size, HISTORY_FORMAT),
                    work_texture(ctx.device, "gtao history 1", size, HISTORY_FORMAT),
                ],
            };
            self.textures = Some((textures, key));
            self.groups = None;
        }
        if self.groups.as_ref().is_some_and(|(_, k)| *k == key) {
            return;
        }
        let Some((t, _)) = &self.textures else { return };
        // Parity i reads history i and writes history 1 - i.
        let groups = [0, 1].map(|read| Groups {
            gtao: Self::bind(ctx, p, &t.denoised, &t.history[read]),
            denoise: Self::bind(ctx, p, &t.raw, &t.history[read]),
            temporal: Self::bind(ctx, p, &t.denoised, &t.history[read]),
            resolve: Self::bind(ctx, p, &t.history[1 - read], &t.raw),
        });
        self.groups = Some((groups, key));
    }

    fn has_work(&self) -> bool {
        self.active && self.groups.is_some()
    }

    fn execute(&mut self, ctx: &mut PassContext<'_>) {
        let (Some(p), Some((t, _)), Some((groups, _))) = (self.pipelines.get(), &self.textures, &self.groups) else {
            return;
        };
        let read = self.parity;
        let g = &groups[read];
        let ao_view = ctx.targets.view("ao").clone();
        let steps: [(&wgpu::RenderPipeline, &wgpu::BindGroup, &wgpu::TextureView, &str); 4] = [
            (&p.gtao, &g.gtao, &t.raw, "gtao"),
            (&p.denoise, &g.denoise, &t.denoised, "gtao denoise"),
            (&p.temporal, &g.temporal, &t.history[1 - read], "gtao temporal"),
            (&p.resolve, &g.resolve, &ao_view, "gtao resolve"),
        ];
        let count = steps.len();
        for (index, (pipeline, group, target, label)) in steps.into_iter().enumerate() {
            let attachments = [Some(wgpu::RenderPassColorAttachment {
                view: target,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations { load: wgpu::LoadOp::Clear(wgpu::Color::WHITE), store: wgpu::StoreOp::Store },
            })];
            let mut pass = ctx.begin_render_pass_of(
                wgpu::RenderPassDescriptor {
                    label: Some(label),
                    color_attachments: &attachments,
                    ..Default::default()
                },
                index,
                count,
            );
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, group, &[]);
            pass.draw(0..3, 0..1);
        }
        self.parity = 1 - read;
    }
}
