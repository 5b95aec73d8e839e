//! The editor without a desktop and without a GPU: headless commands print no error noise when
//! there is no desktop session, and scripts and `editor import` that render nothing run where
//! no Vulkan or GL driver exists (the renderer comes with the first step that renders).

use std::cell::Cell;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::rc::Rc;

use editor::core::{CreateKind, Editor, EditorCommand};

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("editor-headless-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

fn model() -> PathBuf {
    editor::core::builtin::asset("models/BoxTextured/BoxTextured.glb")
}

/// The binary as run on a machine without a desktop session, where a `WAYLAND_DISPLAY` was
/// inherited all the same (an ssh or container shell): Mesa's Vulkan device-selection layer
/// then tries that display, and libwayland complains about `XDG_RUNTIME_DIR` on stderr.
fn without_desktop() -> Command {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_editor"));
    cmd.env_remove("XDG_RUNTIME_DIR").env("WAYLAND_DISPLAY", "wayland-0").env_remove("DISPLAY").env_remove("RUST_LOG");
    cmd.env_remove("NODEVICE_SELECT").env_remove("MESA_VK_DEVICE_SELECT").env_remove("DRI_PRIME");
    cmd.env("RENDERER_ADAPTER", "cpu");
    cmd
}

/// The binary as run on a machine with no Vulkan driver and no GL driver (no adapter at all).
fn without_gpu() -> Command {
    let mut cmd = without_desktop();
    cmd.env("VK_ICD_FILENAMES", "/nonexistent.json")
        .env("VK_DRIVER_FILES", "/nonexistent.json")
        .env("__EGL_VENDOR_LIBRARY_FILENAMES", "/nonexistent.json")
        .env("RENDERER_ADAPTER", "gpu");
    cmd
}

fn stderr_of(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

fn error_lines(output: &Output) -> Vec<String> {
    stderr_of(output).lines().filter(|l| l.to_lowercase().contains("error")).map(str::to_owned).collect()
}

fn has_adapter() -> bool {
    renderer::GpuContext::new_headless(renderer::AdapterPreference::Cpu).is_ok()
}

/// A script that edits, saves and asserts, and renders nothing.
fn write_edit_script(dir: &Path) -> PathBuf {
    let script = dir.join("edit.ron");
    std::fs::write(
        &script,
        r#"(steps: [
            NewProject(path: "project", overwrite: true),
            Create(kind: Cube, name: Some("Crate"), parent: None, at: Some((1.0, 0.5, 0.0))),
            Set(entity: "Crate", field: "translation.1", value: "2.0"),
            Import(file: "MODEL", parent: None, at: None),
            Save,
            AssertCount(count: 4, with: None), // the crate and the box model's three
            AssertField(entity: "Crate", field: "translation.1", equals: "2.0", tolerance: None),
        ])"#
        .replace("MODEL", &model().display().to_string()),
    )
    .expect("write script");
    script
}

