//! Import tests over the shared corpora (real models, the glTF validator's bad files, the
//! tinyobjloader regressions, the glTF Asset Generator) and over bad files made on the fly.
//!
//! Corpus tests skip with a printed reason when `../shared/testdata` is absent (under CI they fail).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use ecs_bridge::import::{ImportError, ImportLimits, ImportedScene, import_file};

mod compressed;

const PER_FILE_TIME: Duration = Duration::from_secs(5);

fn testdata() -> Option<PathBuf> {
    let dir = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../shared/testdata"));
    renderer::headless::test_data_present(&dir).then_some(dir)
}

fn files_with(dir: &Path, extensions: &[&str]) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_owned()];
    while let Some(d) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else {
            continue;
        };
        for entry in entries.flatten() {
            let path = entry.path();
            if path.is_dir() {
                stack.push(path);
            } else if path
                .extension()
                .and_then(|e| e.to_str())
                .is_some_and(|e| extensions.iter().any(|x| e.eq_ignore_ascii_case(x)))
            {
                out.push(path);
            }
        }
    }
    out.sort();
    out
}

enum Outcome {
    Ok(Box<ImportedScene>),
    Err(ImportError),
    Panicked(String),
    TimedOut,
}

/// Imports on a worker thread, catching panics and giving up waiting after a time limit.
fn guarded_import(path: &Path) -> (Outcome, Duration) {
    let limits = ImportLimits { time_limit: PER_FILE_TIME, ..ImportLimits::default() };
    let (send, receive) = mpsc::channel();
    let owned = path.to_owned();
    let started = Instant::now();
    std::thread::spawn(move || {
        let result = std::panic::catch_unwind(|| import_file(&owned, &limits));
        let outcome = match result {
            Ok(Ok(scene)) => Outcome::Ok(Box::new(scene)),
            Ok(Err(e)) => Outcome::Err(e),
            Err(payload) => Outcome::Panicked(
                payload
                    .downcast_ref::<String>()
                    .cloned()
                    .or_else(|| payload.downcast_ref::<&str>().map(|s| (*s).to_owned()))
                    .unwrap_or_default(),
            ),
        };
        let _ = send.send(outcome);
    });
    let outcome = receive.recv_timeout(PER_FILE_TIME * 2).unwrap_or(Outcome::TimedOut);
    (outcome, started.elapsed())
}

fn import_ok(path: &Path) -> ImportedScene {
    match guarded_import(path).0 {
        Outcome::Ok(scene) => {
            for mesh in &scene.meshes {
                mesh.validate().unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            }
            for texture in &scene.textures {
                texture.validate().unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            }
            for (i, node) in scene.nodes.iter().enumerate() {
                assert!(node.parent.is_none_or(|p| p < i), "{}: node {i} before its parent", path.display());
                if let Some(mesh) = node.mesh {
                    let sections = scene.meshes.get(mesh).map(|m| m.sections.len());
                    assert_eq!(sections, Some(node.materials.len()), "{}: node {i}", path.display());
                }
            }
            *scene
        }
        Outcome::Err(e) => panic!("{} should import: {e}", path.display()),
        Outcome::Panicked(m) => panic!("{} panicked: {m}", path.display()),
        Outcome::TimedOut => panic!("{} timed out", path.display()),
    }
}

