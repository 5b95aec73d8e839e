// The G-buffer's layers target (Rgba32Uint): the layered extensions packed into 128 bits.
//   x: dielectric F0 tint rgb (F0 / its largest channel, which the normal target's w keeps)
//      and the specular strength, 8-bit unorm each
//   y: clear coat strength, clear coat roughness, sheen roughness, 8-bit unorm each
//   z: sheen colour rgb, 8-bit unorm each
//   w: the clear coat's normal, octahedral, two 16-bit snorm
// Packed by hand (not pack4x8unorm) so every backend's shading language has the operations.
#import "common/brdf.inc.wgsl"

fn pack_unorm4(v: vec4<f32>) -> u32 {
    let q = vec4<u32>(round(clamp(v, vec4<f32>(0.0), vec4<f32>(1.0)) * 255.0));
    return q.x | (q.y << 8u) | (q.z << 16u) | (q.w << 24u);
}

fn unpack_unorm4(p: u32) -> vec4<f32> {
    return vec4<f32>(f32(p & 255u), f32((p >> 8u) & 255u), f32((p >> 16u) & 255u), f32(p >> 24u)) / 255.0;
}

fn octahedral_encode(n: vec3<f32>) -> vec2<f32> {
    let p = n.xy / max(abs(n.x) + abs(n.y) + abs(n.z), 1e-8);
    if (n.z >= 0.0) {
        return p;
    }
    return (vec2<f32>(1.0) - abs(p.yx)) * select(vec2<f32>(-1.0), vec2<f32>(1.0), p >= vec2<f32>(0.0));
}

fn octahedral_decode(e: vec2<f32>) -> vec3<f32> {
    var n = vec3<f32>(e, 1.0 - abs(e.x) - abs(e.y));
    let t = max(-n.z, 0.0);
    n.x = n.x + select(t, -t, n.x >= 0.0);
    n.y = n.y + select(t, -t, n.y >= 0.0);
    return normalize(n);
}

fn pack_snorm2(v: vec2<f32>) -> u32 {
    let q = vec2<i32>(round(clamp(v, vec2<f32>(-1.0), vec2<f32>(1.0)) * 32767.0));
    return (bitcast<u32>(q.x) & 65535u) | (bitcast<u32>(q.y) << 16u);
}

fn unpack_snorm2(p: u32) -> vec2<f32> {
    let x = bitcast<i32>(p << 16u) >> 16u;
    let y = bitcast<i32>(p) >> 16u;
    return clamp(vec2<f32>(f32(x), f32(y)) / 32767.0, vec2<f32>(-1.0), vec2<f32>(1.0));
}

// The F0 the normal target keeps in w: the dielectric's largest channel.
fn layers_f0_scale(layers: Layers) -> f32 {
    return max3(layers.f0_dielectric);
}

fn encode_layers(layers: Layers) -> vec4<u32> {
    let scale = max3(layers.f0_dielectric);
    let tint = select(vec3<f32>(1.0), layers.f0_dielectric / scale, scale > 0.0);
    return vec4<u32>(
        pack_unorm4(vec4<f32>(tint, layers.specular_weight)),
        pack_unorm4(vec4<f32>(layers.clearcoat, layers.clearcoat_roughness, layers.sheen_roughness, 0.0)),
        pack_unorm4(vec4<f32>(layers.sheen_color, 0.0)),
        pack_snorm2(octahedral_encode(layers.clearcoat_normal)));
}

// `f0_scale` is the normal target's w.
fn decode_layers(packed: vec4<u32>, f0_scale: f32) -> Layers {
    let x = unpack_unorm4(packed.x);
    let y = unpack_unorm4(packed.y);
    let z = unpack_unorm4(packed.z);
    return Layers(x.rgb * f0_scale, x.a, y.x, y.y, octahedral_decode(unpack_snorm2(packed.w)), z.rgb, y.z);
}
