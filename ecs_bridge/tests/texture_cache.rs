//! Block-compressed textures cached in the project: the first import encodes (BC7 for colour,
//! BC5 for a normal map, BC4 for occlusion) and writes the cache; the second decodes no image
//! it has blocks for; damaged cache files are re-encoded with a warning; compression can be
//! turned off.

use std::path::{Path, PathBuf};

use ecs_bridge::import::{ImportLimits, ImportedScene, TextureCompression, import_file};
use image::RgbaImage;
use renderer::block_texture::BlockFormat;

/// A glTF with one material: base colour, normal, occlusion (64x64) and a 30x30
/// metallic-roughness image, which cannot be block-compressed.
fn write_model(dir: &Path) -> PathBuf {
    let png = |name: &str, size: u32, f: &dyn Fn(u32, u32) -> [u8; 4]| {
        RgbaImage::from_fn(size, size, |x, y| image::Rgba(f(x, y))).save(dir.join(name)).expect("png");
    };
    png("base.png", 64, &|x, y| [(x * 4) as u8, (y * 4) as u8, 90, 255]);
    png("normal.png", 64, &|x, _| [(128.0 + 60.0 * (x as f32 * 0.3).sin()) as u8, 128, 230, 255]);
    png("occlusion.png", 64, &|x, y| [((x + y) * 2) as u8, 0, 0, 255]);
    png("mr.png", 30, &|x, _| [0, (x * 8) as u8, 200, 255]);
    let gltf = r#"{
      "asset": {"version": "2.0"},
      "images": [{"uri": "base.png"}, {"uri": "normal.png"}, {"uri": "occlusion.png"}, {"uri": "mr.png"}],
      "textures": [{"source": 0}, {"source": 1}, {"source": 2}, {"source": 3}],
      "materials": [{
        "pbrMetallicRoughness": {"baseColorTexture": {"index": 0}, "metallicRoughnessTexture": {"index": 3}},
        "normalTexture": {"index": 1},
        "occlusionTexture": {"index": 2}
      }]
    }"#;
    let path = dir.join("model.gltf");
    std::fs::write(&path, gltf).expect("gltf");
    path
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("texture_cache").join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

fn limits(cache: &Path, enabled: bool) -> ImportLimits {
    ImportLimits {
        textures: TextureCompression { enabled, cache_dir: Some(cache.to_owned()) },
        ..ImportLimits::default()
    }
}

fn formats(scene: &ImportedScene) -> Vec<Option<BlockFormat>> {
    scene.textures.iter().map(|t| t.compressed.as_ref().map(|c| c.format)).collect()
}

/// Asserts two imports made the same textures, saying which field differs.
fn assert_same_textures(a: &ImportedScene, b: &ImportedScene, what: &str) {
    assert_eq!(a.textures.len(), b.textures.len(), "{what}: texture count");
    for (i, (x, y)) in a.textures.iter().zip(&b.textures).enumerate() {
        let describe =
            |t: &renderer::TextureData| (t.label.clone(), t.width, t.height, t.color_space, t.sampler, t.rgba8.len());
        assert_eq!(describe(x), describe(y), "{what}: texture {i}");
        assert!(x.rgba8 == y.rgba8, "{what}: texture {i} pixels differ");
        assert!(x.compressed == y.compressed, "{what}: texture {i} blocks differ");
    }
}

fn cache_files(cache: &Path) -> Vec<PathBuf> {
    let mut files: Vec<_> = std::fs::read_dir(cache).expect("cache").map(|e| e.expect("entry").path()).collect();
    files.sort();
    files
}

#[test]
fn a_second_import_reads_the_cache_and_decodes_no_cached_image() {
    let dir = temp_dir("second_import");
    let model = write_model(&dir);
    let cache = dir.join(".editor/cache/textures");
    let first = import_file(&model, &limits(&cache, true)).expect("first import");
    // Uses in first-use order: base colour, metallic-roughness, normal, occlusion.
    assert_eq!(formats(&first), [Some(BlockFormat::Bc7Srgb), None, Some(BlockFormat::Bc5), Some(BlockFormat::Bc4)]);
    assert_eq!((first.stats.images_decoded, first.stats.textures_encoded, first.stats.texture_cache_hits), (4, 3, 0));
    assert!(first.textures.iter().filter(|t| t.compressed.is_some()).all(|t| t.rgba8.is_empty()), "blocks only");
    assert_eq!(first.textures[1].rgba8.len(), 30 * 30 * 4, "30x30 stays RGBA8");
    assert_eq!(cache_files(&cache).len(), 3);

    let second = import_file(&model, &limits(&cache, true)).expect("second import");
    // Only the 30x30 image, which has no blocks, is decoded again.
    assert_eq!(
        (second.stats.images_decoded, second.stats.textures_encoded, second.stats.texture_cache_hits),
        (1, 0, 3)
    );
    assert_same_textures(&second, &first, "cached vs encoded");
    assert!(second.warnings.is_empty(), "{:?}", second.warnings);
}

