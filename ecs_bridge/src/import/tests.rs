//! Unit tests of glTF features on small documents written to a temp folder: embedded
//! buffers, strips, skipped points, materials, lights, cameras, hierarchies and cycles.

use super::{ImportLimits, ImportedScene, import_file};

/// Writes `text` to a fresh temp folder, imports it and checks the meshes are valid.
fn import_text(name: &str, text: &str) -> ImportedScene {
    let nanos = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_nanos());
    let dir = std::env::temp_dir().join(format!("ecs_bridge_unit_{name}_{}_{nanos}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("create temp dir");
    let path = dir.join(name);
    std::fs::write(&path, text).expect("write temp file");
    let result = import_file(&path, &ImportLimits::default());
    let _ = std::fs::remove_dir_all(&dir);
    let scene = result.expect("the document imports");
    for mesh in &scene.meshes {
        mesh.validate().expect("a valid mesh");
    }
    scene
}

#[test]
fn embedded_gltf_features_are_imported() {
    use base64::Engine as _;
    // Four vertices as a strip (two triangles), no normals: flat normals and tangents are made.
    let positions: Vec<u8> =
        [0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 1.0, 1.0, 0.0].iter().flat_map(|f| f.to_le_bytes()).collect();
    let data = base64::engine::general_purpose::STANDARD.encode(&positions);
    let json = format!(
        r#"{{"asset": {{"version": "2.0"}},
        "extensionsUsed": ["KHR_lights_punctual", "KHR_materials_emissive_strength", "EXT_unknown"],
        "extensions": {{"KHR_lights_punctual": {{"lights": [{{"type": "point", "intensity": 100}},
            {{"type": "spot", "intensity": 5, "range": 7, "spot": {{"outerConeAngle": 0.5}}}}]}}}},
        "scenes": [{{"nodes": [0]}}],
        "nodes": [{{"mesh": 0, "children": [1, 2]}}, {{"extensions": {{"KHR_lights_punctual": {{"light": 0}}}}}},
                  {{"camera": 0, "translation": [0, 0, 5]}}],
        "cameras": [{{"type": "perspective", "perspective": {{"yfov": 0.7, "znear": 0.1}}}}],
        "materials": [{{"alphaMode": "MASK", "alphaCutoff": 0.3, "doubleSided": true, "emissiveFactor": [1, 0, 0],
            "extensions": {{"KHR_materials_emissive_strength": {{"emissiveStrength": 4}}}}}}],
        "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0}}, "mode": 5, "material": 0}},
                                   {{"attributes": {{"POSITION": 0}}, "mode": 0}}]}}],
        "buffers": [{{"uri": "data:application/octet-stream;base64,{data}", "byteLength": 48}}],
        "bufferViews": [{{"buffer": 0, "byteLength": 48}}],
        "accessors": [{{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3"}}]}}"#
    );
    let scene = import_text("features.gltf", &json);
    let mesh = scene.meshes.first().expect("one mesh");
    assert_eq!(mesh.sections.len(), 1, "the points primitive is skipped");
    assert_eq!(mesh.indices.len(), 6);
    assert!(mesh.normals.iter().all(|n| (n.z.abs() - 1.0).abs() < 1e-5), "{:?}", mesh.normals);
    assert!(scene.warnings.iter().any(|w| w.contains("EXT_unknown")));
    assert!(scene.warnings.iter().any(|w| w.contains("point and line")));
    let material = &scene.materials.first().expect("a material").desc;
    assert_eq!(material.alpha_mode, renderer::AlphaMode::Mask { cutoff: 0.3 });
    assert!(material.double_sided && (material.emissive_strength - 4.0).abs() < 1e-6);
    assert_eq!(scene.nodes.len(), 3);
    let light = scene.nodes.iter().find_map(|n| n.light).expect("a light");
    match light.kind {
        renderer::LightKind::Point { intensity_cd, range_m } => {
            assert!((intensity_cd - 100.0).abs() < 1e-4);
            assert!((range_m - 100.0).abs() < 1e-3, "sqrt(100 / 0.01) = 100 m, got {range_m}");
        }
        other => panic!("expected a point light, got {other:?}"),
    }
    let camera = scene.nodes.iter().find_map(|n| n.camera).expect("a camera");
    assert!((camera.yfov_rad - 0.7).abs() < 1e-6 && camera.zfar.is_none());
    assert_eq!(scene.nodes.first().map(|n| n.materials.clone()), Some(vec![Some(0)]));
}

#[test]
fn deep_and_wide_hierarchies_and_cycles() {
    // A chain 2000 deep plus 1000 children of the root: iterative, parents first.
    let depth = 2000;
    let mut nodes: Vec<String> =
        (0..depth)
            .map(|i| {
                if i + 1 < depth { format!(r#"{{"name": "n{i}", "children": [{}]}}"#, i + 1) } else { "{}".to_owned() }
            })
            .collect();
    let wide: Vec<String> = (depth..depth + 1000).map(|i| i.to_string()).collect();
    if let Some(first) = nodes.first_mut() {
        *first = format!(r#"{{"name": "n0", "children": [1, {}]}}"#, wide.join(","));
    }
    nodes.extend((0..1000).map(|i| format!(r#"{{"translation": [{i}, 0, 0]}}"#)));
    let json =
        format!(r#"{{"asset": {{"version": "2.0"}}, "scenes": [{{"nodes": [0]}}], "nodes": [{}]}}"#, nodes.join(","));
    let scene = import_text("many.gltf", &json);
    assert_eq!(scene.nodes.len(), depth + 1000);
    assert_eq!(scene.nodes.iter().filter(|n| n.parent == Some(0)).count(), 1001);

    // 0 -> 1 -> 0 and a node that is its own child: no hang, a warning.
    let cycle = r#"{"asset": {"version": "2.0"}, "nodes": [{"children": [1]}, {"children": [0]}, {"children": [2]}]}"#;
    let scene = import_text("cycle.gltf", cycle);
    assert!(scene.nodes.len() <= 3);
    assert!(scene.warnings.iter().any(|w| w.contains("own child")), "{:?}", scene.warnings);
}
