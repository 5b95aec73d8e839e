// Vertex stage shared by the depth prepass and the G-buffer: instances come from the culled
// visible list by instance index; vertices from the shared pool.
#import "common/camera.inc.wgsl"
#import "common/scene.inc.wgsl"

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<storage, read> instances: array<Instance>;
@group(0) @binding(2) var<storage, read> visible_instances: array<u32>;
// x: where this draw's run starts in the visible list, added to the instance index. 0 where the
// draw's first instance carries it; the bucket's start where the device cannot use an indirect
// first instance and each bucket is drawn on its own (renderer::passes::bucket_draws).
@group(0) @binding(3) var<uniform> draw_base: vec4<u32>;

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec4<f32>,
    @location(2) tangent: vec4<f32>,
    @location(3) uv: vec2<f32>,
    @location(4) color: vec4<f32>,
};

struct VertexOut {
    @builtin(position) clip_position: vec4<f32>,
    @location(0) world_normal: vec3<f32>,
    @location(1) world_tangent: vec4<f32>,
    @location(2) uv: vec2<f32>,
    @location(3) color: vec4<f32>,
    @location(4) @interpolate(flat) material: u32,
    @location(5) @interpolate(flat) instance: u32,
    // -1 where the instance's transform mirrors (flips the winding), else 1.
    @location(6) @interpolate(flat) winding: f32,
};

// Whether the fragment is on the front of the surface, with mirrored instances' winding undone.
fn is_front_face(in: VertexOut, front_facing: bool) -> bool {
    return front_facing != (in.winding < 0.0);
}

@vertex
fn vs_main(vertex: VertexIn, @builtin(instance_index) instance_index: u32) -> VertexOut {
    let index = visible_instances[draw_base.x + instance_index];
    let inst = instances[index];
    let world = transform_point(inst, vertex.position);
    var out: VertexOut;
    out.clip_position = frame.clip_from_world * vec4<f32>(world, 1.0);
    out.world_normal = transform_normal(inst, vertex.normal.xyz);
    out.world_tangent = vec4<f32>(transform_direction(inst, vertex.tangent.xyz), vertex.tangent.w);
    out.uv = vertex.uv;
    out.color = vertex.color;
    out.material = inst.material;
    out.instance = index;
    out.winding = inst.normal_rows[0].w;
    return out;
}
