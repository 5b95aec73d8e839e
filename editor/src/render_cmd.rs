//! `editor render`: headless rendering to a PNG of a project's scene, of a model file
//! (.gltf, .glb, .obj, .fbx) without a project, or (with neither) of the renderer's built-in demo
//! scene. Render settings come from `--preset`, then the scene's saved settings, then the
//! flags (`--tonemapper`, `--encoding`, `--exposure`, `--ambient`, `--background`, `--fov`,
//! `--near`, `--far`, `--aa`), each overriding the one before.

use std::path::{Path, PathBuf};

use anyhow::{Context, anyhow};
use clap::{Args, ValueEnum};
use ecs_bridge::RenderSettingsDef;
use ecs_bridge::render_settings::{EncodingDef, TonemapperDef};
use glam::Vec3;
use renderer::preset::Preset;
use renderer::{Camera, Movability, Renderer};

use crate::cli::Size;
use crate::core::Editor;
pub use crate::core::headless_renderer;

#[derive(Debug, Args)]
pub struct RenderArgs {
    /// Project folder, or a model file (.gltf, .glb, .obj, .fbx) rendered without a project
    /// (default: the built-in demo scene).
    pub project: Option<PathBuf>,
    /// Scene of the project (default: the project's default scene).
    #[arg(long)]
    pub scene: Option<String>,
    /// Name of the node (entity) holding the camera to look through, in the project's scene or
    /// the model file (glTF: the node's name, not the camera's): its
    /// projection (perspective or orthographic) and clip planes at the image's aspect ratio
    /// (default: frame the whole scene).
    #[arg(long)]
    pub camera: Option<String>,
    /// Camera position as X,Y,Z (looking at --camera-target).
    #[arg(long, allow_hyphen_values = true)]
    pub camera_eye: Option<Vec3Arg>,
    /// Point the camera looks at as X,Y,Z (default: the origin with --camera-eye).
    #[arg(long, allow_hyphen_values = true)]
    pub camera_target: Option<Vec3Arg>,
    /// Render settings preset: `default` or `reference` (the glTF Sample Viewer's
    /// conventions: one light, no tonemapping, gamma 2.2, FOV 45, flat background).
    #[arg(long)]
    pub preset: Option<String>,
    #[arg(long, value_enum)]
    pub tonemapper: Option<TonemapperArg>,
    #[arg(long, value_enum)]
    pub encoding: Option<EncodingArg>,
    /// Exposure as EV100 (instead of the camera's).
    #[arg(long, allow_hyphen_values = true)]
    pub exposure: Option<f32>,
    /// Ambient and image-based light intensity (multiplier).
    #[arg(long)]
    pub ambient: Option<f32>,
    /// Flat background as 8-bit R,G,B display values.
    #[arg(long)]
    pub background: Option<Rgb8Arg>,
    /// Vertical field of view in degrees.
    #[arg(long)]
    pub fov: Option<f32>,
    /// Near plane in metres.
    #[arg(long)]
    pub near: Option<f32>,
    /// Far plane in metres (default: infinite).
    #[arg(long)]
    pub far: Option<f32>,
    /// Anti-aliasing: on (2x2 supersampling) or off.
    #[arg(long)]
    pub aa: Option<bool>,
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

#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum TonemapperArg {
    None,
    Aces,
    PbrNeutral,
    Agx,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum EncodingArg {
    Srgb,
    Gamma22,
}

/// `X,Y,Z`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Vec3Arg(pub Vec3);

impl std::str::FromStr for Vec3Arg {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let v: Vec<f32> = s
            .split(',')
            .map(|p| p.trim().parse::<f32>())
            .collect::<Result<_, _>>()
            .map_err(|_| format!("'{s}' is not a point like 1.5,-2,3"))?;
        match v.as_slice() {
            [x, y, z] if v.iter().all(|c| c.is_finite()) => Ok(Self(Vec3::new(*x, *y, *z))),
            _ => Err(format!("'{s}' is not a point like 1.5,-2,3")),
        }
    }
}

/// `R,G,B` with 0..=255 each.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Rgb8Arg(pub [u8; 3]);

