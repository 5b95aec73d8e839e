// Deferred lighting: reconstructs world position from reverse-Z depth, applies every light with
// the Cook-Torrance BRDF (lux for directional, candela for point and spot with a windowed range
// falloff), cascaded shadows for the shadowed directional light, the sun attenuated by the
// atmosphere, plus image-based ambient from the sky (or a hemisphere ambient), and writes linear HDR radiance with the physically based
// sky (or the hemisphere colours) behind geometry. Also renders debug views.
#import "common/camera.inc.wgsl"
#import "common/scene.inc.wgsl"
#import "common/brdf.inc.wgsl"
#import "common/fullscreen.inc.wgsl"
#import "common/shadow.inc.wgsl"
#import "common/atmosphere.inc.wgsl"
#import "common/ibl.inc.wgsl"
#import "common/gbuffer_layers.inc.wgsl"

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<storage, read> lights: array<Light>;
// Depth bound as unfilterable float: textureLoad of depth textures has no GLSL form.
@group(1) @binding(0) var depth_tex: texture_2d<f32>;
@group(1) @binding(1) var albedo_tex: texture_2d<f32>;
@group(1) @binding(2) var normal_tex: texture_2d<f32>;
@group(1) @binding(3) var orm_tex: texture_2d<f32>;
@group(1) @binding(4) var emissive_tex: texture_2d<f32>;
@group(1) @binding(5) var layers_tex: texture_2d<u32>;
// Screen-space ambient occlusion (GTAO), or a 1x1 white texture when the pass is off.
@group(1) @binding(6) var ao_tex: texture_2d<f32>;
@group(3) @binding(0) var<uniform> atmosphere: Atmosphere;
@group(3) @binding(1) var lut_sampler: sampler;
@group(3) @binding(2) var transmittance_lut: texture_2d<f32>;
@group(3) @binding(3) var multi_scattering_lut: texture_2d<f32>;
@group(3) @binding(4) var sky_view_lut: texture_2d<f32>;
@group(3) @binding(5) var specular_cube: texture_cube<f32>;
@group(3) @binding(6) var irradiance_cube: texture_cube<f32>;
@group(3) @binding(7) var brdf_lut: texture_2d<f32>;
// Mips of the specular cubemap (renderer::environment::SPECULAR_MIPS).
const SPECULAR_MIPS: f32 = 6.0;

// The sky LUTs side by side, times the sun's illuminance (debug view 12).
fn sky_luts_debug(uv: vec2<f32>) -> vec3<f32> {
    let sun = atmosphere.sun_illuminance.rgb;
    if (uv.y < 0.6) {
        return textureSampleLevel(sky_view_lut, lut_sampler, vec2<f32>(uv.x, uv.y / 0.6), 0.0).rgb * sun;
    }
    let v = (uv.y - 0.6) / 0.4;
    if (uv.x < 0.5) {
        return textureSampleLevel(transmittance_lut, lut_sampler, vec2<f32>(uv.x * 2.0, v), 0.0).rgb;
    }
    return textureSampleLevel(multi_scattering_lut, lut_sampler, vec2<f32>(uv.x * 2.0 - 1.0, v), 0.0).rgb * sun * 10.0;
}

fn background(dir: vec3<f32>) -> vec3<f32> {
    if (atmosphere.config.x != 0u) {
        // Below the horizon the background keeps the horizon's colour: the virtual planet's
        // ground would draw a hard dark edge behind every object seen from eye level.
        let above = normalize(vec3<f32>(dir.x, max(dir.y, 0.0), dir.z) + vec3<f32>(0.0, 1e-4, 0.0));
        return sky_radiance(atmosphere, sky_view_lut, transmittance_lut, lut_sampler, above, true);
    }
    return sky_color(dir);
}

fn sky_color(dir: vec3<f32>) -> vec3<f32> {
    let t = clamp(dir.y * 0.5 + 0.5, 0.0, 1.0);
    return mix(frame.ambient_ground.rgb, frame.ambient_sky.rgb, t);
}

// Occlusion of diffuse ambient with interreflections of the surrounding albedo (Jimenez 2016).
fn multi_bounce_ao(visibility: f32, albedo: vec3<f32>) -> vec3<f32> {
    let a = 2.0404 * albedo - 0.3324;
    let b = -4.7951 * albedo + 0.6417;
    let c = 2.7552 * albedo + 0.6903;
    let x = vec3<f32>(visibility);
    return max(x, ((x * a + b) * x + c) * x);
}

fn distance_attenuation(distance_sq: f32, range: f32) -> f32 {
    let factor = distance_sq / (range * range);
    let window = clamp(1.0 - factor * factor, 0.0, 1.0);
    return window * window / max(distance_sq, 1e-4);
}