#[test]
fn headless_commands_print_no_error_lines_without_a_desktop_session() {
    let dir = temp("quiet");
    let import = without_desktop()
        .args(["import"])
        .arg(model())
        .arg("--into")
        .arg(dir.join("imported"))
        .output()
        .expect("run import");
    assert!(import.status.success(), "{}", stderr_of(&import));
    assert_eq!(error_lines(&import), Vec::<String>::new(), "import's stderr: {}", stderr_of(&import));

    let script = without_desktop().arg("script").arg(write_edit_script(&dir)).output().expect("run script");
    assert!(script.status.success(), "{}", stderr_of(&script));
    assert_eq!(error_lines(&script), Vec::<String>::new(), "script's stderr: {}", stderr_of(&script));

    if !has_adapter() {
        eprintln!("skipping the render half: no GPU adapter");
        return;
    }
    let render = without_desktop()
        .args(["render", "--size", "64x48", "--out"])
        .arg(dir.join("demo.png"))
        .output()
        .expect("run render");
    assert!(render.status.success(), "{}", stderr_of(&render));
    assert_eq!(error_lines(&render), Vec::<String>::new(), "render's stderr: {}", stderr_of(&render));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn scripts_and_imports_that_render_nothing_need_no_gpu() {
    let dir = temp("nogpu");
    let import = without_gpu()
        .args(["import"])
        .arg(model())
        .arg("--into")
        .arg(dir.join("imported"))
        .output()
        .expect("run import");
    assert!(import.status.success(), "import without a GPU: {}", stderr_of(&import));
    assert!(dir.join("imported/scenes/main.scene.ron").is_file(), "the scene was saved");

    let script = without_gpu().arg("script").arg(write_edit_script(&dir)).output().expect("run script");
    assert!(script.status.success(), "an editing script without a GPU: {}", stderr_of(&script));
    let saved = std::fs::read_to_string(dir.join("project/scenes/main.scene.ron")).expect("saved scene");
    assert!(saved.contains("Crate") && saved.contains("BoxTextured"), "{saved}");

    let rendering = dir.join("render.ron");
    std::fs::write(&rendering, r#"(steps: [Create(kind: Cube, name: None, parent: None, at: None), Frames(1)])"#)
        .expect("write script");
    let output = without_gpu().arg("script").arg(&rendering).output().expect("run script");
    assert_eq!(output.status.code(), Some(2), "a rendering step without a GPU is a script error");
    let stderr = stderr_of(&output);
    assert!(stderr.contains("step 2 (Frames)") && stderr.contains("no GPU adapter is available"), "{stderr}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Edits that leave plenty in the journal: spawns, moves, a delete, an undo, a material.
fn edit(ed: &mut Editor) {
    for i in 0..12 {
        ed.execute(EditorCommand::Create {
            kind: CreateKind::Cube,
            parent: None,
            position: Some([i as f32, 0.0, 0.0]),
        })
        .expect("create");
    }
    let ids: Vec<u64> = ed.world.hierarchy_order().iter().filter_map(|e| ed.world.id_of(*e)).collect();
    ed.execute(EditorCommand::SetField { id: ids[3], field: "translation.1".into(), value: "1.5".into() })
        .expect("move");
    ed.execute(EditorCommand::Delete { ids: vec![ids[5]] }).expect("delete");
    ed.execute(EditorCommand::Delete { ids: vec![ids[6]] }).expect("delete");
    ed.execute(EditorCommand::Undo).expect("undo");
    ed.execute(EditorCommand::Reparent { id: ids[1], parent: Some(ids[0]), index: None }).expect("reparent");
    let mut red = ed.world.material(editor::core::DEFAULT_MATERIAL).cloned().expect("default material");
    red.base_color = [0.9, 0.1, 0.1, 1.0];
    ed.execute(EditorCommand::SetMaterial {
        key: editor::core::DEFAULT_MATERIAL.into(),
        def: Box::new(red),
        merge: None,
    })
    .expect("material");
    ed.execute(EditorCommand::Create { kind: CreateKind::PointLight, parent: None, position: None }).expect("light");
    ed.frame_all();
}

#[test]
fn a_renderer_made_after_many_edits_draws_the_whole_world() {
    if !has_adapter() {
        eprintln!("skipping: no GPU adapter");
        return;
    }
    let made = Rc::new(Cell::new(0));
    let counter = made.clone();
    let mut lazy = Editor::new_lazy(Box::new(move || {
        counter.set(counter.get() + 1);
        renderer::headless::test_renderer(false).ok_or_else(|| anyhow::anyhow!("no adapter"))
    }));
    edit(&mut lazy);
    let dir = temp("lazy");
    lazy.execute(EditorCommand::SaveAs { path: dir.join("p") }).expect("save as");
    assert_eq!(made.get(), 0, "editing and saving make no renderer");
    assert!(lazy.renderer().is_none());

    let Some(renderer) = renderer::headless::test_renderer(false) else { return };
    let mut eager = Editor::new(renderer);
    edit(&mut eager);
    for _ in 0..2 {
        eager.frame((96, 96)).expect("frame");
    }
    let want = eager.screenshot((96, 96)).expect("screenshot");

    lazy.frame((96, 96)).expect("the first frame makes the renderer");
    assert_eq!(made.get(), 1, "made once");
    lazy.frame((96, 96)).expect("frame");
    let got = lazy.screenshot((96, 96)).expect("screenshot");
    let (a, b) = (lazy.renderer().expect("a renderer"), eager.renderer().expect("a renderer"));
    assert_eq!(a.scene.object_count(), 11, "every cube but the deleted one");
    assert_eq!(a.scene.object_count(), b.scene.object_count());
    assert_eq!(a.scene.light_count(), b.scene.light_count());
    let differing = got.pixels().zip(want.pixels()).filter(|(p, q)| p != q).count();
    assert_eq!(differing, 0, "pixels that differ from the eager editor's frame");
    assert_eq!(made.get(), 1, "made only once");
    let _ = std::fs::remove_dir_all(&dir);
}
