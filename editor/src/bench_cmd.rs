//! `editor bench`: headless benchmark of the frame at scale. For each case it generates N
//! objects (a few meshes and materials on a large grid) through the real ECS bridge, moves M
//! of them every frame, and reports CPU time split into sync, flush and encode+submit
//! (median and p95 after warm-up), GPU time per pass, bytes uploaded, visible instances and
//! memory. JSON per case goes to `--json`; a short table to stdout.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, bail};
use clap::Args;
use ecs_bridge::{
    AssetLibrary, AssetRef, EntityRecord, LightKindDef, LightRecord, MaterialDef, SyncSystem, TrackedWorld, Transform,
};
use glam::Vec3;
use renderer::{Camera, Renderer};
use serde::Serialize;

use crate::cli::Size;

#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Object counts, comma separated.
    #[arg(long, value_delimiter = ',', default_values_t = vec![1_000u32, 10_000, 100_000])]
    pub objects: Vec<u32>,
    /// Objects moved every frame, comma separated.
    #[arg(long, value_delimiter = ',', default_values_t = vec![0u32, 100, 10_000])]
    pub moving: Vec<u32>,
    /// Measured frames per case (after warm-up).
    #[arg(long, default_value_t = 100)]
    pub frames: u32,
    /// Warm-up frames per case.
    #[arg(long, default_value_t = 10)]
    pub warmup: u32,
    /// Keep warming up until this many milliseconds have passed too: a GPU that idled while
    /// the scene was built needs time to raise its clocks, and cheap frames give it little.
    #[arg(long, default_value_t = 1500)]
    pub warmup_ms: u64,
    /// Camera: `patch` looks down on a patch of the field about 90 m across (about 1,400
    /// objects visible whatever N is); `wide` looks across the whole field from one corner,
    /// so most objects are in the frustum.
    #[arg(long, default_value = "patch")]
    pub view: BenchView,
    /// Frame size.
    #[arg(long, default_value = "1280x720")]
    pub size: Size,
    /// Culling and drawing path: gpu (GPU-driven), cpu (CPU-driven baseline) or both.
    #[arg(long, default_value = "gpu")]
    pub path: String,
    /// Let the sun cast cascaded shadows (off by default: the main view is measured).
    #[arg(long)]
    pub shadows: bool,
    /// Write one JSON object per case (a JSON array) to this file.
    #[arg(long)]
    pub json: Option<PathBuf>,
}

/// Median, 95th percentile and minimum of a sample, in milliseconds. On a shared machine the
/// minimum is the frame that nobody interrupted.
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct Summary {
    pub median_ms: f64,
    pub p95_ms: f64,
    pub min_ms: f64,
}

fn summarize(mut values: Vec<f64>) -> Summary {
    if values.is_empty() {
        return Summary::default();
    }
    values.sort_by(f64::total_cmp);
    let at = |q: f64| values[((values.len() - 1) as f64 * q).round() as usize];
    Summary { median_ms: at(0.5), p95_ms: at(0.95), min_ms: at(0.0) }
}

#[derive(Clone, Debug, Serialize)]
pub struct PassGpu {
    pub name: String,
    pub median_ms: Option<f64>,
}

/// The result of one case.
#[derive(Clone, Debug, Serialize)]
pub struct CaseReport {
    pub objects: u32,
    pub moving: u32,
    pub path: String,
    pub view: BenchView,
    pub frames: u32,
    pub device: String,
    pub sync: Summary,
    pub flush: Summary,
    /// Preparing and recording every pass (includes CPU culling on the baseline path).
    pub encode: Summary,
    /// Finishing and submitting (on a software GPU this includes waiting for it).
    pub submit: Summary,
    /// The renderer's own CPU work: sync + flush + encode.
    pub cpu: Summary,
    /// Wall time of the whole frame, submit and waits included.
    pub frame_wall: Summary,
    pub gpu_passes: Vec<PassGpu>,
    pub gpu_frame_median_ms: Option<f64>,
    pub bytes_uploaded_median: u64,
    pub visible_instances: u32,
    pub draw_calls: u32,
    pub rss_mib: f64,
    pub gpu_buffers_mib: f64,
    pub setup_s: f64,
}

fn rss_mib() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| s.lines().find(|l| l.starts_with("VmRSS:")).map(str::to_owned))
        .and_then(|l| l.split_whitespace().nth(1).and_then(|kb| kb.parse::<f64>().ok()))
        .map_or(0.0, |kb| kb / 1024.0)
}

/// Spacing of the object grid, metres.
const SPACING_M: f32 = 2.5;