#[test]
fn damaged_cache_files_are_encoded_again_with_a_warning() {
    let dir = temp_dir("damaged");
    let model = write_model(&dir);
    let cache = dir.join("cache");
    let first = import_file(&model, &limits(&cache, true)).expect("first import");
    let files = cache_files(&cache);
    // One file cut short, one with a flipped byte, one emptied.
    let bytes = std::fs::read(&files[0]).expect("read");
    std::fs::write(&files[0], &bytes[..bytes.len() / 2]).expect("truncate");
    let mut flipped = std::fs::read(&files[1]).expect("read");
    let last = flipped.len() - 1;
    flipped[last] ^= 0x40;
    std::fs::write(&files[1], flipped).expect("flip");
    std::fs::write(&files[2], b"").expect("empty");

    let again = import_file(&model, &limits(&cache, true)).expect("import with a damaged cache");
    assert_eq!((again.stats.textures_encoded, again.stats.texture_cache_hits), (3, 0));
    let damaged = again.warnings.iter().filter(|w| w.contains("texture cache") && w.contains("damaged")).count();
    assert_eq!(damaged, 3, "one warning per damaged file: {:?}", again.warnings);
    assert_same_textures(&again, &first, "encoded again");
    let healed = import_file(&model, &limits(&cache, true)).expect("import after the repair");
    assert_eq!(healed.stats.texture_cache_hits, 3, "the files were rewritten");
}

#[test]
fn compression_can_be_turned_off_and_needs_a_cache_folder() {
    let dir = temp_dir("off");
    let model = write_model(&dir);
    let off = import_file(&model, &limits(&dir.join("cache"), false)).expect("import");
    assert!(formats(&off).iter().all(Option::is_none));
    assert!(!dir.join("cache").exists(), "nothing cached");
    let no_folder =
        ImportLimits { textures: TextureCompression { enabled: true, cache_dir: None }, ..ImportLimits::default() };
    let plain = import_file(&model, &no_folder).expect("import");
    assert!(formats(&plain).iter().all(Option::is_none));
    assert_eq!(plain.textures[0].rgba8.len(), 64 * 64 * 4);
}

#[test]
fn a_texture_used_as_normal_map_and_colour_is_bc7() {
    let dir = temp_dir("shared_use");
    let model = write_model(&dir);
    // Image 1 as the normal map and as emissive: not only a normal map.
    let gltf = std::fs::read_to_string(&model).expect("read").replace(
        r#""occlusionTexture": {"index": 2}"#,
        r#""occlusionTexture": {"index": 2}, "emissiveTexture": {"index": 1}"#,
    );
    std::fs::write(&model, gltf).expect("write");
    let scene = import_file(&model, &limits(&dir.join("cache"), true)).expect("import");
    // The emissive use is sRGB: a texture of its own (BC7 sRGB); the linear normal use stays
    // linear and only a normal map, so BC5.
    assert!(formats(&scene).contains(&Some(BlockFormat::Bc7Srgb)));
    assert!(formats(&scene).contains(&Some(BlockFormat::Bc5)));
}

#[test]
fn encoding_time_does_not_count_against_the_import_time_limit() {
    let dir = temp_dir("time_limit");
    let model = write_model(&dir);
    // A 512x512 base colour: BC7 takes over a second here, decoding it a few milliseconds.
    let noisy = |x: u32, y: u32| image::Rgba([((x * 7) ^ (y * 13)) as u8, (x * y) as u8, (x + y) as u8, 255]);
    RgbaImage::from_fn(512, 512, noisy).save(dir.join("base.png")).expect("png");
    let limits = ImportLimits { time_limit: std::time::Duration::from_millis(300), ..limits(&dir.join("cache"), true) };
    let started = std::time::Instant::now();
    let scene = import_file(&model, &limits).expect("the import does not time out for its encoding");
    println!("import took {:?}, encoding {:?}", started.elapsed(), scene.stats.texture_encode_time);
    assert_eq!(scene.stats.textures_encoded, 3);
    assert!(scene.stats.texture_encode_time > limits.time_limit, "the test encodes for longer than the limit");
}
