// Vertex stage shared by the depth prepass and the G-buffer: instances come from the culled
// visible list by instance index; vertices from the shared pool.
#import "common/camera.inc.wgsl"
#import "common/scene.inc.wgsl"

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<storage, read> instances: array<Instance>;
@group(0) @binding(2) var<storage, read> visible_instances: array<u32>;
// x: 0 where the draw's first instance carries its start in the visible list; 1 + the bucket
// where the device cannot use an indirect first instance and each bucket is drawn on its own
// (renderer::passes::bucket_draws): the start is then that bucket's offset.
@group(0) @binding(3) var<uniform> draw_base: vec4<u32>;
@group(0) @binding(4) var<storage, read> bucket_offsets: array<u32>;

// Where this draw's run starts in the visible list, added to the instance index.
fn draw_start() -> u32 {
    if (draw_base.x == 0u) {
        return 0u;
    }
    return bucket_offsets[draw_base.x - 1u];
}

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec4<f32>,
    @location(2) tangent: vec4<f32>,
    @location(3) uv0: vec2<f32>,
    @location(4) color: vec4<f32>,
    @location(5) uv1: vec2<f32>,
};

struct VertexOut {
    @builtin(position) clip_position: vec4<f32>,
    @location(0) world_normal: vec3<f32>,
    @location(1) world_tangent: vec4<f32>,
    // Both UV sets: xy set 0, zw set 1 (see sample_material).
    @location(2) uvs: vec4<f32>,
    @location(3) color: vec4<f32>,
    @location(4) @interpolate(flat) material: u32,
    @location(5) @interpolate(flat) instance: u32,
    // -1 where the instance's transform mirrors (flips the winding), else 1.
    @location(6) @interpolate(flat) winding: f32,
};

// What the pipeline draws (renderer::passes::list_primitive): 0 triangles, 1 lines, 2 points.
override primitive_topology: u32 = 0u;

// Whether the fragment is on the front of the surface, with mirrored instances' winding undone.
// Lines and points have no back.
fn is_front_face(in: VertexOut, front_facing: bool) -> bool {
    return primitive_topology != 0u || front_facing != (in.winding < 0.0);
}

// Whether the fragment is a line's or a point's without a normal: drawn unlit in its base
// colour, as the glTF Sample Viewer shows such primitives.
fn is_unlit_line_or_point(in: VertexOut) -> bool {
    return primitive_topology != 0u && has_no_normal(in);
}

// Whether the transform left the fragment without a normal (the normal matrix maps it to zero,
// as a scale of 0 can, see renderer::gpu_types::normal_from_local).
fn has_no_normal(in: VertexOut) -> bool {
    return dot(in.world_normal, in.world_normal) <= 1e-12;
}

// The fragment's unit world normal; where it has none, one facing the camera, so no NaN
// reaches the G-buffer, the lighting or the AO history.
fn surface_normal(in: VertexOut) -> vec3<f32> {
    if (!has_no_normal(in)) {
        return in.world_normal * inverseSqrt(dot(in.world_normal, in.world_normal));
    }
    let world = world_from_screen(frame, in.clip_position.xy * frame.viewport.zw, in.clip_position.z);
    var to_camera = frame.camera_position.xyz - world;
    if (view_is_orthographic(frame)) {
        to_camera = frame.world_from_clip[2].xyz;
    }
    return select(vec3<f32>(0.0, 0.0, 1.0), normalize(to_camera), dot(to_camera, to_camera) > 1e-12);
}

// The normal with the normal map applied, then turned to the viewer on back faces. The
// bitangent is the local one carried through the transform: cross(n, t) takes the handedness of
// the world axes, so a mirroring transform (winding -1) flips it back. On back faces the whole
// basis is negated, as the glTF Sample Viewer does, except where the camera-facing stand-in of
// surface_normal was taken: it faces the viewer on either side already.
fn shading_normal(in: VertexOut, front: bool, normal_texel: vec3<f32>, normal_scale: f32, has_map: bool) -> vec3<f32> {
    var n = surface_normal(in);
    var t = in.world_tangent.xyz - n * dot(n, in.world_tangent.xyz);
    if (has_map && dot(t, t) > 1e-8) {
        t = normalize(t);
        let b = cross(n, t) * select(-1.0, 1.0, in.world_tangent.w >= 0.0) * in.winding;
        let tn = (normal_texel * 2.0 - 1.0) * vec3<f32>(normal_scale, normal_scale, 1.0);
        let perturbed = t * tn.x + b * tn.y + n * tn.z;
        n = select(n, normalize(perturbed), dot(perturbed, perturbed) > 1e-12);
    }
    return select(-n, n, front || has_no_normal(in));
}

@vertex
fn vs_main(vertex: VertexIn, @builtin(instance_index) instance_index: u32) -> VertexOut {
    let index = visible_instances[draw_start() + instance_index];
    let inst = instances[index];
    let world = transform_point(inst, vertex.position);
    var out: VertexOut;
    out.clip_position = frame.clip_from_world * vec4<f32>(world, 1.0);
    out.world_normal = transform_normal(inst, vertex.normal.xyz);
    out.world_tangent = vec4<f32>(transform_direction(inst, vertex.tangent.xyz), vertex.tangent.w);
    out.uvs = vec4<f32>(vertex.uv0, vertex.uv1);
    out.color = vertex.color;
    out.material = inst.material;
    out.instance = index;
    out.winding = inst.normal_rows[0].w;
    return out;
}
