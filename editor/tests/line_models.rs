//! glTF point and line models reach the viewport like any other: dropped on the viewport
//! (imported on the worker, synced, drawn) and through `editor import` then `editor render`.
//! Lines and points without normals draw unlit white, brighter than anything else in the
//! default view, so the bright pixels are theirs (rendered without supersampling, which would
//! average a 1 px line with the sky).

use std::path::PathBuf;
use std::process::Command;

use editor::core::Editor;
use editor::gui::{GuiState, shell_ui};
use egui_kittest::Harness;

fn primitive_mode(n: &str) -> Option<PathBuf> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join(format!("../../shared/testdata/gltf-asset-generator/Mesh_PrimitiveMode/Mesh_PrimitiveMode_{n}.gltf"));
    if path.exists() {
        Some(path)
    } else {
        eprintln!("skipping: {} is absent", path.display());
        None
    }
}

/// Pixels brighter than the default sky gets (about 140 at most): unlit white through the
/// default tonemapper comes out near 206.
fn white_pixels(image: &image::RgbaImage) -> usize {
    image.pixels().filter(|p| p.0[..3].iter().all(|&c| c >= 180)).count()
}

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("editor-lines-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

#[test]
fn a_dropped_line_model_is_drawn_in_the_viewport() {
    let Some(model) = primitive_mode("01") else { return };
    let Some(mut ed) = renderer::headless::test_renderer(false).map(Editor::new) else { return };
    let dir = temp("drop");
    ed.execute(editor::core::EditorCommand::NewProject { path: dir.clone(), overwrite: false }).expect("new project");
    let mut gui = GuiState::new(None);
    gui.panels.viewport.dropped.push((model, None));
    let mut h = Harness::builder()
        .with_size([1280.0, 720.0])
        .with_accessibility_check(false)
        .build_ui_state(|ui, s: &mut (Editor, GuiState)| shell_ui(ui, &mut s.0, &mut s.1), (ed, gui));
    h.run_steps(2);
    let started = std::time::Instant::now();
    while h.state().0.last_import.is_none() {
        assert!(started.elapsed().as_secs() < 60, "the import finishes");
        std::thread::sleep(std::time::Duration::from_millis(20));
        h.run_steps(1);
    }
    let ed = &mut h.state_mut().0;
    ed.frame_all();
    let size = (160, 120);
    let stats = ed.frame(size).expect("frame");
    assert_eq!(stats.instances, 1, "the line primitive is an instance");
    ed.sync_now();
    let camera = ed.camera.camera();
    let renderer = ed.renderer_mut().expect("a renderer");
    // Without supersampling a 1 px line keeps its colour (averaged with the sky it would not).
    renderer.settings.display.antialiasing = false;
    let image = renderer.render_to_image(&camera, size).expect("image");
    renderer.wait_idle();
    assert_eq!(renderer.stats().visible_instances, 1);
    assert!(white_pixels(&image) >= 100, "the square's outline is drawn ({} white px)", white_pixels(&image));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn editor_import_then_render_shows_points_and_lines() {
    let (Some(lines), Some(points)) = (primitive_mode("01"), primitive_mode("00")) else { return };
    if renderer::GpuContext::new_headless(renderer::AdapterPreference::Cpu).is_err() {
        eprintln!("skipping: no GPU adapter");
        return;
    }
    let dir = temp("cli");
    let editor = |args: &[&std::ffi::OsStr]| {
        let output = Command::new(env!("CARGO_BIN_EXE_editor"))
            .env("RENDERER_ADAPTER", "cpu")
            .env("RUST_LOG", "error")
            .args(args)
            .output()
            .expect("run editor");
        assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    };
    editor(&["import".as_ref(), "--into".as_ref(), dir.as_os_str(), lines.as_os_str()]);
    let out = dir.join("lines.png");
    editor(&[
        "render".as_ref(),
        dir.as_os_str(),
        "--size".as_ref(),
        "320x240".as_ref(),
        "--out".as_ref(),
        out.as_os_str(),
    ]);
    let with_lines = white_pixels(&image::open(&out).expect("png").to_rgba8());
    assert!(with_lines >= 60, "the imported lines are drawn ({with_lines} white px)");
    // The points model in a project of its own: its dotted outline.
    let points_only = dir.join("points.png");
    let points_dir = temp("cli-points");
    editor(&["import".as_ref(), "--into".as_ref(), points_dir.as_os_str(), points.as_os_str()]);
    editor(&[
        "render".as_ref(),
        points_dir.as_os_str(),
        "--size".as_ref(),
        "320x240".as_ref(),
        "--aa".as_ref(),
        "false".as_ref(),
        "--out".as_ref(),
        points_only.as_os_str(),
    ]);
    let dots = white_pixels(&image::open(&points_only).expect("png").to_rgba8());
    assert!(dots >= 20, "the imported points are drawn ({dots} white px)");
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_dir_all(&points_dir);
}
