//! Unit tests of glTF point and line primitives (modes 0 to 3): kept as point and line lists,
//! loops closed, strips unrolled, bad index counts repaired or refused, no triangle code run
//! on them, and their bytes counted by the import budget.

use super::{ImportLimits, ImportedScene, import_file};
use base64::Engine as _;
use glam::Vec3;
use renderer::Topology;

/// A document with one mesh of one primitive of `mode` over the four corners of a unit square
/// (no normals), with `indices` as u32 when given; imported with `limits`.
fn import_mode(name: &str, mode: u32, indices: Option<&[u32]>, limits: &ImportLimits) -> Result<ImportedScene, String> {
    let mut bytes: Vec<u8> =
        [0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 1.0, 0.0].iter().flat_map(|f| f.to_le_bytes()).collect();
    let mut views = vec![r#"{"buffer": 0, "byteLength": 48}"#.to_owned()];
    let mut accessors = vec![r#"{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3"}"#.to_owned()];
    let mut index_field = String::new();
    if let Some(indices) = indices {
        views.push(format!(r#"{{"buffer": 0, "byteOffset": 48, "byteLength": {}}}"#, indices.len() * 4));
        accessors.push(format!(
            r#"{{"bufferView": 1, "componentType": 5125, "count": {}, "type": "SCALAR"}}"#,
            indices.len()
        ));
        bytes.extend(indices.iter().flat_map(|i| i.to_le_bytes()));
        index_field = r#", "indices": 1"#.to_owned();
    }
    let data = base64::engine::general_purpose::STANDARD.encode(&bytes);
    let json = format!(
        r#"{{"asset": {{"version": "2.0"}}, "scenes": [{{"nodes": [0]}}], "nodes": [{{"mesh": 0}}],
        "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0}}, "mode": {mode}{index_field}}}]}}],
        "buffers": [{{"uri": "data:application/octet-stream;base64,{data}", "byteLength": {}}}],
        "bufferViews": [{}], "accessors": [{}]}}"#,
        bytes.len(),
        views.join(", "),
        accessors.join(", ")
    );
    let nanos = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_nanos());
    let dir = std::env::temp_dir().join(format!("ecs_bridge_modes_{name}_{}_{nanos}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("create temp dir");
    let path = dir.join(format!("{name}.gltf"));
    std::fs::write(&path, json).expect("write temp file");
    let result = import_file(&path, limits);
    let _ = std::fs::remove_dir_all(&dir);
    let scene = result.map_err(|e| e.to_string())?;
    for mesh in &scene.meshes {
        mesh.validate()?;
    }
    Ok(scene)
}

/// The one mesh's indices and its one section's topology.
fn imported(name: &str, mode: u32, indices: Option<&[u32]>) -> (ImportedScene, Vec<u32>, Topology) {
    let scene = import_mode(name, mode, indices, &ImportLimits::default()).expect("imports");
    let mesh = scene.meshes.first().expect("one mesh");
    assert_eq!(mesh.sections.len(), 1);
    let (indices, topology) = (mesh.indices.clone(), mesh.sections[0].topology);
    (scene, indices, topology)
}

#[test]
fn points_need_no_indices_and_keep_their_vertices() {
    let (scene, indices, topology) = imported("points", 0, None);
    assert_eq!(topology, Topology::Points);
    assert_eq!(indices, vec![0, 1, 2, 3]);
    let mesh = &scene.meshes[0];
    assert_eq!(mesh.positions.len(), 4, "points are not un-indexed");
    assert!(mesh.normals.iter().all(|n| *n == Vec3::ZERO), "no normal made up: {:?}", mesh.normals);
    assert!(!scene.warnings.iter().any(|w| w.contains("flat normals")), "{:?}", scene.warnings);
    let (_, indexed, _) = imported("points_indexed", 0, Some(&[3, 1]));
    assert_eq!(indexed, vec![3, 1]);
}

#[test]
fn lines_are_kept_as_lists() {
    let (scene, indices, topology) = imported("lines", 1, None);
    assert_eq!(topology, Topology::Lines);
    assert_eq!(indices, vec![0, 1, 2, 3]);
    assert_eq!(scene.meshes[0].positions.len(), 4);
    assert!(scene.meshes[0].tangents.iter().all(|t| t.is_finite() && t.truncate().length() > 0.5));
    let (_, indexed, _) = imported("lines_indexed", 1, Some(&[0, 3, 3, 2, 2, 1, 1, 0]));
    assert_eq!(indexed, vec![0, 3, 3, 2, 2, 1, 1, 0]);
}

#[test]
fn line_loops_close_back_to_the_first_vertex() {
    let (_, indices, topology) = imported("loop", 2, None);
    assert_eq!(topology, Topology::Lines);
    assert_eq!(indices, vec![0, 1, 1, 2, 2, 3, 3, 0]);
    let (_, indexed, _) = imported("loop_indexed", 2, Some(&[0, 3, 2, 1]));
    assert_eq!(indexed, vec![0, 3, 3, 2, 2, 1, 1, 0]);
}

#[test]
fn line_strips_become_lists() {
    let (_, indices, topology) = imported("strip", 3, None);
    assert_eq!(topology, Topology::Lines);
    assert_eq!(indices, vec![0, 1, 1, 2, 2, 3]);
    let (_, indexed, _) = imported("strip_indexed", 3, Some(&[0, 3, 2, 1, 0]));
    assert_eq!(indexed, vec![0, 3, 3, 2, 2, 1, 1, 0]);
}

#[test]
fn bad_index_counts_are_repaired_or_skipped_and_bad_indices_refused() {
    // An odd line list loses its last index, with a warning.
    let (scene, indices, _) = imported("odd_lines", 1, Some(&[0, 1, 2]));
    assert_eq!(indices, vec![0, 1]);
    assert!(scene.warnings.iter().any(|w| w.contains("odd index count")), "{:?}", scene.warnings);
    // A strip or loop of one index and a line list of one draw nothing: skipped, not an error.
    for (name, mode) in [("one_strip", 3), ("one_loop", 2), ("one_line", 1)] {
        let scene = import_mode(name, mode, Some(&[2]), &ImportLimits::default()).expect("imports");
        assert!(scene.meshes.is_empty(), "{name}: {:?}", scene.meshes);
        assert!(scene.warnings.iter().any(|w| w.contains("without a whole line")), "{name}: {:?}", scene.warnings);
    }
    // Out-of-range indices are errors for lines and points as for triangles.
    for (name, mode) in [("bad_points", 0), ("bad_lines", 1), ("bad_loop", 2)] {
        let error = import_mode(name, mode, Some(&[0, 9]), &ImportLimits::default()).expect_err("refused");
        assert!(error.contains("out of range"), "{name}: {error}");
    }
}

#[test]
fn the_memory_budget_counts_line_and_point_primitives() {
    // 4 positions of 12 bytes (read twice) and a strip's indices unrolled: a few hundred bytes,
    // over a budget of 64.
    let limits = ImportLimits { memory_budget_bytes: 64, ..ImportLimits::default() };
    for (name, mode) in [("budget_points", 0), ("budget_strip", 3)] {
        let error = import_mode(name, mode, None, &limits).expect_err("over budget");
        assert!(error.contains("budget") || error.contains("memory"), "{name}: {error}");
    }
}
