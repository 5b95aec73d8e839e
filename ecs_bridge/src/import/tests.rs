//! Unit tests of glTF features on small documents written to a temp folder: embedded
//! buffers, strips, points, materials, lights, cameras, hierarchies and cycles.

use super::{ImportLimits, ImportedScene, import_file};
use glam::Vec2;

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
    assert_eq!(mesh.sections.len(), 2, "the points primitive is kept");
    assert_eq!(mesh.sections[1].topology, renderer::Topology::Points);
    assert_eq!(mesh.indices.len(), 6 + 4);
    let (triangles, points) = mesh.normals.split_at(6);
    assert!(triangles.iter().all(|n| (n.z.abs() - 1.0).abs() < 1e-5), "{:?}", mesh.normals);
    assert!(points.iter().all(|n| *n == glam::Vec3::ZERO), "points keep no normal: {points:?}");
    assert!(scene.warnings.iter().any(|w| w.contains("EXT_unknown")));
    assert!(!scene.warnings.iter().any(|w| w.contains("point and line")));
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
    match camera.projection {
        crate::CameraProjection::Perspective { yfov_rad, zfar_m, .. } => {
            assert!((yfov_rad - 0.7).abs() < 1e-6 && zfar_m.is_none());
        }
        other => panic!("expected a perspective camera, got {other:?}"),
    }
    let materials = scene.nodes.first().map(|n| n.materials.clone()).unwrap_or_default();
    assert_eq!((materials.len(), materials.first()), (2, Some(&Some(0))), "one per section");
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

/// A 2x2 PNG of one colour as a data URI.
fn png_data_uri(rgba: [u8; 4]) -> String {
    use base64::Engine as _;
    let image = image::RgbaImage::from_pixel(2, 2, image::Rgba(rgba));
    let mut bytes = std::io::Cursor::new(Vec::new());
    image.write_to(&mut bytes, image::ImageFormat::Png).expect("encode png");
    format!("data:image/png;base64,{}", base64::engine::general_purpose::STANDARD.encode(bytes.into_inner()))
}

/// One triangle with TEXCOORD_0 and a different TEXCOORD_1 and `material` (a JSON object)
/// over textures 0 (white) and 1 (black, glossiness 0.5).
fn two_uv_set_document(material: &str) -> String {
    use base64::Engine as _;
    let floats: Vec<f32> = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0] // positions
        .into_iter()
        .chain([0.0, 0.0, 1.0, 0.0, 0.0, 1.0]) // uv0
        .chain([0.5, 0.5, 1.0, 0.5, 0.5, 1.0]) // uv1
        .collect();
    let bytes: Vec<u8> = floats.iter().flat_map(|f| f.to_le_bytes()).collect();
    let data = base64::engine::general_purpose::STANDARD.encode(&bytes);
    format!(
        r#"{{"asset": {{"version": "2.0"}}, "extensionsUsed": ["KHR_materials_pbrSpecularGlossiness", "KHR_texture_transform"],
        "scenes": [{{"nodes": [0]}}], "nodes": [{{"mesh": 0}}],
        "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0, "TEXCOORD_0": 1, "TEXCOORD_1": 2}}, "material": 0}}]}}],
        "materials": [{material}],
        "textures": [{{"source": 0}}, {{"source": 1}}],
        "images": [{{"uri": "{white}"}}, {{"uri": "{black}"}}],
        "buffers": [{{"uri": "data:application/octet-stream;base64,{data}", "byteLength": {len}}}],
        "bufferViews": [{{"buffer": 0, "byteLength": 36}}, {{"buffer": 0, "byteOffset": 36, "byteLength": 24}},
                        {{"buffer": 0, "byteOffset": 60, "byteLength": 24}}],
        "accessors": [{{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]}},
                      {{"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC2"}},
                      {{"bufferView": 2, "componentType": 5126, "count": 3, "type": "VEC2"}}]}}"#,
        white = png_data_uri([255, 255, 255, 255]),
        black = png_data_uri([0, 0, 0, 128]),
        len = bytes.len(),
    )
}

