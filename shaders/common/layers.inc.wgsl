// A material's layered extensions at a fragment (KHR_materials_ior, _specular, _clearcoat,
// _sheen): factors times their textures' channels, for the G-buffer and the forward pass.
#import "common/geometry.inc.wgsl"
#import "common/material.inc.wgsl"
#import "common/brdf.inc.wgsl"

fn has_texture(mat: Material, slot: u32) -> bool {
    return bitcast<u32>(mat.textures[slot].row0.w) != NO_TEXTURE;
}

// Without a map of its own the coat has the surface's normal before normal mapping, as the
// extension says (a bumpy base under a smooth coat).
fn material_layers(mat: Material, in: VertexOut, front: bool, uvs: vec4<f32>, ddx: vec4<f32>, ddy: vec4<f32>) -> Layers {
    var layers = plain_layers(shading_normal(in, front, vec3<f32>(0.5, 0.5, 1.0), 1.0, false));
    let white = vec4<f32>(1.0);
    layers.specular_weight = mat.specular.a * sample_material(mat, 5u, uvs, ddx, ddy, white).a;
    layers.f0_dielectric = min(mat.specular.rgb * sample_material(mat, 6u, uvs, ddx, ddy, white).rgb, vec3<f32>(1.0));
    if (mat.clearcoat.x > 0.0) {
        layers.clearcoat = mat.clearcoat.x * sample_material(mat, 7u, uvs, ddx, ddy, white).r;
        layers.clearcoat_roughness = mat.clearcoat.y * sample_material(mat, 8u, uvs, ddx, ddy, white).g;
        if (has_texture(mat, 9u)) {
            let texel = sample_material(mat, 9u, uvs, ddx, ddy, vec4<f32>(0.5, 0.5, 1.0, 1.0));
            layers.clearcoat_normal = shading_normal(in, front, texel.xyz, mat.clearcoat.z, true);
        }
    }
    if (max3(mat.sheen.rgb) > 0.0) {
        layers.sheen_color = mat.sheen.rgb * sample_material(mat, 10u, uvs, ddx, ddy, white).rgb;
        layers.sheen_roughness = mat.sheen.a * sample_material(mat, 11u, uvs, ddx, ddy, white).a;
    }
    return layers;
}
