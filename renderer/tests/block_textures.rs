//! Block-compressed material textures draw like their RGBA8 sources: BC7 (sRGB base colour),
//! BC5 (normal map, z rebuilt in the shader from flag bit 9) and BC4 (occlusion) on a lit,
//! textured plane, uploaded as blocks where lavapipe offers `TEXTURE_COMPRESSION_BC`, and
//! decoded to RGBA8 without it (`DeviceOptions::force_no_bc`) and in the portable tier.

use std::sync::Arc;

use glam::{Mat4, Vec3};
use image::RgbaImage;
use renderer::block_texture::{BlockFormat, cpu};
use renderer::image_diff::{Tolerance, compare};
use renderer::{
    Camera, ColorSpace, DeviceOptions, LightDesc, MaterialDesc, Movability, ObjectDesc, Renderer, SamplerDesc,
    TextureData, TextureRef, primitives,
};

fn renderer_with(options: DeviceOptions) -> Option<Renderer> {
    let gpu = renderer::headless::test_gpu(options)?;
    let mut r = Renderer::new(gpu).expect("the renderer starts on the CPU adapter");
    r.settings.ao.enabled = false;
    r.settings.sky.enabled = false;
    Some(r)
}

fn colour_image(size: u32) -> RgbaImage {
    RgbaImage::from_fn(size, size, |x, y| {
        let checker = if (x / 16 + y / 16) % 2 == 0 { 40.0 } else { 0.0 };
        let c = |v: f32| (v + checker).clamp(0.0, 255.0) as u8;
        image::Rgba([c(x as f32 * 3.0), c(y as f32 * 3.0), c(200.0 - x as f32), 255])
    })
}

/// Strong bumps: the shading of the plane depends on them.
fn normal_image(size: u32) -> RgbaImage {
    RgbaImage::from_fn(size, size, |x, y| {
        let (dx, dy) = ((x as f32 * 0.15).sin() * 0.9, (y as f32 * 0.1).cos() * 0.9);
        let n = Vec3::new(-dx, -dy, 1.0).normalize();
        let e = |c: f32| ((c * 0.5 + 0.5) * 255.0).round() as u8;
        image::Rgba([e(n.x), e(n.y), e(n.z), 255])
    })
}

fn occlusion_image(size: u32) -> RgbaImage {
    RgbaImage::from_fn(size, size, |x, _| image::Rgba([(80 + x * 2).min(255) as u8, 0, 0, 255]))
}

fn texture(label: &str, image: &RgbaImage, color_space: ColorSpace, blocks: Option<BlockFormat>) -> TextureData {
    let compressed = blocks.map(|format| Arc::new(cpu::encode(image.clone(), format, true)));
    TextureData {
        label: label.into(),
        width: image.width(),
        height: image.height(),
        // A compressed texture carries no pixels: the fallback must decode its blocks.
        rgba8: if compressed.is_some() { Vec::new() } else { image.as_raw().clone() },
        color_space,
        sampler: SamplerDesc::default(),
        compressed,
    }
}

/// Which textures the plane's material has.
#[derive(Clone, Copy, PartialEq)]
enum Maps {
    Rgba8,
    Compressed,
    /// Base colour and occlusion only (to show the normal map matters).
    NoNormal,
}

/// The plane seen from above, lit from the side; also the formats its textures sample from.
fn draw(r: &mut Renderer, maps: Maps) -> (RgbaImage, Vec<wgpu::TextureFormat>) {
    r.clear_scene().expect("clear");
    let size = 64;
    let bc = |f| (maps == Maps::Compressed).then_some(f);
    let base = texture("base", &colour_image(size), ColorSpace::Srgb, bc(BlockFormat::Bc7Srgb));
    let normal = texture("normal", &normal_image(size), ColorSpace::Linear, bc(BlockFormat::Bc5));
    let occlusion = texture("occlusion", &occlusion_image(size), ColorSpace::Linear, bc(BlockFormat::Bc4));
    let ids: Vec<_> =
        [&base, &normal, &occlusion].iter().map(|t| r.scene.insert_texture(t).expect("texture")).collect();
    let formats = ids.iter().map(|&id| r.scene.texture_format(id).expect("format")).collect();
    let material = MaterialDesc {
        base_color_texture: Some(TextureRef::new(ids[0])),
        normal_texture: (maps != Maps::NoNormal).then(|| TextureRef::new(ids[1])),
        occlusion_texture: Some(TextureRef::new(ids[2])),
        roughness: 0.6,
        ..MaterialDesc::default()
    };
    let material = r.scene.insert_material(material).expect("material");
    let mesh = r.scene.insert_mesh(&primitives::plane(2.0, 1.0)).expect("mesh");
    let object = ObjectDesc {
        mesh,
        materials: vec![material],
        world_from_local: Mat4::IDENTITY,
        movability: Movability::Static,
        groups: 1,
    };
    r.scene.insert_object(object).expect("object");
    let sun = LightDesc { casts_shadows: false, ..LightDesc::directional(Vec3::new(-1.0, -0.6, 0.3), Vec3::ONE, 3.0) };
    r.scene.insert_light(sun, Movability::Static);
    let camera = Camera::look_at(Vec3::new(0.0, 2.2, 0.01), Vec3::ZERO);
    let image = r.render_to_image(&camera, (96, 96)).expect("render");
    assert_eq!(r.gpu.error_count(), 0, "no wgpu errors");
    (image, formats)
}

