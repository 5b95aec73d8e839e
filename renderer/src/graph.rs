//! The render graph: typed passes with `prepare` and `execute`, declared reads and writes
//! checked when the graph is built or a pass is toggled, transient targets sized to the
//! viewport, and automatic per-pass profiling (a CPU timer around prepare + execute and GPU
//! timestamps written at the start and end of the pass's one wgpu pass).

use std::collections::HashMap;
use std::time::Instant;

use crate::device::Capabilities;
use crate::frame::FrameResources;
use crate::scene::Scene;
use crate::shader_library::ShaderLibrary;

/// Resources that exist before any pass runs (not produced by a pass).
pub const EXTERNAL_RESOURCES: &[&str] = &["scene", "frame"];

/// Resources that live in `FrameResources` rather than as viewport-sized targets (culling
/// outputs, the shadow atlas): passes may write them; the graph orders and checks them but
/// allocates nothing.
pub const FRAME_RESOURCES: &[&str] = &["draws", "shadow_draws", "shadow_atlas", "sky_luts", "environment", "hiz"];

/// A transient render target the graph allocates at viewport size.
#[derive(Clone, Copy, Debug)]
pub struct TargetDesc {
    pub name: &'static str,
    pub format: wgpu::TextureFormat,
    pub usage: wgpu::TextureUsages,
    /// Extra view format (e.g. the linear view of an sRGB output for egui).
    pub view_format: Option<wgpu::TextureFormat>,
}

/// An allocated target.
pub struct Target {
    pub desc: TargetDesc,
    pub texture: wgpu::Texture,
    pub view: wgpu::TextureView,
}

/// All transient targets of the current size.
#[derive(Default)]
pub struct Targets {
    map: HashMap<&'static str, Target>,
    pub size: (u32, u32),
    /// Changes on every reallocation (resize), so passes rebuild bind groups.
    pub generation: u64,
}

impl Targets {
    /// A target by name; the graph checked at build time that it exists.
    pub fn get(&self, name: &str) -> &Target {
        self.map.get(name).unwrap_or_else(|| panic!("render target '{name}' was not declared"))
    }

    pub fn view(&self, name: &str) -> &wgpu::TextureView {
        &self.get(name).view
    }

    fn allocate(&mut self, device: &wgpu::Device, descs: &[TargetDesc], size: (u32, u32)) {
        self.map.clear();
        // Extra view formats need a downlevel flag the GL backend lacks.
        let view_formats = device.adapter_info().backend != wgpu::Backend::Gl;
        for desc in descs {
            let texture = device.create_texture(&wgpu::TextureDescriptor {
                label: Some(desc.name),
                size: wgpu::Extent3d { width: size.0, height: size.1, depth_or_array_layers: 1 },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: desc.format,
                usage: desc.usage,
                view_formats: if view_formats { desc.view_format.as_slice() } else { &[] },
            });
            let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
            self.map.insert(desc.name, Target { desc: *desc, texture, view });
        }
        self.size = size;
        self.generation += 1;
    }
}

/// What `prepare` may use: create pipelines and bind groups, write uniforms.
pub struct PrepareContext<'a> {
    pub device: &'a wgpu::Device,
    pub queue: &'a wgpu::Queue,
    pub caps: &'a Capabilities,
    pub scene: &'a Scene,
    pub targets: &'a Targets,
    pub frame: &'a FrameResources,
    /// Validated WGSL (reloaded when a watched file changes).
    pub shaders: &'a ShaderLibrary,
    /// Whether an earlier enabled pass writes the resource.
    pub written_before: &'a dyn Fn(&str) -> bool,
}

impl PrepareContext<'_> {
    /// Shader defines for the active tier.
    pub fn defines(&self) -> &'static [&'static str] {
        tier_defines(self.caps)
    }
}

/// Shader defines of a tier: `FULL_TIER` with bindless textures.
pub fn tier_defines(caps: &Capabilities) -> &'static [&'static str] {
    if caps.bindless_textures { &["FULL_TIER"] } else { &[] }
}

/// What `execute` records into: the frame's one encoder, with profiling attached.
pub struct PassContext<'a> {
    pub encoder: &'a mut wgpu::CommandEncoder,
    pub caps: &'a Capabilities,
    pub scene: &'a Scene,
    pub targets: &'a Targets,
    pub frame: &'a FrameResources,
    pub written_before: &'a dyn Fn(&str) -> bool,
    query: Option<&'a wgpu_profiler::GpuProfilerQuery>,
    timestamps_taken: bool,
}

