//! Deferred lighting: one fullscreen triangle reads depth, the G-buffer and the shadow atlas
//! the sky LUTs and the image-based ambient maps, and writes linear HDR radiance with the sky behind geometry (see
//! `shaders/lighting.wgsl`), or a debug view of one channel.

use super::{
    GBUFFER_FORMATS, HDR_FORMAT, buffer_binding, fullscreen_pipeline, gbuffer::GBUFFER_TARGETS, shader_module,
    storage_entry, texture_entry, uniform_entry,
};
use crate::graph::{PassContext, PrepareContext, RenderPass};
use crate::reloadable::Reloadable;

struct Pipeline {
    layouts: [wgpu::BindGroupLayout; 4],
    pipeline: wgpu::RenderPipeline,
    shadow_sampler: wgpu::Sampler,
    lut_sampler: wgpu::Sampler,
    /// Bound instead of the `ao` target while GTAO is off.
    no_ao: wgpu::TextureView,
}

/// A 1x1 white `R8Unorm` texture: no occlusion.
fn white_texture(device: &wgpu::Device, queue: &wgpu::Queue) -> wgpu::TextureView {
    use wgpu::util::DeviceExt;
    device
        .create_texture_with_data(
            queue,
            &wgpu::TextureDescriptor {
                label: Some("no ambient occlusion"),
                size: wgpu::Extent3d { width: 1, height: 1, depth_or_array_layers: 1 },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: wgpu::TextureFormat::R8Unorm,
                usage: wgpu::TextureUsages::TEXTURE_BINDING,
                view_formats: &[],
            },
            wgpu::util::TextureDataOrder::LayerMajor,
            &[255],
        )
        .create_view(&wgpu::TextureViewDescriptor::default())
}

/// Generations (frame, lights, targets, pipelines) the bind groups were built from, and
/// whether GTAO is bound.
type BindingKey = (u64, u64, u64, u64, bool);

#[derive(Default)]
pub struct LightingPass {
    pipeline: Reloadable<Pipeline>,
    groups: Option<([wgpu::BindGroup; 4], BindingKey)>,
}

impl LightingPass {
    fn create(ctx: &PrepareContext<'_>) -> Option<Pipeline> {
        let module = shader_module(ctx, "lighting.wgsl")?;
        let f = wgpu::ShaderStages::FRAGMENT;
        let scene_layout = ctx.device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("lighting scene"),
            entries: &[uniform_entry(0, f), storage_entry(1, f, true)],
        });
        let unfilterable = wgpu::TextureSampleType::Float { filterable: false };
        let d2 = wgpu::TextureViewDimension::D2;
        let mut entries = vec![texture_entry(0, unfilterable, d2)];
        for (i, format) in (0u32..).zip(GBUFFER_FORMATS) {
            let sample_type = match format.sample_type(None, None) {
                Some(uint @ wgpu::TextureSampleType::Uint) => uint,
                _ => unfilterable,
            };
            entries.push(texture_entry(1 + i, sample_type, d2));
        }
        // The GTAO result (or the white fallback).
        entries.push(texture_entry(1 + GBUFFER_FORMATS.len() as u32, unfilterable, d2));
        let gbuffer_layout = ctx
            .device
            .create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some("gbuffer"), entries: &entries });
        let shadow_layout = ctx.device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("lighting shadow"),
            entries: &[
                uniform_entry(0, f),
                texture_entry(1, wgpu::TextureSampleType::Depth, wgpu::TextureViewDimension::D2Array),
                wgpu::BindGroupLayoutEntry {
                    binding: 2,
                    visibility: f,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Comparison),
                    count: None,
                },
                texture_entry(3, unfilterable, wgpu::TextureViewDimension::D2Array),
            ],
        });
        let filterable = wgpu::TextureSampleType::Float { filterable: true };
        let environment_layout = ctx.device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("lighting environment"),
            entries: &[
                uniform_entry(0, f),
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: f,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                    count: None,
                },
                texture_entry(2, filterable, d2),
                texture_entry(3, filterable, d2),
                texture_entry(4, filterable, d2),
                texture_entry(5, filterable, wgpu::TextureViewDimension::Cube),
                texture_entry(6, filterable, wgpu::TextureViewDimension::Cube),
                texture_entry(7, filterable, d2),
            ],
        });
        let pipeline = fullscreen_pipeline(
            ctx.device,
            "lighting",
            &module,
            &[&scene_layout, &gbuffer_layout, &shadow_layout, &environment_layout],
            HDR_FORMAT,
        );
        let shadow_sampler = ctx.device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("shadow comparison"),
            address_mode_u: wgpu::AddressMode::ClampToEdge,
            address_mode_v: wgpu::AddressMode::ClampToEdge,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            // Forward Z: lit where the receiver is no farther than the stored caster depth.
            compare: Some(wgpu::CompareFunction::LessEqual),
            ..Default::default()
        });
        Some(Pipeline {
            layouts: [scene_layout, gbuffer_layout, shadow_layout, environment_layout],
            pipeline,
            shadow_sampler,
            lut_sampler: crate::sky::lut_sampler(ctx.device),
            no_ao: white_texture(ctx.device, ctx.queue),
        })
    }
}

