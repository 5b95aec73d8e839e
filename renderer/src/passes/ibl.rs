//! Image-based ambient pass: when the sky LUTs changed, prefilters the sky into the specular
//! cubemap's mips and the irradiance cubemap (`shaders/ibl.wgsl`); the split-sum BRDF LUT is
//! drawn on the first run only. A steady frame records nothing.

use super::sky_lut::{auto_layout_pipeline, color_attachment};
use super::{buffer_binding, shader_module, texture_entry, uniform_entry};
use crate::environment::{PARAMS_STRIDE, SPECULAR_MIPS};
use crate::graph::{PassContext, PrepareContext, RenderPass};
use crate::reloadable::Reloadable;
use crate::sky::{LUT_FORMAT, lut_sampler};

struct Pipelines {
    specular: wgpu::RenderPipeline,
    irradiance: wgpu::RenderPipeline,
    brdf: wgpu::RenderPipeline,
    group: wgpu::BindGroup,
}

#[derive(Default)]
pub struct IblPass {
    pipelines: Reloadable<Pipelines>,
    /// Sky version and pipeline generation the maps were drawn with.
    built_version: Option<(u64, u64)>,
    /// Pipeline generation the BRDF LUT was drawn with.
    brdf_built: Option<u64>,
    pending: bool,
}

fn create(ctx: &PrepareContext<'_>) -> Option<Pipelines> {
    let module = shader_module(ctx, "ibl.wgsl")?;
    let f = wgpu::ShaderStages::FRAGMENT;
    let layout = ctx.device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("ibl"),
        entries: &[
            uniform_entry(0, f),
            wgpu::BindGroupLayoutEntry {
                binding: 1,
                visibility: f,
                ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                count: None,
            },
            texture_entry(2, wgpu::TextureSampleType::Float { filterable: true }, wgpu::TextureViewDimension::D2),
            wgpu::BindGroupLayoutEntry {
                binding: 3,
                visibility: f,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: true,
                    min_binding_size: wgpu::BufferSize::new(16),
                },
                count: None,
            },
        ],
    });
    let pipeline_layout = ctx.device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("ibl"),
        bind_group_layouts: &[Some(&layout)],
        immediate_size: 0,
    });
    let make = |entry: &str| {
        ctx.device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some(entry),
            layout: Some(&pipeline_layout),
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vs_fullscreen"),
                compilation_options: Default::default(),
                buffers: &[],
            },
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some(entry),
                compilation_options: Default::default(),
                targets: &[Some(LUT_FORMAT.into())],
            }),
            primitive: wgpu::PrimitiveState::default(),
            depth_stencil: None,
            multisample: wgpu::MultisampleState::default(),
            multiview_mask: None,
            cache: None,
        })
    };
    let sampler = lut_sampler(ctx.device);
    let frame = ctx.frame;
    let group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("ibl"),
        layout: &layout,
        entries: &[
            buffer_binding(0, &frame.sky.uniform),
            wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::Sampler(&sampler) },
            wgpu::BindGroupEntry { binding: 2, resource: wgpu::BindingResource::TextureView(&frame.sky.sky_view.view) },
            wgpu::BindGroupEntry {
                binding: 3,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: &frame.environment.params,
                    offset: 0,
                    size: wgpu::BufferSize::new(16),
                }),
            },
        ],
    });
    Some(Pipelines {
        specular: make("fs_specular"),
        irradiance: make("fs_irradiance"),
        brdf: auto_layout_pipeline(ctx.device, &module, "fs_brdf", LUT_FORMAT),
        group,
    })
}

impl RenderPass for IblPass {
    fn name(&self) -> &'static str {
        "ibl"
    }

    fn reads(&self) -> &'static [&'static str] {
        &["frame", "sky_luts"]
    }

    fn writes(&self) -> &'static [&'static str] {
        &["environment"]
    }

    fn optional(&self) -> bool {
        true
    }

    fn has_work(&self) -> bool {
        self.pending
    }

    fn prepare(&mut self, ctx: &mut PrepareContext<'_>) {
        self.pipelines.prepare(ctx, create);
        let built = Some((ctx.frame.sky.version, self.pipelines.generation()));
        self.pending = self.pipelines.get().is_some() && self.built_version != built;
    }

    fn execute(&mut self, ctx: &mut PassContext<'_>) {
        let Some(p) = self.pipelines.get() else { return };
        let generation = self.pipelines.generation();
        let env = &ctx.frame.environment;
        let mut draws: Vec<(&wgpu::TextureView, &wgpu::RenderPipeline, Option<u64>)> = Vec::new();
        if self.brdf_built != Some(generation) {
            draws.push((&env.brdf_lut.view, &p.brdf, None));
        }
        for (index, view) in env.specular.face_views.iter().enumerate() {
            draws.push((view, &p.specular, Some(index as u64)));
        }
        let irradiance_base = u64::from(SPECULAR_MIPS) * 6;
        for (face, view) in env.irradiance.face_views.iter().enumerate() {
            draws.push((view, &p.irradiance, Some(irradiance_base + face as u64)));
        }
        let count = draws.len();
        for (index, (view, pipeline, params)) in draws.into_iter().enumerate() {
            let attachments = [Some(color_attachment(view))];
            let mut pass = ctx.begin_render_pass_of(
                wgpu::RenderPassDescriptor {
                    label: Some("ibl"),
                    color_attachments: &attachments,
                    ..Default::default()
                },
                index,
                count,
            );
            pass.set_pipeline(pipeline);
            if let Some(draw) = params {
                pass.set_bind_group(0, &p.group, &[(draw * PARAMS_STRIDE) as u32]);
            }
            pass.draw(0..3, 0..1);
        }
        self.brdf_built = Some(generation);
        self.built_version = Some((ctx.frame.sky.version, generation));
        self.pending = false;
    }
}
