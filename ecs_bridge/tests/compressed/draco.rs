//! KHR_draco_mesh_compression (part of `import_corpus`): models made by `gltf-transform draco`
//! match their uncompressed originals (positions, normals and uvs within the quantization,
//! the same triangles with the same winding), and damaged Draco streams or attribute maps are
//! clear errors naming the primitive, never a panic.

use ecs_bridge::import::ImportError;
use gltf::json::Value;

use super::super::{TempDir, expect_err, import_ok, testdata};
use super::{assert_same_geometry, box_textured, data, split_glb, to_glb};

#[test]
fn draco_models_match_their_uncompressed_originals() {
    let original = import_ok(&box_textured());
    let compressed = import_ok(&data("box_draco.glb"));
    assert!(compressed.warnings.iter().all(|w| !w.contains("extension")), "{:?}", compressed.warnings);
    // gltf-transform's defaults: 14-bit positions, 10-bit normals, 12-bit uvs (over the box's
    // uv range, a step of about 1.5e-3).
    assert_same_geometry(&original, &compressed, 0.01, 2e-3);
    assert_eq!(compressed.textures[0].rgba8, original.textures[0].rgba8, "the texture is untouched");
    let Some(testdata) = testdata() else { return };
    let duck = import_ok(&testdata.join("models/gltf/Duck.glb"));
    let compressed = import_ok(&data("duck_draco.glb"));
    println!("Duck.glb import {:?}; Draco {:?}", duck.stats.total_time, compressed.stats.total_time);
    assert_same_geometry(&duck, &compressed, 0.01, 2e-3);
}

/// The Draco primitive's extension object and the byte range of its stream in the binary chunk.
fn draco_stream(json: &Value) -> (Value, std::ops::Range<usize>) {
    let ext = json["meshes"][0]["primitives"][0]["extensions"]["KHR_draco_mesh_compression"].clone();
    let view = &json["bufferViews"][ext["bufferView"].as_u64().expect("bufferView") as usize];
    let offset = view["byteOffset"].as_u64().unwrap_or(0) as usize;
    (ext, offset..offset + view["byteLength"].as_u64().expect("byteLength") as usize)
}

#[test]
fn damaged_draco_streams_are_clear_errors() {
    let dir = TempDir::new("draco_damaged");
    let bytes = std::fs::read(data("box_draco.glb")).expect("read the model");
    let (json, bin) = split_glb(&bytes);
    let (_, range) = draco_stream(&json);
    // A wrong magic: an error naming the primitive and the extension.
    let mut corrupt = bin.clone();
    corrupt[range.start] ^= 0x5a;
    let e =
        expect_err(&dir.write("magic.glb", &to_glb(&json, &corrupt)), "mesh 0 primitive 0: KHR_draco_mesh_compression");
    assert!(matches!(e, ImportError::Malformed { .. }), "{e}");
    // An attribute map naming a Draco attribute the stream lacks.
    let mut renamed = json.clone();
    renamed["meshes"][0]["primitives"][0]["extensions"]["KHR_draco_mesh_compression"]["attributes"]["POSITION"] =
        Value::from(42);
    expect_err(&dir.write("missing_attribute.glb", &to_glb(&renamed, &bin)), "Draco attribute 42");
    // Bytes flipped anywhere in the stream: an error or a valid mesh, never a panic.
    let (mut errors, mut state) = (0, 0x9e37_79b9_u32);
    for round in 0..200 {
        let mut flipped = bin.clone();
        for _ in 0..1 + round % 3 {
            state ^= state << 13;
            state ^= state >> 17;
            state ^= state << 5;
            let at = range.start + state as usize % range.len();
            flipped[at] ^= (state >> 24) as u8 | 1;
        }
        let path = dir.write("flipped.glb", &to_glb(&json, &flipped));
        if ecs_bridge::import::import_file(&path, &ecs_bridge::import::ImportLimits::default()).is_err() {
            errors += 1;
        } else {
            import_ok(&path);
        }
    }
    println!("{errors} of 200 damaged Draco streams were errors, the rest imported as valid meshes");
}
