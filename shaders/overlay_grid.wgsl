// Editor overlay: an infinite ground grid on y = 0, blended over the tonemapped output and
// hidden by scene depth (reverse-Z). Minor lines every metre, major lines every ten, the X axis
// red and the Z axis blue; lines are antialiased with screen-space derivatives and fade with
// distance so the horizon does not alias.
#import "common/camera.inc.wgsl"
#import "common/fullscreen.inc.wgsl"

@group(0) @binding(0) var<uniform> frame: Frame;
// Depth bound as unfilterable float: textureLoad of depth textures has no GLSL form.
@group(1) @binding(0) var depth_tex: texture_2d<f32>;

struct GridOut {
    @location(0) color: vec4<f32>,
};

// Coverage of lines every `spacing` metres at `coord` (1 on a line, 0 between).
fn line_coverage(coord: vec2<f32>, spacing: f32, width_px: f32) -> f32 {
    let c = coord / spacing;
    let w = max(fwidth(c), vec2<f32>(1e-6));
    let distance_px = abs(fract(c - 0.5) - 0.5) / w;
    let line = 1.0 - clamp(distance_px - 0.5 * width_px + 0.5, vec2<f32>(0.0), vec2<f32>(1.0));
    // Fade lines whose spacing shrinks below a couple of pixels.
    let fade = 1.0 - smoothstep(0.15, 0.45, max(w.x, w.y));
    return max(line.x, line.y) * fade;
}

@fragment
fn fs_main(in: FullscreenOut) -> GridOut {
    // Two points on the pixel's ray: the near plane and four times as far (reverse-Z depth
    // 0.25); a depth close to 0 would lose the ray's direction to precision.
    let near = world_from_screen(frame, in.uv, 1.0);
    let far = world_from_screen(frame, in.uv, 0.25);
    let dir = far - near;
    // Derivatives first (uniform control flow), rejections after.
    let denominator = select(dir.y, 1e-8, abs(dir.y) < 1e-8);
    let t = -near.y / denominator;
    let world = near + dir * t;
    let xz = world.xz;
    let minor = line_coverage(xz, 1.0, 1.0);
    let major = line_coverage(xz, 10.0, 1.5);
    let d = max(fwidth(xz), vec2<f32>(1e-6));
    let axis_x = 1.0 - clamp(abs(world.z) / d.y - 1.0, 0.0, 1.0);
    let axis_z = 1.0 - clamp(abs(world.x) / d.x - 1.0, 0.0, 1.0);

    let clip = frame.clip_from_world * vec4<f32>(world, 1.0);
    let grid_depth = clip.z / clip.w;
    let scene_depth = textureLoad(depth_tex, vec2<i32>(in.position.xy), 0).r;
    // Reverse-Z: larger is nearer; the grid is hidden behind geometry and above the horizon.
    // A relative tolerance (0.05 % of the distance) keeps it on a ground plane lying at y = 0.
    if (t <= 0.0 || grid_depth * 1.0005 < scene_depth) {
        discard;
    }
    let distance = length(world - frame.camera_position.xyz);
    let fade = 1.0 - smoothstep(40.0, 180.0, distance);
    var color = vec3<f32>(0.55);
    var alpha = max(minor * 0.25, major * 0.5);
    color = mix(color, vec3<f32>(0.9, 0.2, 0.2), axis_x);
    alpha = max(alpha, axis_x * 0.85);
    color = mix(color, vec3<f32>(0.25, 0.4, 0.95), axis_z);
    alpha = max(alpha, axis_z * 0.85);
    alpha = alpha * fade;
    if (alpha <= 0.002) {
        discard;
    }
    var out: GridOut;
    out.color = vec4<f32>(color, alpha);
    return out;
}