#[test]
fn specular_glossiness_converts_factors_and_ignores_the_fallback() {
    // A dielectric: black specular, half-grey diffuse, glossiness 0.25; the metallic-roughness
    // block is only a fallback and must not be used.
    let material = r#"{"pbrMetallicRoughness": {"baseColorTexture": {"index": 1}, "metallicFactor": 1},
        "extensions": {"KHR_materials_pbrSpecularGlossiness":
            {"diffuseFactor": [0.5, 0.5, 0.5, 0.8], "specularFactor": [0, 0, 0], "glossinessFactor": 0.25}}}"#;
    let scene = import_text("sg_factors.gltf", &two_uv_set_document(material));
    let m = &scene.materials[0];
    assert_eq!(m.desc.metallic, 0.0);
    assert!((m.desc.roughness - 0.75).abs() < 1e-6);
    assert!((m.desc.base_color.x - 0.5 / 0.96).abs() < 1e-5 && (m.desc.base_color.w - 0.8).abs() < 1e-6);
    assert!(m.base_color_texture.is_none() && m.metallic_roughness_texture.is_none(), "the fallback texture is unused");
}

#[test]
fn specular_glossiness_textures_are_baked_with_their_uv_set_and_transform() {
    let material = r#"{"extensions": {"KHR_materials_pbrSpecularGlossiness": {
        "diffuseTexture": {"index": 0, "texCoord": 1,
            "extensions": {"KHR_texture_transform": {"offset": [0.5, 0], "scale": [2, 2]}}},
        "specularGlossinessTexture": {"index": 1, "texCoord": 1,
            "extensions": {"KHR_texture_transform": {"offset": [0.5, 0], "scale": [2, 2]}}}}}}"#;
    let scene = import_text("sg_textures.gltf", &two_uv_set_document(material));
    let m = &scene.materials[0];
    let base = m.base_color_texture.as_ref().expect("a baked base colour");
    let metal_rough = m.metallic_roughness_texture.as_ref().expect("a baked metallic-roughness");
    for r in [base, metal_rough] {
        assert_eq!(r.tex_coord, 1, "the textures' own UV set");
        assert_eq!((r.transform.offset.x, r.transform.scale.x), (0.5, 2.0), "their KHR_texture_transform");
    }
    let texel = |i: usize| scene.textures[i].rgba8[..4].to_vec();
    // White diffuse, black specular: a dielectric of base 1/0.96 (clamped to 1); glossiness 0.5.
    assert_eq!(texel(base.texture), [255, 255, 255, 255]);
    assert_eq!(texel(metal_rough.texture), [0, 127, 0, 255]);
    assert_eq!((m.desc.metallic, m.desc.roughness), (1.0, 1.0), "the factors are in the texels");
    assert_eq!(scene.textures.len(), 2, "the bake's inputs are not kept beside its outputs");

    // Different UV sets cannot share one baked texture: the specular-glossiness texture is
    // left out with a warning, its factors (white specular, gloss 1: a smooth metal) stand in.
    let mixed = material.replacen(r#""texCoord": 1,"#, r#""texCoord": 0,"#, 1);
    let scene = import_text("sg_mixed.gltf", &two_uv_set_document(&mixed));
    assert!(scene.warnings.iter().any(|w| w.contains("different UV sets")), "{:?}", scene.warnings);
    let m = &scene.materials[0];
    let metal_rough = m.metallic_roughness_texture.as_ref().expect("baked from the factors");
    assert_eq!(scene.textures[metal_rough.texture].rgba8[..4], [0, 0, 255, 255]);
}

#[test]
fn each_texture_reads_its_own_uv_set_and_meshes_keep_both() {
    // Base colour on set 1, the normal map on set 0 through its transform's override (1 -> 0).
    let material = r#"{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0, "texCoord": 1}},
        "normalTexture": {"index": 1, "texCoord": 1, "extensions": {"KHR_texture_transform": {"texCoord": 0}}}}"#;
    let scene = import_text("two_sets.gltf", &two_uv_set_document(material));
    assert!(scene.warnings.iter().all(|w| !w.contains("UV set")), "{:?}", scene.warnings);
    let m = &scene.materials[0];
    assert_eq!(m.base_color_texture.as_ref().map(|t| t.tex_coord), Some(1));
    assert_eq!(m.normal_texture.as_ref().map(|t| t.tex_coord), Some(0), "the transform's override");
    let mesh = &scene.meshes[0];
    assert_eq!(mesh.uv0, [Vec2::new(0.0, 0.0), Vec2::new(1.0, 0.0), Vec2::new(0.0, 1.0)]);
    assert_eq!(mesh.uv1, [Vec2::new(0.5, 0.5), Vec2::new(1.0, 0.5), Vec2::new(0.5, 1.0)]);
}

