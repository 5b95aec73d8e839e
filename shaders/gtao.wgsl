// Ground-truth ambient occlusion (Jimenez et al. 2016, integration as in XeGTAO): per pixel,
// `slices` screen-space directions, each searched on both sides for the highest horizon within
// `radius` metres (with a distance falloff), and the cosine-weighted visible arc integrated
// against the normal projected into the slice. Four fullscreen entry points: `fs_gtao` (at half
// or full resolution), `fs_denoise` (5x5 depth-aware filter that cancels the 4x4 rotation
// pattern), `fs_temporal` (history reprojected with the previous view-projection, rejected where
// its depth disagrees, clamped to the current neighbourhood) and `fs_resolve` (depth-aware
// upsample into the full-resolution `ao` target the lighting pass reads).
#import "common/fullscreen.inc.wgsl"

struct Ao {
    view_from_world: mat4x4<f32>,
    view_from_clip: mat4x4<f32>,
    world_from_clip: mat4x4<f32>,
    prev_clip_from_world: mat4x4<f32>,
    // radius (m), intensity (exponent), pixels per metre at 1 m depth (orthographic: at every
    // depth), 1 for an orthographic view.
    params: vec4<f32>,
    // slices, steps per side, temporal (0/1), frames averaged at most.
    config: vec4<u32>,
    // occlusion width, height, full-resolution pixels per occlusion pixel, unused.
    size: vec4<u32>,
};

@group(0) @binding(0) var<uniform> ao: Ao;
// Depth bound as unfilterable float (reverse-Z, 0 = sky).
@group(0) @binding(1) var depth_tex: texture_2d<f32>;
@group(0) @binding(2) var normal_tex: texture_2d<f32>;
// The previous step's output: raw occlusion (denoise), denoised (temporal), history (resolve).
// Occlusion textures hold r = visibility, g = linear view depth (0 = sky).
@group(0) @binding(3) var input_tex: texture_2d<f32>;
// Last frame's history: r visibility, g linear depth, b frame counter, a frames averaged.
@group(0) @binding(4) var history_tex: texture_2d<f32>;

const PI: f32 = 3.14159265;
const HALF_PI: f32 = 1.57079633;
// How far a neighbour's depth may stray from the pixel's plane, relative to its depth.
const DENOISE_DEPTH_TOLERANCE: f32 = 0.03;
const HISTORY_DEPTH_TOLERANCE: f32 = 0.03;

fn full_size() -> vec2<i32> {
    return vec2<i32>(textureDimensions(depth_tex));
}

fn ao_size() -> vec2<i32> {
    return vec2<i32>(ao.size.xy);
}

// The full-resolution pixel an occlusion pixel stands for.
fn full_pixel(p: vec2<i32>) -> vec2<i32> {
    return min(p * i32(ao.size.z), full_size() - vec2<i32>(1));
}

fn view_position(pixel: vec2<i32>, depth: f32) -> vec3<f32> {
    let uv = (vec2<f32>(pixel) + 0.5) / vec2<f32>(full_size());
    let v = ao.view_from_clip * vec4<f32>(uv.x * 2.0 - 1.0, 1.0 - uv.y * 2.0, depth, 1.0);
    return v.xyz / v.w;
}

fn bayer4(p: vec2<i32>) -> u32 {
    var m = array<u32, 16>(0u, 8u, 2u, 10u, 12u, 4u, 14u, 6u, 3u, 11u, 1u, 9u, 15u, 7u, 13u, 5u);
    return m[(u32(p.y) & 3u) * 4u + (u32(p.x) & 3u)];
}

fn inside(p: vec2<i32>, size: vec2<i32>) -> bool {
    return all(p >= vec2<i32>(0)) && all(p < size);
}

