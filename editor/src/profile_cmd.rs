//! `editor profile`: renders frames of a project headlessly, then writes their per-pass CPU
//! and GPU times as a Chrome trace (Perfetto, chrome://tracing) and prints the means.

use std::path::PathBuf;

use anyhow::{Context, bail};
use clap::Args;

use crate::cli::Size;
use crate::core::Editor;

#[derive(Debug, Args)]
pub struct ProfileArgs {
    /// Project folder to profile.
    pub project: PathBuf,
    /// Number of frames to capture (the renderer keeps the last 300).
    #[arg(long, default_value_t = 120, value_parser = clap::value_parser!(u32).range(1..=300))]
    pub frames: u32,
    /// Output path of the Chrome trace JSON.
    #[arg(long)]
    pub out: PathBuf,
    /// Frame size as WIDTHxHEIGHT.
    #[arg(long, default_value = "1280x720")]
    pub size: Size,
    /// Scene of the project (default: the project's default scene).
    #[arg(long)]
    pub scene: Option<String>,
    /// Render quality preset: low, medium, high or ultra (default: the scene's settings).
    #[arg(long)]
    pub quality: Option<renderer::QualityPreset>,
    /// Switch these passes off (comma separated graph pass names, e.g. `gtao,hiz`), to see
    /// what each costs.
    #[arg(long, value_delimiter = ',')]
    pub disable: Vec<String>,
    /// Point the camera at the whole scene first (a freshly imported model, say).
    #[arg(long)]
    pub frame_all: bool,
}

pub fn run(args: &ProfileArgs) -> anyhow::Result<()> {
    if !args.project.join(ecs_bridge::project::PROJECT_FILE).is_file() {
        bail!("{} is not a project folder (no {} in it)", args.project.display(), ecs_bridge::project::PROJECT_FILE);
    }
    // Fail on an unwritable path before spending time on the GPU.
    std::fs::File::create(&args.out).with_context(|| format!("cannot write {}", args.out.display()))?;
    let mut editor = Editor::new(crate::render_cmd::headless_renderer()?);
    editor.open_project(&args.project, args.scene.as_deref())?;
    if args.frame_all {
        editor.frame_all();
    }
    let renderer = editor.ensure_renderer()?;
    if let Some(preset) = args.quality {
        preset.apply(&mut renderer.settings);
    }
    for pass in &args.disable {
        renderer.set_pass_enabled(pass, false).with_context(|| format!("cannot switch off '{pass}'"))?;
    }
    let size = (args.size.width, args.size.height);
    for _ in 0..args.frames {
        editor.frame(size)?;
    }
    let renderer = editor.ensure_renderer()?;
    renderer.wait_idle();
    let history = renderer.pass_timings();
    let n = (args.frames as usize).min(history.len());
    let frames: Vec<_> = history.iter().skip(history.len() - n).cloned().collect();
    crate::profile_trace::write_chrome_trace(&args.out, &frames)?;
    let gpu = if renderer.caps().timestamps { "" } else { " (no GPU timestamps on this device)" };
    println!("wrote {}: {}{gpu}", args.out.display(), crate::profile_trace::summary_line(&frames));
    Ok(())
}
