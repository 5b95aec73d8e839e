//! Command-line interface: `editor [PROJECT_DIR]` and its subcommands.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

#[derive(Debug, Parser)]
#[command(name = "editor", version, about = "A real-time 3D scene editor with a GPU-driven renderer")]
pub struct Cli {
    /// Project folder to open in the GUI (default: projects/demo).
    pub project: Option<PathBuf>,
    /// Shader folder to load and hot-reload WGSL from (default: $RENDERER_SHADER_DIR, else the
    /// source tree's shaders/ when present, else the built-in copies).
    #[arg(long, value_name = "DIR")]
    pub shaders: Option<PathBuf>,
    #[command(subcommand)]
    pub command: Option<Command>,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Render a frame headlessly to a PNG (without a project: the built-in demo scene).
    Render(crate::render_cmd::RenderArgs),
    /// Import glTF, OBJ, FBX or USD files into a project's scene and save it.
    Import(crate::import_cmd::ImportArgs),
    /// Run an editor script headlessly (exit 0 passed, 1 assertion failed, 2 script error).
    Script(crate::script_cmd::ScriptArgs),
    /// Benchmark the frame at scale: GPU-driven against the CPU-driven baseline.
    Bench(crate::bench_cmd::BenchArgs),
    /// Benchmark import throughput on a large generated glTF (geometry and images apart).
    BenchImport(crate::bench_import_cmd::BenchImportArgs),
    /// Benchmark texture block compression: CPU and GPU encode speed, cached imports, GPU memory.
    BenchTextures(crate::bench_textures_cmd::BenchTexturesArgs),
    /// Render frames of a project headlessly and write per-pass times as a Chrome trace JSON.
    Profile(crate::profile_cmd::ProfileArgs),
}

/// A `WIDTHxHEIGHT` pixel size.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Size {
    pub width: u32,
    pub height: u32,
}

impl std::str::FromStr for Size {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let bad = || format!("'{s}' is not a size like 1280x720");
        let (w, h) = s.split_once(['x', 'X']).ok_or_else(bad)?;
        let width: u32 = w.trim().parse().map_err(|_| bad())?;
        let height: u32 = h.trim().parse().map_err(|_| bad())?;
        if width == 0 || height == 0 || width > 16384 || height > 16384 {
            return Err(format!("size {width}x{height} is out of range (1..=16384 per side)"));
        }
        Ok(Self { width, height })
    }
}

fn init_logging() {
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("warn")).format_timestamp(None).init();
}

/// Environment variables with which the user picks the GPU through Mesa's Vulkan
/// device-selection layer; while one is set, the layer stays on.
const DEVICE_CHOICE_ENV: [&str; 3] = ["NODEVICE_SELECT", "MESA_VK_DEVICE_SELECT", "DRI_PRIME"];

/// A command that opens no window has no display whose GPU to prefer, so Mesa's Vulkan
/// device-selection layer is switched off for it (`NODEVICE_SELECT=1`). Left on, the layer
/// connects to Wayland to find the display's GPU, and where there is no desktop session
/// libwayland prints `error: XDG_RUNTIME_DIR is invalid or not set in the environment.` once
/// per adapter enumeration. The renderer's own adapter preference decides instead.
fn skip_display_gpu_probe() {
    if DEVICE_CHOICE_ENV.iter().any(|v| std::env::var_os(v).is_some()) {
        return;
    }
    // SAFETY: called first thing in `main`, before any other thread exists, so nothing reads
    // the environment concurrently.
    #[allow(unsafe_code, reason = "setting an environment variable before any thread starts")]
    unsafe {
        std::env::set_var("NODEVICE_SELECT", "1");
    }
}

/// Runs the command line; every error is printed once as `error: ...`.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    // The GUI installs its own logger (it feeds the console panel).
    if cli.command.is_some() {
        skip_display_gpu_probe();
        init_logging();
    }
    let result = match cli.command {
        Some(Command::Render(args)) => crate::render_cmd::run(&args),
        Some(Command::Import(args)) => crate::import_cmd::run(&args),
        Some(Command::Script(args)) => return crate::script_cmd::run(&args),
        Some(Command::Bench(args)) => crate::bench_cmd::run(&args),
        Some(Command::BenchImport(args)) => crate::bench_import_cmd::run(&args),
        Some(Command::BenchTextures(args)) => crate::bench_textures_cmd::run(&args),
        Some(Command::Profile(args)) => crate::profile_cmd::run(&args),
        None => crate::gui::run(cli.project, cli.shaders),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Size;

    #[test]
    fn sizes_parse_or_explain() {
        assert_eq!("256x128".parse::<Size>(), Ok(Size { width: 256, height: 128 }));
        assert!("0x5".parse::<Size>().expect_err("zero").contains("out of range"));
        assert!("big".parse::<Size>().expect_err("junk").contains("not a size"));
    }
}