#[test]
fn real_models_import_with_expected_content() {
    let Some(data) = testdata() else { return };
    let models = data.join("models");
    // The corpus lacks the .bin files these two refer to: a clear error naming it is right.
    let broken = [("TestScene.gltf", "TestScene.bin"), ("many-cubes.gltf", "many-cubes.bin")];
    for path in files_with(&models, &["gltf", "glb", "obj"]) {
        if let Some((_, missing)) = broken.iter().find(|(b, _)| path.ends_with(b)) {
            match guarded_import(&path).0 {
                Outcome::Err(e) if e.to_string().contains(missing) => {
                    println!("{:<40} error as expected: {e}", path.display());
                }
                _ => panic!("{} should fail to import, naming {missing}", path.display()),
            }
            continue;
        }
        let scene = import_ok(&path);
        let triangles: usize = scene.meshes.iter().map(|m| m.indices.len() / 3).sum();
        println!(
            "{:<40} meshes={} triangles={} materials={} textures={} nodes={} warnings={:?}",
            path.strip_prefix(&models).unwrap_or(&path).display(),
            scene.meshes.len(),
            triangles,
            scene.materials.len(),
            scene.textures.len(),
            scene.nodes.len(),
            scene.warnings
        );
    }
    let helmet = import_ok(&models.join("gltf/FlightHelmet/FlightHelmet.gltf"));
    assert!(helmet.meshes.len() > 1 && helmet.materials.len() > 1 && !helmet.textures.is_empty());
    assert!(helmet.stats.bytes_read > 1_000_000, "{:?}", helmet.stats);
    let duck = import_ok(&models.join("gltf/Duck.glb"));
    assert_eq!(duck.meshes.len(), 1);
    assert!(duck.materials.iter().any(|m| m.base_color_texture.is_some()));
    let textured = import_ok(&models.join("gltf/BoxTextured.glb"));
    assert!(textured.materials.iter().any(|m| m.base_color_texture.is_some()));
    let nested = import_ok(&models.join("gltf/nested.glb"));
    assert!(nested.nodes.iter().any(|n| n.parent.is_some()), "nested.glb has a hierarchy");
    for name in ["negative_indices.obj", "polygonfaces.obj"] {
        let scene = import_ok(&models.join("obj").join(name));
        assert!(scene.meshes.iter().any(|m| m.indices.len() >= 3), "{name} has no triangles");
    }
    // fuze.obj.mtl's map_Kd names 'fuze uv.jpg', which the corpus lacks: a warning, no texture.
    let fuze = import_ok(&models.join("obj/fuze.obj"));
    assert_eq!(fuze.materials.len(), 1);
    assert!(fuze.warnings.iter().any(|w| w.contains("fuze uv.jpg")), "{:?}", fuze.warnings);
}

/// Runs every file of a bad-input corpus; fails on any panic or hang, prints counts.
fn run_bad_input_corpus(dir: &Path, extensions: &[&str]) {
    let files = files_with(dir, extensions);
    assert!(!files.is_empty(), "no files under {}", dir.display());
    let mut by_kind: BTreeMap<&'static str, usize> = BTreeMap::new();
    let mut ok = 0;
    let mut failures = Vec::new();
    let mut slowest = (Duration::ZERO, PathBuf::new());
    for path in &files {
        let (outcome, elapsed) = guarded_import(path);
        if elapsed > slowest.0 {
            slowest = (elapsed, path.clone());
        }
        match outcome {
            Outcome::Ok(_) => ok += 1,
            Outcome::Err(e) => {
                let message = e.to_string();
                if std::env::var_os("IMPORT_CORPUS_VERBOSE").is_some() {
                    println!("  {message}");
                }
                assert!(message.contains(&path.display().to_string()), "error does not name the file: {message}");
                *by_kind.entry(e.kind()).or_default() += 1;
            }
            Outcome::Panicked(m) => failures.push(format!("{}: panicked: {m}", path.display())),
            Outcome::TimedOut => failures.push(format!("{}: timed out", path.display())),
        }
        if elapsed > PER_FILE_TIME + Duration::from_secs(1) {
            failures.push(format!("{}: took {elapsed:?}", path.display()));
        }
    }
    println!(
        "{}: {} files, {ok} ok, {} err {by_kind:?}; slowest {:?} ({})",
        dir.display(),
        files.len(),
        files.len() - ok - failures.len(),
        slowest.0,
        slowest.1.display()
    );
    assert!(failures.is_empty(), "{} failures:\n{}", failures.len(), failures.join("\n"));
}

#[test]
fn gltf_validator_corpus_never_panics() {
    let Some(data) = testdata() else { return };
    run_bad_input_corpus(&data.join("gltf-validator"), &["gltf", "glb"]);
}

#[test]
fn tinyobjloader_corpus_never_panics() {
    let Some(data) = testdata() else { return };
    run_bad_input_corpus(&data.join("obj-tinyobjloader"), &["obj"]);
}

#[test]
fn asset_generator_models_import() {
    let Some(data) = testdata() else { return };
    let root = data.join("gltf-asset-generator");
    let mut table: BTreeMap<String, (usize, usize)> = BTreeMap::new();
    let mut failures = Vec::new();
    for path in files_with(&root, &["gltf", "glb"]) {
        let folder = path
            .strip_prefix(&root)
            .ok()
            .and_then(|p| p.components().next())
            .map(|c| c.as_os_str().to_string_lossy().into_owned())
            .unwrap_or_default();
        let row = table.entry(folder).or_default();
        match guarded_import(&path).0 {
            Outcome::Ok(scene) => {
                row.0 += 1;
                for mesh in &scene.meshes {
                    if let Err(e) = mesh.validate() {
                        failures.push(format!("{}: {e}", path.display()));
                    }
                }
            }
            Outcome::Err(ImportError::UnsupportedExtension { extension, .. }) => {
                row.1 += 1;
                println!("  {}: requires {extension}", path.display());
            }
            Outcome::Err(e) => {
                row.1 += 1;
                failures.push(e.to_string());
            }
            Outcome::Panicked(m) => failures.push(format!("{}: panicked: {m}", path.display())),
            Outcome::TimedOut => failures.push(format!("{}: timed out", path.display())),
        }
    }
    println!("{:<32} {:>4} {:>4}", "folder", "ok", "err");
    for (folder, (ok, err)) in &table {
        println!("{folder:<32} {ok:>4} {err:>4}");
    }
    assert!(failures.is_empty(), "{} failures:\n{}", failures.len(), failures.join("\n"));
}

