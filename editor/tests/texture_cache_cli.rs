//! `editor import` block-compresses textures into the project's cache
//! (`.editor/cache/textures`): the first import encodes, a second import of the same model
//! reads the blocks and decodes no image; `--no-texture-compression` keeps RGBA8 and writes
//! no cache.

use std::path::{Path, PathBuf};
use std::process::Command;

fn editor() -> Command {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_editor"));
    cmd.env("RENDERER_ADAPTER", "cpu").env("RUST_LOG", "error").env("LP_NUM_THREADS", "2");
    cmd.env_remove("EDITOR_TEXTURE_COMPRESSION");
    cmd
}

/// A folder holding `model/model.gltf`: one triangle with a base colour and a normal map (8x8).
fn model_folder(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("editor-texcache-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("model")).expect("create temp dir");
    let png = |file: &str, f: fn(u32, u32) -> [u8; 4]| {
        image::RgbaImage::from_fn(8, 8, |x, y| image::Rgba(f(x, y))).save(dir.join("model").join(file)).expect("png");
    };
    png("base.png", |x, y| [(x * 30) as u8, (y * 30) as u8, 80, 255]);
    png("normal.png", |x, _| [(100 + x * 8) as u8, 128, 240, 255]);
    let json = r#"{"asset": {"version": "2.0"}, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "material": 0}]}],
        "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}, "normalTexture": {"index": 1}}],
        "textures": [{"source": 0}, {"source": 1}],
        "images": [{"uri": "base.png"}, {"uri": "normal.png"}],
        "buffers": [{"uri": "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA",
                     "byteLength": 36}],
        "bufferViews": [{"buffer": 0, "byteLength": 36}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"}]}"#;
    std::fs::write(dir.join("model/model.gltf"), json).expect("write");
    dir
}

fn import(model: &Path, project: &Path, extra: &[&str]) -> String {
    let out = editor().arg("import").arg(model).arg("--into").arg(project).args(extra).output().expect("editor runs");
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(out.status.success(), "import fails: {stdout}{}", String::from_utf8_lossy(&out.stderr));
    stdout
}

fn cache_entries(project: &Path) -> usize {
    std::fs::read_dir(project.join(".editor/cache/textures")).map_or(0, Iterator::count)
}

#[test]
fn a_second_import_into_the_project_reads_its_texture_cache() {
    let dir = model_folder("twice");
    let (model, project) = (dir.join("model/model.gltf"), dir.join("project"));
    let first = import(&model, &project, &[]);
    assert!(first.contains("2 textures (0 from the cache, 2 compressed"), "{first}");
    assert_eq!(cache_entries(&project), 2, "BC7 base colour and BC5 normal map cached");
    let second = import(&model, &project, &[]);
    assert!(second.contains("2 textures (2 from the cache, 0 compressed"), "{second}");
}

#[test]
fn compression_can_be_turned_off_for_an_import() {
    let dir = model_folder("off");
    let (model, project) = (dir.join("model/model.gltf"), dir.join("project"));
    let out = import(&model, &project, &["--no-texture-compression"]);
    assert!(out.contains("2 textures (0 from the cache, 0 compressed"), "{out}");
    assert_eq!(cache_entries(&project), 0);
}
