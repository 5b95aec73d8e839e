//! KTX2 textures (KHR_texture_basisu) on import and on screen: BC1/BC7 payloads keep their
//! blocks and every mip (no re-encode, Zstandard inflated), RGBA8 payloads become pixels,
//! ETC1S and UASTC transcode to BC7, a KTX2 source is chosen over a PNG fallback, malformed
//! files leave the texture out with a clear warning (never a panic), and a KTX2-textured quad
//! renders the colours of its PNG twin at 256x256, from its blocks where the device samples BC
//! and decoded to RGBA8 where it does not. The models are `tests/data/ktx2/`
//! (made by its `make_ktx2.py`).

use std::path::{Path, PathBuf};

use ecs_bridge::import::{ImportLimits, ImportedScene, TextureCompression, import_file};
use glam::{Mat4, Vec3};
use image::RgbaImage;
use renderer::block_texture::{BlockFormat, cpu};
use renderer::image_diff::{Tolerance, compare};
use renderer::{Camera, ColorSpace, DeviceOptions, Movability, ObjectDesc, Renderer, TextureData};

const RED: [u8; 4] = [255, 1, 1, 255];
const GREEN: [u8; 4] = [1, 255, 1, 255];
const BLUE: [u8; 4] = [1, 1, 255, 255];
const WHITE: [u8; 4] = [255; 4];
/// Levels 2, 3 and 4 of the hand-made 16x16 files (make_ktx2.py's LOWER_MIPS).
const LOWER_MIPS: [[u8; 4]; 3] = [[65, 1, 1, 255], [1, 65, 1, 255], [1, 1, 65, 255]];

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/ktx2").join(name)
}

/// Compression off (no cache folder): what is compressed comes from the file.
fn plain_limits() -> ImportLimits {
    ImportLimits { textures: TextureCompression { enabled: false, cache_dir: None }, ..ImportLimits::default() }
}

fn import(name: &str) -> ImportedScene {
    let scene = import_file(&data(name), &plain_limits()).unwrap_or_else(|e| panic!("{name}: {e}"));
    assert!(scene.warnings.is_empty(), "{name}: {:?}", scene.warnings);
    assert_eq!(scene.textures.len(), 1, "{name}: one texture");
    scene
}

fn close(a: [u8; 4], b: [u8; 4], tolerance: u8) -> bool {
    a.iter().zip(&b).all(|(x, y)| x.abs_diff(*y) <= tolerance)
}

/// The quadrant colours of an image (top left, top right, bottom left, bottom right).
fn quadrants(image: &RgbaImage) -> [[u8; 4]; 4] {
    let (w, h) = image.dimensions();
    let at = |x: u32, y: u32| image.get_pixel(x, y).0;
    [at(w / 4, h / 4), at(3 * w / 4, h / 4), at(w / 4, 3 * h / 4), at(3 * w / 4, 3 * h / 4)]
}

fn assert_quadrants(what: &str, image: &RgbaImage, tolerance: u8) {
    let got = quadrants(image);
    for (g, want) in got.iter().zip([RED, GREEN, BLUE, WHITE]) {
        assert!(close(*g, want, tolerance), "{what}: quadrants {got:?}, expected red, green, blue, white");
    }
}

/// Asserts the hand-made 16x16 file's five levels: quadrants in 0 and 1, one colour below.
fn assert_hand_made_levels(what: &str, texture: &TextureData, format: BlockFormat, tolerance: u8) {
    let blocks = texture.compressed.as_ref().unwrap_or_else(|| panic!("{what}: kept as blocks"));
    assert_eq!(blocks.format, format, "{what}: format");
    assert_eq!((blocks.width, blocks.height, blocks.levels.len()), (16, 16, 5), "{what}: size and mips");
    assert!(texture.rgba8.is_empty(), "{what}: no pixels beside the blocks");
    for level in 0..2 {
        assert_quadrants(&format!("{what} level {level}"), &cpu::decode_level(blocks, level), tolerance);
    }
    for (level, want) in (2..5).zip(LOWER_MIPS) {
        let decoded = cpu::decode_level(blocks, level);
        assert!(
            decoded.pixels().all(|p| close(p.0, want, tolerance)),
            "{what} level {level}: {:?}",
            decoded.get_pixel(0, 0)
        );
    }
}