// Raises the running horizon cosine with the sample at `pixel` (faded to `low` with distance).
fn horizon(pixel: vec2<i32>, pos: vec3<f32>, view_vec: vec3<f32>, falloff: vec2<f32>, low: f32, current: f32) -> f32 {
    if (!inside(pixel, full_size())) {
        return current;
    }
    let depth = textureLoad(depth_tex, pixel, 0).r;
    if (depth <= 0.0) {
        return current;
    }
    let delta = view_position(pixel, depth) - pos;
    let dist = length(delta);
    let cos_h = dot(delta, view_vec) / max(dist, 1e-5);
    let weight = clamp(dist * falloff.x + falloff.y, 0.0, 1.0);
    return max(current, mix(low, cos_h, weight));
}

// Cosine-weighted visible arc between the normal's angle `n` and a horizon angle `h`.
fn arc(h: f32, n: f32, cos_n: f32, sin_n: f32) -> f32 {
    return (cos_n + 2.0 * h * sin_n - cos(2.0 * h - n)) * 0.25;
}

@fragment
fn fs_gtao(in: FullscreenOut) -> @location(0) vec4<f32> {
    let p = vec2<i32>(in.position.xy);
    let q = full_pixel(p);
    let depth = textureLoad(depth_tex, q, 0).r;
    if (depth <= 0.0) {
        return vec4<f32>(1.0, 0.0, 0.0, 0.0);
    }
    let pos = view_position(q, depth);
    let linear_depth = -pos.z;
    // Orthographic views look along -z everywhere, and a metre covers the same pixels at any depth.
    let orthographic = ao.params.w > 0.5;
    let view_vec = select(normalize(-pos), vec3<f32>(0.0, 0.0, 1.0), orthographic);
    let world_n = textureLoad(normal_tex, q, 0).xyz;
    let n_view = normalize((ao.view_from_world * vec4<f32>(world_n, 0.0)).xyz);
    let radius_m = ao.params.x;
    let depth_scale = select(max(linear_depth, 1e-4), 1.0, orthographic);
    let radius_px = min(radius_m * ao.params.z / depth_scale, f32(full_size().y) * 0.25);
    if (radius_px < 1.5) {
        return vec4<f32>(1.0, linear_depth, 0.0, 0.0);
    }
    let falloff_range = 0.615 * radius_m;
    let falloff = vec2<f32>(-1.0 / falloff_range, (radius_m - falloff_range) / falloff_range + 1.0);
    // Slice rotation and step jitter: an R2 sequence over the 4x4 pattern and the frame counter
    // of this pixel's history, so consecutive frames (and the denoise footprint) see new angles.
    let frame = u32(textureLoad(history_tex, min(p, ao_size() - vec2<i32>(1)), 0).b);
    let index = bayer4(p) + 16u * (frame % 16u);
    let noise = fract(vec2<f32>(0.5) + f32(index) * vec2<f32>(0.75487766624669276, 0.569840290998053));
    let slices = ao.config.x;
    let steps = ao.config.y;
    var visibility = 0.0;
    for (var s = 0u; s < slices; s = s + 1u) {
        let phi = (f32(s) + noise.x) * PI / f32(slices);
        let omega = vec2<f32>(cos(phi), sin(phi));
        let dir = vec3<f32>(omega, 0.0);
        let ortho = dir - dot(dir, view_vec) * view_vec;
        let axis = normalize(cross(ortho, view_vec));
        let proj_n = n_view - axis * dot(n_view, axis);
        let proj_len = length(proj_n);
        let cos_n = clamp(dot(proj_n, view_vec) / max(proj_len, 1e-5), 0.0, 1.0);
        let n = sign(dot(ortho, proj_n)) * acos(cos_n);
        // View-space +y is up, pixel rows go down.
        let screen_dir = vec2<f32>(omega.x, -omega.y);
        let low_plus = cos(n + HALF_PI);
        let low_minus = cos(n - HALF_PI);
        var cos_plus = low_plus;
        var cos_minus = low_minus;
        for (var t = 0u; t < steps; t = t + 1u) {
            var f = (f32(t) + noise.y) / f32(steps);
            f = f * f;
            let offset = vec2<i32>(round(screen_dir * (f * radius_px + 1.3)));
            cos_plus = horizon(q + offset, pos, view_vec, falloff, low_plus, cos_plus);
            cos_minus = horizon(q - offset, pos, view_vec, falloff, low_minus, cos_minus);
        }
        let h_plus = n + clamp(acos(clamp(cos_plus, -1.0, 1.0)) - n, -HALF_PI, HALF_PI);
        let h_minus = n + clamp(-acos(clamp(cos_minus, -1.0, 1.0)) - n, -HALF_PI, HALF_PI);
        let sin_n = sin(n);
        visibility = visibility + proj_len * (arc(h_plus, n, cos_n, sin_n) + arc(h_minus, n, cos_n, sin_n));
    }
    visibility = clamp(visibility / f32(slices), 0.0, 1.0);
    return vec4<f32>(pow(visibility, ao.params.y), linear_depth, 0.0, 0.0);
}

