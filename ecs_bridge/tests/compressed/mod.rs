//! Compressed glTF content (part of `import_corpus`): EXT_meshopt_compression models compared
//! with their uncompressed originals, corrupt and oversized compressed views, fallback buffers
//! that do not exist, and EXT_texture_webp textures compared with the PNG they were made from;
//! beside them the KHR_materials_unlit model made by the same tool. The models are in `tests/data/` (see its README for how each was made).

use std::path::PathBuf;

use ecs_bridge::import::{ImportError, ImportLimits, ImportedScene, import_file};
use glam::{Mat3, Mat4, Vec2, Vec3};
use gltf::json::Value;

use super::{TempDir, expect_err, glb, import_ok, testdata};

mod draco;

fn data(name: &str) -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data")).join(name)
}

fn box_textured() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../assets/models/BoxTextured/BoxTextured.glb"))
}

/// A GLB's JSON and binary chunk.
fn split_glb(bytes: &[u8]) -> (Value, Vec<u8>) {
    let word = |at: usize| u32::from_le_bytes(bytes[at..at + 4].try_into().expect("4 bytes")) as usize;
    let json_len = word(12);
    let json = gltf::json::deserialize::from_slice(&bytes[20..20 + json_len]).expect("GLB JSON");
    let bin_at = 20 + json_len;
    let bin = if bin_at < bytes.len() { bytes[bin_at + 8..bin_at + 8 + word(bin_at)].to_vec() } else { Vec::new() };
    (json, bin)
}

fn to_glb(json: &Value, bin: &[u8]) -> Vec<u8> {
    glb(&gltf::json::serialize::to_string(json).expect("JSON"), bin)
}

/// Every vertex of every mesh node in world space (position, unit normal, uv) and the
/// triangles over them.
struct WorldMesh {
    vertices: Vec<(Vec3, Vec3, Vec2)>,
    triangles: Vec<[usize; 3]>,
}

fn world_mesh(scene: &ImportedScene) -> WorldMesh {
    let mut world: Vec<Mat4> = Vec::with_capacity(scene.nodes.len());
    let mut out = WorldMesh { vertices: Vec::new(), triangles: Vec::new() };
    for node in &scene.nodes {
        let local = Mat4::from_scale_rotation_translation(node.scale, node.rotation, node.translation);
        let parent = node.parent.map_or(Mat4::IDENTITY, |p| world[p]);
        world.push(parent * local);
        let Some(mesh) = node.mesh.map(|m| &scene.meshes[m]) else { continue };
        let world_from_local = *world.last().expect("just pushed");
        let normal_matrix = Mat3::from_mat4(world_from_local).inverse().transpose();
        let base = out.vertices.len();
        for i in 0..mesh.positions.len() {
            out.vertices.push((
                world_from_local.transform_point3(mesh.positions[i]),
                (normal_matrix * mesh.normals[i]).normalize(),
                mesh.uv0[i],
            ));
        }
        for t in mesh.indices.chunks_exact(3) {
            out.triangles.push([base + t[0] as usize, base + t[1] as usize, base + t[2] as usize]);
        }
    }
    out
}