// ---- files made by the test ----

struct TempDir(PathBuf);

impl TempDir {
    fn new(name: &str) -> Self {
        let nanos = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_nanos());
        let dir = std::env::temp_dir().join(format!("ecs_bridge_{name}_{}_{nanos}", std::process::id()));
        std::fs::create_dir_all(dir.join("models")).expect("create temp dir");
        Self(dir)
    }

    fn write(&self, name: &str, bytes: &[u8]) -> PathBuf {
        let path = self.0.join("models").join(name);
        std::fs::write(&path, bytes).expect("write temp file");
        path
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn glb(json: &str, bin: &[u8]) -> Vec<u8> {
    let mut json = json.as_bytes().to_vec();
    while !json.len().is_multiple_of(4) {
        json.push(b' ');
    }
    let mut bin = bin.to_vec();
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let total = 12 + 8 + json.len() + if bin.is_empty() { 0 } else { 8 + bin.len() };
    let mut out = Vec::new();
    out.extend(b"glTF");
    out.extend(2u32.to_le_bytes());
    out.extend(u32::try_from(total).expect("small").to_le_bytes());
    out.extend(u32::try_from(json.len()).expect("small").to_le_bytes());
    out.extend(b"JSON");
    out.extend(&json);
    if !bin.is_empty() {
        out.extend(u32::try_from(bin.len()).expect("small").to_le_bytes());
        out.extend(b"BIN\0");
        out.extend(&bin);
    }
    out
}

/// A triangle's positions (3 x vec3 f32) as a buffer.
fn triangle_bytes() -> Vec<u8> {
    [0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0].iter().flat_map(|f| f.to_le_bytes()).collect()
}

fn gltf_with_buffer(buffer_uri: Option<&str>, count: u64) -> String {
    let uri = buffer_uri.map_or(String::new(), |u| format!(r#""uri": "{u}","#));
    format!(
        r#"{{"asset": {{"version": "2.0"}}, "scene": 0, "scenes": [{{"nodes": [0]}}],
        "nodes": [{{"mesh": 0, "matrix": [2,0,0,0, 0,2,0,0, 0,0,2,0, 1,2,3,1]}}],
        "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0}}}}]}}],
        "buffers": [{{{uri} "byteLength": 36}}],
        "bufferViews": [{{"buffer": 0, "byteLength": 36}}],
        "accessors": [{{"bufferView": 0, "componentType": 5126, "count": {count}, "type": "VEC3"}}]}}"#
    )
}

fn expect_err(path: &Path, needle: &str) -> ImportError {
    match guarded_import(path).0 {
        Outcome::Err(e) => {
            let message = e.to_string();
            assert!(message.contains(&path.display().to_string()), "message does not name the file: {message}");
            assert!(message.contains(needle), "message '{message}' does not mention '{needle}'");
            println!("{message}");
            e
        }
        Outcome::Ok(_) => panic!("{} imported but should not", path.display()),
        Outcome::Panicked(m) => panic!("{} panicked: {m}", path.display()),
        Outcome::TimedOut => panic!("{} timed out", path.display()),
    }
}

#[test]
fn crafted_bad_files_give_clear_errors() {
    let dir = TempDir::new("bad");
    let good = glb(&gltf_with_buffer(None, 3), &triangle_bytes());
    let ok = dir.write("good.glb", &good);
    let scene = import_ok(&ok);
    assert_eq!(scene.meshes.len(), 1);
    let node = scene.nodes.first().expect("a node");
    assert!((node.translation - glam::Vec3::new(1.0, 2.0, 3.0)).length() < 1e-5);
    assert!((node.scale - glam::Vec3::splat(2.0)).length() < 1e-5);

    let truncated = dir.write("truncated.glb", good.get(..good.len() - 10).expect("long enough"));
    expect_err(&truncated, "truncated");
    let mut wrong_magic = good.clone();
    wrong_magic.get_mut(..4).expect("header").copy_from_slice(b"glXF");
    expect_err(&dir.write("magic.glb", &wrong_magic), "magic");
    let tiny = dir.write("tiny.glb", b"glTF\x02\0\0\0");
    expect_err(&tiny, "truncated");

    let huge = glb(&gltf_with_buffer(None, 4_000_000_000), &triangle_bytes());
    let e = expect_err(&dir.write("huge.glb", &huge), "4000000000");
    assert!(matches!(e, ImportError::LimitExceeded { .. } | ImportError::Malformed { .. }));
    let big = glb(&gltf_with_buffer(None, 1_000_000), &triangle_bytes());
    expect_err(&dir.write("big.glb", &big), "buffer view");

    std::fs::write(dir.0.join("outside.bin"), triangle_bytes()).expect("write outside file");
    let escaping = gltf_with_buffer(Some("../outside.bin"), 3);
    let e = expect_err(&dir.write("escape.gltf", escaping.as_bytes()), "outside.bin");
    assert!(matches!(e, ImportError::UriRefused { .. }), "{e}");
    let passwd = gltf_with_buffer(Some("../../etc/passwd"), 3);
    assert!(matches!(
        expect_err(&dir.write("passwd.gltf", passwd.as_bytes()), "passwd"),
        ImportError::UriRefused { .. }
    ));
    let absolute = gltf_with_buffer(Some("/etc/passwd"), 3);
    assert!(matches!(
        expect_err(&dir.write("absolute.gltf", absolute.as_bytes()), "absolute"),
        ImportError::UriRefused { .. }
    ));
    let http = gltf_with_buffer(Some("http://example.com/x.bin"), 3);
    assert!(matches!(expect_err(&dir.write("http.gltf", http.as_bytes()), "http"), ImportError::UriRefused { .. }));
    let file_scheme = gltf_with_buffer(Some("file:///etc/passwd"), 3);
    expect_err(&dir.write("file.gltf", file_scheme.as_bytes()), "scheme");

    expect_err(&dir.write("junk.gltf", b"{ not json"), "JSON");
    expect_err(&dir.write("model.3ds", b"x"), "unsupported file type");
    // (KHR_draco_mesh_compression, once the example here, is supported now.)
    let required = r#"{"asset": {"version": "2.0"}, "extensionsRequired": ["KHR_gaussian_splatting"]}"#;
    let e = expect_err(&dir.write("splats.gltf", required.as_bytes()), "KHR_gaussian_splatting");
    assert!(matches!(e, ImportError::UnsupportedExtension { .. }));
    expect_err(&dir.write("bad.obj", b"v 1 2\nf 1 2 3\n"), "OBJ");
    let mtl_escape = dir.write("escape.obj", b"mtllib ../../../etc/passwd\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    let scene = import_ok(&mtl_escape);
    assert!(scene.warnings.iter().any(|w| w.contains("leaves the model's folder")), "{:?}", scene.warnings);
}

/// Copies every file of `from` (one level) into `to`.
fn copy_folder(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).expect("create folder");
    for entry in std::fs::read_dir(from).expect("read folder").flatten() {
        if entry.path().is_file() {
            std::fs::copy(entry.path(), to.join(entry.file_name())).expect("copy file");
        }
    }
}

#[test]
fn missing_and_undecodable_textures_are_warnings() {
    let Some(data) = testdata() else { return };
    let dir = TempDir::new("textures");
    let helmet = dir.0.join("FlightHelmet");
    copy_folder(&data.join("models/gltf/FlightHelmet"), &helmet);
    let model = helmet.join("FlightHelmet.gltf");
    let intact = import_ok(&model);

    let missing = "FlightHelmet_Materials_LensesMat_Normal.png";
    let corrupt = "FlightHelmet_Materials_RubberWoodMat_BaseColor.png";
    std::fs::remove_file(helmet.join(missing)).expect("delete a texture");
    let mut bytes = std::fs::read(helmet.join(corrupt)).expect("read a texture");
    bytes.truncate(200);
    bytes.extend(b"not the rest of a PNG");
    std::fs::write(helmet.join(corrupt), bytes).expect("corrupt a texture");

    let broken = import_ok(&model);
    for name in [missing, corrupt] {
        let warning = broken.warnings.iter().find(|w| w.contains(name));
        let warning = warning.unwrap_or_else(|| panic!("no warning names {name}: {:?}", broken.warnings));
        assert!(warning.contains("left out"), "{warning}");
        println!("{warning}");
    }
    // The rest is intact: the same meshes, nodes and materials, two textures fewer.
    assert_eq!(broken.meshes.len(), intact.meshes.len());
    assert_eq!(broken.nodes, intact.nodes);
    assert_eq!(broken.materials.len(), intact.materials.len());
    assert_eq!(broken.textures.len(), intact.textures.len() - 2);
    assert!(broken.textures.iter().all(|t| t.label != missing && t.label != corrupt));
    let by_name = |scene: &ImportedScene, name: &str| {
        scene.materials.iter().find(|m| m.desc.label == name).cloned().unwrap_or_else(|| panic!("material {name}"))
    };
    for name in ["HoseMat", "RubberWoodMat"] {
        let (before, after) = (by_name(&intact, name), by_name(&broken, name));
        assert!(before.base_color_texture.is_some() && after.base_color_texture.is_none(), "{name}");
        assert!(after.normal_texture.is_some(), "{name} keeps its normal map");
    }
    let lenses = by_name(&broken, "LensesMat");
    assert!(lenses.normal_texture.is_none() && lenses.base_color_texture.is_some());
    // Every remaining reference points at the texture it pointed at before.
    for (before, after) in intact.materials.iter().zip(&broken.materials) {
        let label = |scene: &ImportedScene, r: Option<ecs_bridge::import::ImportedTextureRef>| {
            r.map(|r| scene.textures.get(r.texture).map(|t| t.label.clone()).expect("a valid texture index"))
        };
        for (b, a) in [
            (before.metallic_roughness_texture, after.metallic_roughness_texture),
            (before.occlusion_texture, after.occlusion_texture),
            (before.emissive_texture, after.emissive_texture),
        ] {
            assert_eq!(label(&intact, b), label(&broken, a), "{}", after.desc.label);
        }
        if after.normal_texture.is_some() {
            assert_eq!(label(&intact, before.normal_texture), label(&broken, after.normal_texture));
        }
        if after.base_color_texture.is_some() {
            assert_eq!(label(&intact, before.base_color_texture), label(&broken, after.base_color_texture));
        }
    }
}

/// Cases the fuzz test (`tests/fuzz.rs`) found, each as it was found.
#[test]
fn fuzz_findings_import_without_panicking() {
    let dir = TempDir::new("fuzz_findings");
    // Seed 0xa6cef13f9cd19f7e: an MTL cut after "Ka 0"; tobj 4.0.5 panicked on a colour with
    // fewer than three numbers. A lone r means r r r.
    dir.write("short.mtl", b"newmtl None\nKa 0 0 0\nKd 0 0 1\nKs 0 0 0\n\nnewmtl None1\nKa 0");
    let obj = dir.write("short.obj", b"mtllib short.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl None1\nf 1 2 3\n");
    let scene = import_ok(&obj);
    assert_eq!(scene.materials.len(), 2, "{:?}", scene.warnings);
}

/// COLOR_0 as float, normalized unsigned byte and normalized unsigned short, RGB and RGBA
/// (Asset Generator Mesh_PrimitiveVertexColor_00..05, the same colours in six encodings):
/// every encoding decodes to the float model's colours within one step of its precision, an
/// RGB colour gets alpha 1.
#[test]
fn vertex_colours_decode_alike_in_every_encoding() {
    let Some(data) = testdata() else { return };
    let dir = data.join("gltf-asset-generator/Mesh_PrimitiveVertexColor");
    let colours = |n: u32| {
        let scene = import_ok(&dir.join(format!("Mesh_PrimitiveVertexColor_{n:02}.gltf")));
        scene.meshes.iter().flat_map(|m| m.colors.iter().copied()).collect::<Vec<glam::Vec4>>()
    };
    let (rgb, rgba) = (colours(0), colours(3));
    assert!(!rgb.is_empty() && rgb.iter().any(|c| c.truncate() != glam::Vec3::ONE), "the float model has colours");
    assert!(rgb.iter().all(|c| c.w == 1.0), "RGB colours get alpha 1");
    for (n, reference, step) in
        [(1, &rgb, 1.0 / 255.0), (2, &rgb, 1.0 / 65535.0), (4, &rgba, 1.0 / 255.0), (5, &rgba, 1.0 / 65535.0)]
    {
        let got = colours(n);
        assert_eq!(got.len(), reference.len(), "model {n:02}: vertex count");
        for (g, r) in got.iter().zip(reference.iter()) {
            assert!(g.abs_diff_eq(*r, step * 1.01), "model {n:02}: {g} against {r}");
        }
    }
}
