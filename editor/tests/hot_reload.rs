//! Shader hot reload end to end on a headless editor watching a copy of `shaders/`: breaking
//! `lighting.wgsl` reports the error (file, line, offending text) while frames keep the old
//! pipeline; fixing it with a red tint clears the error and turns the lit pixels red; saving
//! an include reloads every shader importing it. Everything is read back from the renderer.
//! The Shaders panel, in an egui_kittest harness, shows the error and forces a reload.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use editor::core::{CreateKind, Editor, EditorCommand};
use editor::gui::shaders::{ShadersState, shaders_ui};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use renderer::ShaderState;

const SIZE: (u32, u32) = (96, 96);

/// A headless editor on the CPU adapter (see `renderer::headless::test_renderer`).
fn editor() -> Option<Editor> {
    renderer::headless::test_renderer(false).map(Editor::new)
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).expect("create folder");
    for entry in std::fs::read_dir(from).expect("read shaders") {
        let entry = entry.expect("entry");
        let target = to.join(entry.file_name());
        if entry.path().is_dir() {
            copy_dir(&entry.path(), &target);
        } else {
            std::fs::copy(entry.path(), target).expect("copy shader");
        }
    }
}

/// Renders frames until `done` holds (10 s at most); returns how long it took.
fn frames_until(ed: &mut Editor, what: &str, done: impl Fn(&Editor) -> bool) -> Duration {
    let start = Instant::now();
    while !done(ed) {
        assert!(start.elapsed() < Duration::from_secs(10), "timed out waiting for {what}");
        ed.frame(SIZE).expect("frame");
        std::thread::sleep(Duration::from_millis(20));
    }
    start.elapsed()
}

fn reloads(ed: &Editor, name: &str) -> u32 {
    ed.renderer().expect("a renderer").shaders().status(name).map_or(0, |s| s.reloads)
}

/// The lit result of the lighting shader (its last `return vec4<f32>(..., 1.0);`) tinted red.
fn tinted_red(source: &str) -> String {
    let mut lines: Vec<String> = source.lines().map(str::to_owned).collect();
    let index = lines
        .iter()
        .rposition(|l| l.trim().starts_with("return vec4<f32>(") && l.trim().ends_with(", 1.0);"))
        .expect("lighting.wgsl ends with the lit colour's return");
    let line = &lines[index];
    let indent = &line[..line.len() - line.trim_start().len()];
    let expr = line.trim().trim_start_matches("return vec4<f32>(").trim_end_matches(", 1.0);");
    lines[index] = format!("{indent}return vec4<f32>(({expr}) * vec3<f32>(1.0, 0.0, 0.0), 1.0);");
    lines.join("\n") + "\n"
}

fn pixel_difference(p: &image::Rgba<u8>, q: &image::Rgba<u8>) -> u8 {
    (0..3).map(|c| p[c].abs_diff(q[c])).max().unwrap_or(0)
}

fn max_difference(a: &image::RgbaImage, b: &image::RgbaImage) -> u8 {
    a.pixels().zip(b.pixels()).map(|(p, q)| pixel_difference(p, q)).max().unwrap_or(0)
}

/// A headless editor watching a fresh copy of `shaders/` (in a folder named by `tag`), with a
/// cube and a sphere in front of the sky.
fn watched_scene(tag: &str) -> Option<(Editor, PathBuf)> {
    let mut ed = editor()?;
    let dir: PathBuf = std::env::temp_dir().join(format!("editor-hot-reload-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    copy_dir(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../shaders"), &dir);
    ed.use_shader_folder(&dir, true).expect("watch the shader copy");
    assert!(ed.renderer().expect("a renderer").shaders().is_watching());
    for (kind, position) in [(CreateKind::Cube, [-0.7, 0.0, 0.0]), (CreateKind::Sphere, [0.7, 0.0, 0.0])] {
        ed.execute(EditorCommand::Create { kind, parent: None, position: Some(position) }).expect("create");
    }
    ed.camera.target = glam::Vec3::ZERO;
    ed.camera.pitch_rad = 0.3;
    ed.camera.distance_m = 5.0;
    // GTAO accumulates over frames; the comparisons here are about pipelines, not convergence.
    ed.renderer_mut().expect("a renderer").settings.ao.enabled = false;
    Some((ed, dir))
}