fn build_world(objects: u32, shadows: bool) -> TrackedWorld {
    let mut world = TrackedWorld::new();
    let palette = [[0.8, 0.3, 0.2, 1.0], [0.2, 0.6, 0.9, 1.0], [0.9, 0.8, 0.3, 1.0], [0.4, 0.8, 0.4, 1.0]];
    for (i, color) in palette.iter().enumerate() {
        world.set_material(
            &format!("m{i}"),
            MaterialDef { base_color: *color, roughness: 0.3 + 0.15 * i as f32, ..MaterialDef::default() },
        );
    }
    let meshes = ["cube", "sphere_low", "cube", "sphere_low"];
    let side = (f64::from(objects).sqrt().ceil() as u32).max(1);
    for i in 0..objects {
        let (x, z) = (i % side, i / side);
        let mut r = EntityRecord::named(0, "o");
        r.translation = [x as f32 * SPACING_M, 0.5, z as f32 * SPACING_M];
        r.mesh = Some(AssetRef::builtin(meshes[(i % 4) as usize]));
        r.materials = vec![format!("m{}", (i / 7) % 4)];
        // Spawning through the tracked API: the journal and sync see every object.
        let _ = world.spawn(r);
    }
    let mut sun = EntityRecord::named(0, "sun");
    sun.rotation = glam::Quat::from_rotation_arc(Vec3::NEG_Z, Vec3::new(0.3, -0.8, 0.5).normalize()).to_array();
    sun.light = Some(LightRecord {
        kind: LightKindDef::Directional { illuminance_lux: 5.0 },
        color: [1.0; 3],
        casts_shadows: shadows,
    });
    let _ = world.spawn(sun);
    world
}

/// Where the bench camera looks.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum BenchView {
    /// Down on a patch of the field (about 90 m across): at large N most objects are off
    /// screen, and the visible count stays comparable between cases.
    #[default]
    Patch,
    /// Across the whole field from a low corner: most objects are in the frustum, and the
    /// near rows hide many behind them from occlusion culling.
    Wide,
}

fn bench_camera(objects: u32, view: BenchView) -> Camera {
    match view {
        BenchView::Patch => {
            let target = Vec3::new(40.0, 0.0, 40.0);
            Camera { position: Vec3::new(40.0, 70.0, 10.0), target, near_m: 0.1, ..Camera::default() }
        }
        BenchView::Wide => {
            let side_m = f64::from(objects).sqrt().ceil() as f32 * SPACING_M;
            let target = Vec3::new(side_m * 0.5, 0.0, side_m * 0.5).min(Vec3::new(60.0, 0.0, 60.0));
            Camera { position: Vec3::new(-8.0, 14.0, -8.0), target, near_m: 0.1, ..Camera::default() }
        }
    }
}

fn run_case(
    renderer: &mut Renderer,
    objects: u32,
    moving: u32,
    args: &BenchArgs,
    cpu_path: bool,
) -> anyhow::Result<CaseReport> {
    let setup = Instant::now();
    renderer.clear_scene()?;
    renderer.settings.cpu_driven = cpu_path;
    let mut world = build_world(objects, args.shadows);
    let mut assets = AssetLibrary::new(std::env::temp_dir());
    let mut sync = SyncSystem::new();
    let report = sync.sync(&mut world, &mut renderer.scene, &mut assets);
    if let Some(e) = report.errors.first() {
        bail!("building the bench scene: {e}");
    }
    let camera = bench_camera(objects, args.view);
    let size = (args.size.width, args.size.height);
    renderer.render(&camera, size)?;
    renderer.wait_idle();
    let setup_s = setup.elapsed().as_secs_f64();
    let movers: Vec<hecs::Entity> = world.hierarchy_order().into_iter().take(moving.min(objects) as usize).collect();

    let (mut sync_ms, mut flush_ms, mut encode_ms, mut submit_ms) = (vec![], vec![], vec![], vec![]);
    let (mut cpu_ms, mut frame_ms, mut uploaded) = (vec![], vec![], vec![]);
    let warmup_until = Instant::now() + std::time::Duration::from_millis(args.warmup_ms);
    let mut frame = 0u32;
    while (sync_ms.len() as u32) < args.frames {
        let start = Instant::now();
        let warming = frame < args.warmup || start < warmup_until;
        frame += 1;
        let y = 0.5 + 0.25 * (frame as f32 * 0.1).sin();
        for (k, e) in movers.iter().enumerate() {
            if let Some(mut t) = world.get::<Transform>(*e) {
                t.translation.y = y + (k % 3) as f32 * 0.01;
                let _ = world.set_transform(*e, t);
            }
        }
        let sync_start = Instant::now();
        sync.sync(&mut world, &mut renderer.scene, &mut assets);
        let sync_end = Instant::now();
        let stats = renderer.render(&camera, size)?;
        let end = Instant::now();
        if !warming {
            let sync = sync_end.duration_since(sync_start).as_secs_f64() * 1e3;
            sync_ms.push(sync);
            flush_ms.push(stats.flush_us as f64 / 1e3);
            encode_ms.push(stats.encode_us as f64 / 1e3);
            submit_ms.push(stats.submit_us as f64 / 1e3);
            cpu_ms.push(sync + (stats.flush_us + stats.encode_us) as f64 / 1e3);
            frame_ms.push(end.duration_since(start).as_secs_f64() * 1e3);
            uploaded.push(stats.bytes_uploaded);
        }
    }
    renderer.wait_idle();
    let timings = renderer.pass_timings();
    let recent: Vec<&Vec<renderer::graph::PassTiming>> = timings.iter().rev().take(args.frames as usize).collect();
    // On the baseline the `cull` pass records no GPU work, so it has no GPU time to report.
    let names: Vec<&'static str> = recent
        .first()
        .map(|f| f.iter().map(|t| t.name).filter(|n| !(cpu_path && *n == "cull")).collect())
        .unwrap_or_default();
    let gpu_passes: Vec<PassGpu> = names
        .iter()
        .map(|name| {
            let values: Vec<f64> =
                recent.iter().filter_map(|f| f.iter().find(|t| t.name == *name).and_then(|t| t.gpu_ms)).collect();
            PassGpu { name: (*name).to_owned(), median_ms: (!values.is_empty()).then(|| summarize(values).median_ms) }
        })
        .collect();
    let gpu_frame: Vec<f64> = recent
        .iter()
        .filter_map(|f| f.iter().filter(|t| names.contains(&t.name)).map(|t| t.gpu_ms).sum::<Option<f64>>())
        .collect();
    uploaded.sort_unstable();
    let stats = renderer.stats();
    Ok(CaseReport {
        objects,
        moving,
        path: if cpu_path { "cpu" } else { "gpu" }.into(),
        view: args.view,
        frames: args.frames,
        device: renderer.gpu.describe(),
        sync: summarize(sync_ms),
        flush: summarize(flush_ms),
        encode: summarize(encode_ms),
        submit: summarize(submit_ms),
        cpu: summarize(cpu_ms),
        frame_wall: summarize(frame_ms),
        gpu_passes,
        gpu_frame_median_ms: (!gpu_frame.is_empty()).then(|| summarize(gpu_frame).median_ms),
        bytes_uploaded_median: uploaded.get(uploaded.len() / 2).copied().unwrap_or(0),
        visible_instances: stats.visible_instances,
        draw_calls: stats.draw_calls,
        rss_mib: rss_mib(),
        gpu_buffers_mib: renderer.scene.gpu_bytes() as f64 / (1024.0 * 1024.0),
        setup_s,
    })
}

