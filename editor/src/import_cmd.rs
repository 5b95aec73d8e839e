//! `editor import FILE... --into PROJECT_DIR [--scene S]`: imports models into a project's
//! scene (creating the project when the folder is empty or missing) and saves it.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context;
use clap::Args;

use crate::core::{Editor, EditorCommand};

#[derive(Debug, Args)]
pub struct ImportArgs {
    /// glTF (.gltf, .glb), OBJ or FBX files.
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// Project folder; created when missing or empty.
    #[arg(long)]
    pub into: PathBuf,
    /// Scene to import into (default: the project's default scene).
    #[arg(long)]
    pub scene: Option<String>,
    /// Memory budget of each import, e.g. 8GiB or 512MiB (default: the IMPORT_MEMORY_BUDGET
    /// environment variable, else 4 GiB).
    #[arg(long, value_name = "SIZE", value_parser = parse_budget)]
    pub memory_budget: Option<u64>,
    /// Keep textures RGBA8: no BC7/BC5/BC4 encoding into the project's texture cache
    /// (`.editor/cache/textures`). Default: compressed, unless EDITOR_TEXTURE_COMPRESSION=off.
    #[arg(long)]
    pub no_texture_compression: bool,
}

fn parse_budget(text: &str) -> Result<u64, String> {
    ecs_bridge::import::parse_byte_size(text).ok_or_else(|| format!("'{text}' is not a size (e.g. 8GiB, 512MiB)"))
}

pub fn run(args: &ImportArgs) -> anyhow::Result<()> {
    let (_, created) = ecs_bridge::Project::open_or_create(&args.into)
        .with_context(|| format!("cannot use {} as a project", args.into.display()))?;
    if created {
        println!("created project {}", args.into.display());
    }
    // Importing renders nothing: no GPU needed.
    let mut editor = Editor::new_headless();
    editor.open_project(&args.into, args.scene.as_deref())?;
    if let Some(bytes) = args.memory_budget {
        editor.limits.memory_budget_bytes = bytes;
    }
    if args.no_texture_compression {
        editor.limits.textures.enabled = false;
    }
    let mut failures = Vec::new();
    for file in &args.files {
        let start = Instant::now();
        let before = editor.world.len();
        let big = std::fs::metadata(file).map(|m| m.len() > 32 << 20).unwrap_or(false);
        if big {
            println!(
                "importing {} ({} MB)...",
                file.display(),
                std::fs::metadata(file).map(|m| m.len() >> 20).unwrap_or(0)
            );
        }
        if let Err(e) = editor.execute(EditorCommand::Import { file: file.clone(), parent: None, position: None }) {
            eprintln!("error: {e:#}");
            failures.push(file.display().to_string());
            continue;
        }
        let Some(s) = editor.last_import.clone() else {
            continue;
        };
        println!(
            "{}: {} entities, {} meshes, {} materials, {} textures ({} from the cache, {} compressed in {:.0} ms), \
             {:.1} MB in {:.0} ms (images {:.0} ms){}",
            file.display(),
            editor.world.len() - before,
            s.meshes,
            s.materials,
            s.textures,
            s.texture_cache_hits,
            s.textures_encoded,
            s.texture_encode.as_secs_f64() * 1e3,
            s.file_bytes as f64 / 1e6,
            start.elapsed().as_secs_f64() * 1e3,
            s.image_decode.as_secs_f64() * 1e3,
            match s.warnings.len() {
                0 => String::new(),
                1 => ", 1 warning:".to_owned(),
                n => format!(", {n} warnings:"),
            }
        );
        // Skipped textures and other repairs, in the summary (the log has them too).
        for warning in &s.warnings {
            println!("  warning: {warning}");
        }
    }
    if failures.len() < args.files.len() {
        let path = editor.save()?;
        println!("saved {}", path.display());
    }
    if failures.is_empty() {
        Ok(())
    } else {
        anyhow::bail!("{} of {} file(s) failed to import: {}", failures.len(), args.files.len(), failures.join(", "))
    }
}
