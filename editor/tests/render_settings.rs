//! Render settings as a user reaches them: presets and edits through the editor's commands
//! (undoable, saved with the scene, applied to the renderer, the reference light added and
//! removed), and `editor render MODEL.gltf --preset reference` without a project.

use std::process::Command;

use editor::core::{CreateKind, Editor, EditorCommand};
use renderer::preset::Preset;
use renderer::{AdapterPreference, GpuContext, OutputEncoding, Tonemapper};

/// A headless editor on the CPU adapter (see `renderer::headless::test_renderer`).
fn editor() -> Option<Editor> {
    renderer::headless::test_renderer(false).map(Editor::new)
}

#[test]
fn preset_applies_undoes_saves_and_reloads() {
    let Some(mut ed) = editor() else { return };
    let dir = std::env::temp_dir().join(format!("editor-render-settings-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    ed.execute(EditorCommand::NewProject { path: dir.clone(), overwrite: false }).expect("new project");
    ed.execute(EditorCommand::Create { kind: CreateKind::Cube, parent: None, position: None }).expect("cube");
    ed.frame((32, 32)).expect("frame");
    let lights_before = ed.renderer().expect("a renderer").scene.light_count();

    ed.apply_preset("reference").expect("preset");
    ed.frame((32, 32)).expect("frame");
    assert_eq!(ed.renderer().expect("a renderer").settings, Preset::Reference.settings());
    // The default sun gave way to the preset's one light.
    assert_eq!(ed.renderer().expect("a renderer").scene.light_count(), 1);
    assert!(ed.apply_preset("nope").expect_err("unknown").to_string().contains("reference"));

    let mut def = ed.world.render_settings.clone().expect("settings");
    def.tonemapper = ecs_bridge::render_settings::TonemapperDef::Agx;
    let settings = Some(Box::new(def));
    ed.execute(EditorCommand::SetRenderSettings { settings, merge: None }).expect("edit");
    ed.frame((32, 32)).expect("frame");
    assert_eq!(ed.renderer().expect("a renderer").settings.display.tonemapper, Tonemapper::Agx);
    ed.save().expect("save");
    let text = std::fs::read_to_string(ed.scene_path().expect("path")).expect("scene file");
    assert!(text.contains("render_settings") && text.contains("Agx"), "{text}");

    ed.execute(EditorCommand::Undo).expect("undo");
    ed.frame((32, 32)).expect("frame");
    assert_eq!(ed.renderer().expect("a renderer").settings.display.tonemapper, Tonemapper::None);
    ed.execute(EditorCommand::Undo).expect("undo");
    ed.frame((32, 32)).expect("frame");
    assert_eq!(ed.world.render_settings, None);
    assert_eq!(ed.renderer().expect("a renderer").settings.display.encoding, OutputEncoding::Srgb);
    assert_eq!(ed.renderer().expect("a renderer").scene.light_count(), lights_before, "the preset light is gone again");

    ed.execute(EditorCommand::OpenProject { path: dir.clone(), scene: None }).expect("reopen");
    ed.frame((32, 32)).expect("frame");
    assert_eq!(ed.renderer().expect("a renderer").settings.display.tonemapper, Tonemapper::Agx, "saved with the scene");
    assert_eq!(ed.renderer().expect("a renderer").settings.display.encoding, OutputEncoding::Gamma22);
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn render_command_draws_a_model_file_with_the_reference_preset() {
    let model = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../shared/testdata/gltf-asset-generator/Material_AlphaBlend/Material_AlphaBlend_06.gltf");
    if !renderer::headless::test_data_present(&model) {
        return;
    }
    if GpuContext::new_headless(AdapterPreference::Cpu).is_err() {
        assert!(std::env::var_os("CI").is_none(), "CI needs a GPU adapter (lavapipe)");
        return;
    }
    let out = std::env::temp_dir().join(format!("editor-render-model-{}.png", std::process::id()));
    let output = Command::new(env!("CARGO_BIN_EXE_editor"))
        .env("RENDERER_ADAPTER", "cpu")
        .args(["render"])
        .arg(&model)
        .args(["--preset", "reference", "--camera-eye", "0,0,1.3", "--size", "64x64", "--out"])
        .arg(&out)
        .output()
        .expect("run editor");
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    let image = image::open(&out).expect("a PNG").to_rgb8();
    assert_eq!(image.dimensions(), (64, 64));
    // The corner is the reference's flat background; the middle is the blended plane.
    assert_eq!(image.get_pixel(0, 0).0, [51, 51, 51]);
    assert_ne!(image.get_pixel(32, 32).0, [51, 51, 51]);
    let _ = std::fs::remove_file(out);
}

#[test]
fn render_command_looks_through_a_models_orthographic_camera() {
    let model = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../ecs_bridge/tests/data/cameras.gltf");
    if GpuContext::new_headless(AdapterPreference::Cpu).is_err() {
        assert!(std::env::var_os("CI").is_none(), "CI needs a GPU adapter (lavapipe)");
        return;
    }
    let render = |camera: &str, size: &str| {
        let out = std::env::temp_dir().join(format!("editor-render-camera-{camera}-{}.png", std::process::id()));
        let output = Command::new(env!("CARGO_BIN_EXE_editor"))
            .env("RENDERER_ADAPTER", "cpu")
            .args(["render"])
            .arg(&model)
            .args(["--preset", "reference", "--aa", "false", "--camera", camera, "--size", size, "--out"])
            .arg(&out)
            .output()
            .expect("run editor");
        assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
        let image = image::open(&out).expect("a PNG").to_rgb8();
        let _ = std::fs::remove_file(out);
        image
    };
    // The white 1 m floor quad under "Plan" (orthographic, ymag 2 m): 1/4 of the image height
    // wide and tall at any image size, and the aspect ratio widens the view (ymag is kept).
    for (size, (w, h)) in [("64x64", (64u32, 64u32)), ("128x64", (128, 64))] {
        let image = render("Plan", size);
        assert_eq!(image.dimensions(), (w, h));
        let white: Vec<(u32, u32)> =
            image.enumerate_pixels().filter(|(_, _, p)| p.0.iter().all(|&c| c > 200)).map(|(x, y, _)| (x, y)).collect();
        let (xs, ys): (Vec<u32>, Vec<u32>) = white.iter().copied().unzip();
        let span = |v: &[u32]| v.iter().max().zip(v.iter().min()).map_or(0, |(hi, lo)| hi - lo + 1);
        assert_eq!((span(&xs), span(&ys)), (h / 4, h / 4), "{size}: the quad is a square of ymag/4 of the height");
        assert_eq!(white.len() as u32, (h / 4) * (h / 4), "{size}: and a full one");
    }
    let missing = Command::new(env!("CARGO_BIN_EXE_editor"))
        .env("RENDERER_ADAPTER", "cpu")
        .args(["render"])
        .arg(&model)
        .args(["--camera", "Nowhere", "--out"])
        .arg(std::env::temp_dir().join("editor-render-camera-missing.png"))
        .output()
        .expect("run editor");
    assert!(!missing.status.success());
    assert!(String::from_utf8_lossy(&missing.stderr).contains("no camera named 'Nowhere'"));
}

#[test]
fn the_panel_applies_a_preset_and_edits_a_setting() {
    use egui_kittest::Harness;
    use egui_kittest::kittest::Queryable;
    let Some(ed) = editor() else { return };
    let mut h = Harness::new_ui_state(
        |ui, ed: &mut Editor| {
            editor::gui::render_settings::render_settings_ui(ui, ed);
        },
        ed,
    );
    h.run();
    assert_eq!(h.state().world.render_settings, None, "a fresh scene keeps the renderer's settings");
    h.get_by_label("reference").click();
    h.run();
    h.state_mut().frame((16, 16)).expect("frame");
    assert_eq!(h.state().renderer().expect("a renderer").settings, Preset::Reference.settings());
    // The grid shows the scene's settings now; switching anti-aliasing on is one more edit.
    h.get_by_role_and_label(egui::accesskit::Role::CheckBox, "Anti-aliasing").click();
    h.run();
    h.state_mut().frame((16, 16)).expect("frame");
    assert!(h.state().renderer().expect("a renderer").settings.display.antialiasing);
    h.state_mut().execute(EditorCommand::Undo).expect("undo");
    h.state_mut().frame((16, 16)).expect("frame");
    assert!(!h.state().renderer().expect("a renderer").settings.display.antialiasing);
}

#[test]
fn the_panel_sets_the_quality_preset_and_ambient_occlusion_undoably() {
    use egui_kittest::Harness;
    use egui_kittest::kittest::Queryable;
    use renderer::QualityPreset;
    let Some(mut ed) = editor() else { return };
    ed.apply_preset("default").expect("own settings");
    ed.frame((16, 16)).expect("frame");
    let before = ed.renderer().expect("a renderer").settings;
    let mut h = Harness::new_ui_state(
        |ui, ed: &mut Editor| {
            editor::gui::render_settings::render_settings_ui(ui, ed);
        },
        ed,
    );
    h.run();
    h.get_by_role_and_label(egui::accesskit::Role::ComboBox, "Quality").click();
    h.run();
    h.get_by_label("Low").click();
    h.run();
    h.state_mut().frame((16, 16)).expect("frame");
    assert_eq!(QualityPreset::detect(&h.state().renderer().expect("a renderer").settings), Some(QualityPreset::Low));
    assert!(!h.state().renderer().expect("a renderer").settings.ao.enabled, "Low has no ambient occlusion");
    assert_eq!(h.state().undo.undo_label(), Some("Render settings"));

    // Ambient occlusion on top of the preset, as `--quality low --ao on` does.
    h.get_by_role_and_label(egui::accesskit::Role::CheckBox, "Ambient occlusion").click();
    h.run();
    h.state_mut().frame((16, 16)).expect("frame");
    assert!(h.state().renderer().expect("a renderer").settings.ao.enabled);
    assert_eq!(
        h.state().renderer().expect("a renderer").settings.shadows.quality,
        renderer::shadow::ShadowQuality::Low
    );

    // Edits in the grid merge into one undo step (as slider drags do).
    h.state_mut().execute(EditorCommand::Undo).expect("undo");
    h.state_mut().frame((16, 16)).expect("frame");
    assert_eq!(h.state().renderer().expect("a renderer").settings, before, "undo: the renderer's own quality again");
}