pub fn run(args: &BenchArgs) -> anyhow::Result<()> {
    let paths: Vec<bool> = match args.path.as_str() {
        "gpu" => vec![false],
        "cpu" => vec![true],
        "both" => vec![false, true],
        other => bail!("--path must be gpu, cpu or both, not '{other}'"),
    };
    if args.frames == 0 {
        bail!("--frames must be at least 1");
    }
    let mut renderer = crate::render_cmd::headless_renderer()?;
    println!("bench on {}", renderer.gpu.describe());
    println!(
        "{:>9} {:>7} {:>4} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>10} {:>9} {:>7}",
        "objects",
        "moving",
        "path",
        "sync",
        "flush",
        "encode",
        "cpu",
        "cpu p95",
        "submit",
        "gpu",
        "uploaded",
        "visible",
        "cpu/gpu"
    );
    println!("{:>31}(medians in ms; cpu = sync + flush + encode; cpu/gpu = baseline cpu over GPU-driven cpu)", "");
    let mut reports = Vec::new();
    for &objects in &args.objects {
        for &moving in &args.moving {
            let mut gpu_frame = None;
            for &cpu in &paths {
                let r = run_case(&mut renderer, objects, moving, args, cpu)
                    .with_context(|| format!("case {objects} objects, {moving} moving"))?;
                let ratio = match (cpu, gpu_frame) {
                    (false, _) => {
                        gpu_frame = Some(r.cpu.median_ms);
                        String::from("-")
                    }
                    (true, Some(g)) => format!("{:.1}x", r.cpu.median_ms / g.max(1e-6)),
                    (true, None) => String::from("-"),
                };
                println!(
                    "{:>9} {:>7} {:>4} {:>8.3} {:>8.3} {:>8.3} {:>8.3} {:>8.3} {:>8.2} {:>8} {:>10} {:>9} {:>7}",
                    objects,
                    moving,
                    r.path,
                    r.sync.median_ms,
                    r.flush.median_ms,
                    r.encode.median_ms,
                    r.cpu.median_ms,
                    r.cpu.p95_ms,
                    r.submit.median_ms,
                    r.gpu_frame_median_ms.map_or_else(|| "n/a".to_owned(), |g| format!("{g:.2}")),
                    r.bytes_uploaded_median,
                    r.visible_instances,
                    ratio
                );
                reports.push(r);
            }
        }
    }
    if let Some(path) = &args.json {
        let text = serde_json::to_string_pretty(&reports)?;
        std::fs::write(path, text).with_context(|| format!("cannot write {}", path.display()))?;
        println!("wrote {}", path.display());
    }
    Ok(())
}
