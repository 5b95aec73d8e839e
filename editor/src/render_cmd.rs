//! `editor render`: headless rendering of the built-in demo scene (projects come with the
//! ECS bridge) into a PNG.

use std::path::PathBuf;

use anyhow::Context;
use clap::Args;
use renderer::{AdapterPreference, GpuContext, Renderer};

use crate::cli::Size;

#[derive(Debug, Args)]
pub struct RenderArgs {
    /// Output PNG path.
    #[arg(long)]
    pub out: PathBuf,
    /// Image size as WIDTHxHEIGHT.
    #[arg(long, default_value = "1280x720")]
    pub size: Size,
}

pub fn run(args: &RenderArgs) -> anyhow::Result<()> {
    // Fail on an unwritable path before spending time on the GPU.
    let file = std::fs::File::create(&args.out)
        .with_context(|| format!("cannot write {}", args.out.display()))?;
    let gpu = GpuContext::new_headless(AdapterPreference::from_env_or(
        AdapterPreference::HighPerformance,
    ))?;
    log::info!("rendering on {}", gpu.describe());
    let mut renderer = Renderer::new(gpu)?;
    let camera = renderer::demo::build_demo_scene(&mut renderer.scene)?;
    let image = renderer.render_to_image(&camera, (args.size.width, args.size.height))?;
    let mut writer = std::io::BufWriter::new(file);
    image
        .write_to(&mut writer, image::ImageFormat::Png)
        .with_context(|| format!("cannot write {}", args.out.display()))?;
    let stats = renderer.stats();
    println!(
        "wrote {} ({}x{}, {} instances, {} visible, {} draws)",
        args.out.display(),
        args.size.width,
        args.size.height,
        stats.instances,
        stats.visible_instances,
        stats.draw_commands
    );
    Ok(())
}