#[test]
fn bc7_ktx2_keeps_its_blocks_and_every_mip() {
    let scene = import("quad_bc7.gltf");
    assert_hand_made_levels("bc7", &scene.textures[0], BlockFormat::Bc7Srgb, 0);
    assert_eq!((scene.stats.textures_encoded, scene.stats.texture_cache_hits), (0, 0), "no re-encode");
    // The blocks are the file's own bytes: level 0 is the last thing in the file.
    let file = std::fs::read(data("bc7_srgb.ktx2")).expect("read");
    assert!(file.ends_with(&scene.textures[0].compressed.as_ref().expect("blocks").levels[0]));
    assert_eq!(scene.textures[0].color_space, ColorSpace::Srgb);
}

#[test]
fn zstandard_supercompressed_bc7_inflates_to_the_same_blocks() {
    let plain = import("quad_bc7.gltf");
    let zstd = import("quad_bc7_zstd.gltf");
    assert!(zstd.textures[0].compressed == plain.textures[0].compressed, "same blocks after inflating");
}

#[test]
fn bc1_ktx2_keeps_its_blocks() {
    let scene = import("quad_bc1.gltf");
    // BC1 holds 565 colours: 1 reads as 0, 65 as 66.
    assert_hand_made_levels("bc1", &scene.textures[0], BlockFormat::Bc1Srgb, 1);
}

#[test]
fn rgba8_ktx2_becomes_pixels_and_is_encoded_like_any_image() {
    let scene = import("quad_rgba8_zstd.gltf");
    let texture = &scene.textures[0];
    assert!(texture.compressed.is_none());
    let image = RgbaImage::from_raw(texture.width, texture.height, texture.rgba8.clone()).expect("16x16 RGBA8");
    assert_eq!(image.dimensions(), (16, 16));
    assert_quadrants("rgba8", &image, 0);

    // With compression on it is BC7-encoded and cached like a PNG.
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("ktx2_rgba8_cache");
    let _ = std::fs::remove_dir_all(&dir);
    let limits = ImportLimits {
        textures: TextureCompression { enabled: true, cache_dir: Some(dir.clone()) },
        ..ImportLimits::default()
    };
    let encoded = import_file(&data("quad_rgba8_zstd.gltf"), &limits).expect("import");
    assert_eq!(encoded.stats.textures_encoded, 1);
    let blocks = encoded.textures[0].compressed.as_ref().expect("encoded");
    assert_eq!((blocks.format, blocks.levels.len()), (BlockFormat::Bc7Srgb, 5));
    let again = import_file(&data("quad_rgba8_zstd.gltf"), &limits).expect("import");
    assert_eq!(again.stats.texture_cache_hits, 1, "the second import reads the cache");
}

#[test]
fn etc1s_transcodes_to_bc7_with_every_mip() {
    let scene = import("quad_etc1s.gltf");
    let blocks = scene.textures[0].compressed.as_ref().expect("transcoded to blocks");
    assert_eq!((blocks.format, blocks.width, blocks.height, blocks.levels.len()), (BlockFormat::Bc7Srgb, 32, 32, 6));
    assert_quadrants("etc1s", &cpu::decode_level(blocks, 0), 8);
    assert_eq!(scene.stats.textures_encoded, 0);
}

#[test]
fn uastc_is_chosen_over_its_png_fallback_and_transcodes_to_bc7() {
    let scene = import("quad_uastc_fallback.gltf");
    // With compression off a PNG would stay RGBA8: blocks mean the KTX2 image was read.
    let blocks = scene.textures[0].compressed.as_ref().expect("the KTX2 source, transcoded");
    assert_eq!((blocks.format, blocks.levels.len()), (BlockFormat::Bc7Srgb, 6));
    assert_quadrants("uastc", &cpu::decode_level(blocks, 0), 2);
    assert_eq!(scene.files_read.iter().filter(|f| f.extension().is_some_and(|e| e == "png")).count(), 0);
}