/// Asserts that `compressed` has `original`'s vertices (within the quantization tolerances:
/// `position_tol` as a fraction of the model's size, `normal_tol` and `uv_tol` absolute) and
/// the same triangles with the same winding, whatever the order of vertices and triangles.
fn assert_same_geometry(original: &ImportedScene, compressed: &ImportedScene, normal_tol: f32, uv_tol: f32) {
    let (a, b) = (world_mesh(original), world_mesh(compressed));
    assert_eq!(a.vertices.len(), b.vertices.len(), "vertex count");
    assert_eq!(a.triangles.len(), b.triangles.len(), "triangle count");
    let (min, max) =
        a.vertices.iter().fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(lo, hi), v| (lo.min(v.0), hi.max(v.0)));
    // 14-bit positions: an error of 1/16384 of the bounds per axis; a margin on top.
    let position_tol = (max - min).length() * 4e-4;
    let close = |x: &(Vec3, Vec3, Vec2), y: &(Vec3, Vec3, Vec2)| {
        x.0.distance(y.0) <= position_tol && x.1.distance(y.1) <= normal_tol && x.2.distance(y.2) <= uv_tol
    };
    // Vertices equal within the tolerance share the first one's id, in both meshes.
    let canonical: Vec<usize> =
        a.vertices.iter().enumerate().map(|(j, v)| (0..=j).find(|&k| close(&a.vertices[k], v)).unwrap_or(j)).collect();
    let mut worst = (0.0_f32, 0.0_f32, 0.0_f32);
    let matched: Vec<usize> = b
        .vertices
        .iter()
        .map(|v| {
            let j = a.vertices.iter().position(|o| close(o, v)).unwrap_or_else(|| {
                panic!("compressed vertex {v:?} has no original within {position_tol}/{normal_tol}/{uv_tol}")
            });
            let o = &a.vertices[j];
            worst = (worst.0.max(o.0.distance(v.0)), worst.1.max(o.1.distance(v.1)), worst.2.max(o.2.distance(v.2)));
            canonical[j]
        })
        .collect();
    println!(
        "largest differences: position {} normal {} uv {} (position tolerance {position_tol})",
        worst.0, worst.1, worst.2
    );
    // A triangle as its canonical ids, rotated to start at the smallest (winding kept).
    let key = |t: [usize; 3]| {
        let r = (0..3).min_by_key(|&i| t[i]).unwrap_or(0);
        [t[r], t[(r + 1) % 3], t[(r + 2) % 3]]
    };
    let mut original_triangles: Vec<_> = a.triangles.iter().map(|t| key(t.map(|i| canonical[i]))).collect();
    let mut compressed_triangles: Vec<_> = b.triangles.iter().map(|t| key(t.map(|i| matched[i]))).collect();
    original_triangles.sort_unstable();
    compressed_triangles.sort_unstable();
    assert!(original_triangles == compressed_triangles, "the triangles differ");
}

#[test]
fn meshopt_models_match_their_uncompressed_originals() {
    let original = import_ok(&box_textured());
    for name in ["box_meshopt_high.glb", "box_meshopt_medium.glb"] {
        let compressed = import_ok(&data(name));
        println!("{name}: warnings {:?}, {:?}", compressed.warnings, compressed.stats.total_time);
        assert!(compressed.warnings.iter().all(|w| !w.contains("extension")), "{:?}", compressed.warnings);
        // BoxTextured's normals are axis-aligned: 8-bit octahedral normals hit them exactly enough.
        assert_same_geometry(&original, &compressed, 0.01, 1e-6);
        assert_eq!(compressed.textures.len(), 1);
        assert_eq!(compressed.textures[0].rgba8, original.textures[0].rgba8, "{name}: the texture is untouched");
    }
    let Some(testdata) = testdata() else { return };
    let duck = import_ok(&testdata.join("models/gltf/Duck.glb"));
    let compressed = import_ok(&data("duck_meshopt_high.glb"));
    println!(
        "Duck.glb import {:?} (geometry {:?}); meshopt {:?} (buffers and decoding {:?}, geometry {:?})",
        duck.stats.total_time,
        duck.stats.geometry_time,
        compressed.stats.total_time,
        compressed.stats.buffer_load_time,
        compressed.stats.geometry_time
    );
    // 8-bit octahedral normals (OCTAHEDRAL filter) and 12-bit uvs.
    assert_same_geometry(&duck, &compressed, 0.02, 5e-4);
}

/// The compressed views of a GLB made by gltf-transform, as (view index, extension object).
fn compressed_views(json: &Value) -> Vec<(usize, Value)> {
    let views = json["bufferViews"].as_array().expect("bufferViews");
    let with = views
        .iter()
        .enumerate()
        .filter_map(|(i, v)| Some((i, v["extensions"].get("EXT_meshopt_compression")?.clone())));
    with.collect()
}

#[test]
fn meshopt_fallback_buffers_are_never_required() {
    let bytes = std::fs::read(data("box_meshopt_high.glb")).expect("read the model");
    let (mut json, bin) = split_glb(&bytes);
    let fallback = &json["buffers"][1];
    assert_eq!(fallback["extensions"]["EXT_meshopt_compression"]["fallback"], Value::Bool(true));
    assert!(fallback.get("uri").is_none(), "the fallback buffer has no data: {fallback}");
    let scene = import_ok(&data("box_meshopt_high.glb"));
    assert_eq!(scene.files_read.len(), 1, "{:?}", scene.files_read);

    // As a .gltf whose fallback buffer names a file that does not exist: it is not read.
    let dir = TempDir::new("meshopt_fallback");
    dir.write("box.bin", &bin);
    json["buffers"][0]["uri"] = Value::from("box.bin");
    json["buffers"][1]["uri"] = Value::from("missing-fallback.bin");
    let text = gltf::json::serialize::to_string(&json).expect("JSON");
    let model = dir.write("box.gltf", text.as_bytes());
    let separate = import_ok(&model);
    assert_eq!(separate.meshes[0].positions, scene.meshes[0].positions);
    assert!(separate.files_read.iter().all(|f| !f.ends_with("missing-fallback.bin")), "{:?}", separate.files_read);

    // A view without the extension that reads the fallback buffer does need it: a clear error.
    json["bufferViews"][2]["extensions"] = Value::Null;
    let text = gltf::json::serialize::to_string(&json).expect("JSON");
    expect_err(&dir.write("plain.gltf", text.as_bytes()), "missing-fallback.bin");
}

