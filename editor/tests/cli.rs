//! The `editor` binary as a user runs it: good renders write a PNG, bad input is one clear
//! error line and a non-zero exit, never a panic.

use std::process::Command;

fn editor() -> Command {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_editor"));
    cmd.env("RENDERER_ADAPTER", "cpu").env("RUST_LOG", "error");
    cmd
}

fn has_adapter() -> bool {
    let ok = renderer::GpuContext::new_headless(renderer::AdapterPreference::Cpu).is_ok();
    if !ok && std::env::var_os("CI").is_some() {
        panic!("CI needs a GPU adapter (lavapipe)");
    }
    ok
}

#[test]
fn render_writes_a_png_of_the_requested_size() {
    if !has_adapter() {
        eprintln!("skipping: no GPU adapter");
        return;
    }
    let out = std::env::temp_dir().join(format!("editor-cli-{}.png", std::process::id()));
    let status = editor().args(["render", "--size", "96x64", "--out"]).arg(&out).output().expect("run editor");
    assert!(status.status.success(), "{}", String::from_utf8_lossy(&status.stderr));
    let image = image::open(&out).expect("a PNG").to_rgba8();
    assert_eq!(image.dimensions(), (96, 64));
    let _ = std::fs::remove_file(out);
}

#[test]
fn bad_size_is_one_clear_line() {
    let output = editor().args(["render", "--size", "12by7", "--out", "/tmp/x.png"]).output().expect("run editor");
    assert!(!output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains("not a size like 1280x720"), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
}

#[test]
fn unwritable_path_is_one_clear_line() {
    let output = editor().args(["render", "--out", "/nonexistent-dir/frame.png"]).output().expect("run editor");
    assert_eq!(output.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(stderr.trim().lines().count(), 1, "{stderr}");
    assert!(stderr.starts_with("error: cannot write /nonexistent-dir/frame.png"), "{stderr}");
}

#[test]
fn a_failed_render_leaves_the_output_as_it_was() {
    if !has_adapter() {
        eprintln!("skipping: no GPU adapter");
        return;
    }
    let model = concat!(env!("CARGO_MANIFEST_DIR"), "/../ecs_bridge/tests/data/cameras.gltf");
    let dir = std::env::temp_dir().join(format!("editor-cli-failed-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("mkdir");
    let (absent, present) = (dir.join("absent.png"), dir.join("present.png"));
    std::fs::write(&present, b"an earlier image").expect("write");
    for out in [&absent, &present] {
        let output = editor().args(["render", model, "--camera", "Nope", "--out"]).arg(out).output().expect("run");
        assert_eq!(output.status.code(), Some(1));
        assert!(String::from_utf8_lossy(&output.stderr).contains("no camera named 'Nope'"));
    }
    assert!(!absent.exists(), "no empty file is left behind");
    assert_eq!(std::fs::read(&present).expect("read"), b"an earlier image", "the earlier file is untouched");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn render_takes_a_quality_preset() {
    let output = editor().args(["render", "--quality", "extreme", "--out", "/tmp/x.png"]).output().expect("run editor");
    assert!(!output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains("not a quality preset (low, medium, high, ultra)"), "{stderr}");
    if !has_adapter() {
        eprintln!("skipping: no GPU adapter");
        return;
    }
    let out = std::env::temp_dir().join(format!("editor-cli-quality-{}.png", std::process::id()));
    let args = ["render", "--quality", "low", "--ao", "off", "--frames", "2", "--size", "64x48", "--out"];
    let status = editor().args(args).arg(&out).output().expect("run editor");
    assert!(status.status.success(), "{}", String::from_utf8_lossy(&status.stderr));
    assert_eq!(image::open(&out).expect("a PNG").to_rgba8().dimensions(), (64, 48));
    let _ = std::fs::remove_file(out);
}

/// A hand-written FBX test model of `ecs_bridge/tests/data/fbx`.
fn fbx_model(name: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../ecs_bridge/tests/data/fbx").join(name)
}

#[test]
fn import_takes_an_fbx_file_with_its_meshes_materials_and_texture() {
    let dir = std::env::temp_dir().join(format!("editor-cli-fbx-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let out = editor().arg("import").arg(fbx_model("cube.fbx")).arg("--into").arg(&dir).output().expect("run editor");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let scene = ecs_bridge::SceneFile::load(&dir.join("scenes/main.scene.ron")).expect("saved scene");
    let cube = scene.entities.iter().find(|e| e.name == "Cube").expect("an entity for the FBX node 'Cube'");
    let mesh = cube.mesh.as_ref().expect("the cube has a mesh");
    assert!(mesh.path.ends_with("cube.fbx"), "{mesh:?}");
    assert_eq!(cube.materials.len(), 2, "one material per section: {:?}", cube.materials);
    let root = scene.entities.iter().find(|e| e.name == "cube").expect("the file's root node");
    assert_eq!(cube.parent, Some(root.id));
    // The model came into the project with the texture it reads.
    let folder = dir.join(std::path::Path::new(&mesh.path).parent().expect("a folder"));
    assert!(folder.join("checker.png").is_file(), "{}", folder.display());
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn render_takes_an_fbx_file() {
    if !has_adapter() {
        eprintln!("skipping: no GPU adapter");
        return;
    }
    let out = std::env::temp_dir().join(format!("editor-cli-fbx-{}.png", std::process::id()));
    let status = editor()
        .arg("render")
        .arg(fbx_model("cube.fbx"))
        .args(["--size", "96x64", "--out"])
        .arg(&out)
        .output()
        .expect("run editor");
    assert!(status.status.success(), "{}", String::from_utf8_lossy(&status.stderr));
    let image = image::open(&out).expect("a PNG").to_rgba8();
    // The cube fills the middle of the frame: its centre differs from the corner (background).
    assert_ne!(image.get_pixel(48, 32), image.get_pixel(1, 1));
    let _ = std::fs::remove_file(out);
}
