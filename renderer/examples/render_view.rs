//! Renders the demo scene with a chosen debug view and shadow quality to a PNG, for looking at
//! passes by eye: `cargo run -p renderer --example render_view -- OUT.png [VIEW] [QUALITY] [WxH] [shadow:DIST|sky:ELEVATION_DEG]`
//! (VIEW: lit, cascades, shadow, ...; QUALITY: low, medium, high, ultra, off); FRAMES=N
//! renders N frames and prints median per-pass times (REBUILD_SKY=1 rebuilds the sky LUTs and
//! the environment maps every frame, to time them).

use renderer::{AdapterPreference, DebugView, GpuContext, Renderer, ShadowQuality, demo};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let out = args.first().ok_or("usage: render_view OUT.png [VIEW] [QUALITY] [WxH]")?;
    let view = match args.get(1).map_or("lit", String::as_str) {
        "cascades" => DebugView::ShadowCascades,
        "shadow" => DebugView::Shadow,
        "normals" => DebugView::Normals,
        "depth" => DebugView::Depth,
        "sky" => DebugView::SkyLuts,
        "ambient" => DebugView::Ambient,
        _ => DebugView::Lit,
    };
    let quality = match args.get(2).map_or("high", String::as_str) {
        "low" => ShadowQuality::Low,
        "medium" => ShadowQuality::Medium,
        "ultra" => ShadowQuality::Ultra,
        _ => ShadowQuality::High,
    };
    let size = args
        .get(3)
        .and_then(|s| s.split_once('x'))
        .and_then(|(w, h)| Some((w.parse().ok()?, h.parse().ok()?)))
        .unwrap_or((1280, 720));
    let gpu = GpuContext::new_headless_with_tier(AdapterPreference::Cpu, false)?;
    let mut r = Renderer::new(gpu)?;
    r.settings.debug_view = view;
    r.settings.shadows.quality = quality;
    if args.get(2).is_some_and(|q| q == "off") {
        r.set_pass_enabled("shadow_atlas", false)?;
        r.set_pass_enabled("shadow_cull", false)?;
    }
    let scene_arg = args.get(4).map_or("", String::as_str);
    let camera = if let Some(distance) = scene_arg.strip_prefix("shadow:") {
        demo::build_shadow_scene(&mut r.scene, distance.parse()?)?
    } else if let Some(elevation) = scene_arg.strip_prefix("sky:") {
        renderer::feature_scenes::build_sky_scene(&mut r.scene, elevation.parse()?)?
    } else {
        demo::build_demo_scene(&mut r.scene)?
    };
    let frames: usize = std::env::var("FRAMES").ok().and_then(|f| f.parse().ok()).unwrap_or(1);
    // REBUILD_SKY=1 nudges the atmosphere every frame so the sky and environment passes run
    // (and get timed) in every frame instead of only when the sun changes.
    let rebuild_sky = std::env::var_os("REBUILD_SKY").is_some();
    for frame in 1..frames {
        if rebuild_sky {
            r.settings.sky.mie_scale = 1.0 + (frame % 2) as f32 * 1e-3;
        }
        r.render(&camera, size)?;
        r.wait_idle();
    }
    if rebuild_sky {
        r.settings.sky.mie_scale = 1.0 + (frames % 2) as f32 * 1e-3;
    }
    let image = r.render_to_image(&camera, size)?;
    image.save(out)?;
    if r.gpu.error_count() > 0 {
        eprintln!("{} wgpu errors: {:?}", r.gpu.error_count(), r.gpu.uncaptured_errors.distinct());
    }
    // Median GPU (else CPU) milliseconds per pass over the recorded frames.
    let timings = r.pass_timings();
    let Some(last) = timings.back() else {
        return Ok(());
    };
    for pass in last {
        let median = |values: &mut Vec<f64>| {
            values.sort_by(f64::total_cmp);
            values.get(values.len() / 2).copied()
        };
        let mut gpu: Vec<f64> = timings.iter().filter_map(|f| f.iter().find(|t| t.name == pass.name)?.gpu_ms).collect();
        let mut cpu: Vec<f64> =
            timings.iter().filter_map(|f| Some(f.iter().find(|t| t.name == pass.name)?.cpu_ms)).collect();
        println!(
            "{:>14} gpu {:>8} ms  cpu {:>7} ms  ({} frames)",
            pass.name,
            median(&mut gpu).map_or("-".into(), |v| format!("{v:.2}")),
            median(&mut cpu).map_or("-".into(), |v| format!("{v:.2}")),
            timings.len()
        );
    }
    Ok(())
}