#[test]
fn a_texture_on_a_third_uv_set_reads_the_first_with_a_warning() {
    let material = r#"{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0, "texCoord": 2}}}"#;
    let scene = import_text("third_set.gltf", &two_uv_set_document(material));
    assert!(scene.warnings.iter().any(|w| w.contains("TEXCOORD_2")), "{:?}", scene.warnings);
    assert_eq!(scene.materials[0].base_color_texture.as_ref().map(|t| t.tex_coord), Some(0));
}

#[test]
fn khr_materials_unlit_marks_the_material_and_is_accepted_when_required() {
    let material = r#"{"pbrMetallicRoughness": {"baseColorFactor": [0.2, 0.4, 0.6, 1]},
        "extensions": {"KHR_materials_unlit": {}}}"#;
    let document = two_uv_set_document(material).replacen(
        r#""extensionsUsed": ["#,
        r#""extensionsRequired": ["KHR_materials_unlit"], "extensionsUsed": ["KHR_materials_unlit", "#,
        1,
    );
    let scene = import_text("unlit.gltf", &document);
    assert!(scene.materials[0].desc.unlit);
    assert!((scene.materials[0].desc.base_color.y - 0.4).abs() < 1e-6);
    let lit = import_text("lit.gltf", &two_uv_set_document(r#"{"pbrMetallicRoughness": {}}"#));
    assert!(!lit.materials[0].desc.unlit);
}

#[test]
fn invalid_camera_values_are_replaced_and_named_in_warnings() {
    use crate::CameraProjection;
    // glTF-Validator's camera cases: zero and negative magnitudes, zfar before znear.
    let json = r#"{"asset": {"version": "2.0"}, "scenes": [{"nodes": [0, 1, 2, 3]}], "scene": 0,
        "nodes": [{"camera": 0}, {"camera": 1}, {"camera": 2}, {"camera": 3}],
        "cameras": [
            {"type": "orthographic", "orthographic": {"xmag": 0, "ymag": -2, "znear": 1, "zfar": 2}},
            {"type": "orthographic", "orthographic": {"xmag": 1, "ymag": 1, "znear": 10, "zfar": 1}},
            {"name": "Bad lens", "type": "perspective", "perspective": {"yfov": 0, "znear": -1, "zfar": 0.001, "aspectRatio": 0}},
            {"type": "orthographic"}
        ]}"#;
    let scene = import_text("bad_cameras.gltf", json);
    let cameras: Vec<_> = scene.nodes.iter().map(|n| n.camera.map(|c| (c.projection, c.znear_m))).collect();
    assert_eq!(cameras[0], Some((CameraProjection::Orthographic { xmag_m: 1.0, ymag_m: 2.0, zfar_m: 2.0 }, 1.0)));
    let far = 10.0 + renderer::ORTHOGRAPHIC_DEFAULT_DEPTH_M;
    assert_eq!(cameras[1], Some((CameraProjection::Orthographic { xmag_m: 1.0, ymag_m: 1.0, zfar_m: far }, 10.0)));
    let yfov_rad = std::f32::consts::FRAC_PI_4;
    let lens = CameraProjection::Perspective { yfov_rad, aspect_ratio: None, zfar_m: None };
    assert_eq!(cameras[2], Some((lens, 0.01)), "defaults for every invalid value");
    assert_eq!(cameras[3], None, "no orthographic object: no camera");
    let w = &scene.warnings;
    let has = |s: &str| w.iter().any(|x| x.contains(s));
    assert!(has("camera 0 has an invalid xmag (0); 1 m is used"), "{w:?}");
    assert!(has("camera 0 has a negative ymag (-2); its magnitude is used"), "{w:?}");
    assert!(has("camera 1 has a zfar (1) not beyond znear (10)"), "{w:?}");
    for what in [
        "an invalid yfov (0)",
        "an invalid znear (-1)",
        "a zfar (0.001) not beyond znear (0.01)",
        "an invalid aspectRatio (0)",
    ] {
        assert!(has(&format!("camera 2 ('Bad lens') has {what}")), "{what}: {w:?}");
    }
    assert!(has("camera 3 has no valid type with its projection"), "{w:?}");
}