#[test]
fn breaking_and_fixing_a_shader_while_the_editor_renders() {
    let Some((mut ed, dir)) = watched_scene("lighting") else { return };
    let before = ed.screenshot(SIZE).expect("render");
    let lighting = dir.join("lighting.wgsl");
    let good = std::fs::read_to_string(&lighting).expect("lighting.wgsl");

    // Break it: the error appears with its location and text, and the image stays.
    let broken = format!("{good}fn broken( {{\n");
    let broken_line = broken.lines().count() as u32;
    std::fs::write(&lighting, &broken).expect("write broken shader");
    let is_error = |ed: &Editor| {
        ed.renderer()
            .expect("a renderer")
            .shaders()
            .status("lighting.wgsl")
            .is_some_and(|s| matches!(s.state, ShaderState::Error(_)))
    };
    let error_after = frames_until(&mut ed, "the error", is_error);
    let Some(ShaderState::Error(diagnostic)) =
        ed.renderer().expect("a renderer").shaders().status("lighting.wgsl").map(|s| s.state)
    else {
        unreachable!("checked above")
    };
    assert_eq!((diagnostic.error.file.as_str(), diagnostic.error.line), ("lighting.wgsl", broken_line), "{diagnostic}");
    assert!(diagnostic.error.column > 0, "{diagnostic}");
    assert_eq!(diagnostic.line_text.as_deref(), Some("fn broken( {"));
    let during = ed.screenshot(SIZE).expect("render with the old pipeline");
    assert!(max_difference(&before, &during) <= 1, "the last good pipeline keeps drawing the same image");

    // Fix it with a visible change: the error clears and lit pixels turn red.
    std::fs::write(&lighting, tinted_red(&good)).expect("write tinted shader");
    let ok_after = frames_until(&mut ed, "the fix", |ed| !is_error(ed) && reloads(ed, "lighting.wgsl") >= 1);
    let after = ed.screenshot(SIZE).expect("render tinted");
    let out = Path::new(env!("CARGO_MANIFEST_DIR")).join("../target/hot-reload");
    if std::fs::create_dir_all(&out).is_ok() {
        for (name, image) in [("before", &before), ("broken", &during), ("tinted", &after)] {
            let _ = image.save(out.join(format!("{name}.png")));
        }
    }
    let mut changed = 0;
    for (old, new) in before.pixels().zip(after.pixels()) {
        if pixel_difference(old, new) > 2 {
            changed += 1;
            // The tonemapper's colour matrices leak a little of the red into blue.
            assert!(new[1] <= 8 && new[2] <= 8, "a changed pixel {new:?} (was {old:?}) is not red");
        }
    }
    let total = SIZE.0 * SIZE.1;
    assert!(changed > total / 10, "only {changed} of {total} pixels turned red");
    assert!(after.pixels().any(|p| p[0] > 40 && p[1] == 0), "the red tint is visible");
    assert!(after.pixels().filter(|p| p[2] > 40).count() > (total / 10) as usize, "the sky is not tinted");

    // An include: saving it reloads every shader importing it, and only those.
    let importers = ["lighting.wgsl", "tonemap.wgsl", "sky_lut.wgsl", "ibl.wgsl"];
    let counts = importers.map(|n| reloads(&ed, n));
    let cull_reloads = reloads(&ed, "cull.wgsl");
    let include = dir.join("common/fullscreen.inc.wgsl");
    let text = std::fs::read_to_string(&include).expect("include");
    std::fs::write(&include, text + "// touched by the hot-reload test\n").expect("touch include");
    let include_after = frames_until(&mut ed, "the importers", |ed| {
        importers.iter().zip(counts).all(|(n, count)| reloads(ed, n) > count)
    });
    assert_eq!(reloads(&ed, "cull.wgsl"), cull_reloads, "cull.wgsl does not import fullscreen.inc.wgsl");
    let last = ed.screenshot(SIZE).expect("render after the include change");
    assert!(max_difference(&after, &last) <= 1, "a comment changes nothing");
    eprintln!(
        "save to state: error {} ms, fix {} ms, include {} ms",
        error_after.as_millis(),
        ok_after.as_millis(),
        include_after.as_millis()
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// WGSL that naga accepts but the pass's pipeline layout does not: wgpu's validation error is
/// caught in an error scope (none reaches the uncaptured handler), the shader shows the error
/// and the last good pipeline keeps drawing.
#[test]
fn a_pipeline_creation_error_keeps_the_last_good_pipeline() {
    let Some((mut ed, dir)) = watched_scene("pipeline") else { return };
    let before = ed.screenshot(SIZE).expect("render");
    let tonemap = dir.join("tonemap.wgsl");
    let good = std::fs::read_to_string(&tonemap).expect("tonemap.wgsl");
    let unbound = "@group(1) @binding(0) var hdr_tex";
    assert!(good.contains(unbound), "tonemap.wgsl binds its input at group 1, binding 0");
    std::fs::write(&tonemap, good.replace(unbound, "@group(1) @binding(3) var hdr_tex")).expect("write");
    let failed = |ed: &Editor| {
        ed.renderer()
            .expect("a renderer")
            .shaders()
            .status("tonemap.wgsl")
            .is_some_and(|s| matches!(s.state, ShaderState::Error(_)))
    };
    frames_until(&mut ed, "the pipeline error", failed);
    let Some(ShaderState::Error(diagnostic)) =
        ed.renderer().expect("a renderer").shaders().status("tonemap.wgsl").map(|s| s.state)
    else {
        unreachable!("checked above")
    };
    assert_eq!(diagnostic.error.file, "tonemap.wgsl");
    assert!(!diagnostic.error.message.is_empty());
    assert_eq!(ed.renderer().expect("a renderer").gpu.error_count(), 0, "the error scope caught it");
    let during = ed.screenshot(SIZE).expect("render with the old pipeline");
    assert!(max_difference(&before, &during) <= 1, "the last good pipeline keeps drawing");
    std::fs::write(&tonemap, &good).expect("restore");
    frames_until(&mut ed, "the restored shader", |ed| !failed(ed));
    let _ = std::fs::remove_dir_all(&dir);
}

/// The Shaders panel lists the broken shader with its location and offending line, and its
/// Force reload button validates every shader again.
#[test]
fn the_shaders_panel_shows_the_error_and_forces_a_reload() {
    let Some((mut ed, dir)) = watched_scene("panel") else { return };
    ed.frame(SIZE).expect("frame");
    let lighting = dir.join("lighting.wgsl");
    let good = std::fs::read_to_string(&lighting).expect("lighting.wgsl");
    let typo = good.replacen("radiance = radiance + ambient;", "radiance = radiance + ambiant;", 1);
    assert_ne!(typo, good, "lighting.wgsl adds the ambient term");
    std::fs::write(&lighting, &typo).expect("write typo");
    let is_error = |ed: &Editor| {
        ed.renderer()
            .expect("a renderer")
            .shaders()
            .status("lighting.wgsl")
            .is_some_and(|s| matches!(s.state, ShaderState::Error(_)))
    };
    frames_until(&mut ed, "the error", is_error);
    let mut h = Harness::new_ui_state(
        |ui, s: &mut (Editor, ShadersState)| shaders_ui(ui, &mut s.0, &mut s.1),
        (ed, ShadersState::default()),
    );
    h.run();
    let line = typo.lines().position(|l| l.contains("ambiant")).expect("typo line") + 1;
    h.get_by_label_contains(&format!("lighting.wgsl:{line}:"));
    h.get_by_label_contains("no definition in scope for identifier: `ambiant`");
    h.get_by_label_contains("radiance = radiance + ambiant;");
    assert_eq!(h.get_all_by_label("error").count(), 1, "one shader is in error");
    h.get_by_label("Force reload").click();
    h.run();
    // Only lighting.wgsl had changed: after the forced reload every other shader has reloaded.
    frames_until(&mut h.state_mut().0, "the forced reload", |ed| {
        ed.renderer()
            .expect("a renderer")
            .shaders()
            .statuses()
            .iter()
            .all(|s| s.name == "lighting.wgsl" || s.reloads > 0)
    });
    h.run();
    let ok_shaders = h.state().0.renderer().expect("a renderer").shaders().statuses().len() - 1;
    assert_eq!(
        h.get_all_by_label_contains("reloaded at ").count(),
        ok_shaders,
        "every good shader says when it reloaded"
    );
    assert!(is_error(&h.state().0), "a forced reload of the broken file keeps its error");
    let _ = std::fs::remove_dir_all(&dir);
}
