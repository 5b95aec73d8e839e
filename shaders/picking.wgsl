// Picking: writes each covered pixel's instance slot + 1 (0 = nothing) into an R32Uint target,
// depth-tested against the prepass (equal depth passes), alpha-masked like the prepass.
#import "common/geometry.inc.wgsl"
#import "common/material.inc.wgsl"

@fragment
fn fs_main(in: VertexOut) -> @location(0) u32 {
    let mat = materials[in.material];
    if (mat.alpha.x > 0.0) {
        let base = material_base_color(mat, in.uv, dpdx(in.uv), dpdy(in.uv), in.color);
        if (base.a < mat.alpha.x) {
            discard;
        }
    }
    return in.instance + 1u;
}
