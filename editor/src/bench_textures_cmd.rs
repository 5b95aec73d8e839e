//! `editor bench-textures`: block compression of textures. Encode speed (megapixels per
//! second) and quality (PSNR) of the CPU and the GPU encoders per format; import time of a
//! model without compression, with an empty cache and with a full one; and the GPU memory of
//! its textures as RGBA8 and as BC. Prints one JSON object.
//!
//! `editor bench-textures --gpu-only` runs just the GPU encoder timing (for a hardware GPU:
//! `RENDERER_ADAPTER=gpu editor bench-textures --gpu-only --size 4096`).

use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::Context;
use clap::Args;
use ecs_bridge::import::{ImportLimits, ImportedScene, TextureCompression, import_file};
use image::RgbaImage;
use renderer::block_texture::{BlockFormat, compare_channels, cpu, gpu::GpuEncoder};
use renderer::{AdapterPreference, GpuContext, Renderer};
use serde_json::{Value, json};

#[derive(Debug, Args)]
pub struct BenchTexturesArgs {
    /// Models whose import and texture memory are measured (default: the built-in FlightHelmet).
    #[arg(long)]
    pub model: Vec<PathBuf>,
    /// Also generate a model with this many textures of `--generated-size` pixels.
    #[arg(long, default_value_t = 6)]
    pub generated_textures: u32,
    #[arg(long, default_value_t = 4096)]
    pub generated_size: u32,
    /// Side of the square test image the encoders are timed on.
    #[arg(long, default_value_t = 2048)]
    pub size: u32,
    /// Only time the GPU encoder (no CPU encoding, no imports).
    #[arg(long)]
    pub gpu_only: bool,
    /// Write the report to this file too.
    #[arg(long)]
    pub json: Option<PathBuf>,
}

/// A texture with structure and noise (so it does not compress to nothing).
fn test_image(size: u32) -> RgbaImage {
    let mut state = 0x5eed_u32;
    RgbaImage::from_fn(size, size, |x, y| {
        state = state.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
        let noise = (state >> 24) as f32 * 0.15;
        let wave = ((x as f32 * 0.03).sin() * 0.5 + 0.5) * 200.0;
        let checker = if (x / 64 + y / 64) % 2 == 0 { 40.0 } else { 0.0 };
        let c = |v: f32| v.clamp(0.0, 255.0) as u8;
        image::Rgba([c(wave + noise), c(checker + y as f32 * 0.1 + noise), c(((x ^ y) & 0xff) as f32), 255])
    })
}

fn channels(format: BlockFormat) -> &'static [usize] {
    match format {
        BlockFormat::Bc4 => &[0],
        BlockFormat::Bc5 => &[0, 1],
        _ => &[0, 1, 2],
    }
}

fn encode_report(
    image: &RgbaImage,
    format: BlockFormat,
    seconds: f64,
    blocks: &renderer::block_texture::BlockTexture,
) -> Value {
    let decoded = cpu::decode_level(blocks, 0);
    let (mean_error, psnr) = compare_channels(image.as_raw(), decoded.as_raw(), channels(format));
    // Megapixels of the whole mip chain's base (the chain adds a third, included in the time).
    let megapixels = f64::from(image.width()) * f64::from(image.height()) / 1e6;
    json!({ "format": format!("{format:?}"), "seconds": seconds, "ms_per_megapixel": seconds * 1e3 / megapixels,
            "psnr_db": psnr, "mean_abs_error": mean_error })
}

fn cpu_encoding(image: &RgbaImage) -> Vec<Value> {
    [BlockFormat::Bc7Srgb, BlockFormat::Bc5, BlockFormat::Bc4]
        .into_iter()
        .map(|format| {
            let started = Instant::now();
            let blocks = cpu::encode(image.clone(), format, true);
            encode_report(image, format, started.elapsed().as_secs_f64(), &blocks)
        })
        .collect()
}

fn gpu_encoding(image: &RgbaImage) -> anyhow::Result<Value> {
    let gpu = GpuContext::new_headless(AdapterPreference::from_env_or(AdapterPreference::HighPerformance))?;
    let adapter = gpu.describe();
    let mut encoder = GpuEncoder::new(&gpu.device, &gpu.queue);
    let mut results = Vec::new();
    for format in [BlockFormat::Bc7Srgb, BlockFormat::Bc5, BlockFormat::Bc4] {
        // The first call builds the pipelines: warm up on a small image.
        let started = Instant::now();
        encoder.encode(RgbaImage::new(64, 64), format, false).map_err(anyhow::Error::msg)?;
        let warm_up = started.elapsed().as_secs_f64();
        let started = Instant::now();
        let blocks = encoder.encode(image.clone(), format, true).map_err(anyhow::Error::msg)?;
        let mut report = encode_report(image, format, started.elapsed().as_secs_f64(), &blocks);
        report["first_call_s"] = json!(warm_up);
        results.push(report);
    }
    Ok(json!({ "adapter": adapter, "formats": results }))
}

