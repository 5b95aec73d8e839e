//! `editor import` as a user runs it on a model with a missing and a corrupt texture: the
//! import succeeds and its summary lists both skipped files; `--memory-budget` sets the
//! budget, and running out of it is one clear error that says how to raise it.

use std::path::PathBuf;
use std::process::Command;

fn editor() -> Command {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_editor"));
    cmd.env("RENDERER_ADAPTER", "cpu").env("RUST_LOG", "error").env("LP_NUM_THREADS", "2");
    cmd
}

fn has_adapter() -> bool {
    let ok = renderer::GpuContext::new_headless(renderer::AdapterPreference::Cpu).is_ok();
    assert!(ok || std::env::var_os("CI").is_none(), "CI needs a GPU adapter (lavapipe)");
    ok
}

/// A folder holding `model.gltf`: one triangle whose material names `missing.png` (absent)
/// and `corrupt.png` (not a PNG).
fn model_folder(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("editor-import-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("model")).expect("create temp dir");
    std::fs::write(dir.join("model/corrupt.png"), b"\x89PNG but not really").expect("write");
    let json = r#"{"asset": {"version": "2.0"}, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "material": 0}]}],
        "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}, "normalTexture": {"index": 1}}],
        "textures": [{"source": 0}, {"source": 1}],
        "images": [{"uri": "missing.png"}, {"uri": "corrupt.png"}],
        "buffers": [{"uri": "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA",
                     "byteLength": 36}],
        "bufferViews": [{"buffer": 0, "byteLength": 36}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"}]}"#;
    std::fs::write(dir.join("model/model.gltf"), json).expect("write");
    dir
}

#[test]
fn skipped_textures_are_listed_in_the_summary() {
    if !has_adapter() {
        eprintln!("skipping: no GPU adapter");
        return;
    }
    let dir = model_folder("warnings");
    let out = editor()
        .arg("import")
        .arg(dir.join("model/model.gltf"))
        .arg("--into")
        .arg(dir.join("project"))
        .output()
        .expect("run editor");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains(" warnings:"), "{stdout}");
    for file in ["missing.png", "corrupt.png"] {
        assert!(stdout.lines().any(|l| l.contains("warning:") && l.contains(file)), "{file} not listed:\n{stdout}");
    }
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn the_memory_budget_flag_is_used_and_named_when_it_runs_out() {
    if !has_adapter() {
        eprintln!("skipping: no GPU adapter");
        return;
    }
    let dir = model_folder("budget");
    let out = editor()
        .arg("import")
        .arg(dir.join("model/model.gltf"))
        .arg("--into")
        .arg(dir.join("project"))
        .args(["--memory-budget", "1KiB"])
        .output()
        .expect("run editor");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(stderr.contains("budget of 1.0 KiB") && stderr.contains("--memory-budget"), "{stderr}");
    let bad = editor().args(["import", "x.gltf", "--into", "p", "--memory-budget", "lots"]).output().expect("run");
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("not a size"));
    let _ = std::fs::remove_dir_all(dir);
}