impl PassContext<'_> {
    /// Begins a render pass; the first one of a graph pass carries its GPU timestamps.
    pub fn begin_render_pass<'p>(&'p mut self, mut desc: wgpu::RenderPassDescriptor<'p>) -> wgpu::RenderPass<'p> {
        let query = if self.timestamps_taken { None } else { self.query };
        self.timestamps_taken = true;
        desc.timestamp_writes = query.and_then(wgpu_profiler::GpuProfilerQuery::render_pass_timestamp_writes);
        self.encoder.begin_render_pass(&desc)
    }

    /// Begins one of `count` render passes of a graph pass: the first writes the beginning
    /// timestamp and the last the end one, so the GPU time spans all of them.
    pub fn begin_render_pass_of<'p>(
        &'p mut self,
        mut desc: wgpu::RenderPassDescriptor<'p>,
        index: usize,
        count: usize,
    ) -> wgpu::RenderPass<'p> {
        desc.timestamp_writes = self
            .query
            .filter(|_| index == 0 || index + 1 == count)
            .and_then(wgpu_profiler::GpuProfilerQuery::render_pass_timestamp_writes)
            .map(|w| wgpu::RenderPassTimestampWrites {
                query_set: w.query_set,
                beginning_of_pass_write_index: w.beginning_of_pass_write_index.filter(|_| index == 0),
                end_of_pass_write_index: w.end_of_pass_write_index.filter(|_| index + 1 == count),
            });
        self.timestamps_taken = true;
        self.encoder.begin_render_pass(&desc)
    }

    /// Begins a compute pass; the first one of a graph pass carries its GPU timestamps.
    pub fn begin_compute_pass(&mut self, label: &str) -> wgpu::ComputePass<'_> {
        let query = if self.timestamps_taken { None } else { self.query };
        self.timestamps_taken = true;
        let timestamp_writes = query.and_then(wgpu_profiler::GpuProfilerQuery::compute_pass_timestamp_writes);
        self.encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some(label), timestamp_writes })
    }
}