impl std::str::FromStr for Rgb8Arg {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let bad = || format!("'{s}' is not a colour like 51,51,51 (0..=255 each)");
        let v: Vec<u8> = s.split(',').map(|p| p.trim().parse::<u8>()).collect::<Result<_, _>>().map_err(|_| bad())?;
        <[u8; 3]>::try_from(v).map(Self).map_err(|_| bad())
    }
}

impl RenderArgs {
    fn preset(&self) -> anyhow::Result<Option<Preset>> {
        self.preset
            .as_deref()
            .map(|name| {
                Preset::from_name(name)
                    .ok_or_else(|| anyhow!("no render preset '{name}' (presets: default, reference)"))
            })
            .transpose()
    }

    /// The flags on top of `base`.
    fn settings(&self, base: RenderSettingsDef) -> RenderSettingsDef {
        let mut def = base;
        if let Some(t) = self.tonemapper {
            def.tonemapper = match t {
                TonemapperArg::None => TonemapperDef::None,
                TonemapperArg::Aces => TonemapperDef::AcesFitted,
                TonemapperArg::PbrNeutral => TonemapperDef::KhronosPbrNeutral,
                TonemapperArg::Agx => TonemapperDef::Agx,
            };
        }
        if let Some(e) = self.encoding {
            def.encoding = match e {
                EncodingArg::Srgb => EncodingDef::Srgb,
                EncodingArg::Gamma22 => EncodingDef::Gamma22,
            };
        }
        def.exposure_ev100 = self.exposure.or(def.exposure_ev100);
        def.ambient_intensity = self.ambient.unwrap_or(def.ambient_intensity);
        def.background = self.background.map(|b| b.0).or(def.background);
        def.fov_y_deg = self.fov.or(def.fov_y_deg);
        def.near_m = self.near.or(def.near_m);
        def.far_m = self.far.or(def.far_m);
        def.antialiasing = self.aa.unwrap_or(def.antialiasing);
        def.quality = self.quality.map(ecs_bridge::render_settings::QualityDef::of).or(def.quality);
        def.ambient_occlusion = self.ao.map(|ao| ao == OnOff::On).or(def.ambient_occlusion);
        def
    }

    fn has_overrides(&self) -> bool {
        self.preset.is_some()
            || self.tonemapper.is_some()
            || self.encoding.is_some()
            || self.exposure.is_some()
            || self.ambient.is_some()
            || self.background.is_some()
            || self.fov.is_some()
            || self.near.is_some()
            || self.far.is_some()
            || self.aa.is_some()
            || self.quality.is_some()
            || self.ao.is_some()
    }

    fn explicit_camera(&self) -> Option<Camera> {
        self.camera_eye.map(|eye| Camera::look_at(eye.0, self.camera_target.map_or(Vec3::ZERO, |t| t.0)))
    }
}

/// Renders a model file without a project: the preset's (or the default) settings and lights;
/// a default sun when neither the preset nor the model brings a light.
fn render_model(args: &RenderArgs, path: &Path, size: (u32, u32)) -> anyhow::Result<(image::RgbaImage, Renderer)> {
    let preset = args.preset()?.unwrap_or(Preset::Default);
    let mut renderer = headless_renderer()?;
    let model = ecs_bridge::model_view::load_model(&mut renderer.scene, path, &Default::default())
        .with_context(|| format!("cannot render {}", path.display()))?;
    for warning in &model.warnings {
        log::warn!("{}: {warning}", path.display());
    }
    args.settings(RenderSettingsDef::preset(preset)).apply(&mut renderer.settings);
    for light in preset.lights() {
        renderer.scene.insert_light(light, Movability::Static);
    }
    if renderer.scene.light_count() == 0 {
        let sun = renderer::LightDesc::directional(Vec3::new(-0.4, -1.0, -0.6), Vec3::new(1.0, 0.97, 0.92), 4.0);
        renderer.scene.insert_light(sun, Movability::Static);
    }
    let through = match &args.camera {
        Some(name) => Some(
            ecs_bridge::model_view::named_camera(&model.world, name)
                .ok_or_else(|| anyhow!("no camera named '{name}' in {}", path.display()))?,
        ),
        None => None,
    };
    let camera = args.explicit_camera().or(through).unwrap_or_else(|| {
        let fov = renderer.settings.view.fov_y_deg.unwrap_or(50.0).to_radians();
        let (eye, target) = model
            .bounds
            .map_or((Vec3::new(0.0, 1.0, 4.0), Vec3::ZERO), |b| ecs_bridge::model_view::framing_eye(b, fov));
        Camera::look_at(eye, target)
    });
    let image = renderer.render_to_image(&camera, size)?;
    drop(model);
    Ok((image, renderer))
}

