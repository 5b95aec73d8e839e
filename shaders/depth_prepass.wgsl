// Depth prepass (reverse-Z): lays down depth so the G-buffer shades each pixel once.
// Masked materials are alpha-tested here too; blended ones are left to the transparent pass, and
// back faces of mirrored single-sided instances (drawn without culling) are discarded.
#import "common/geometry.inc.wgsl"
#import "common/material.inc.wgsl"

@fragment
fn fs_main(in: VertexOut, @builtin(front_facing) front_facing: bool) {
    let mat = materials[in.material];
    if (mat.alpha.z > 0.5 || (mat.alpha.y == 0.0 && !is_front_face(in, front_facing))) {
        discard;
    }
    if (mat.alpha.w > 0.5) {
        let base = material_base_color(mat, in.uvs, dpdx(in.uvs), dpdy(in.uvs), in.color);
        if (base.a < mat.alpha.x) {
            discard;
        }
    }
}