#[test]
fn a_ktx2_specular_glossiness_diffuse_is_baked_from_its_blocks() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("ktx2_specgloss");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("dir");
    std::fs::copy(data("bc7_srgb.ktx2"), dir.join("bc7_srgb.ktx2")).expect("copy");
    // A black specular: a dielectric whose base colour is the diffuse texture.
    let text = std::fs::read_to_string(data("quad_bc7.gltf")).expect("gltf");
    let mut json: gltf::json::Value = gltf::json::deserialize::from_str(&text).expect("JSON");
    json["materials"][0]["extensions"] = gltf::json::deserialize::from_str(
        r#"{"KHR_materials_pbrSpecularGlossiness": {"diffuseTexture": {"index": 0}, "specularFactor": [0, 0, 0]}}"#,
    )
    .expect("extension JSON");
    let gltf = gltf::json::serialize::to_string(&json).expect("JSON");
    std::fs::write(dir.join("specgloss.gltf"), gltf).expect("write");
    let scene = import_file(&dir.join("specgloss.gltf"), &plain_limits()).expect("import");
    let base = scene.materials[0].base_color_texture.expect("a baked base colour");
    let baked = &scene.textures[base.texture];
    let image = RgbaImage::from_raw(baked.width, baked.height, baked.rgba8.clone()).expect("baked pixels");
    assert_quadrants("baked from KTX2 blocks", &image, 2);
}

/// Writes `gltf_name` (a copy of quad_bc7.gltf) beside a KTX2 file holding `bytes`, imports it
/// and returns the warnings; the import itself must succeed without the texture.
fn import_damaged(dir: &Path, name: &str, bytes: &[u8]) -> Vec<String> {
    std::fs::create_dir_all(dir).expect("dir");
    let gltf = std::fs::read_to_string(data("quad_bc7.gltf")).expect("gltf");
    let ktx2 = format!("{name}.ktx2");
    std::fs::write(dir.join(&ktx2), bytes).expect("write ktx2");
    let model = dir.join(format!("{name}.gltf"));
    std::fs::write(&model, gltf.replace("bc7_srgb.ktx2", &ktx2)).expect("write gltf");
    let scene = import_file(&model, &plain_limits()).unwrap_or_else(|e| panic!("{name}: {e}"));
    assert!(scene.textures.is_empty(), "{name}: the texture is left out");
    assert!(scene.materials[0].base_color_texture.is_none(), "{name}: the material does without");
    scene.warnings
}

fn set_u32(bytes: &mut [u8], at: usize, value: u32) {
    bytes[at..at + 4].copy_from_slice(&value.to_le_bytes());
}

fn set_u64(bytes: &mut [u8], at: usize, value: u64) {
    bytes[at..at + 8].copy_from_slice(&value.to_le_bytes());
}

