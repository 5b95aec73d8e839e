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
