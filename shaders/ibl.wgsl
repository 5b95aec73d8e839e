// Image-based ambient from the sky, fullscreen passes into cube faces: `fs_specular` prefilters
// the sky (sky-view LUT times the sun's illuminance, no sun disk: the sun is a direct light) by
// GGX importance sampling for one roughness per mip; `fs_irradiance` convolves it with a cosine
// lobe (stored divided by pi, so diffuse = irradiance * albedo); `fs_brdf` is the split-sum
// BRDF LUT (scale, bias of F0) over (n.v, roughness), with the sheen lobe's directional albedo
// (KHR_materials_sheen's energy the sheen takes from the layers under it) in blue.
#import "common/fullscreen.inc.wgsl"
#import "common/brdf.inc.wgsl"
#import "common/atmosphere.inc.wgsl"
#import "common/ibl.inc.wgsl"

struct DrawParams {
    face: u32,
    mip: u32,
    roughness_bits: u32,
    samples: u32,
};

@group(0) @binding(0) var<uniform> atm: Atmosphere;
@group(0) @binding(1) var lut_sampler: sampler;
@group(0) @binding(2) var sky_view_lut: texture_2d<f32>;
@group(0) @binding(3) var<uniform> params: DrawParams;

// World direction through `uv` of cube face `face` (+X, -X, +Y, -Y, +Z, -Z; v downward).
fn cube_direction(face: u32, uv: vec2<f32>) -> vec3<f32> {
    let u = uv.x * 2.0 - 1.0;
    let v = uv.y * 2.0 - 1.0;
    switch (face) {
        case 0u: { return normalize(vec3<f32>(1.0, -v, -u)); }
        case 1u: { return normalize(vec3<f32>(-1.0, -v, u)); }
        case 2u: { return normalize(vec3<f32>(u, 1.0, v)); }
        case 3u: { return normalize(vec3<f32>(u, -1.0, -v)); }
        case 4u: { return normalize(vec3<f32>(u, -v, 1.0)); }
        default: { return normalize(vec3<f32>(-u, -v, -1.0)); }
    }
}

fn environment(dir: vec3<f32>) -> vec3<f32> {
    return sky_radiance_unit(atm, sky_view_lut, lut_sampler, dir) * atm.sun_illuminance.rgb;
}

// An orthonormal basis around n.
fn tangent_frame(n: vec3<f32>) -> mat3x3<f32> {
    var up = vec3<f32>(0.0, 0.0, 1.0);
    if (abs(n.z) > 0.999) {
        up = vec3<f32>(1.0, 0.0, 0.0);
    }
    let t = normalize(cross(up, n));
    let b = cross(n, t);
    return mat3x3<f32>(t, b, n);
}

@fragment
fn fs_specular(in: FullscreenOut) -> @location(0) vec4<f32> {
    let n = cube_direction(params.face, in.uv);
    let roughness = bitcast<f32>(params.roughness_bits);
    if (params.samples <= 1u) {
        return vec4<f32>(environment(n), 1.0);
    }
    let alpha = roughness * roughness;
    let frame = tangent_frame(n);
    var sum = vec3<f32>(0.0);
    var weight = 0.0;
    for (var i = 0u; i < params.samples; i = i + 1u) {
        let h = frame * ggx_half_vector(hammersley(i, params.samples), alpha);
        // N = V = R: the reflected direction about the sampled half vector.
        let l = 2.0 * dot(n, h) * h - n;
        let n_dot_l = dot(n, l);
        if (n_dot_l > 0.0) {
            sum = sum + environment(l) * n_dot_l;
            weight = weight + n_dot_l;
        }
    }
    return vec4<f32>(sum / max(weight, 1e-4), 1.0);
}

@fragment
fn fs_irradiance(in: FullscreenOut) -> @location(0) vec4<f32> {
    let n = cube_direction(params.face, in.uv);
    let frame = tangent_frame(n);
    var sum = vec3<f32>(0.0);
    for (var i = 0u; i < params.samples; i = i + 1u) {
        // Cosine-weighted hemisphere: the estimator of E / pi is the plain mean.
        let xi = hammersley(i, params.samples);
        let r = sqrt(xi.x);
        let phi = 2.0 * ATMOSPHERE_PI * xi.y;
        let l = frame * vec3<f32>(r * cos(phi), r * sin(phi), sqrt(max(1.0 - xi.x, 0.0)));
        sum = sum + environment(l);
    }
    return vec4<f32>(sum / f32(params.samples), 1.0);
}

@fragment
fn fs_brdf(in: FullscreenOut) -> @location(0) vec4<f32> {
    let n_dot_v = max(in.uv.x, 1e-3);
    let roughness = in.uv.y;
    let alpha = roughness * roughness;
    let v = vec3<f32>(sqrt(1.0 - n_dot_v * n_dot_v), 0.0, n_dot_v);
    var a = 0.0;
    var b = 0.0;
    let samples = 256u;
    for (var i = 0u; i < samples; i = i + 1u) {
        let h = ggx_half_vector(hammersley(i, samples), alpha);
        let l = 2.0 * dot(v, h) * h - v;
        let n_dot_l = clamp(l.z, 0.0, 1.0);
        let n_dot_h = clamp(h.z, 0.0, 1.0);
        let v_dot_h = clamp(dot(v, h), 0.0, 1.0);
        if (n_dot_l > 0.0) {
            // Height-correlated Smith visibility, as in the direct lighting.
            let a2 = alpha * alpha;
            let gv = n_dot_l * sqrt(n_dot_v * n_dot_v * (1.0 - a2) + a2);
            let gl = n_dot_v * sqrt(n_dot_l * n_dot_l * (1.0 - a2) + a2);
            let vis = 0.5 / max(gv + gl, 1e-5);
            let g = 4.0 * vis * n_dot_l * v_dot_h / max(n_dot_h, 1e-5);
            let fc = pow(1.0 - v_dot_h, 5.0);
            a = a + (1.0 - fc) * g;
            b = b + fc * g;
        }
    }
    // Sheen: uniform hemisphere samples of D_charlie * V_neubelt * n.l (pdf 1 / 2pi).
    let sheen = sheen_alpha(roughness);
    var e = 0.0;
    for (var i = 0u; i < samples; i = i + 1u) {
        let xi = hammersley(i, samples);
        let z = xi.x;
        let ring = sqrt(max(1.0 - z * z, 0.0));
        let phi = 6.28318530718 * xi.y;
        let l = vec3<f32>(ring * cos(phi), ring * sin(phi), z);
        let h = normalize(v + l);
        e = e + d_charlie(h.z, sheen) * v_neubelt(n_dot_v, z) * z;
    }
    e = e * 2.0 * PI / f32(samples);
    return vec4<f32>(a / f32(samples), b / f32(samples), clamp(e, 0.0, 1.0), 1.0);
}
