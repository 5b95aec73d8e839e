// Picking: writes each covered pixel's instance slot + 1 (0 = nothing) into an R32Uint target,
// with the pass's own depth test so the nearest visible surface wins. Like the prepass, masked
// materials are alpha-tested and back faces of mirrored single-sided instances discarded;
// blended materials count only where their alpha leaves a trace in the 8-bit output.
#import "common/geometry.inc.wgsl"
#import "common/material.inc.wgsl"

// Below half an 8-bit step a blended surface changes no output pixel: it is not there to click.
const VISIBLE_ALPHA: f32 = 0.5 / 255.0;

@fragment
fn fs_main(in: VertexOut, @builtin(front_facing) front_facing: bool) -> @location(0) u32 {
    let mat = materials[in.material];
    if (mat.alpha.y == 0.0 && !is_front_face(in, front_facing)) {
        discard;
    }
    let masked = mat.alpha.w > 0.5;
    if (masked || mat.alpha.z > 0.5) {
        let base = material_base_color(mat, in.uvs, dpdx(in.uvs), dpdy(in.uvs), in.color);
        if (base.a < select(VISIBLE_ALPHA, mat.alpha.x, masked)) {
            discard;
        }
    }
    return in.instance + 1u;
}
