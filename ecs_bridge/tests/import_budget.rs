//! The import's memory budget: tiny hand-made files that declare gigabytes (accessors without
//! buffer views, many attributes, huge image headers, many images) fail fast with a typed
//! error naming the budget and how to raise it, before anything big is allocated (a counting
//! allocator measures it); a file named by two buffers is read once.
//!
//! The tests hold one lock so that each measures only its own allocations.

mod support;

use std::path::Path;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use ecs_bridge::import::{DEFAULT_MEMORY_BUDGET_BYTES, ImportError, ImportLimits, ImportedScene, import_file};
use support::{CountingAlloc, TempDir, png_header};

#[global_allocator]
static ALLOCATOR: CountingAlloc = CountingAlloc;

/// One test at a time, so the allocator's peak is the running test's.
static SERIAL: Mutex<()> = Mutex::new(());

/// Most a refused import may allocate, and take.
const SMALL_BYTES: usize = 64 << 20;
const FAST: Duration = Duration::from_secs(2);

fn limits(budget_bytes: u64) -> ImportLimits {
    ImportLimits { memory_budget_bytes: budget_bytes, ..ImportLimits::default() }
}

/// Imports `path`, returning the result, the peak bytes allocated meanwhile and the time.
/// Allocations past 2 GiB abort the test binary instead of exhausting the machine.
fn measured(path: &Path, limits: &ImportLimits) -> (Result<ImportedScene, ImportError>, usize, Duration) {
    support::set_cap(support::live_bytes() + (2 << 30));
    let baseline = support::reset_peak();
    let started = Instant::now();
    let result = import_file(path, limits);
    let elapsed = started.elapsed();
    let peak = support::peak_bytes().saturating_sub(baseline);
    support::set_cap(usize::MAX);
    (result, peak, elapsed)
}

/// Asserts a fast budget error that names the file, the budget and how to raise it.
fn expect_budget_error(path: &Path, limits: &ImportLimits, what: &str) {
    let (result, peak, elapsed) = measured(path, limits);
    let error = match result {
        Err(e @ ImportError::BudgetExceeded { .. }) => e,
        Err(e) => panic!("expected a budget error, got: {e}"),
        Ok(_) => panic!("{} imported but declares more than the budget", path.display()),
    };
    let message = error.to_string();
    println!("{message}\n  (peak {peak} B, {elapsed:?})");
    assert!(message.contains(&path.display().to_string()), "{message}");
    assert!(message.contains(what), "'{message}' does not mention '{what}'");
    assert!(message.contains("budget of") && message.contains("IMPORT_MEMORY_BUDGET="), "{message}");
    assert!(peak < SMALL_BYTES, "a refused import allocated {peak} bytes");
    assert!(elapsed < FAST, "a refused import took {elapsed:?}");
}

/// A triangle as a data: URI buffer, and JSON pieces around it.
const TRIANGLE_URI: &str = "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA";

#[test]
fn accessors_without_buffer_views_cannot_ask_for_gigabytes() {
    let _serial = SERIAL.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
    let dir = TempDir::new("budget_zeros");
    // Three zero positions, and 45 million zero indices read by four primitives: each would
    // un-index to 45 million flat-shaded vertices (about 2 GB apiece).
    let json = r#"{"asset": {"version": "2.0"},
        "meshes": [{"primitives": [
            {"attributes": {"POSITION": 0}, "indices": 1}, {"attributes": {"POSITION": 0}, "indices": 1},
            {"attributes": {"POSITION": 0}, "indices": 1}, {"attributes": {"POSITION": 0}, "indices": 1}]}],
        "accessors": [{"componentType": 5126, "count": 3, "type": "VEC3"},
                      {"componentType": 5125, "count": 45000000, "type": "SCALAR"}]}"#;
    let path = dir.write("zeros.gltf", json.as_bytes());
    assert!(json.len() < 1024, "a file under 1 KB");
    expect_budget_error(&path, &limits(DEFAULT_MEMORY_BUDGET_BYTES), "budget of 4.0 GiB");
}