fn import_timed(model: &std::path::Path, textures: TextureCompression) -> anyhow::Result<(ImportedScene, Duration)> {
    let limits = ImportLimits { textures, time_limit: Duration::from_secs(1800), ..ImportLimits::default() };
    let started = Instant::now();
    let scene = import_file(model, &limits).with_context(|| format!("importing {}", model.display()))?;
    Ok((scene, started.elapsed()))
}

/// Texture bytes on the GPU (`allocated_bytes`) of a model's textures.
fn texture_bytes(renderer: &mut Renderer, scene: &ImportedScene) -> anyhow::Result<u64> {
    renderer.clear_scene()?;
    for texture in &scene.textures {
        renderer.scene.insert_texture(texture)?;
    }
    Ok(renderer.scene_memory().texture_bytes)
}

fn model_report(model: &std::path::Path, renderer: Option<&mut Renderer>) -> anyhow::Result<Value> {
    let cache = tempfile_dir("bench-textures-cache")?;
    let on = TextureCompression { enabled: true, cache_dir: Some(cache.clone()) };
    let (plain, plain_time) = import_timed(model, TextureCompression { enabled: false, cache_dir: None })?;
    let (first, first_time) = import_timed(model, on.clone())?;
    let (second, second_time) = import_timed(model, on)?;
    let _ = std::fs::remove_dir_all(&cache);
    let megapixels: f64 = plain.textures.iter().map(|t| f64::from(t.width) * f64::from(t.height) / 1e6).sum();
    let mut report = json!({
        "model": model.display().to_string(),
        "textures": plain.textures.len(),
        "texture_megapixels": megapixels,
        "compressed": first.stats.textures_encoded,
        "import_uncompressed_s": plain_time.as_secs_f64(),
        "import_first_s": first_time.as_secs_f64(),
        "import_first_encode_s": first.stats.texture_encode_time.as_secs_f64(),
        "import_second_s": second_time.as_secs_f64(),
        "second_images_decoded": second.stats.images_decoded,
        "second_cache_hits": second.stats.texture_cache_hits,
    });
    if let Some(renderer) = renderer {
        report["gpu_texture_bytes_rgba8"] = json!(texture_bytes(renderer, &plain)?);
        report["gpu_texture_bytes_bc"] = json!(texture_bytes(renderer, &second)?);
        renderer.clear_scene()?;
    }
    Ok(report)
}

fn tempfile_dir(name: &str) -> anyhow::Result<PathBuf> {
    let dir = std::env::temp_dir().join(format!("{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
    Ok(dir)
}

pub fn run(args: &BenchTexturesArgs) -> anyhow::Result<()> {
    let image = test_image(args.size);
    let mut report = json!({ "encode_size": args.size, "threads": std::thread::available_parallelism().map_or(1, std::num::NonZero::get) });
    report["gpu_encode"] = gpu_encoding(&image)?;
    if !args.gpu_only {
        report["cpu_encode"] = json!(cpu_encoding(&image));
        let gpu = GpuContext::new_headless(AdapterPreference::from_env_or(AdapterPreference::HighPerformance))?;
        report["renderer"] = json!(format!("{}, BC textures {}", gpu.describe(), gpu.caps.bc_textures));
        let mut renderer = Renderer::new(gpu)?;
        let mut models = args.model.clone();
        if models.is_empty() {
            models.push(crate::core::builtin::assets_dir().join("models/FlightHelmet/FlightHelmet.gltf"));
        }
        let generated = tempfile_dir("bench-textures-model")?;
        if args.generated_textures > 0 {
            models.push(crate::bench_import_cmd::generate_textured_model(
                &generated,
                args.generated_textures,
                args.generated_size,
            )?);
        }
        let reports: anyhow::Result<Vec<_>> = models.iter().map(|m| model_report(m, Some(&mut renderer))).collect();
        report["models"] = json!(reports?);
        let _ = std::fs::remove_dir_all(&generated);
    }
    let text = serde_json::to_string_pretty(&report)?;
    println!("{text}");
    if let Some(path) = &args.json {
        std::fs::write(path, &text).with_context(|| format!("cannot write {}", path.display()))?;
    }
    Ok(())
}