fn save(name: &str, image: &RgbaImage) {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("block_textures");
    let _ = std::fs::create_dir_all(&dir);
    let _ = image.save(dir.join(format!("{name}.png")));
}

/// Renders RGBA8 and compressed on one device, checks the formats and compares the images.
fn compressed_draws_like_rgba8(options: DeviceOptions, name: &str, expect_blocks: bool) {
    let Some(mut r) = renderer_with(options) else { return };
    let (reference, rgba_formats) = draw(&mut r, Maps::Rgba8);
    let (compressed, formats) = draw(&mut r, Maps::Compressed);
    let (flat, _) = draw(&mut r, Maps::NoNormal);
    save(&format!("{name}_rgba8"), &reference);
    save(&format!("{name}_compressed"), &compressed);
    assert_eq!(rgba_formats[0], wgpu::TextureFormat::Rgba8UnormSrgb);
    let expected = if expect_blocks {
        vec![wgpu::TextureFormat::Bc7RgbaUnormSrgb, wgpu::TextureFormat::Bc5RgUnorm, wgpu::TextureFormat::Bc4RUnorm]
    } else {
        vec![wgpu::TextureFormat::Rgba8UnormSrgb, wgpu::TextureFormat::Rgba8Unorm, wgpu::TextureFormat::Rgba8Unorm]
    };
    // The portable tier samples its arrays, whose format the record does not name.
    if !r.caps().bindless_textures {
        assert_eq!(formats[0], wgpu::TextureFormat::Rgba8UnormSrgb);
    } else {
        assert_eq!(formats, expected, "{name}: sampled formats");
    }
    let tolerance = Tolerance { pixel_delta_e: 4.0, max_differing: 0.02, max_mean_delta_e: 1.0 };
    let (close, _) = compare(&compressed, &reference, &tolerance);
    println!("{name}: compressed vs RGBA8 {close:?}");
    assert!(close.within(&tolerance), "{name}: compressed textures draw like RGBA8: {close:?}");
    // Without z rebuilt (or without the normal map) the shading differs far more.
    let (apart, _) = compare(&flat, &reference, &tolerance);
    println!("{name}: without the normal map {apart:?}");
    assert!(apart.mean_delta_e > 4.0 * close.mean_delta_e.max(0.5), "{name}: the normal map shapes the image");
}

#[test]
fn bc_textures_draw_like_rgba8_on_a_device_with_bc() {
    let Some(r) = renderer_with(DeviceOptions::default()) else { return };
    let has_bc = r.caps().bc_textures;
    let full = r.caps().bindless_textures;
    drop(r);
    println!("lavapipe TEXTURE_COMPRESSION_BC: {has_bc}, bindless: {full}");
    assert!(has_bc, "Mesa 25 lavapipe offers BC formats");
    compressed_draws_like_rgba8(DeviceOptions::default(), "bc", true);
}

#[test]
fn without_bc_the_blocks_are_decoded_to_rgba8() {
    let options = DeviceOptions { force_no_bc: true, ..DeviceOptions::default() };
    compressed_draws_like_rgba8(options, "no_bc", false);
}

#[test]
fn the_portable_tier_decodes_the_blocks_into_its_arrays() {
    let options = DeviceOptions { force_portable: true, ..DeviceOptions::default() };
    compressed_draws_like_rgba8(options, "portable", false);
}

/// The GPU encoder (WGSL compute) makes blocks that decode as close to the source as the CPU
/// encoder's. BC4 and BC5 only: lavapipe takes about 30 s to build the BC7 pipeline (timed
/// by `editor bench-textures`).
#[test]
fn the_gpu_encoder_matches_the_cpu_encoder_in_quality() {
    let Some(r) = renderer_with(DeviceOptions::default()) else { return };
    let mut encoder = renderer::block_texture::gpu::GpuEncoder::new(&r.gpu.device, &r.gpu.queue);
    let normal = normal_image(64);
    let occlusion = occlusion_image(64);
    for (format, image, channels) in [(BlockFormat::Bc5, &normal, &[0, 1][..]), (BlockFormat::Bc4, &occlusion, &[0])] {
        let on_gpu = encoder.encode(image.clone(), format, true).expect("GPU encode");
        on_gpu.validate().expect("a whole chain");
        assert_eq!(on_gpu.levels.len(), 7);
        let on_cpu = cpu::encode(image.clone(), format, true);
        let quality = |blocks| {
            renderer::block_texture::compare_channels(image.as_raw(), cpu::decode_level(blocks, 0).as_raw(), channels)
        };
        let ((gpu_error, gpu_psnr), (_, cpu_psnr)) = (quality(&on_gpu), quality(&on_cpu));
        println!("{format:?}: GPU PSNR {gpu_psnr:.1} dB (mean error {gpu_error:.2}), CPU {cpu_psnr:.1} dB");
        assert!(gpu_psnr > 38.0 && gpu_psnr > cpu_psnr - 2.0, "{format:?}: GPU {gpu_psnr:.1} dB, CPU {cpu_psnr:.1}");
        // The smallest mips too: the 1x1 level decodes near the image's mean.
        let last = cpu::decode_level(&on_gpu, 6);
        let cpu_last = cpu::decode_level(&on_cpu, 6);
        assert!((i32::from(last.get_pixel(0, 0)[0]) - i32::from(cpu_last.get_pixel(0, 0)[0])).abs() <= 3);
    }
}
