// Hi-Z pyramid build: each texel of the destination mip keeps the farthest depth of the source
// texels it covers. Depth is reverse-Z (1 near, 0 at infinity), so the farthest depth is the
// *minimum*. Mip 0 reads the depth buffer (up to 3x3 pixels per texel, as mip 0 is the largest
// power of two not above the viewport); every further mip reads the one before (2x2). All mips
// live in one storage buffer, one after the other (see `hiz` in cull.wgsl).

struct Mip {
    source_size: vec2<u32>,
    size: vec2<u32>,
    // Offsets of the source mip (unused for mip 0) and of this mip in the pyramid buffer.
    source_offset: u32,
    offset: u32,
    // 1 when the source is the depth buffer.
    from_depth: u32,
    unused: u32,
};

@group(0) @binding(0) var depth_tex: texture_2d<f32>;
@group(0) @binding(1) var<storage, read_write> pyramid: array<f32>;
@group(0) @binding(2) var<uniform> mip: Mip;

fn source(p: vec2<u32>) -> f32 {
    if (mip.from_depth != 0u) {
        return textureLoad(depth_tex, p, 0).r;
    }
    return pyramid[mip.source_offset + p.y * mip.source_size.x + p.x];
}

@compute @workgroup_size(8, 8)
fn reduce(@builtin(global_invocation_id) id: vec3<u32>) {
    if (any(id.xy >= mip.size)) {
        return;
    }
    let ratio = vec2<f32>(mip.source_size) / vec2<f32>(mip.size);
    let lo = vec2<u32>(floor(vec2<f32>(id.xy) * ratio));
    let hi = min(vec2<u32>(ceil(vec2<f32>(id.xy + vec2<u32>(1u)) * ratio)), mip.source_size) - vec2<u32>(1u);
    var farthest = 1.0;
    for (var y = lo.y; y <= hi.y; y = y + 1u) {
        for (var x = lo.x; x <= hi.x; x = x + 1u) {
            farthest = min(farthest, source(vec2<u32>(x, y)));
        }
    }
    pyramid[mip.offset + id.y * mip.size.x + id.x] = farthest;
}