fn input_depth(p: vec2<i32>) -> f32 {
    return textureLoad(input_tex, clamp(p, vec2<i32>(0), ao_size() - vec2<i32>(1)), 0).g;
}

// The smaller one-sided depth difference (the other side may cross an edge).
fn depth_slope(z: f32, before: f32, after: f32) -> f32 {
    let a = select(1e9, z - before, before > 0.0);
    let b = select(1e9, after - z, after > 0.0);
    let s = select(b, a, abs(a) < abs(b));
    return select(s, 0.0, abs(s) > 1e8);
}

@fragment
fn fs_denoise(in: FullscreenOut) -> @location(0) vec4<f32> {
    let p = vec2<i32>(in.position.xy);
    let centre = textureLoad(input_tex, p, 0);
    let z = centre.g;
    if (z <= 0.0) {
        return centre;
    }
    let slope = vec2<f32>(
        depth_slope(z, input_depth(p - vec2<i32>(1, 0)), input_depth(p + vec2<i32>(1, 0))),
        depth_slope(z, input_depth(p - vec2<i32>(0, 1)), input_depth(p + vec2<i32>(0, 1))),
    );
    var sum = 0.0;
    var weight_sum = 0.0;
    // 5x5 with half-weight rims: every residue of the 4x4 rotation pattern weighs the same.
    for (var dy = -2; dy <= 2; dy = dy + 1) {
        for (var dx = -2; dx <= 2; dx = dx + 1) {
            let tap = p + vec2<i32>(dx, dy);
            if (!inside(tap, ao_size())) {
                continue;
            }
            let s = textureLoad(input_tex, tap, 0);
            if (s.g <= 0.0) {
                continue;
            }
            let kernel = select(1.0, 0.5, abs(dx) == 2) * select(1.0, 0.5, abs(dy) == 2);
            let expected = z + slope.x * f32(dx) + slope.y * f32(dy);
            let w = kernel * clamp(1.0 - abs(s.g - expected) / (DENOISE_DEPTH_TOLERANCE * z), 0.0, 1.0);
            sum = sum + s.r * w;
            weight_sum = weight_sum + w;
        }
    }
    return vec4<f32>(sum / max(weight_sum, 1e-5), z, 0.0, 0.0);
}

