// GPU scene records (mirror renderer::gpu_types).
const INACTIVE_SECTION: u32 = 0xffffffffu;
const NO_TEXTURE: u32 = 0xffffffffu;

struct Instance {
    world_from_local_rows: array<vec4<f32>, 3>,
    normal_rows: array<vec4<f32>, 3>,
    // World-space centre xyz, radius w.
    bounding_sphere: vec4<f32>,
    // Draw bucket: section * 2 + double_sided (always 0 for line and point sections).
    bucket: u32,
    material: u32,
    groups_lo: u32,
    groups_hi: u32,
};

struct Section {
    index_count: u32,
    first_index: u32,
    base_vertex: i32,
    // 0 triangles, 1 lines, 2 points (renderer::Topology::gpu_code).
    topology: u32,
};

struct TextureSlot {
    // uv transform row 0 (a, b, tx), w = texture reference bits.
    row0: vec4<f32>,
    // uv transform row 1 (c, d, ty), w = flags bits (wrap, filters, UV set: renderer::scene).
    row1: vec4<f32>,
};

struct Material {
    base_color: vec4<f32>,
    emissive: vec4<f32>,
    // metallic, roughness, normal scale, occlusion strength.
    params: vec4<f32>,
    // alpha cutoff, double sided (1/0), blended (1/0), alpha-tested (1/0).
    alpha: vec4<f32>,
    // Slots 0-4: base colour, metallic-roughness, normal, occlusion, emissive; 5-11 the
    // layers': specular (a), specular colour, clear coat (r), clear coat roughness (g), clear
    // coat normal, sheen colour, sheen roughness (a).
    textures: array<TextureSlot, 12>,
    // x: shading model, SHADING_LIT or SHADING_UNLIT (KHR_materials_unlit); yzw unused.
    shading: vec4<u32>,
    // rgb: the dielectric's F0 (ior times specular colour); a: specular strength.
    specular: vec4<f32>,
    // Clear coat strength, roughness, normal scale; w unused.
    clearcoat: vec4<f32>,
    // Sheen colour (rgb) and roughness (a).
    sheen: vec4<f32>,
};

const SHADING_LIT: u32 = 0u;
const SHADING_UNLIT: u32 = 1u;

struct Light {
    position_range: vec4<f32>,
    // xyz travel direction, w kind: 0 directional, 1 point, 2 spot.
    direction_kind: vec4<f32>,
    color_intensity: vec4<f32>,
    // cos(outer), 1 / (cos(inner) - cos(outer)), groups lo/hi bits.
    cone_groups: vec4<f32>,
};

fn transform_point(inst: Instance, p: vec3<f32>) -> vec3<f32> {
    let p4 = vec4<f32>(p, 1.0);
    return vec3<f32>(dot(inst.world_from_local_rows[0], p4), dot(inst.world_from_local_rows[1], p4), dot(inst.world_from_local_rows[2], p4));
}

fn transform_normal(inst: Instance, n: vec3<f32>) -> vec3<f32> {
    return vec3<f32>(dot(inst.normal_rows[0].xyz, n), dot(inst.normal_rows[1].xyz, n), dot(inst.normal_rows[2].xyz, n));
}

fn transform_direction(inst: Instance, d: vec3<f32>) -> vec3<f32> {
    return vec3<f32>(dot(inst.world_from_local_rows[0].xyz, d), dot(inst.world_from_local_rows[1].xyz, d), dot(inst.world_from_local_rows[2].xyz, d));
}