#[test]
fn every_attribute_counts_toward_the_budget() {
    let _serial = SERIAL.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
    let dir = TempDir::new("budget_attributes");
    // Five million vertices: POSITION alone fits 768 MiB; with normals, tangents, UVs and
    // colours (all zeros, no buffer views) it does not.
    let accessor = |ty: &str| format!(r#"{{"componentType": 5126, "count": 5000000, "type": "{ty}"}}"#);
    let json = format!(
        r#"{{"asset": {{"version": "2.0"}},
        "meshes": [{{"primitives": [{{"attributes":
            {{"POSITION": 0, "NORMAL": 1, "TANGENT": 2, "TEXCOORD_0": 3, "COLOR_0": 4}}}}]}}],
        "accessors": [{}, {}, {}, {}, {}]}}"#,
        accessor("VEC3"),
        accessor("VEC3"),
        accessor("VEC4"),
        accessor("VEC2"),
        accessor("VEC4")
    );
    let path = dir.write("attributes.gltf", json.as_bytes());
    expect_budget_error(&path, &limits(768 << 20), "vertex and index data");
}

#[test]
fn a_gigapixel_png_header_is_refused_before_decoding() {
    let _serial = SERIAL.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
    let dir = TempDir::new("budget_png");
    dir.write("huge.png", &png_header(60_000, 60_000));
    let json = format!(
        r#"{{"asset": {{"version": "2.0"}}, "scenes": [{{"nodes": [0]}}], "nodes": [{{"mesh": 0}}],
        "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0}}, "material": 0}}]}}],
        "materials": [{{"pbrMetallicRoughness": {{"baseColorTexture": {{"index": 0}}}}}}],
        "textures": [{{"source": 0}}], "images": [{{"uri": "huge.png"}}],
        "buffers": [{{"uri": "{TRIANGLE_URI}", "byteLength": 36}}],
        "bufferViews": [{{"buffer": 0, "byteLength": 36}}],
        "accessors": [{{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"}}]}}"#
    );
    let path = dir.write("huge_png.gltf", json.as_bytes());
    let (result, peak, elapsed) = measured(&path, &limits(DEFAULT_MEMORY_BUDGET_BYTES));
    let message = match result {
        Err(e @ ImportError::LimitExceeded { .. }) => e.to_string(),
        Err(e) => panic!("expected the pixel limit, got: {e}"),
        Ok(_) => panic!("a 60000x60000 image was accepted"),
    };
    println!("{message}\n  (peak {peak} B, {elapsed:?})");
    assert!(message.contains("60000x60000") && message.contains("limit is"), "{message}");
    assert!(peak < SMALL_BYTES, "allocated {peak} bytes");
    assert!(elapsed < FAST, "took {elapsed:?}");
}

#[test]
fn images_are_checked_against_the_budget_together_before_decoding() {
    let _serial = SERIAL.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
    let dir = TempDir::new("budget_images");
    // Twelve 8192x8192 RGBA headers (within the pixel limit): 256 MiB each, 3 GiB together.
    let count = 12;
    for i in 0..count {
        dir.write(&format!("big{i}.png"), &png_header(8192, 8192));
    }
    let list = |f: &dyn Fn(usize) -> String| (0..count).map(f).collect::<Vec<_>>().join(", ");
    let json = format!(
        r#"{{"asset": {{"version": "2.0"}}, "scenes": [{{"nodes": [0]}}], "nodes": [{{"mesh": 0}}],
        "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0}}, "material": 0}}]}}],
        "materials": [{}],
        "textures": [{}], "images": [{}],
        "buffers": [{{"uri": "{TRIANGLE_URI}", "byteLength": 36}}],
        "bufferViews": [{{"buffer": 0, "byteLength": 36}}],
        "accessors": [{{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"}}]}}"#,
        list(&|i| format!(r#"{{"pbrMetallicRoughness": {{"baseColorTexture": {{"index": {i}}}}}}}"#)),
        list(&|i| format!(r#"{{"source": {i}}}"#)),
        list(&|i| format!(r#"{{"uri": "big{i}.png"}}"#)),
    );
    let path = dir.write("images.gltf", json.as_bytes());
    expect_budget_error(&path, &limits(1 << 30), "decoding 12 images");
}

#[test]
fn a_file_named_by_two_buffers_is_read_once() {
    let _serial = SERIAL.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
    let dir = TempDir::new("budget_once");
    // One file holds positions (36 bytes) then indices (12 bytes); buffer 0 and buffer 1
    // both name it, one view each.
    let mut bin: Vec<u8> =
        [0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0].iter().flat_map(|f| f.to_le_bytes()).collect();
    bin.extend([0u32, 1, 2].iter().flat_map(|i| i.to_le_bytes()));
    dir.write("shared.bin", &bin);
    let json = r#"{"asset": {"version": "2.0"}, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        "buffers": [{"uri": "shared.bin", "byteLength": 48}, {"uri": "./shared.bin", "byteLength": 48}],
        "bufferViews": [{"buffer": 0, "byteLength": 36}, {"buffer": 1, "byteOffset": 36, "byteLength": 12}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"},
                      {"bufferView": 1, "componentType": 5125, "count": 3, "type": "SCALAR"}]}"#;
    let path = dir.write("twice.gltf", json.as_bytes());
    let (result, _, _) = measured(&path, &limits(DEFAULT_MEMORY_BUDGET_BYTES));
    let scene = result.unwrap_or_else(|e| panic!("imports: {e}"));
    assert_eq!(scene.meshes.first().map(|m| m.indices.len()), Some(3));
    let expected = (json.len() + bin.len()) as u64;
    assert_eq!(scene.stats.bytes_read, expected, "the model and shared.bin, each read once");
    assert_eq!(scene.files_read.len(), 2, "{:?}", scene.files_read);
    assert!(scene.stats.budget_used_bytes >= expected, "{:?}", scene.stats);
}

#[test]
fn a_real_model_fits_a_small_budget_and_not_a_tiny_one() {
    let _serial = SERIAL.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
    let Some(data) = support::testdata() else { return };
    let duck = data.join("models/gltf/Duck.glb");
    let (result, peak, _) = measured(&duck, &limits(64 << 20));
    let scene = result.unwrap_or_else(|e| panic!("Duck.glb within 64 MiB: {e}"));
    let used = scene.stats.budget_used_bytes;
    println!("Duck.glb: budget used {used} B, peak allocation {peak} B");
    assert!(used > 0 && used < 64 << 20, "{:?}", scene.stats);
    // What the budget counts is most of what the import allocates.
    assert!(peak < usize::try_from(used).unwrap_or(usize::MAX) * 2 + (8 << 20), "peak {peak} B for {used} B reserved");
    expect_budget_error(&duck, &limits(used / 2), "budget of");
}

/// An OBJ's text is parsed by tobj before the importer sees any array, so its bound (a byte of
/// text can become about a dozen bytes of triangles) is reserved first: a one-line polygon
/// that fans into hundreds of thousands of triangles is refused before tobj builds them, and
/// the import never holds more than its budget.
#[test]
fn an_obj_polygon_is_refused_before_tobj_builds_it() {
    let _serial = SERIAL.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
    let dir = TempDir::new("obj-fan");
    let mut text = String::from("v 0 0 0\nv 1 0 0\nv 0 1 0\nf");
    text.push_str(&" 1 2 3".repeat(200_000));
    text.push('\n');
    let path = dir.write("fan.obj", text.as_bytes());
    let budget = 4 << 20;
    let (result, peak, _) = measured(&path, &limits(budget));
    let error = result.expect_err("the fan does not fit 4 MiB");
    assert!(matches!(error, ImportError::BudgetExceeded { .. }), "{error}");
    assert!(error.to_string().contains("parsing the OBJ text"), "{error}");
    assert!(peak < budget as usize, "the import allocated {peak} bytes, over its budget of {budget}");
}