#[test]
fn malformed_ktx2_files_leave_the_texture_out_with_a_clear_warning() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("ktx2_malformed");
    let _ = std::fs::remove_dir_all(&dir);
    let good = std::fs::read(data("bc7_srgb.ktx2")).expect("read");
    let zstd = std::fs::read(data("bc7_srgb_zstd.ktx2")).expect("read");
    let mutate = |base: &[u8], f: &dyn Fn(&mut Vec<u8>)| {
        let mut bytes = base.to_vec();
        f(&mut bytes);
        bytes
    };
    // Level index entries start at byte 80: offset, length, uncompressed length (u64 each).
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("truncated", good[..good.len() - 40].to_vec(), "not a valid KTX2 file"),
        ("header_only", good[..60].to_vec(), "not a valid KTX2 file"),
        ("level_past_the_end", mutate(&good, &|b| set_u64(b, 80, 1 << 40)), "not a valid KTX2 file"),
        ("level_too_short", mutate(&good, &|b| set_u64(b, 88, 16)), "mip 0 has 16 bytes"),
        ("unknown_format", mutate(&good, &|b| set_u32(b, 12, 97)), "vkFormat"),
        (
            "too_many_levels",
            mutate(&good, &|b| {
                set_u32(b, 20, 4);
                set_u32(b, 24, 4);
            }),
            "5 mip levels for 4x4",
        ),
        ("level_count_past_the_index", mutate(&good, &|b| set_u32(b, 40, 9)), "not a valid KTX2 file"),
        ("cube_map", mutate(&good, &|b| set_u32(b, 36, 6)), "only single 2D images"),
        ("zlib", mutate(&good, &|b| set_u32(b, 44, 3)), "supercompression"),
        (
            "zstd_garbage",
            mutate(&zstd, &|b| {
                let end = b.len();
                b[end - 20..].fill(0x5A);
            }),
            "Zstandard",
        ),
        ("zstd_wrong_length", mutate(&zstd, &|b| set_u64(b, 96, 4096)), "declares 4096 bytes uncompressed"),
    ];
    for (name, bytes, expected) in cases {
        let warnings = import_damaged(&dir, name, &bytes);
        assert!(
            warnings.iter().any(|w| w.contains(&format!("{name}.ktx2")) && w.contains(expected)),
            "{name}: a warning naming the image and saying '{expected}': {warnings:?}"
        );
    }
}

#[test]
fn damaged_basis_payloads_never_panic_the_import() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("ktx2_basis_fuzz");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("dir");
    for source in ["etc1s.ktx2", "uastc_zstd.ktx2"] {
        let good = std::fs::read(data(source)).expect("read");
        let gltf = std::fs::read_to_string(data("quad_etc1s.gltf")).expect("gltf");
        // Deterministic byte flips over the whole file (header, index, DFD, global data, levels).
        let mut state = 0x2545_f491_u32;
        for round in 0..150 {
            let mut bytes = good.clone();
            for _ in 0..1 + round % 4 {
                state ^= state << 13;
                state ^= state >> 17;
                state ^= state << 5;
                let at = state as usize % bytes.len();
                bytes[at] ^= (state >> 24) as u8 | 1;
            }
            std::fs::write(dir.join("mutant.ktx2"), &bytes).expect("write");
            let model = dir.join("mutant.gltf");
            std::fs::write(&model, gltf.replace("etc1s.ktx2", "mutant.ktx2")).expect("gltf");
            // Ok (with or without the texture) or a clear error; a panic fails the test.
            if let Ok(scene) = import_file(&model, &plain_limits()) {
                for texture in &scene.textures {
                    texture.validate().unwrap_or_else(|e| panic!("{source} round {round}: {e}"));
                }
            }
        }
    }
}

/// A renderer on the CPU adapter; `no_bc` hides TEXTURE_COMPRESSION_BC (blocks are decoded).
fn renderer(no_bc: bool) -> Option<Renderer> {
    let options = DeviceOptions { force_no_bc: no_bc, ..DeviceOptions::default() };
    let gpu = renderer::headless::test_gpu(options)?;
    let mut r = Renderer::new(gpu).expect("the renderer starts on the CPU adapter");
    r.settings.ao.enabled = false;
    r.settings.sky.enabled = false;
    Some(r)
}