/// A node of the render graph.
pub trait RenderPass {
    fn name(&self) -> &'static str;
    /// Named resources read (targets or [`EXTERNAL_RESOURCES`]).
    fn reads(&self) -> &'static [&'static str];
    /// Named targets written.
    fn writes(&self) -> &'static [&'static str];
    /// Whether the pass may be switched off at run time.
    fn optional(&self) -> bool {
        false
    }
    fn prepare(&mut self, ctx: &mut PrepareContext<'_>);
    /// Asked after `prepare`: `false` skips `execute` and records nothing (e.g. a LUT pass
    /// whose inputs did not change).
    fn has_work(&self) -> bool {
        true
    }
    fn execute(&mut self, ctx: &mut PassContext<'_>);
}

#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum GraphError {
    #[error("pass '{pass}' reads '{resource}' but no earlier enabled pass writes it")]
    UnwrittenRead { pass: &'static str, resource: &'static str },
    #[error("pass '{pass}' writes '{resource}', which is not a declared target")]
    UndeclaredTarget { pass: &'static str, resource: &'static str },
    #[error("no pass named '{0}'")]
    NoSuchPass(String),
    #[error("pass '{0}' cannot be disabled")]
    Required(&'static str),
}

/// Timing of one pass in one frame.
#[derive(Clone, Debug, PartialEq)]
pub struct PassTiming {
    pub name: &'static str,
    pub cpu_ms: f64,
    /// `None` without timestamp support or before results arrive.
    pub gpu_ms: Option<f64>,
}

struct Node {
    pass: Box<dyn RenderPass>,
    enabled: bool,
}

/// Ordered passes plus their targets.
pub struct RenderGraph {
    nodes: Vec<Node>,
    target_descs: Vec<TargetDesc>,
    pub targets: Targets,
}

impl RenderGraph {
    /// Builds and validates a graph; passes run in the given order.
    pub fn new(passes: Vec<Box<dyn RenderPass>>, target_descs: Vec<TargetDesc>) -> Result<Self, GraphError> {
        let graph = Self {
            nodes: passes.into_iter().map(|pass| Node { pass, enabled: true }).collect(),
            target_descs,
            targets: Targets::default(),
        };
        graph.validate()?;
        Ok(graph)
    }

    fn validate(&self) -> Result<(), GraphError> {
        let mut written: Vec<&str> = EXTERNAL_RESOURCES.to_vec();
        for node in self.nodes.iter().filter(|n| n.enabled) {
            let name = node.pass.name();
            for &read in node.pass.reads() {
                if !written.contains(&read) {
                    return Err(GraphError::UnwrittenRead { pass: name, resource: read });
                }
            }
            for &write in node.pass.writes() {
                if !self.target_descs.iter().any(|t| t.name == write) && !FRAME_RESOURCES.contains(&write) {
                    return Err(GraphError::UndeclaredTarget { pass: name, resource: write });
                }
                written.push(write);
            }
        }
        Ok(())
    }

    /// Names of all passes with their enabled state, in order.
    pub fn passes(&self) -> Vec<(&'static str, bool, bool)> {
        self.nodes.iter().map(|n| (n.pass.name(), n.enabled, n.pass.optional())).collect()
    }

    /// Whether the named pass exists and is enabled.
    pub fn is_enabled(&self, name: &str) -> bool {
        self.nodes.iter().any(|n| n.enabled && n.pass.name() == name)
    }

    /// Switches a pass on or off; refused (and nothing changes) when the graph would break.
    pub fn set_enabled(&mut self, name: &str, enabled: bool) -> Result<(), GraphError> {
        let index = self
            .nodes
            .iter()
            .position(|n| n.pass.name() == name)
            .ok_or_else(|| GraphError::NoSuchPass(name.to_owned()))?;
        if !enabled && !self.nodes[index].pass.optional() {
            return Err(GraphError::Required(self.nodes[index].pass.name()));
        }
        let before = self.nodes[index].enabled;
        self.nodes[index].enabled = enabled;
        if let Err(e) = self.validate() {
            self.nodes[index].enabled = before;
            return Err(e);
        }
        Ok(())
    }

    /// Reallocates targets when the size changes.
    pub fn resize(&mut self, device: &wgpu::Device, size: (u32, u32)) {
        if self.targets.size != size || self.targets.map.is_empty() {
            self.targets.allocate(device, &self.target_descs, size);
        }
    }

    /// Prepares and records every enabled pass; returns per-pass CPU times.
    #[allow(clippy::too_many_arguments, reason = "the frame's shared state, passed once")]
    pub fn run(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        caps: &Capabilities,
        scene: &Scene,
        frame: &FrameResources,
        shaders: &ShaderLibrary,
        encoder: &mut wgpu::CommandEncoder,
        profiler: &wgpu_profiler::GpuProfiler,
    ) -> Vec<PassTiming> {
        let mut timings = Vec::new();
        for index in 0..self.nodes.len() {
            if !self.nodes[index].enabled {
                continue;
            }
            let start = Instant::now();
            // Split borrows: the written-before closure looks at earlier nodes only.
            let (earlier, rest) = self.nodes.split_at_mut(index);
            let written =
                |resource: &str| earlier.iter().filter(|n| n.enabled).any(|n| n.pass.writes().contains(&resource));
            let node = &mut rest[0];
            let name = node.pass.name();
            let mut prepare = PrepareContext {
                device,
                queue,
                caps,
                scene,
                targets: &self.targets,
                frame,
                shaders,
                written_before: &written,
            };
            node.pass.prepare(&mut prepare);
            if !node.pass.has_work() {
                continue;
            }
            let query = profiler.begin_pass_query(name, encoder);
            {
                let mut ctx = PassContext {
                    encoder,
                    caps,
                    scene,
                    targets: &self.targets,
                    frame,
                    written_before: &written,
                    query: Some(&query),
                    timestamps_taken: false,
                };
                node.pass.execute(&mut ctx);
            }
            profiler.end_query(encoder, query);
            timings.push(PassTiming { name, cpu_ms: start.elapsed().as_secs_f64() * 1e3, gpu_ms: None });
        }
        timings
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Fake {
        name: &'static str,
        reads: &'static [&'static str],
        writes: &'static [&'static str],
    }

    impl RenderPass for Fake {
        fn name(&self) -> &'static str {
            self.name
        }
        fn reads(&self) -> &'static [&'static str] {
            self.reads
        }
        fn writes(&self) -> &'static [&'static str] {
            self.writes
        }
        fn optional(&self) -> bool {
            true
        }
        fn prepare(&mut self, _: &mut PrepareContext<'_>) {}
        fn execute(&mut self, _: &mut PassContext<'_>) {}
    }

    fn target(name: &'static str) -> TargetDesc {
        TargetDesc {
            name,
            format: wgpu::TextureFormat::Rgba8Unorm,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
            view_format: None,
        }
    }

    #[test]
    fn read_without_writer_is_an_error() {
        let passes: Vec<Box<dyn RenderPass>> = vec![
            Box::new(Fake { name: "a", reads: &["scene"], writes: &["x"] }),
            Box::new(Fake { name: "b", reads: &["y"], writes: &[] }),
        ];
        let err = RenderGraph::new(passes, vec![target("x"), target("y")]).err();
        assert_eq!(err, Some(GraphError::UnwrittenRead { pass: "b", resource: "y" }));
    }

    #[test]
    fn disabling_a_needed_writer_is_refused() {
        let passes: Vec<Box<dyn RenderPass>> = vec![
            Box::new(Fake { name: "a", reads: &[], writes: &["x"] }),
            Box::new(Fake { name: "b", reads: &["x"], writes: &["y"] }),
        ];
        let mut graph = RenderGraph::new(passes, vec![target("x"), target("y")]).expect("valid");
        assert!(graph.set_enabled("a", false).is_err());
        assert!(graph.passes()[0].1, "refused toggle leaves the pass on");
        assert!(graph.set_enabled("b", false).is_ok());
        assert!(graph.set_enabled("a", false).is_ok());
        assert!(matches!(graph.set_enabled("zzz", false), Err(GraphError::NoSuchPass(_))));
    }
}
