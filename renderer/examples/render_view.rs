//! Renders the demo scene with a chosen debug view and shadow quality to a PNG, for looking at
//! passes by eye: `cargo run -p renderer --example render_view -- OUT.png [VIEW] [QUALITY] [WxH] [shadow:DIST]`
//! (VIEW: lit, cascades, shadow, ...; QUALITY: low, medium, high, ultra).

use renderer::{AdapterPreference, DebugView, GpuContext, Renderer, ShadowQuality, demo};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let out = args
        .first()
        .ok_or("usage: render_view OUT.png [VIEW] [QUALITY] [WxH]")?;
    let view = match args.get(1).map_or("lit", String::as_str) {
        "cascades" => DebugView::ShadowCascades,
        "shadow" => DebugView::Shadow,
        "normals" => DebugView::Normals,
        "depth" => DebugView::Depth,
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
    let camera = match args.get(4).and_then(|s| s.strip_prefix("shadow:")) {
        Some(distance) => demo::build_shadow_scene(&mut r.scene, distance.parse()?)?,
        None => demo::build_demo_scene(&mut r.scene)?,
    };
    let image = r.render_to_image(&camera, size)?;
    image.save(out)?;
    for frame in r.pass_timings().iter().rev().take(1) {
        for t in frame {
            println!("{:>14} cpu {:.2} ms gpu {:?}", t.name, t.cpu_ms, t.gpu_ms);
        }
    }
    Ok(())
}