pub fn run(args: &RenderArgs) -> anyhow::Result<()> {
    // Fail on an unwritable path before spending time on the GPU, without truncating a file
    // that is there (a render that fails later must not leave it empty) or leaving one behind.
    let existed = args.out.exists();
    std::fs::OpenOptions::new()
        .write(true)
        .create(true)
        .truncate(false)
        .open(&args.out)
        .with_context(|| format!("cannot write {}", args.out.display()))?;
    if !existed {
        let _ = std::fs::remove_file(&args.out);
    }
    let size = (args.size.width, args.size.height);
    let (image, stats) = match &args.project {
        Some(path) if ecs_bridge::import::is_model_file(path) => {
            let (image, renderer) = render_model(args, path, size)?;
            (image, renderer.stats())
        }
        None => {
            let mut renderer = headless_renderer()?;
            apply_settings(args, &mut renderer);
            let camera = renderer::demo::build_demo_scene(&mut renderer.scene)?;
            let preset = args.preset()?.unwrap_or(Preset::Default);
            args.settings(RenderSettingsDef::preset(preset)).apply(&mut renderer.settings);
            let camera = args.explicit_camera().unwrap_or(camera);
            for _ in 1..args.frames {
                renderer.render(&camera, size)?;
            }
            let image = renderer.render_to_image(&camera, size)?;
            (image, renderer.stats())
        }
        Some(dir) => {
            let mut editor = Editor::new(headless_renderer()?);
            apply_settings(args, editor.ensure_renderer()?);
            editor.open_project(dir, args.scene.as_deref())?;
            if let Some(name) = &args.camera {
                editor.look_through(name).ok_or_else(|| anyhow!("no camera named '{name}' in the scene"))?;
            }
            if args.has_overrides() {
                let base = match args.preset()? {
                    Some(p) => RenderSettingsDef::preset(p),
                    None => editor.world.render_settings.clone().unwrap_or_default(),
                };
                editor.world.render_settings = Some(args.settings(base));
            }
            let image = match args.explicit_camera() {
                Some(camera) => {
                    editor.sync_now();
                    let renderer = editor.ensure_renderer()?;
                    for _ in 1..args.frames {
                        renderer.render(&camera, size)?;
                    }
                    renderer.render_to_image(&camera, size)?
                }
                None => {
                    for _ in 1..args.frames {
                        editor.frame(size)?;
                    }
                    editor.screenshot(size)?
                }
            };
            (image, editor.ensure_renderer()?.stats())
        }
    };
    // Encoded in memory and written atomically: the old image or the new one, never half.
    let mut png = std::io::Cursor::new(Vec::new());
    image.write_to(&mut png, image::ImageFormat::Png).context("cannot encode the PNG")?;
    ecs_bridge::atomic_file::write_atomic(&args.out, png.get_ref())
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn points_and_colours_parse_or_explain() {
        assert_eq!("1,-2.5, 3".parse::<Vec3Arg>(), Ok(Vec3Arg(Vec3::new(1.0, -2.5, 3.0))));
        assert!("1,2".parse::<Vec3Arg>().is_err());
        assert!("1,2,nan".parse::<Vec3Arg>().is_err());
        assert_eq!("51,51,51".parse::<Rgb8Arg>(), Ok(Rgb8Arg([51, 51, 51])));
        assert!("256,0,0".parse::<Rgb8Arg>().expect_err("range").contains("0..=255"));
    }
}