/// Draws `scene`'s quad (its one texture, unlit) filling most of a 256x256 frame; also the
/// block format the texture is sampled from (`None`: RGBA8).
fn draw_quad(r: &mut Renderer, scene: &ImportedScene, texture: &TextureData) -> (RgbaImage, Option<BlockFormat>) {
    r.clear_scene().expect("clear");
    let id = r.scene.insert_texture(texture).expect("texture");
    let sampled = r.scene.texture_format(id).expect("format");
    let format = BlockFormat::ALL.into_iter().find(|f| f.wgpu_format() == sampled);
    let material = r.scene.insert_material(scene.materials[0].to_desc(&[id])).expect("material");
    let mesh = r.scene.insert_mesh(&scene.meshes[0]).expect("mesh");
    let object = ObjectDesc {
        mesh,
        materials: vec![material],
        world_from_local: Mat4::IDENTITY,
        movability: Movability::Static,
        groups: 1,
    };
    r.scene.insert_object(object).expect("object");
    let camera = Camera::look_at(Vec3::new(0.5, 0.5, 1.6), Vec3::new(0.5, 0.5, 0.0));
    let image = r.render_to_image(&camera, (256, 256)).expect("render");
    assert_eq!(r.gpu.error_count(), 0, "no wgpu errors");
    (image, format)
}

/// The quadrant image as an RGBA8 texture of `like`'s size (the PNG twin of the KTX2 files):
/// the portable tier resamples both the same way.
fn rgba8_twin(like: &TextureData) -> TextureData {
    let half = like.width / 2;
    let quadrant =
        |x: u32, y: u32| image::Rgba([[RED, GREEN], [BLUE, WHITE]][usize::from(y >= half)][usize::from(x >= half)]);
    let image = RgbaImage::from_fn(like.width, like.height, quadrant);
    TextureData { rgba8: image.into_raw(), compressed: None, ..like.clone() }
}

#[test]
fn a_ktx2_textured_quad_renders_like_its_png_twin() {
    quads_render_like_their_png_twins(false);
}

#[test]
fn without_bc_the_ktx2_blocks_are_decoded_and_render_the_same() {
    quads_render_like_their_png_twins(true);
}

fn quads_render_like_their_png_twins(no_bc: bool) {
    let Some(mut r) = renderer(no_bc) else { return };
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("ktx2_render");
    let _ = std::fs::create_dir_all(&out);
    let suffix = if no_bc { "_no_bc" } else { "" };
    for (name, expected_format) in [
        ("quad_bc7.gltf", BlockFormat::Bc7Srgb),
        ("quad_bc1.gltf", BlockFormat::Bc1Srgb),
        ("quad_etc1s.gltf", BlockFormat::Bc7Srgb),
    ] {
        let scene = import(name);
        let texture = &scene.textures[0];
        let (image, format) = draw_quad(&mut r, &scene, texture);
        let (reference, _) = draw_quad(&mut r, &scene, &rgba8_twin(texture));
        let _ = image.save(out.join(format!("{name}{suffix}.png")));
        let _ = reference.save(out.join(format!("{name}_reference.png")));
        if no_bc {
            assert_eq!(format, None, "{name}: without BC the blocks are decoded to RGBA8");
        } else if r.caps().bindless_textures {
            assert!(r.caps().bc_textures, "Mesa 25 lavapipe offers BC formats");
            assert_eq!(format, Some(expected_format), "{name}: drawn from its blocks");
        }
        // The quad's centre is the corner of its quadrants: 40 pixels off it lies inside each
        // (the tonemapper desaturates: green draws as about (90, 207, 48)).
        let at = |x: u32, y: u32| image.get_pixel(x, y).0;
        let seen = [at(88, 88), at(168, 88), at(88, 168), at(168, 168)];
        let dominant = |p: [u8; 4], channel: usize| (0..3).all(|c| c == channel || p[channel] > p[c] + 100);
        assert!(dominant(seen[0], 0) && dominant(seen[1], 1) && dominant(seen[2], 2), "{name}: {seen:?}");
        assert!(seen[3].iter().take(3).all(|&c| c > 200), "{name}: white quadrant {seen:?}");
        let tolerance = Tolerance { pixel_delta_e: 6.0, max_differing: 0.02, max_mean_delta_e: 1.5 };
        let (diff, _) = compare(&image, &reference, &tolerance);
        println!("{name}: {format:?}, against its RGBA8 twin {diff:?}");
        assert!(diff.within(&tolerance), "{name}: draws like the RGBA8 twin: {diff:?}");
    }
}
