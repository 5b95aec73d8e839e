//! Keeps `editor bench-import` working on a small generated model: it must import what it
//! wrote (the command checks meshes, vertices, triangles and textures itself) and report
//! sizes and rates that add up.

use std::process::Command;

#[test]
fn bench_import_runs_on_a_small_generated_model() {
    let dir = std::env::temp_dir().join(format!("editor-bench-import-test-{}", std::process::id()));
    let json = dir.with_extension("json");
    let output = Command::new(env!("CARGO_BIN_EXE_editor"))
        .args(["bench-import", "--geometry-mb", "1.5", "--textures", "4", "--texture-size", "64", "--runs", "2"])
        .arg("--json")
        .arg(&json)
        .output()
        .expect("run editor bench-import");
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(stdout.contains("MB/s"), "a human line: {stdout}");
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).expect("json written")).expect("json parses");
    let number = |key: &str| r[key].as_f64().unwrap_or_else(|| panic!("{key} in {r}"));
    assert!(number("geometry_file_mb") >= 1.5 && number("geometry_file_mb") < 3.0, "{r}");
    assert!(number("file_mb") > number("geometry_file_mb") + number("image_file_mb") - 1e-9, "{r}");
    assert!(number("meshes") >= 2.0 && number("vertices") > 1000.0, "{r}");
    assert_eq!(number("textures"), 4.0);
    assert!(number("threads") >= 1.0);
    for key in ["geometry_s", "image_decode_s", "total_s", "geometry_mb_per_s", "image_mb_per_s"] {
        assert!(number(key) > 0.0, "{key} in {r}");
    }
    assert!(number("geometry_s") + number("image_decode_s") <= number("total_s") * 1.01, "parts of the total: {r}");
    assert!(r["warnings"].as_array().is_some_and(Vec::is_empty), "the generated file is clean: {r}");
    let _ = std::fs::remove_file(json);
}
