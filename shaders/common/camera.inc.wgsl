// Per-view uniforms shared by every pass (mirrors renderer::gpu_types::GpuFrame).
struct Frame {
    clip_from_world: mat4x4<f32>,
    world_from_clip: mat4x4<f32>,
    // xyz camera position, w exposure multiplier.
    camera_position: vec4<f32>,
    frustum_planes: array<vec4<f32>, 6>,
    // width, height, 1/width, 1/height.
    viewport: vec4<f32>,
    // hidden groups lo, hi, instance slot count, light count.
    counts: vec4<u32>,
    // hemisphere sky radiance, w ambient intensity.
    ambient_sky: vec4<f32>,
    ambient_ground: vec4<f32>,
    // debug view, tier, section capacity, projection (0 perspective, 1 orthographic).
    debug: vec4<u32>,
    // soloed groups lo, hi, 1 when any is soloed (it overrides the hidden mask), unused.
    solo: vec4<u32>,
};

// The visibility rule of groups (mirrors renderer::scene::groups_shown): `hidden` is the
// frame's counts.xy, `solo` its solo field.
fn groups_shown(groups_lo: u32, groups_hi: u32, hidden: vec2<u32>, solo: vec4<u32>) -> bool {
    if (solo.z != 0u) {
        return (groups_lo & solo.x) != 0u || (groups_hi & solo.y) != 0u;
    }
    return (groups_lo & hidden.x) == 0u && (groups_hi & hidden.y) == 0u;
}

// Whether the view is orthographic: every view ray is parallel to the camera's forward axis.
fn view_is_orthographic(frame: Frame) -> bool {
    return frame.debug.w == 1u;
}

// Unit vector from `world` towards the viewer. Orthographic: minus the forward axis, the third
// column of world_from_clip (the near-plane point minus the far-plane one of a pixel: w is 1).
fn to_viewer(frame: Frame, world: vec3<f32>) -> vec3<f32> {
    if (view_is_orthographic(frame)) {
        return normalize(frame.world_from_clip[2].xyz);
    }
    return normalize(frame.camera_position.xyz - world);
}

// Reverse-Z: depth 1 at the near plane, 0 at infinity (orthographic: at the far plane).
fn world_from_screen(frame: Frame, uv: vec2<f32>, depth: f32) -> vec3<f32> {
    let ndc = vec4<f32>(uv.x * 2.0 - 1.0, 1.0 - uv.y * 2.0, depth, 1.0);
    let world = frame.world_from_clip * ndc;
    return world.xyz / world.w;
}
