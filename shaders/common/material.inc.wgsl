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

// Texel size of a texture (the array's in the portable tier, where layers share a size).
fn texture_size_ref(tex_ref: u32) -> vec2<f32> {
#if FULL_TIER
    return vec2<f32>(textureDimensions(textures[tex_ref]));
#else
    switch (tex_ref >> 16u) {
        case 0u: { return vec2<f32>(textureDimensions(tex_array_0)); }
        case 1u: { return vec2<f32>(textureDimensions(tex_array_1)); }
        case 2u: { return vec2<f32>(textureDimensions(tex_array_2)); }
        case 3u: { return vec2<f32>(textureDimensions(tex_array_3)); }
        case 4u: { return vec2<f32>(textureDimensions(tex_array_4)); }
        case 5u: { return vec2<f32>(textureDimensions(tex_array_5)); }
        case 6u: { return vec2<f32>(textureDimensions(tex_array_6)); }
        default: { return vec2<f32>(textureDimensions(tex_array_7)); }
    }
#endif
}

// Wraps a coordinate for the repeating hardware sampler. Clamped and mirrored coordinates
// stay half a texel of the sampled mip level inside the edge (`lod` rounded up, so trilinear
// filtering's coarser level too), so filtering never reaches across to the opposite edge,
// which the repeating sampler would blend in; that is where clamp-to-edge puts them too.
fn wrap_coord(x: f32, mode: u32, size: f32, lod: f32) -> f32 {
    let half_texel = min(0.5 * exp2(ceil(max(lod, 0.0))) / max(size, 1.0), 0.5);
    switch (mode) {
        case 1u: {
            let t = x - 2.0 * floor(x * 0.5);
            return clamp(select(t, 2.0 - t, t > 1.0), half_texel, 1.0 - half_texel);
        }
        case 2u: { return clamp(x, half_texel, 1.0 - half_texel); }
        default: { return x - floor(x); }
    }
}

// Samples slot `slot` of a material, or returns `fallback` when it has no texture. `uvs`
// holds both UV sets (xy set 0, zw set 1) and `ddx_uvs`/`ddy_uvs` their screen derivatives; bit 8
// of the slot's flags picks the set; bit 9 marks a two-channel normal map (z rebuilt).
fn sample_material(mat: Material, slot: u32, uvs: vec4<f32>, ddx_uvs: vec4<f32>, ddy_uvs: vec4<f32>, fallback: vec4<f32>) -> vec4<f32> {
    let s = mat.textures[slot];
    let tex_ref = bitcast<u32>(s.row0.w);
    if (tex_ref == NO_TEXTURE) {
        return fallback;
    }
    let wrap = bitcast<u32>(s.row1.w);
    let second_set = (wrap & 256u) != 0u;
    let uv = select(uvs.xy, uvs.zw, second_set);
    let ddx = select(ddx_uvs.xy, ddx_uvs.zw, second_set);
    let ddy = select(ddy_uvs.xy, ddy_uvs.zw, second_set);
    let t_uv = vec2<f32>(dot(s.row0.xy, uv) + s.row0.z, dot(s.row1.xy, uv) + s.row1.z);
    var t_ddx = vec2<f32>(dot(s.row0.xy, ddx), dot(s.row1.xy, ddx));
    var t_ddy = vec2<f32>(dot(s.row0.xy, ddy), dot(s.row1.xy, ddy));
    let modes = vec2<u32>(wrap & 3u, (wrap >> 2u) & 3u);
    let size = texture_size_ref(tex_ref);
    let lod = log2(max(length(t_ddx * size), length(t_ddy * size)));
    var w_uv = vec2<f32>(wrap_coord(t_uv.x, modes.x, size.x, lod), wrap_coord(t_uv.y, modes.y, size.y, lod));
    let filters = (wrap >> 4u) & 15u;
    // One sample per call, after both branches: the portable tier fans every sample out to
    // eight arrays, and drivers without uniform branching (Mesa 22's llvmpipe) run every
    // branch, so a second call site doubled the G-buffer's texture work.
    if (filters != 0u) {
        // The one repeating linear sampler emulates glTF's other filters: the mip level is
        // chosen here (none: 0; nearest: rounded), reached with isotropic gradients, and
        // nearest filtering samples the centre of the texel at that level.
        var level = max(lod, 0.0);
        if ((filters & 4u) != 0u) {
            level = 0.0;
        } else if ((filters & 8u) != 0u) {
            level = round(level);
        }
        let nearest = select((filters & 1u) != 0u, (filters & 2u) != 0u, lod > 0.0);
        if (nearest) {
            level = round(level);
            let texels = max(floor(size / exp2(level)), vec2<f32>(1.0));
            w_uv = (min(floor(w_uv * texels), texels - 1.0) + 0.5) / texels;
        }
        let g = exp2(level) / size;
        t_ddx = vec2<f32>(g.x, 0.0);
        t_ddy = vec2<f32>(0.0, g.y);
    } else {
        // Beyond a clamped edge the coordinate is constant along that axis: no footprint there.
        let outside = (t_uv < vec2<f32>(0.0)) | (t_uv > vec2<f32>(1.0));
        let keep = select(vec2<f32>(1.0), vec2<f32>(0.0), outside & (modes == vec2<u32>(2u)));
        t_ddx = t_ddx * keep;
        t_ddy = t_ddy * keep;
    }
    let texel = sample_texture_ref(tex_ref, w_uv, t_ddx, t_ddy);
    if ((wrap & 512u) != 0u) {
        // Bit 9: a two-channel (BC5) normal map; z of the unit tangent-space normal is rebuilt.
        let xy = texel.xy * 2.0 - 1.0;
        let z = sqrt(max(1.0 - dot(xy, xy), 0.0));
        return vec4<f32>(texel.xy, z * 0.5 + 0.5, 1.0);
    }
    return texel;
}

// Whether the material is unlit (KHR_materials_unlit): it shows its base colour as it is.
fn is_unlit(mat: Material) -> bool {
    return mat.shading.x == SHADING_UNLIT;
}

// The HDR radiance an unlit surface writes so that, after `exposure`, it is its base colour:
// unlit surfaces look the same at any exposure, as in the glTF Sample Viewer. Bounded to the
// half-float range of the HDR targets (reached above EV100 15, where very bright colours
// then darken slightly).
fn unlit_radiance(base: vec3<f32>, exposure: f32) -> vec3<f32> {
    return min(base / max(exposure, 1e-30), vec3<f32>(65000.0));
}

// Base colour with alpha, including the factor and the vertex colour.
fn material_base_color(mat: Material, uvs: vec4<f32>, ddx: vec4<f32>, ddy: vec4<f32>, vertex_color: vec4<f32>) -> vec4<f32> {
    return mat.base_color * vertex_color * sample_material(mat, 0u, uvs, ddx, ddy, vec4<f32>(1.0));
}
