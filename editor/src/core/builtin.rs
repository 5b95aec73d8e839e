//! The editor's built-in content: the top-level `assets/` folder (the default environment that
//! new projects start from, the demo's models and a starter set of glTF sample models with their
//! licences). `assets/README.md` lists what is there.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use ecs_bridge::SceneFile;

/// Environment variable naming the built-in assets folder (for installs and tests).
pub const ASSETS_ENV: &str = "EDITOR_ASSETS_DIR";

/// The default environment's scene, relative to [`assets_dir`].
pub const DEFAULT_ENVIRONMENT: &str = "environments/default.scene.ron";

/// The starter models the Assets panel offers, relative to [`assets_dir`].
pub const STARTER_MODELS: [&str; 3] = [
    "models/BoxTextured/BoxTextured.glb",
    "models/AlphaBlendModeTest/AlphaBlendModeTest.glb",
    "models/FlightHelmet/FlightHelmet.gltf",
];

/// The built-in assets folder: [`ASSETS_ENV`], else `assets/` beside the executable (an
/// installed editor), else the source tree's `assets/` (`cargo run`).
pub fn assets_dir() -> PathBuf {
    if let Some(dir) = std::env::var_os(ASSETS_ENV) {
        return PathBuf::from(dir);
    }
    let beside_exe = std::env::current_exe().ok().and_then(|exe| exe.parent().map(|d| d.join("assets")));
    match beside_exe {
        Some(dir) if dir.join(DEFAULT_ENVIRONMENT).is_file() => dir,
        _ => Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets"),
    }
}

/// A built-in asset's path (it may not exist where the editor was installed without them).
pub fn asset(relative: &str) -> PathBuf {
    assets_dir().join(relative)
}

/// The starter models that are present.
pub fn starter_models() -> Vec<PathBuf> {
    STARTER_MODELS.iter().map(|m| asset(m)).filter(|p| p.is_file()).collect()
}

/// Writes the default environment as the scene at `scene_path` (a new project's first scene).
/// The template is parsed before it is written, so a damaged install is a clear error.
pub fn write_default_environment(scene_path: &Path) -> Result<()> {
    let template = asset(DEFAULT_ENVIRONMENT);
    let scene = SceneFile::load(&template)
        .with_context(|| format!("the default environment {} cannot be read", template.display()))?;
    scene.save(scene_path).with_context(|| format!("cannot write {}", scene_path.display()))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_source_tree_ships_the_default_environment_and_the_starter_models() {
        let scene = SceneFile::load(&asset(DEFAULT_ENVIRONMENT)).expect("the default environment parses");
        assert!(scene.entities.iter().any(|e| e.light.is_some()), "it has a sun");
        assert!(scene.entities.iter().any(|e| e.mesh.is_some()), "it has a ground");
        assert!(scene.entities.iter().all(|e| e.groups == 0), "new content is in no visibility group");
        assert_eq!(starter_models().len(), STARTER_MODELS.len(), "every starter model is present");
        for model in STARTER_MODELS {
            let licence = asset(model).with_file_name("LICENSE.md");
            assert!(licence.is_file(), "{} has its licence", model);
        }
    }
}