@fragment
fn fs_main(in: FullscreenOut) -> @location(0) vec4<f32> {
    let pixel = vec2<i32>(in.position.xy);
    let depth = textureLoad(depth_tex, pixel, 0).r;
    let world = world_from_screen(frame, in.uv, max(depth, 1e-7));
    let v = to_viewer(frame, world);
    if (frame.debug.x == 12u) {
        return vec4<f32>(sky_luts_debug(in.uv), 1.0);
    }
    if (depth <= 0.0) {
        if (frame.debug.x == 13u && atmosphere.config.z != 0u) {
            return vec4<f32>(textureSampleLevel(specular_cube, lut_sampler, -v, 0.0).rgb * frame.camera_position.w, 1.0);
        }
        if (frame.debug.x != 0u && frame.debug.x != 6u) {
            return vec4<f32>(0.0, 0.0, 0.0, 1.0);
        }
        // Alpha 0 marks the background for the tonemap pass (a flat display background).
        return vec4<f32>(background(-v), 0.0);
    }
    let albedo = textureLoad(albedo_tex, pixel, 0).rgb;
    let normal_f0 = textureLoad(normal_tex, pixel, 0);
    let orm = textureLoad(orm_tex, pixel, 0);
    let emissive = textureLoad(emissive_tex, pixel, 0).rgb;
    let n = normalize(normal_f0.xyz);
    let gtao = textureLoad(ao_tex, min(vec2<u32>(pixel), textureDimensions(ao_tex) - vec2<u32>(1u)), 0).r;
    let ao = orm.r * gtao;
    let roughness = orm.g;
    let metallic = orm.b;
    let layers = decode_layers(textureLoad(layers_tex, pixel, 0), normal_f0.w);
    let n_dot_v = max(dot(n, v), 1e-4);
    // The split-sum LUT's blue channel: the sheen's directional albedo along the view. The LUT
    // is drawn by the image-based ambient pass; without it, the forward pass's mean value.
    var sheen_albedo = 0.2;
    if (atmosphere.config.z != 0u) {
        sheen_albedo = textureSampleLevel(brdf_lut, lut_sampler, vec2<f32>(n_dot_v, clamp(layers.sheen_roughness, 0.0, 1.0)), 0.0).b;
    }
    let sheen_scaling = 1.0 - max3(layers.sheen_color) * sheen_albedo;

    switch (frame.debug.x) {
        case 1u: { return vec4<f32>(albedo, 1.0); }
        case 2u: { return vec4<f32>(n * 0.5 + 0.5, 1.0); }
        case 3u: { return vec4<f32>(vec3<f32>(roughness), 1.0); }
        case 4u: { return vec4<f32>(vec3<f32>(metallic), 1.0); }
        case 5u: { return vec4<f32>(vec3<f32>(ao), 1.0); }
        case 7u: { return vec4<f32>(albedo, 1.0); }
        case 8u: { return vec4<f32>(emissive, 1.0); }
        case 9u: { return vec4<f32>(vec3<f32>(pow(depth, 0.25)), 1.0); }
        case 14u: { return vec4<f32>(vec3<f32>(gtao), 1.0); }
        default: {}
    }

    if (orm.a < 0.5) {
        // Unlit (KHR_materials_unlit, and lines and points without normals): the colour is in
        // the emissive target, nothing else adds.
        return vec4<f32>(emissive, 1.0);
    }
    var radiance = vec3<f32>(0.0);
    var shadow_debug = 1.0;
    let light_count = frame.counts.w;
    for (var i = 0u; i < light_count; i = i + 1u) {
        let light = lights[i];
        let kind = u32(light.direction_kind.w);
        var l: vec3<f32>;
        var attenuation = 1.0;
        if (kind == 0u) {
            l = -light.direction_kind.xyz;
        } else {
            let to_light = light.position_range.xyz - world;
            let distance_sq = dot(to_light, to_light);
            l = to_light * inverseSqrt(max(distance_sq, 1e-8));
            attenuation = distance_attenuation(distance_sq, light.position_range.w);
            if (kind == 2u) {
                let cd = dot(light.direction_kind.xyz, -l);
                let cone = clamp((cd - light.cone_groups.x) * light.cone_groups.y, 0.0, 1.0);
                attenuation = attenuation * cone * cone;
            }
        }
        if (shadow.config.x != 0u && i == shadow.config.y) {
            let lit = shadow_factor(world, frame.camera_position.xyz, n, l, in.position.xy);
            attenuation = attenuation * lit;
            shadow_debug = lit;
        }
        if (attenuation <= 0.0) {
            continue;
        }
        var light_color = light.color_intensity.rgb;
        if (atmosphere.config.x != 0u && i == atmosphere.config.y) {
            // The sun's illuminance is above the atmosphere: attenuate it toward the sun.
            light_color = light_color * sample_transmittance(atmosphere, transmittance_lut, lut_sampler, atmosphere.radii.z, l.y);
        }
        radiance = radiance + brdf(n, v, l, albedo, metallic, roughness, layers, sheen_scaling) * light_color * attenuation;
    }

    // The dielectric's specular lobe scaled by the specular strength, the metal's not.
    let f0 = mix(layers.f0_dielectric * layers.specular_weight, albedo, metallic);
    let f90 = mix(layers.specular_weight, 1.0, metallic);
    let r = reflect(-v, n);
    var ambient = vec3<f32>(0.0);
    let coat_v = max(dot(layers.clearcoat_normal, v), 1e-4);
    let coat_r = reflect(-v, layers.clearcoat_normal);
    if (atmosphere.config.z != 0u) {
        // Image-based ambient from the sky: irradiance cubemap for diffuse, split-sum
        // specular (prefiltered cubemap by roughness times the BRDF LUT), with specular
        // occlusion derived from the material's ambient occlusion.
        let rough = clamp(roughness, 0.0, 1.0);
        let brdf_ab = textureSampleLevel(brdf_lut, lut_sampler, vec2<f32>(n_dot_v, rough), 0.0).rg;
        let fresnel = f0 + (max(vec3<f32>(1.0 - rough) * f90, f0) - f0) * pow(1.0 - n_dot_v, 5.0);
        let irradiance = textureSampleLevel(irradiance_cube, lut_sampler, n, 0.0).rgb;
        let prefiltered = textureSampleLevel(specular_cube, lut_sampler, r, rough * (SPECULAR_MIPS - 1.0)).rgb;
        let diffuse = irradiance * albedo * (1.0 - metallic) * (vec3<f32>(1.0) - fresnel);
        let specular = prefiltered * (f0 * brdf_ab.x + f90 * brdf_ab.y);
        ambient = diffuse * multi_bounce_ao(ao, albedo) + specular * specular_occlusion(n_dot_v, ao, rough);
        if (max3(layers.sheen_color) > 0.0) {
            // Sheen from the prefiltered sky at the sheen's roughness (an approximation of a
            // Charlie-filtered one), times its directional albedo.
            let sheen_light = textureSampleLevel(specular_cube, lut_sampler, n, clamp(layers.sheen_roughness, 0.0, 1.0) * (SPECULAR_MIPS - 1.0)).rgb;
            ambient = ambient * sheen_scaling + sheen_light * layers.sheen_color * sheen_albedo * ao;
        }
        if (layers.clearcoat > 0.0) {
            let c_rough = clamp(layers.clearcoat_roughness, 0.0, 1.0);
            let coat_ab = textureSampleLevel(brdf_lut, lut_sampler, vec2<f32>(coat_v, c_rough), 0.0).rg;
            let coat_light = textureSampleLevel(specular_cube, lut_sampler, coat_r, c_rough * (SPECULAR_MIPS - 1.0)).rgb;
            let coat = coat_light * (0.04 * coat_ab.x + coat_ab.y) * specular_occlusion(coat_v, ao, c_rough);
            ambient = ambient * (1.0 - clearcoat_fresnel(layers, v)) + layers.clearcoat * coat;
        }
    } else {
        // Hemisphere ambient: diffuse from the sky/ground blend along the normal, a rough
        // specular term from the reflected direction.
        let fresnel = f0 + (max(vec3<f32>(1.0 - roughness) * f90, f0) - f0) * pow(1.0 - n_dot_v, 5.0);
        let ambient_diffuse = sky_color(n) * albedo * (1.0 - metallic);
        let ambient_specular = mix(sky_color(r), sky_color(n), roughness * roughness) * fresnel;
        ambient = (ambient_diffuse * (vec3<f32>(1.0) - fresnel) + ambient_specular) * ao;
        ambient = ambient * sheen_scaling + sky_color(n) * layers.sheen_color * sheen_albedo * ao;
        if (layers.clearcoat > 0.0) {
            let coat = mix(sky_color(coat_r), sky_color(layers.clearcoat_normal), layers.clearcoat_roughness * layers.clearcoat_roughness);
            ambient = ambient * (1.0 - clearcoat_fresnel(layers, v)) + coat * clearcoat_fresnel(layers, v) * ao;
        }
    }
    ambient = ambient * frame.ambient_sky.w;
    if (frame.debug.x == 13u) {
        return vec4<f32>(ambient * frame.camera_position.w, 1.0);
    }
    radiance = radiance + ambient;
    if (frame.debug.x == 11u) {
        return vec4<f32>(vec3<f32>(shadow_debug), 1.0);
    }
    if (frame.debug.x == 10u) {
        let cascade = shadow_cascade(dot(world - frame.camera_position.xyz, shadow.camera_forward.xyz));
        var tints = array<vec3<f32>, 5>(
            vec3<f32>(1.0, 0.3, 0.3), vec3<f32>(0.3, 1.0, 0.3), vec3<f32>(0.3, 0.5, 1.0),
            vec3<f32>(1.0, 1.0, 0.3), vec3<f32>(1.0));
        return vec4<f32>(tints[min(cascade, 4u)] * (0.25 + 0.75 * shadow_debug) * (albedo * 0.5 + 0.5), 1.0);
    }
    // The coat dims the emission under it too.
    return vec4<f32>(radiance + emissive * (1.0 - clearcoat_fresnel(layers, v)), 1.0);
}
