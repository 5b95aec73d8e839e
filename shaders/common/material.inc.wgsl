// Material texture sampling for both tiers. Full: one bindless array indexed by reference.
// Portable: eight 2D arrays (four sizes, sRGB and linear); a reference is (array << 16) | layer.
// Sampling uses explicit gradients so it is legal in non-uniform control flow.
#import "common/scene.inc.wgsl"

#if FULL_TIER
enable wgpu_binding_array;
#endif
@group(1) @binding(0) var<storage, read> materials: array<Material>;
@group(1) @binding(1) var material_sampler: sampler;
#if FULL_TIER
@group(1) @binding(2) var textures: binding_array<texture_2d<f32>>;
#else
@group(1) @binding(2) var tex_array_0: texture_2d_array<f32>;
@group(1) @binding(3) var tex_array_1: texture_2d_array<f32>;
@group(1) @binding(4) var tex_array_2: texture_2d_array<f32>;
@group(1) @binding(5) var tex_array_3: texture_2d_array<f32>;
@group(1) @binding(6) var tex_array_4: texture_2d_array<f32>;
@group(1) @binding(7) var tex_array_5: texture_2d_array<f32>;
@group(1) @binding(8) var tex_array_6: texture_2d_array<f32>;
@group(1) @binding(9) var tex_array_7: texture_2d_array<f32>;
#endif

fn sample_texture_ref(tex_ref: u32, uv: vec2<f32>, ddx: vec2<f32>, ddy: vec2<f32>) -> vec4<f32> {
#if FULL_TIER
    return textureSampleGrad(textures[tex_ref], material_sampler, uv, ddx, ddy);
#else
    let layer = i32(tex_ref & 0xffffu);
    switch (tex_ref >> 16u) {
        case 0u: { return textureSampleGrad(tex_array_0, material_sampler, uv, layer, ddx, ddy); }
        case 1u: { return textureSampleGrad(tex_array_1, material_sampler, uv, layer, ddx, ddy); }
        case 2u: { return textureSampleGrad(tex_array_2, material_sampler, uv, layer, ddx, ddy); }
        case 3u: { return textureSampleGrad(tex_array_3, material_sampler, uv, layer, ddx, ddy); }
        case 4u: { return textureSampleGrad(tex_array_4, material_sampler, uv, layer, ddx, ddy); }
        case 5u: { return textureSampleGrad(tex_array_5, material_sampler, uv, layer, ddx, ddy); }
        case 6u: { return textureSampleGrad(tex_array_6, material_sampler, uv, layer, ddx, ddy); }
        default: { return textureSampleGrad(tex_array_7, material_sampler, uv, layer, ddx, ddy); }
    }
#endif
}

fn wrap_coord(x: f32, mode: u32) -> f32 {
    switch (mode) {
        case 1u: { let t = x - 2.0 * floor(x * 0.5); return select(t, 2.0 - t, t > 1.0); }
        case 2u: { return clamp(x, 0.0, 1.0); }
        default: { return x - floor(x); }
    }
}

// Samples slot `slot` of a material, or returns `fallback` when it has no texture.
fn sample_material(mat: Material, slot: u32, uv: vec2<f32>, ddx: vec2<f32>, ddy: vec2<f32>, fallback: vec4<f32>) -> vec4<f32> {
    let s = mat.textures[slot];
    let tex_ref = bitcast<u32>(s.row0.w);
    if (tex_ref == NO_TEXTURE) {
        return fallback;
    }
    let t_uv = vec2<f32>(dot(s.row0.xy, uv) + s.row0.z, dot(s.row1.xy, uv) + s.row1.z);
    let t_ddx = vec2<f32>(dot(s.row0.xy, ddx), dot(s.row1.xy, ddx));
    let t_ddy = vec2<f32>(dot(s.row0.xy, ddy), dot(s.row1.xy, ddy));
    let wrap = bitcast<u32>(s.row1.w);
    let w_uv = vec2<f32>(wrap_coord(t_uv.x, wrap & 3u), wrap_coord(t_uv.y, (wrap >> 2u) & 3u));
    return sample_texture_ref(tex_ref, w_uv, t_ddx, t_ddy);
}

// Base colour with alpha, including the factor and the vertex colour.
fn material_base_color(mat: Material, uv: vec2<f32>, ddx: vec2<f32>, ddy: vec2<f32>, vertex_color: vec4<f32>) -> vec4<f32> {
    return mat.base_color * vertex_color * sample_material(mat, 0u, uv, ddx, ddy, vec4<f32>(1.0));
}
