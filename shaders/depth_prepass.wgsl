// Depth prepass (reverse-Z): lays down depth so the G-buffer shades each pixel once.
// Masked materials are alpha-tested here too.
#import "common/geometry.inc.wgsl"
#import "common/material.inc.wgsl"

@fragment
fn fs_main(in: VertexOut) {
    let mat = materials[in.material];
    if (mat.alpha.x > 0.0) {
        let base = material_base_color(mat, in.uv, dpdx(in.uv), dpdy(in.uv), in.color);
        if (base.a < mat.alpha.x) {
            discard;
        }
    }
}