@fragment
fn fs_temporal(in: FullscreenOut) -> @location(0) vec4<f32> {
    let p = vec2<i32>(in.position.xy);
    let current = textureLoad(input_tex, p, 0);
    let frame = textureLoad(history_tex, p, 0).b;
    let next_frame = (frame + 1.0) % 1024.0;
    if (current.g <= 0.0) {
        return vec4<f32>(1.0, 0.0, next_frame, 0.0);
    }
    let reset = vec4<f32>(current.r, current.g, next_frame, 1.0);
    if (ao.config.z == 0u) {
        return reset;
    }
    // Where this pixel's surface was last frame.
    let q = full_pixel(p);
    let depth = textureLoad(depth_tex, q, 0).r;
    let uv = (vec2<f32>(q) + 0.5) / vec2<f32>(full_size());
    let world_h = ao.world_from_clip * vec4<f32>(uv.x * 2.0 - 1.0, 1.0 - uv.y * 2.0, depth, 1.0);
    let prev = ao.prev_clip_from_world * vec4<f32>(world_h.xyz / world_h.w, 1.0);
    if (prev.w <= 1e-4) {
        return reset;
    }
    let prev_uv = vec2<f32>(prev.x / prev.w * 0.5 + 0.5, 0.5 - prev.y / prev.w * 0.5);
    if (any(prev_uv < vec2<f32>(0.0)) || any(prev_uv > vec2<f32>(1.0))) {
        return reset;
    }
    // Bilinear history, each tap kept only where its depth matches the reprojected depth.
    let at = prev_uv * vec2<f32>(ao_size()) - 0.5;
    let base = vec2<i32>(floor(at));
    let f = at - floor(at);
    var sum = 0.0;
    var count = 0.0;
    var weight_sum = 0.0;
    for (var j = 0; j < 2; j = j + 1) {
        for (var i = 0; i < 2; i = i + 1) {
            let tap = base + vec2<i32>(i, j);
            if (!inside(tap, ao_size())) {
                continue;
            }
            let h = textureLoad(history_tex, tap, 0);
            let bilinear = select(1.0 - f.x, f.x, i == 1) * select(1.0 - f.y, f.y, j == 1);
            if (h.g > 0.0 && abs(h.g - prev.w) < HISTORY_DEPTH_TOLERANCE * prev.w) {
                sum = sum + h.r * bilinear;
                count = count + h.a * bilinear;
                weight_sum = weight_sum + bilinear;
            }
        }
    }
    if (weight_sum < 0.05) {
        return reset;
    }
    // Clamp to the current neighbourhood so moving objects leave no trails.
    var lo = current.r;
    var hi = current.r;
    for (var dy = -1; dy <= 1; dy = dy + 1) {
        for (var dx = -1; dx <= 1; dx = dx + 1) {
            let tap = p + vec2<i32>(dx, dy);
            if (inside(tap, ao_size())) {
                let s = textureLoad(input_tex, tap, 0);
                if (s.g > 0.0) {
                    lo = min(lo, s.r);
                    hi = max(hi, s.r);
                }
            }
        }
    }
    let history = clamp(sum / weight_sum, lo - 0.05, hi + 0.05);
    let frames = min(round(count / weight_sum) + 1.0, f32(ao.config.w));
    return vec4<f32>(mix(history, current.r, 1.0 / frames), current.g, next_frame, frames);
}

@fragment
fn fs_resolve(in: FullscreenOut) -> @location(0) vec4<f32> {
    let q = vec2<i32>(in.position.xy);
    let depth = textureLoad(depth_tex, q, 0).r;
    if (depth <= 0.0) {
        return vec4<f32>(1.0);
    }
    let divisor = i32(ao.size.z);
    if (divisor == 1) {
        return vec4<f32>(textureLoad(input_tex, q, 0).r);
    }
    // Joint bilateral upsample: bilinear weights times depth similarity.
    let z = -view_position(q, depth).z;
    let at = vec2<f32>(q) / f32(divisor);
    let base = vec2<i32>(floor(at));
    let f = at - floor(at);
    var sum = 0.0;
    var weight_sum = 0.0;
    var nearest = 1.0;
    var nearest_error = 1e9;
    for (var j = 0; j < 2; j = j + 1) {
        for (var i = 0; i < 2; i = i + 1) {
            let tap = min(base + vec2<i32>(i, j), ao_size() - vec2<i32>(1));
            let s = textureLoad(input_tex, tap, 0);
            let error = abs(s.g - z) / z;
            if (error < nearest_error) {
                nearest_error = error;
                nearest = s.r;
            }
            let bilinear = select(1.0 - f.x, f.x, i == 1) * select(1.0 - f.y, f.y, j == 1);
            let w = bilinear * clamp(1.0 - error / DENOISE_DEPTH_TOLERANCE, 0.0, 1.0);
            sum = sum + s.r * w;
            weight_sum = weight_sum + w;
        }
    }
    if (weight_sum < 1e-3) {
        return vec4<f32>(nearest);
    }
    return vec4<f32>(sum / weight_sum);
}
