// Cascaded shadow lookup (mirrors renderer::gpu_types::GpuShadow): cascade selection by view
// distance with a blend band, normal-offset and slope-scaled receiver bias, hardware PCF (1 or
// 3x3 bilinear comparison taps) or PCSS (Vogel-disk blocker search, then variable-size PCF).
// Shadow depth is forward Z: 0 nearest the light, 1 farthest.
struct Shadow {
    light_clip_from_world: array<mat4x4<f32>, 4>,
    split_distance_m: vec4<f32>,
    texel_size_m: vec4<f32>,
    depth_range_m: vec4<f32>,
    // xyz camera forward, w blend fraction.
    camera_forward: vec4<f32>,
    // normal bias texels, slope bias texels, tan(light angular radius), unused.
    params: vec4<f32>,
    // enabled, light index, filter (0 PCF1, 1 PCF3x3, 2 PCSS16, 3 PCSS32), map size px.
    config: vec4<u32>,
};

@group(2) @binding(0) var<uniform> shadow: Shadow;
@group(2) @binding(1) var shadow_map: texture_depth_2d_array;
@group(2) @binding(2) var shadow_sampler: sampler_comparison;
// The same atlas as unfilterable float, for the PCSS blocker search (no depth textureLoad on GL).
@group(2) @binding(3) var shadow_depths: texture_2d_array<f32>;

const GOLDEN_ANGLE: f32 = 2.39996323;
// Largest PCSS kernel radius, in texels.
const MAX_PENUMBRA_TEXELS: f32 = 24.0;

// Cascade index for a view distance (4 when beyond the last one).
fn shadow_cascade(view_distance_m: f32) -> u32 {
    for (var c = 0u; c < 4u; c = c + 1u) {
        if (view_distance_m < shadow.split_distance_m[c]) {
            return c;
        }
    }
    return 4u;
}

fn vogel_disk(i: u32, count: u32, phi: f32) -> vec2<f32> {
    let r = sqrt((f32(i) + 0.5) / f32(count));
    let theta = f32(i) * GOLDEN_ANGLE + phi;
    return vec2<f32>(cos(theta), sin(theta)) * r;
}

// Interleaved gradient noise (Jimenez 2014): a per-pixel rotation of the disk.
fn shadow_noise(pixel: vec2<f32>) -> f32 {
    return fract(52.9829189 * fract(dot(pixel, vec2<f32>(0.06711056, 0.00583715))));
}

fn shadow_compare(uv: vec2<f32>, cascade: u32, depth: f32) -> f32 {
    return textureSampleCompareLevel(shadow_map, shadow_sampler, uv, i32(cascade), depth);
}

fn pcf_3x3(uv: vec2<f32>, cascade: u32, depth: f32, texel_uv: f32) -> f32 {
    var sum = 0.0;
    for (var y = -1; y <= 1; y = y + 1) {
        for (var x = -1; x <= 1; x = x + 1) {
            sum = sum + shadow_compare(uv + vec2<f32>(f32(x), f32(y)) * texel_uv, cascade, depth);
        }
    }
    return sum / 9.0;
}

// PCSS: average blocker depth over a search disk sized for the tallest expected occluder,
// penumbra = (receiver - blocker) distance * tan(light radius), then PCF over that radius.
fn pcss(uv: vec2<f32>, cascade: u32, depth: f32, samples: u32, phi: f32) -> f32 {
    let size = f32(shadow.config.w);
    let texel_m = shadow.texel_size_m[cascade];
    let range_m = shadow.depth_range_m[cascade];
    let tan_light = shadow.params.z;
    // Search radius: what a blocker 2 m above the receiver could cover.
    let search_texels = clamp(2.0 * tan_light / texel_m, 1.0, MAX_PENUMBRA_TEXELS);
    let max_texel = vec2<i32>(i32(size) - 1);
    var blocker_sum = 0.0;
    var blockers = 0.0;
    for (var i = 0u; i < samples; i = i + 1u) {
        let offset = vogel_disk(i, samples, phi) * search_texels;
        let texel = clamp(vec2<i32>(uv * size + offset), vec2<i32>(0), max_texel);
        let d = textureLoad(shadow_depths, texel, i32(cascade), 0).r;
        if (d < depth) {
            blocker_sum = blocker_sum + d;
            blockers = blockers + 1.0;
        }
    }
    if (blockers < 0.5) {
        return 1.0;
    }
    let blocker = blocker_sum / blockers;
    let penumbra_m = (depth - blocker) * range_m * tan_light;
    let radius_texels = clamp(penumbra_m / texel_m, 1.0, MAX_PENUMBRA_TEXELS);
    var lit = 0.0;
    for (var i = 0u; i < samples; i = i + 1u) {
        let offset = vogel_disk(i, samples, phi + 1.0) * radius_texels / size;
        lit = lit + shadow_compare(uv + offset, cascade, depth);
    }
    return lit / f32(samples);
}