#[test]
fn corrupt_and_oversized_meshopt_data_are_clear_errors() {
    let dir = TempDir::new("meshopt_corrupt");
    let bytes = std::fs::read(data("box_meshopt_high.glb")).expect("read the model");
    let (json, bin) = split_glb(&bytes);
    let views = compressed_views(&json);
    assert_eq!(views.len(), 4, "indices, normals, uvs, positions");
    let range = |ext: &Value| {
        let offset = ext["byteOffset"].as_u64().unwrap_or(0) as usize;
        offset..offset + ext["byteLength"].as_u64().expect("byteLength") as usize
    };
    // A wrong header byte in each compressed view: an error naming the file and that view.
    for (index, ext) in &views {
        let mut corrupt = bin.clone();
        corrupt[range(ext).start] ^= 0x5a;
        let path = dir.write(&format!("header_{index}.glb"), &to_glb(&json, &corrupt));
        let e = expect_err(&path, &format!("buffer view {index} (EXT_meshopt_compression"));
        assert!(e.to_string().contains("corrupt"), "{e}");
        assert!(matches!(e, ImportError::Malformed { .. }), "{e}");
    }
    // Bytes flipped anywhere in the compressed data: an error or garbage geometry, never a
    // panic, a hang or an invalid mesh (import_ok's checks run on what imports).
    let mut flipped_errors = 0;
    for (index, ext) in &views {
        for at in range(ext).step_by(3) {
            let mut corrupt = bin.clone();
            corrupt[at] = !corrupt[at];
            let path = dir.write("flipped.glb", &to_glb(&json, &corrupt));
            match import_file(&path, &ImportLimits::default()) {
                Ok(scene) => scene.meshes.iter().for_each(|m| m.validate().expect("a valid mesh")),
                Err(e) => {
                    assert!(e.to_string().contains("flipped.glb"), "view {index} byte {at}: {e}");
                    flipped_errors += 1;
                }
            }
        }
    }
    println!("{flipped_errors} flipped bytes gave errors");
    // Compressed bytes cut short (byteLength past the buffer) and a count that does not match
    // the data.
    let edited = |view: usize, key: &str, value: u64| {
        let mut json = json.clone();
        json["bufferViews"][view]["extensions"]["EXT_meshopt_compression"][key] = Value::from(value);
        to_glb(&json, &bin)
    };
    let (positions, ext) = views.last().expect("a view").clone();
    expect_err(&dir.write("past_end.glb", &edited(positions, "byteLength", bin.len() as u64)), "outside buffer 0");
    expect_err(&dir.write("short_count.glb", &edited(positions, "count", 3)), "corrupt");
    assert_eq!(ext["mode"], Value::from("ATTRIBUTES"));
    // A huge count is refused before anything is allocated: over the element limit, or (with
    // a count under it) over the memory budget.
    let e = expect_err(&dir.write("huge.glb", &edited(positions, "count", 4_000_000_000)), "4000000000");
    assert!(matches!(e, ImportError::LimitExceeded { .. }), "{e}");
    let mut json_big = json.clone();
    let ext_big = &mut json_big["bufferViews"][positions]["extensions"]["EXT_meshopt_compression"];
    ext_big["count"] = Value::from(40_000_000);
    ext_big["byteStride"] = Value::from(256);
    let path = dir.write("big.glb", &to_glb(&json_big, &bin));
    let small = ImportLimits { memory_budget_bytes: 256 << 20, ..ImportLimits::default() };
    let e = import_file(&path, &small).expect_err("over the budget");
    assert!(matches!(e, ImportError::BudgetExceeded { .. }), "{e}");
    assert!(e.to_string().contains("EXT_meshopt_compression"), "{e}");
    // A stride the mode does not allow (the decoder would assert on it).
    expect_err(&dir.write("stride.glb", &edited(positions, "byteStride", 6)), "byteStride 6");
}

