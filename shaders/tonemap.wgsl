// Tonemapping: exposure (from EV100), the selected tonemapper and output encoding, written to
// an sRGB target whose hardware encoding is compensated for (the encoded value is decoded
// first, so gamma 2.2 survives the sRGB store). Background pixels (HDR alpha 0) become the
// flat display-referred background when one is set. Debug views pass through unexposed.
#import "common/camera.inc.wgsl"
#import "common/fullscreen.inc.wgsl"
#import "common/tonemap.inc.wgsl"

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<uniform> display: Display;
@group(1) @binding(0) var hdr_tex: texture_2d<f32>;

@fragment
fn fs_main(in: FullscreenOut) -> @location(0) vec4<f32> {
    let hdr = textureLoad(hdr_tex, vec2<i32>(in.position.xy), 0);
    if (frame.debug.x != 0u && frame.debug.x != 6u) {
        return vec4<f32>(clamp(hdr.rgb, vec3<f32>(0.0), vec3<f32>(1.0)), 1.0);
    }
    if (display.config.z != 0u && hdr.a == 0.0) {
        return vec4<f32>(for_srgb_target(display.background.rgb), 1.0);
    }
    let c = tonemap(display, hdr.rgb * frame.camera_position.w);
    return vec4<f32>(for_srgb_target(encode_output(display, c)), 1.0);
}
