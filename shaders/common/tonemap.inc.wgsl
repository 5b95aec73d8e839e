// Tonemappers and output encodings shared by the tonemap and transparent passes
// (mirrors renderer::output::GpuDisplay). Input is exposed linear radiance; output is
// display-linear in [0, 1], then encoded.

struct Display {
    // tonemapper (0 none, 1 ACES fitted, 2 Khronos PBR Neutral, 3 AgX), encoding (0 sRGB,
    // 1 gamma 2.2), flat background (0/1), unused.
    config: vec4<u32>,
    background: vec4<f32>,
};

const ACES_INPUT: mat3x3<f32> = mat3x3<f32>(
    vec3<f32>(0.59719, 0.07600, 0.02840),
    vec3<f32>(0.35458, 0.90834, 0.13383),
    vec3<f32>(0.04823, 0.01566, 0.83777),
);
const ACES_OUTPUT: mat3x3<f32> = mat3x3<f32>(
    vec3<f32>(1.60475, -0.10208, -0.00327),
    vec3<f32>(-0.53108, 1.10813, -0.07276),
    vec3<f32>(-0.07367, -0.00605, 1.07602),
);

fn rrt_and_odt_fit(v: vec3<f32>) -> vec3<f32> {
    let a = v * (v + 0.0245786) - 0.000090537;
    let b = v * (0.983729 * v + 0.4329510) + 0.238081;
    return a / b;
}

fn aces_fitted(color: vec3<f32>) -> vec3<f32> {
    return ACES_OUTPUT * rrt_and_odt_fit(ACES_INPUT * color);
}

// Khronos PBR Neutral (https://github.com/KhronosGroup/ToneMapping).
fn pbr_neutral(color_in: vec3<f32>) -> vec3<f32> {
    let start_compression = 0.8 - 0.04;
    let desaturation = 0.15;
    let x = min(color_in.r, min(color_in.g, color_in.b));
    let offset = select(0.04, x - 6.25 * x * x, x < 0.08);
    var color = color_in - offset;
    let peak = max(color.r, max(color.g, color.b));
    if (peak < start_compression) {
        return color;
    }
    let d = 1.0 - start_compression;
    let new_peak = 1.0 - d * d / (peak + d - start_compression);
    color = color * (new_peak / peak);
    let g = 1.0 - 1.0 / (desaturation * (peak - new_peak) + 1.0);
    return mix(color, vec3<f32>(new_peak), g);
}

// AgX with the default look: the minimal sixth-order contrast fit (Benjamin Wrensch).
fn agx_contrast(x: vec3<f32>) -> vec3<f32> {
    let x2 = x * x;
    let x4 = x2 * x2;
    return 15.5 * x4 * x2 - 40.14 * x4 * x + 31.96 * x4 - 6.868 * x2 * x + 0.4298 * x2 + 0.1191 * x - 0.00232;
}

fn agx(color: vec3<f32>) -> vec3<f32> {
    let inset = mat3x3<f32>(
        vec3<f32>(0.842479062253094, 0.0423282422610123, 0.0423756549057051),
        vec3<f32>(0.0784335999999992, 0.878468636469772, 0.0784336),
        vec3<f32>(0.0792237451477643, 0.0791661274605434, 0.879142973793104),
    );
    let outset = mat3x3<f32>(
        vec3<f32>(1.19687900512017, -0.0528968517574562, -0.0529716355144438),
        vec3<f32>(-0.0980208811401368, 1.15190312990417, -0.0980434501171241),
        vec3<f32>(-0.0990297440797205, -0.0989611768448433, 1.15107367264116),
    );
    let min_ev = -12.47393;
    let max_ev = 4.026069;
    let log_color = clamp(log2(max(inset * color, vec3<f32>(1e-10))), vec3<f32>(min_ev), vec3<f32>(max_ev));
    let encoded = agx_contrast((log_color - min_ev) / (max_ev - min_ev));
    // The curve's output is display-encoded (power 2.2); back to display-linear.
    return outset * pow(max(encoded, vec3<f32>(0.0)), vec3<f32>(2.2));
}

fn tonemap(display: Display, exposed: vec3<f32>) -> vec3<f32> {
    var c = exposed;
    switch (display.config.x) {
        case 1u: { c = aces_fitted(c); }
        case 2u: { c = pbr_neutral(c); }
        case 3u: { c = agx(c); }
        default: {}
    }
    return clamp(c, vec3<f32>(0.0), vec3<f32>(1.0));
}

fn srgb_encode(c: vec3<f32>) -> vec3<f32> {
    return select(1.055 * pow(c, vec3<f32>(1.0 / 2.4)) - 0.055, c * 12.92, c <= vec3<f32>(0.0031308));
}

fn srgb_decode(e: vec3<f32>) -> vec3<f32> {
    return select(pow((e + 0.055) / 1.055, vec3<f32>(2.4)), e / 12.92, e <= vec3<f32>(0.04045));
}

// Display-linear to the encoded 8-bit value (as a float in [0, 1]).
fn encode_output(display: Display, c: vec3<f32>) -> vec3<f32> {
    if (display.config.y == 1u) {
        return pow(c, vec3<f32>(1.0 / 2.2));
    }
    return srgb_encode(c);
}

// What to write into the sRGB output target so that its hardware encoding stores `encoded`.
fn for_srgb_target(encoded: vec3<f32>) -> vec3<f32> {
    return srgb_decode(clamp(encoded, vec3<f32>(0.0), vec3<f32>(1.0)));
}