/// The first texture's size and pixels.
fn texture(scene: &ImportedScene) -> (u32, u32, &[u8]) {
    let t = scene.textures.first().expect("a texture");
    (t.width, t.height, &t.rgba8)
}

/// The mean and largest difference of two images' channels (the sizes must match).
fn pixel_error(a: (u32, u32, &[u8]), b: (u32, u32, &[u8])) -> (f64, u8) {
    assert_eq!((a.0, a.1, a.2.len()), (b.0, b.1, b.2.len()), "image sizes");
    let sum: f64 = a.2.iter().zip(b.2).map(|(x, y)| f64::from(x.abs_diff(*y))).sum();
    let max = a.2.iter().zip(b.2).map(|(x, y)| x.abs_diff(*y)).max().unwrap_or(0);
    (sum / a.2.len().max(1) as f64, max)
}

#[test]
fn webp_textures_decode_like_their_png_original() {
    let original = import_ok(&box_textured());
    let png = texture(&original);
    let lossless = import_ok(&data("box_webp_lossless.glb"));
    assert!(lossless.warnings.is_empty(), "{:?}", lossless.warnings);
    assert_eq!(pixel_error(texture(&lossless), png), (0.0, 0), "lossless WebP gives the PNG's pixels");
    assert!(lossless.materials[0].base_color_texture.is_some());

    let lossy = import_ok(&data("box_webp_lossy.glb"));
    let (mean_error, max_error) = pixel_error(texture(&lossy), png);
    println!("lossy WebP: mean error {mean_error:.2} per channel, largest {max_error}");
    assert!(mean_error < 2.0, "lossy WebP is far from the PNG: {mean_error}");

    // With a PNG fallback as `source` as well, the WebP source is used.
    let bytes = std::fs::read(data("box_webp_lossless.glb")).expect("read the model");
    let (mut json, mut bin) = split_glb(&bytes);
    let mut fallback = Vec::new();
    image::RgbaImage::from_pixel(2, 2, image::Rgba([255, 0, 0, 255]))
        .write_to(&mut std::io::Cursor::new(&mut fallback), image::ImageFormat::Png)
        .expect("encode a PNG");
    while bin.len() % 4 != 0 {
        bin.push(0);
    }
    let view = json["bufferViews"].as_array().expect("views").len();
    let view_json = format!(r#"{{"buffer": 0, "byteOffset": {}, "byteLength": {}}}"#, bin.len(), fallback.len());
    json["bufferViews"]
        .as_array_mut()
        .expect("views")
        .push(gltf::json::deserialize::from_str(&view_json).expect("JSON"));
    bin.extend(&fallback);
    json["buffers"][0]["byteLength"] = Value::from(bin.len());
    let images = json["images"].as_array_mut().expect("images");
    images.push(
        gltf::json::deserialize::from_str(&format!(r#"{{"mimeType": "image/png", "bufferView": {view}}}"#))
            .expect("JSON"),
    );
    json["textures"][0]["source"] = Value::from(1);
    json["extensionsRequired"] = Value::Array(Vec::new());
    let dir = TempDir::new("webp");
    let both = import_ok(&dir.write("both.glb", &to_glb(&json, &bin)));
    assert_eq!(pixel_error(texture(&both), png), (0.0, 0), "the WebP source wins over the PNG fallback");

    // A WebP image named by the plain `source` (no extension) decodes too.
    json["textures"][0]["source"] = Value::from(0);
    json["textures"][0]["extensions"] = Value::Null;
    let plain = import_ok(&dir.write("plain.glb", &to_glb(&json, &bin)));
    assert_eq!(pixel_error(texture(&plain), png), (0.0, 0));
}

#[test]
fn the_unlit_model_is_the_original_with_its_materials_unlit() {
    let original = import_ok(&box_textured());
    let unlit = import_ok(&data("box_unlit.glb"));
    assert!(unlit.warnings.is_empty(), "{:?}", unlit.warnings);
    assert_same_geometry(&original, &unlit, 1e-6, 1e-6);
    assert!(unlit.materials.iter().all(|m| m.desc.unlit) && !original.materials.iter().any(|m| m.desc.unlit));
    assert_eq!(pixel_error(texture(&unlit), texture(&original)), (0.0, 0), "the base colour texture is kept");
}
