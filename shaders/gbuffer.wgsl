// G-buffer: albedo (sRGB), world normal + dielectric F0 (its largest channel), occlusion/
// roughness/metallic, emissive, and the layered extensions packed (gbuffer_layers.inc.wgsl).
#import "common/geometry.inc.wgsl"
#import "common/material.inc.wgsl"
#import "common/layers.inc.wgsl"
#import "common/gbuffer_layers.inc.wgsl"

struct GBufferOut {
    @location(0) albedo: vec4<f32>,
    @location(1) normal_f0: vec4<f32>,
    @location(2) orm: vec4<f32>,
    @location(3) emissive: vec4<f32>,
    @location(4) layers: vec4<u32>,
};

fn hash_color(i: u32) -> vec3<f32> {
    var h = i * 747796405u + 2891336453u;
    h = ((h >> ((h >> 28u) + 4u)) ^ h) * 277803737u;
    h = (h >> 22u) ^ h;
    return vec3<f32>(f32(h & 255u), f32((h >> 8u) & 255u), f32((h >> 16u) & 255u)) / 255.0;
}

@fragment
fn fs_main(in: VertexOut, @builtin(front_facing) front_facing: bool) -> GBufferOut {
    let mat = materials[in.material];
    let ddx = dpdx(in.uvs);
    let ddy = dpdy(in.uvs);
    let front = is_front_face(in, front_facing);
    if (mat.alpha.z > 0.5 || (mat.alpha.y == 0.0 && !front)) {
        discard;
    }
    let base = material_base_color(mat, in.uvs, ddx, ddy, in.color);
    if (mat.alpha.w > 0.5 && base.a < mat.alpha.x) {
        discard;
    }
    var out: GBufferOut;
    if (is_unlit(mat)) {
        // Unlit: the base colour goes to the emissive target, orm.a = 0 tells the lighting
        // pass to add nothing else; albedo keeps the colour for the debug views.
        out.albedo = vec4<f32>(base.rgb, 1.0);
        out.normal_f0 = vec4<f32>(shading_normal(in, front, vec3<f32>(0.5, 0.5, 1.0), 1.0, false), 0.04);
        out.orm = vec4<f32>(1.0, 1.0, 0.0, 0.0);
        out.emissive = vec4<f32>(unlit_radiance(base.rgb, frame.camera_position.w), 1.0);
        out.layers = encode_layers(plain_layers(out.normal_f0.xyz));
        return out;
    }
    let normal_sample = sample_material(mat, 2u, in.uvs, ddx, ddy, vec4<f32>(0.5, 0.5, 1.0, 1.0));
    let has_normal_map = bitcast<u32>(mat.textures[2].row0.w) != NO_TEXTURE;
    let n = shading_normal(in, front, normal_sample.xyz, mat.params.z, has_normal_map);
    let mr = sample_material(mat, 1u, in.uvs, ddx, ddy, vec4<f32>(1.0));
    let occlusion = sample_material(mat, 3u, in.uvs, ddx, ddy, vec4<f32>(1.0)).r;
    let emissive = sample_material(mat, 4u, in.uvs, ddx, ddy, vec4<f32>(1.0)).rgb * mat.emissive.rgb;

    out.albedo = vec4<f32>(base.rgb, 1.0);
    if (frame.debug.x == 7u) {
        out.albedo = vec4<f32>(hash_color(in.instance), 1.0);
    }
    let layers = material_layers(mat, in, front, in.uvs, ddx, ddy);
    out.normal_f0 = vec4<f32>(n, layers_f0_scale(layers));
    out.layers = encode_layers(layers);
    out.orm = vec4<f32>(1.0 + mat.params.w * (occlusion - 1.0), mat.params.y * mr.g, mat.params.x * mr.b, 1.0);
    out.emissive = vec4<f32>(emissive, 1.0);
    if (is_unlit_line_or_point(in)) {
        // Unlit like KHR_materials_unlit (ORM alpha 0, see lighting.wgsl): the base colour as
        // the displayed value.
        out.albedo = vec4<f32>(0.0, 0.0, 0.0, 1.0);
        out.orm = vec4<f32>(1.0, 1.0, 0.0, 0.0);
        out.emissive = vec4<f32>(unlit_radiance(base.rgb, frame.camera_position.w), 1.0);
    }
    return out;
}