// Shadow factor (1 lit, 0 shadowed) of one cascade.
fn shadow_in_cascade(cascade: u32, world: vec3<f32>, n: vec3<f32>, l: vec3<f32>, pixel: vec2<f32>) -> f32 {
    let texel_m = shadow.texel_size_m[cascade];
    let n_dot_l = clamp(dot(n, l), 0.05, 1.0);
    let sin_l = sqrt(1.0 - n_dot_l * n_dot_l);
    // Normal offset grows where the surface turns away from the light.
    let offset_world = world + n * texel_m * shadow.params.x * (0.5 + sin_l);
    let clip = shadow.light_clip_from_world[cascade] * vec4<f32>(offset_world, 1.0);
    let uv = vec2<f32>(clip.x * 0.5 + 0.5, 0.5 - clip.y * 0.5);
    if (any(uv < vec2<f32>(0.0)) || any(uv > vec2<f32>(1.0)) || clip.z > 1.0) {
        return 1.0;
    }
    let filter_mode = shadow.config.z;
    // Slope-scaled receiver bias: a kernel of k texels spans k * tan(theta) texels of depth.
    var kernel_texels = 1.0;
    if (filter_mode == 1u) {
        kernel_texels = 1.5;
    } else if (filter_mode >= 2u) {
        kernel_texels = 3.0;
    }
    let tan_l = min(sin_l / n_dot_l, 4.0);
    let bias_m = texel_m * shadow.params.y * (0.5 + kernel_texels * tan_l);
    let depth = clip.z - bias_m / shadow.depth_range_m[cascade];
    let texel_uv = 1.0 / f32(shadow.config.w);
    switch (filter_mode) {
        case 0u: { return shadow_compare(uv, cascade, depth); }
        case 1u: { return pcf_3x3(uv, cascade, depth, texel_uv); }
        case 2u: { return pcss(uv, cascade, depth, 16u, shadow_noise(pixel) * 6.2831853); }
        default: { return pcss(uv, cascade, depth, 32u, shadow_noise(pixel) * 6.2831853); }
    }
}

// Shadow factor with cascade blending and a fade at the shadow distance.
fn shadow_factor(world: vec3<f32>, camera: vec3<f32>, n: vec3<f32>, l: vec3<f32>, pixel: vec2<f32>) -> f32 {
    let view_distance = dot(world - camera, shadow.camera_forward.xyz);
    let cascade = shadow_cascade(view_distance);
    if (cascade >= 4u) {
        return 1.0;
    }
    var lit = shadow_in_cascade(cascade, world, n, l, pixel);
    var start = 0.0;
    if (cascade > 0u) {
        start = shadow.split_distance_m[cascade - 1u];
    }
    let end = shadow.split_distance_m[cascade];
    let band = (end - start) * shadow.camera_forward.w;
    let t = clamp((view_distance - (end - band)) / max(band, 1e-4), 0.0, 1.0);
    if (t > 0.0) {
        var next = 1.0;
        if (cascade < 3u) {
            next = shadow_in_cascade(cascade + 1u, world, n, l, pixel);
        }
        lit = mix(lit, next, t);
    }
    return lit;
}