impl RenderPass for LightingPass {
    fn name(&self) -> &'static str {
        "lighting"
    }

    fn reads(&self) -> &'static [&'static str] {
        &[
            "frame",
            "scene",
            "depth",
            "gbuffer_albedo",
            "gbuffer_normal",
            "gbuffer_orm",
            "gbuffer_emissive",
            "gbuffer_layers",
        ]
    }

    fn writes(&self) -> &'static [&'static str] {
        &["hdr"]
    }

    fn prepare(&mut self, ctx: &mut PrepareContext<'_>) {
        self.pipeline.prepare(ctx, Self::create);
        let Some(p) = self.pipeline.get() else { return };
        // GTAO is applied when its pass ran this frame.
        let ao = (ctx.written_before)("ao") && ctx.frame.ao.enabled;
        let key = (
            ctx.frame.generation,
            ctx.scene.lights_table.generation(),
            ctx.targets.generation,
            self.pipeline.generation(),
            ao,
        );
        if self.groups.as_ref().is_some_and(|(_, k)| *k == key) {
            return;
        }
        let scene_group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("lighting scene"),
            layout: &p.layouts[0],
            entries: &[buffer_binding(0, &ctx.frame.frame_uniform), buffer_binding(1, ctx.scene.lights_table.buffer())],
        });
        let mut entries = vec![wgpu::BindGroupEntry {
            binding: 0,
            resource: wgpu::BindingResource::TextureView(ctx.targets.view("depth")),
        }];
        for (i, name) in GBUFFER_TARGETS.iter().enumerate() {
            entries.push(wgpu::BindGroupEntry {
                binding: 1 + i as u32,
                resource: wgpu::BindingResource::TextureView(ctx.targets.view(name)),
            });
        }
        entries.push(wgpu::BindGroupEntry {
            binding: 1 + GBUFFER_TARGETS.len() as u32,
            resource: wgpu::BindingResource::TextureView(if ao { ctx.targets.view("ao") } else { &p.no_ao }),
        });
        let gbuffer_group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("gbuffer"),
            layout: &p.layouts[1],
            entries: &entries,
        });
        let atlas = &ctx.frame.shadow_atlas.array_view;
        let shadow_group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("lighting shadow"),
            layout: &p.layouts[2],
            entries: &[
                buffer_binding(0, &ctx.frame.shadow_uniform),
                wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::TextureView(atlas) },
                wgpu::BindGroupEntry { binding: 2, resource: wgpu::BindingResource::Sampler(&p.shadow_sampler) },
                wgpu::BindGroupEntry { binding: 3, resource: wgpu::BindingResource::TextureView(atlas) },
            ],
        });
        let sky = &ctx.frame.sky;
        let view = |binding, view| wgpu::BindGroupEntry { binding, resource: wgpu::BindingResource::TextureView(view) };
        let environment_group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("lighting environment"),
            layout: &p.layouts[3],
            entries: &[
                buffer_binding(0, &sky.uniform),
                wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::Sampler(&p.lut_sampler) },
                view(2, &sky.transmittance.view),
                view(3, &sky.multi_scattering.view),
                view(4, &sky.sky_view.view),
                view(5, &ctx.frame.environment.specular.cube_view),
                view(6, &ctx.frame.environment.irradiance.cube_view),
                view(7, &ctx.frame.environment.brdf_lut.view),
            ],
        });
        self.groups = Some(([scene_group, gbuffer_group, shadow_group, environment_group], key));
    }

    fn execute(&mut self, ctx: &mut PassContext<'_>) {
        let (Some(p), Some((groups, _))) = (self.pipeline.get(), &self.groups) else {
            return;
        };
        let hdr = ctx.targets.view("hdr").clone();
        let attachments = [Some(wgpu::RenderPassColorAttachment {
            view: &hdr,
            depth_slice: None,
            resolve_target: None,
            ops: wgpu::Operations { load: wgpu::LoadOp::Clear(wgpu::Color::BLACK), store: wgpu::StoreOp::Store },
        })];
        let mut pass = ctx.begin_render_pass(wgpu::RenderPassDescriptor {
            label: Some("lighting"),
            color_attachments: &attachments,
            ..Default::default()
        });
        pass.set_pipeline(&p.pipeline);
        pass.set_bind_group(0, &groups[0], &[]);
        pass.set_bind_group(1, &groups[1], &[]);
        pass.set_bind_group(2, &groups[2], &[]);
        pass.set_bind_group(3, &groups[3], &[]);
        pass.draw(0..3, 0..1);
    }
}
