//! The profiler on lavapipe: every pass reports a CPU time (and a GPU time where timestamps
//! are supported), the Chrome trace holds one event per pass per frame per lane, the
//! `editor profile` command writes a valid trace, and the panel exports one when clicked.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use editor::core::{CreateKind, Editor, EditorCommand};
use editor::gui::profiler::{ProfilerState, profiler_ui};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use renderer::graph::PassTiming;

/// A headless editor on the CPU adapter (see `renderer::headless::test_renderer`).
fn editor() -> Option<Editor> {
    renderer::headless::test_renderer(false).map(Editor::new)
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("editor-profiler-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// A few objects and a light, rendered for `frames` frames.
fn rendered(frames: usize) -> Option<Editor> {
    let mut ed = editor()?;
    for (kind, x) in [(CreateKind::Cube, -1.5), (CreateKind::Sphere, 0.0), (CreateKind::Plane, 1.5)] {
        ed.execute(EditorCommand::Create { kind, parent: None, position: Some([x, 0.0, 0.0]) }).expect("create");
    }
    ed.sync_now();
    ed.frame_all();
    // As in the viewport: the grid overlay on, and a click (GPU pick) in one frame.
    ed.renderer_mut().expect("a renderer").settings.grid = true;
    for i in 0..frames {
        if i == 1 {
            ed.renderer_mut().expect("a renderer").request_pick([80, 60]);
        }
        ed.frame((160, 120)).expect("frame");
    }
    ed.renderer_mut().expect("a renderer").wait_idle();
    Some(ed)
}

/// Checks the trace's structure; returns its complete events by (name, frame, tid).
fn check_trace(trace: &serde_json::Value) -> HashMap<(String, u64, u64), usize> {
    assert_eq!(trace["displayTimeUnit"], "ms");
    let events = trace["traceEvents"].as_array().expect("traceEvents is an array");
    let threads: Vec<u64> =
        events.iter().filter(|e| e["name"] == "thread_name").filter_map(|e| e["tid"].as_u64()).collect();
    assert_eq!(threads, [1, 2], "thread names for the CPU and GPU lanes");
    let mut counts = HashMap::new();
    for e in events.iter().filter(|e| e["ph"] == "X") {
        assert!(e["ts"].as_f64().is_some() && e["dur"].as_f64().is_some_and(|d| d >= 0.0), "{e}");
        assert_eq!(e["pid"], 1);
        let key = (
            e["name"].as_str().expect("name").to_owned(),
            e["args"]["frame"].as_u64().expect("frame arg"),
            e["tid"].as_u64().expect("tid"),
        );
        *counts.entry(key).or_insert(0) += 1;
    }
    counts
}

#[test]
fn every_pass_reports_cpu_and_gpu_times() {
    let Some(ed) = rendered(12) else { return };
    let frames = ed.renderer().expect("a renderer").pass_timings();
    assert!(frames.len() >= 8, "{} frames of timings", frames.len());
    let enabled: Vec<&str> =
        ed.renderer().expect("a renderer").passes().into_iter().filter(|p| p.1).map(|p| p.0).collect();
    for frame in frames {
        let names: Vec<&str> = frame.iter().map(|t| t.name).collect();
        let order: Vec<&str> = enabled.iter().copied().filter(|n| names.contains(n)).collect();
        assert_eq!(names, order, "passes that ran, in graph order");
        for t in frame {
            assert!(t.cpu_ms > 0.0, "{} has no CPU time", t.name);
            if ed.renderer().expect("a renderer").caps().timestamps {
                assert!(t.gpu_ms.is_some_and(|g| g > 0.0), "{} has no GPU time: {:?}", t.name, t.gpu_ms);
            }
        }
    }
    // Passes that run on demand (sky LUTs, IBL in the first frame, picking on a click) ran at
    // least once; the transparent pass runs only where something blends, and nothing does here.
    for name in enabled.into_iter().filter(|n| *n != "transparent") {
        assert!(frames.iter().flatten().any(|t| t.name == name), "{name} never reported a time");
    }
    let always = frames.back().expect("a frame");
    assert!(always.iter().any(|t| t.name == "gbuffer"));
}

#[test]
fn the_trace_has_one_event_per_pass_per_frame_per_lane() {
    let Some(ed) = rendered(10) else { return };
    let frames: Vec<Vec<PassTiming>> = ed.renderer().expect("a renderer").pass_timings().iter().cloned().collect();
    let text = serde_json::to_string(&editor::profile_trace::chrome_trace(&frames)).expect("serialize");
    let trace: serde_json::Value = serde_json::from_str(&text).expect("the trace parses as JSON");
    let counts = check_trace(&trace);
    let mut expected = 0;
    for (i, frame) in frames.iter().enumerate() {
        for t in frame {
            assert_eq!(counts.get(&(t.name.to_owned(), i as u64, 1)), Some(&1), "{} frame {i} CPU", t.name);
            let gpu = counts.get(&(t.name.to_owned(), i as u64, 2)).copied();
            assert_eq!(gpu, t.gpu_ms.map(|_| 1), "{} frame {i} GPU", t.name);
            expected += 1 + usize::from(t.gpu_ms.is_some());
        }
    }
    assert_eq!(counts.values().sum::<usize>(), expected, "no other complete events");
}

fn make_project(dir: &Path) {
    let Some(mut ed) = editor() else { return };
    ed.execute(EditorCommand::NewProject { path: dir.to_path_buf(), overwrite: false }).expect("new project");
    for kind in [CreateKind::Cube, CreateKind::Sphere, CreateKind::PointLight] {
        ed.execute(EditorCommand::Create { kind, parent: None, position: None }).expect("create");
    }
    ed.execute(EditorCommand::Save).expect("save");
}

#[test]
fn editor_profile_writes_a_trace() {
    let dir = temp_dir("cli");
    make_project(&dir);
    if !dir.join("project.ron").exists() {
        return; // no adapter (skipped above)
    }
    let out = dir.join("trace.json");
    let run = Command::new(env!("CARGO_BIN_EXE_editor"))
        .env("RENDERER_ADAPTER", "cpu")
        .args(["profile"])
        .arg(&dir)
        .args(["--frames", "15", "--size", "128x96", "--out"])
        .arg(&out)
        .output()
        .expect("run editor");
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(run.status.success(), "stdout: {stdout}\nstderr: {}", String::from_utf8_lossy(&run.stderr));
    assert!(stdout.contains("mean CPU/GPU ms per pass") && stdout.contains("cull"), "{stdout}");
    let trace: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).expect("trace file")).expect("valid JSON");
    let counts = check_trace(&trace);
    let frames: std::collections::HashSet<u64> = counts.keys().map(|k| k.1).collect();
    assert_eq!(frames.len(), 15, "15 frames in the trace");
    assert!(counts.values().all(|c| *c == 1));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn editor_profile_on_a_missing_project_fails_with_one_line() {
    let dir = temp_dir("missing");
    let run = Command::new(env!("CARGO_BIN_EXE_editor"))
        .env("RENDERER_ADAPTER", "cpu")
        .arg("profile")
        .arg(&dir)
        .args(["--out", "/tmp/never-written-trace.json"])
        .output()
        .expect("run editor");
    assert!(!run.status.success());
    let stderr = String::from_utf8_lossy(&run.stderr);
    let lines: Vec<&str> = stderr.lines().collect();
    assert_eq!(lines.len(), 1, "{stderr}");
    assert!(lines[0].starts_with("error:") && lines[0].contains("not a project folder"), "{stderr}");
}

#[test]
fn the_panel_exports_a_trace() {
    let Some(ed) = rendered(6) else { return };
    let dir = temp_dir("panel");
    let path = dir.join("nested").join("trace.json");
    let mut state = ProfilerState::default();
    state.trace_path = path.display().to_string();
    let mut h = Harness::builder().with_size([900.0, 700.0]).build_ui_state(
        |ui, s: &mut (Editor, ProfilerState)| {
            profiler_ui(ui, &mut s.0, &mut s.1);
        },
        (ed, state),
    );
    h.run();
    assert!(h.state().1.wants_live_frames(), "shown and not paused: the viewport renders continuously");
    h.get_by_label("⏸ Pause").click();
    h.run();
    assert!(!h.state().1.wants_live_frames());
    h.get_by_label("Export trace").click();
    h.run();
    let text = std::fs::read_to_string(&path).expect("the panel wrote the trace");
    check_trace(&serde_json::from_str(&text).expect("valid JSON"));
    let _ = std::fs::remove_dir_all(&dir);
}
