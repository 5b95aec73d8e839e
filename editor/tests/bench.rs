//! Keeps `editor bench` working on a tiny case, and checks through it what the design
//! promises: a steady frame uploads nothing and the sync visits no entity.

use std::process::Command;

#[test]
fn bench_runs_a_tiny_case_and_steady_frames_upload_nothing() {
    if renderer::GpuContext::new_headless(renderer::AdapterPreference::Cpu).is_err() {
        assert!(std::env::var_os("CI").is_none(), "CI needs a GPU adapter (lavapipe)");
        eprintln!("skipping: no GPU adapter");
        return;
    }
    let json = std::env::temp_dir().join(format!("editor-bench-{}.json", std::process::id()));
    let output = Command::new(env!("CARGO_BIN_EXE_editor"))
        .args(["bench", "--objects", "1000", "--moving", "0,10", "--frames", "5", "--warmup", "1", "--warmup-ms", "0"])
        .args(["--size", "64x36"])
        .args(["--path", "both", "--json"])
        .arg(&json)
        .env("RENDERER_ADAPTER", "cpu")
        .output()
        .expect("run editor bench");
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    let reports: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).expect("json written")).expect("json parses");
    let cases = reports.as_array().expect("a list of cases");
    assert_eq!(cases.len(), 4, "2 moving counts x 2 paths");
    for case in cases {
        let moving = case["moving"].as_u64().expect("moving");
        let uploaded = case["bytes_uploaded_median"].as_u64().expect("bytes");
        assert!(case["visible_instances"].as_u64().expect("visible") > 0, "{case}");
        if case["path"] == "gpu" {
            if moving == 0 {
                assert_eq!(uploaded, 0, "a steady GPU-driven frame uploads nothing");
                assert!(case["sync"]["median_ms"].as_f64().expect("sync") < 0.05, "an idle sync does no work");
            } else {
                assert_eq!(uploaded, moving * 128, "moved objects upload one instance each");
            }
        }
    }
    let _ = std::fs::remove_file(json);
}
