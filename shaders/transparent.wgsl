// Transparent pass: blended instances, sorted back to front on the CPU, lit forward (every
// light with the layered Cook-Torrance BRDF, hemisphere ambient, emissive; no shadows or image-based
// light), exposed, tonemapped and encoded per fragment, then blended src-alpha /
// one-minus-src-alpha onto the encoded output (fs_main: the output's linear Rgba8Unorm view, so
// blending acts on encoded values; fs_main_srgb: the sRGB view where no other view exists).
#import "common/geometry.inc.wgsl"
#import "common/material.inc.wgsl"
#import "common/brdf.inc.wgsl"
#import "common/layers.inc.wgsl"
#import "common/tonemap.inc.wgsl"

@group(2) @binding(0) var<storage, read> lights: array<Light>;
@group(2) @binding(1) var<uniform> display: Display;

fn hemisphere(dir: vec3<f32>) -> vec3<f32> {
    let t = clamp(dir.y * 0.5 + 0.5, 0.0, 1.0);
    return mix(frame.ambient_ground.rgb, frame.ambient_sky.rgb, t);
}

fn window_falloff(distance_sq: f32, range: f32) -> f32 {
    let factor = distance_sq / (range * range);
    let window = clamp(1.0 - factor * factor, 0.0, 1.0);
    return window * window / max(distance_sq, 1e-4);
}

// Encoded display colour and alpha of the fragment.
fn shade(in: VertexOut, front_facing: bool) -> vec4<f32> {
    let mat = materials[in.material];
    let ddx = dpdx(in.uvs);
    let ddy = dpdy(in.uvs);
    let front = is_front_face(in, front_facing);
    if (mat.alpha.y == 0.0 && !front) {
        discard;
    }
    let base = material_base_color(mat, in.uvs, ddx, ddy, in.color);
    if (is_unlit(mat)) {
        // Unlit: the base colour is the display-referred colour before tonemapping.
        return vec4<f32>(encode_output(display, tonemap(display, base.rgb)), clamp(base.a, 0.0, 1.0));
    }
    let normal_sample = sample_material(mat, 2u, in.uvs, ddx, ddy, vec4<f32>(0.5, 0.5, 1.0, 1.0));
    let has_normal_map = bitcast<u32>(mat.textures[2].row0.w) != NO_TEXTURE;
    let n = shading_normal(in, front, normal_sample.xyz, mat.params.z, has_normal_map);
    let mr = sample_material(mat, 1u, in.uvs, ddx, ddy, vec4<f32>(1.0));
    let occlusion = sample_material(mat, 3u, in.uvs, ddx, ddy, vec4<f32>(1.0)).r;
    let emissive = sample_material(mat, 4u, in.uvs, ddx, ddy, vec4<f32>(1.0)).rgb * mat.emissive.rgb;
    let ao = 1.0 + mat.params.w * (occlusion - 1.0);
    let roughness = mat.params.y * mr.g;
    let metallic = mat.params.x * mr.b;
    let layers = material_layers(mat, in, front, in.uvs, ddx, ddy);
    // No split-sum LUT here: the sheen's directional albedo taken as its mean over views at
    // mid roughness (an approximation of the deferred path's lookup).
    let sheen_albedo = 0.2;
    let sheen_scaling = 1.0 - max3(layers.sheen_color) * sheen_albedo;

    // World position from the fragment's clip position.
    let uv = in.clip_position.xy * frame.viewport.zw;
    let world = world_from_screen(frame, uv, in.clip_position.z);
    let v = to_viewer(frame, world);
    var radiance = vec3<f32>(0.0);
    for (var i = 0u; i < frame.counts.w; i = i + 1u) {
        let light = lights[i];
        let kind = u32(light.direction_kind.w);
        var l = -light.direction_kind.xyz;
        var attenuation = 1.0;
        if (kind != 0u) {
            let to_light = light.position_range.xyz - world;
            let distance_sq = dot(to_light, to_light);
            l = to_light * inverseSqrt(max(distance_sq, 1e-8));
            attenuation = window_falloff(distance_sq, light.position_range.w);
            if (kind == 2u) {
                let cd = dot(light.direction_kind.xyz, -l);
                let cone = clamp((cd - light.cone_groups.x) * light.cone_groups.y, 0.0, 1.0);
                attenuation = attenuation * cone * cone;
            }
        }
        radiance = radiance + brdf(n, v, l, base.rgb, metallic, roughness, layers, sheen_scaling) * light.color_intensity.rgb * attenuation;
    }
    let n_dot_v = max(dot(n, v), 1e-4);
    let f0 = mix(layers.f0_dielectric * layers.specular_weight, base.rgb, metallic);
    let f90 = mix(layers.specular_weight, 1.0, metallic);
    let fresnel = f0 + (max(vec3<f32>(1.0 - roughness) * f90, f0) - f0) * pow(1.0 - n_dot_v, 5.0);
    let r = reflect(-v, n);
    let ambient_diffuse = hemisphere(n) * base.rgb * (1.0 - metallic) * (vec3<f32>(1.0) - fresnel);
    let ambient_specular = mix(hemisphere(r), hemisphere(n), roughness * roughness) * fresnel;
    var ambient = (ambient_diffuse + ambient_specular) * sheen_scaling + hemisphere(n) * layers.sheen_color * sheen_albedo;
    if (layers.clearcoat > 0.0) {
        let coat_r = reflect(-v, layers.clearcoat_normal);
        let coat = mix(hemisphere(coat_r), hemisphere(layers.clearcoat_normal), layers.clearcoat_roughness * layers.clearcoat_roughness);
        ambient = ambient * (1.0 - clearcoat_fresnel(layers, v)) + coat * clearcoat_fresnel(layers, v);
    }
    // The coat dims the emission under it too.
    radiance = radiance + ambient * ao * max(frame.ambient_sky.w, 0.0) + emissive * (1.0 - clearcoat_fresnel(layers, v));
    let c = tonemap(display, radiance * frame.camera_position.w);
    return vec4<f32>(encode_output(display, c), clamp(base.a, 0.0, 1.0));
}

@fragment
fn fs_main(in: VertexOut, @builtin(front_facing) front_facing: bool) -> @location(0) vec4<f32> {
    return shade(in, front_facing);
}

@fragment
fn fs_main_srgb(in: VertexOut, @builtin(front_facing) front_facing: bool) -> @location(0) vec4<f32> {
    let c = shade(in, front_facing);
    return vec4<f32>(for_srgb_target(c.rgb), c.a);
}
