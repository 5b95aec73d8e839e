//! `editor render`: headless rendering to a PNG of a project's scene, or (without a project)
//! of the renderer's built-in demo scene.

use std::path::PathBuf;

use anyhow::{Context, anyhow};
use clap::Args;
use renderer::{AdapterPreference, GpuContext, Renderer};

use crate::cli::Size;
use crate::core::Editor;

#[derive(Debug, Args)]
pub struct RenderArgs {
    /// Project folder (default: the built-in demo scene, no project).
    pub project: Option<PathBuf>,
    /// Scene of the project (default: the project's default scene).
    #[arg(long)]
    pub scene: Option<String>,
    /// Name of a camera entity to look through (default: frame the whole scene).
    #[arg(long)]
    pub camera: Option<String>,
    /// Output PNG path.
    #[arg(long)]
    pub out: PathBuf,
    /// Image size as WIDTHxHEIGHT.
    #[arg(long, default_value = "1280x720")]
    pub size: Size,
    /// Render quality preset: low, medium, high or ultra (default: the renderer's settings).
    #[arg(long)]
    pub quality: Option<renderer::QualityPreset>,
    /// Screen-space ambient occlusion (GTAO) on or off, after the preset.
    #[arg(long)]
    pub ao: Option<OnOff>,
    /// Frames to render before the one written (temporal effects settle; default 1).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=240))]
    pub frames: u32,
}

/// `on` or `off`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum OnOff {
    On,
    Off,
}

fn apply_settings(args: &RenderArgs, renderer: &mut Renderer) {
    if let Some(preset) = args.quality {
        preset.apply(&mut renderer.settings);
    }
    if let Some(ao) = args.ao {
        renderer.settings.ao.enabled = ao == OnOff::On;
    }
}

/// A renderer on the best adapter (`RENDERER_ADAPTER` may say otherwise).
pub fn headless_renderer() -> anyhow::Result<Renderer> {
    let gpu = GpuContext::new_headless(AdapterPreference::from_env_or(AdapterPreference::HighPerformance))?;
    log::info!("rendering on {}", gpu.describe());
    Ok(Renderer::new(gpu)?)
}

pub fn run(args: &RenderArgs) -> anyhow::Result<()> {
    // Fail on an unwritable path before spending time on the GPU.
    let file = std::fs::File::create(&args.out).with_context(|| format!("cannot write {}", args.out.display()))?;
    let size = (args.size.width, args.size.height);
    let (image, stats) = match &args.project {
        None => {
            let mut renderer = headless_renderer()?;
            apply_settings(args, &mut renderer);
            let camera = renderer::demo::build_demo_scene(&mut renderer.scene)?;
            for _ in 1..args.frames {
                renderer.render(&camera, size)?;
            }
            let image = renderer.render_to_image(&camera, size)?;
            (image, renderer.stats())
        }
        Some(dir) => {
            let mut editor = Editor::new(headless_renderer()?);
            apply_settings(args, &mut editor.renderer);
            editor.open_project(dir, args.scene.as_deref())?;
            if let Some(name) = &args.camera {
                editor.look_through(name).ok_or_else(|| anyhow!("no camera named '{name}' in the scene"))?;
            }
            for _ in 1..args.frames {
                editor.frame(size)?;
            }
            let image = editor.screenshot(size)?;
            (image, editor.renderer.stats())
        }
    };
    let mut writer = std::io::BufWriter::new(file);
    image
        .write_to(&mut writer, image::ImageFormat::Png)
        .with_context(|| format!("cannot write {}", args.out.display()))?;
    println!(
        "wrote {} ({}x{}, {} instances, {} visible, {} draws)",
        args.out.display(),
        size.0,
        size.1,
        stats.instances,
        stats.visible_instances,
        stats.draw_commands
    );
    Ok(())
}
