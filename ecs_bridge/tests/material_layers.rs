//! The layered material extensions (KHR_materials_ior, _specular, _clearcoat, _sheen) end to
//! end below the editor: `tests/data/layers_quads.gltf` (written by `tests/data/make_layers.py`)
//! imports with every factor and texture, the world's materials carry them, and a scene file
//! keeps them; the glTF Validator's own extension samples in `../shared/testdata` import with
//! their factors.

use std::path::{Path, PathBuf};

use ecs_bridge::import::{ImportLimits, import_file};
use ecs_bridge::instantiate::spawn_imported;
use ecs_bridge::{SceneFile, TrackedWorld};
use glam::Vec3;
use renderer::ColorSpace;

fn model() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/layers_quads.gltf")
}

#[test]
fn every_layer_factor_and_texture_is_imported() {
    let scene = import_file(&model(), &ImportLimits::default()).expect("import");
    assert!(scene.warnings.is_empty(), "{:?}", scene.warnings);
    let layers = |i: usize| scene.materials[i].desc.layers;
    let glass = layers(0);
    assert_eq!((glass.ior, glass.specular, glass.specular_color), (1.33, 0.5, Vec3::new(1.0, 0.5, 0.25)));
    let paint = layers(1);
    assert_eq!((paint.clearcoat, paint.clearcoat_roughness), (1.0, 0.05));
    assert_eq!(paint.ior, 1.5, "an extension's absence keeps the default");
    let velvet = layers(2);
    assert_eq!((velvet.sheen_color, velvet.sheen_roughness), (Vec3::new(0.8, 0.1, 0.4), 0.6));
    let textured = &scene.materials[3];
    let coat = textured.layer_textures[2].expect("clear coat texture");
    let sheen = textured.layer_textures[5].expect("sheen colour texture");
    assert_ne!(coat.texture, sheen.texture, "one image read as data and as colour is two textures");
    assert_eq!(scene.textures[coat.texture].color_space, ColorSpace::Linear);
    assert_eq!(scene.textures[sheen.texture].color_space, ColorSpace::Srgb);
    assert!(textured.layer_textures.iter().enumerate().all(|(i, t)| t.is_some() == (i == 2 || i == 5)));
}

#[test]
fn layers_reach_the_world_and_survive_a_scene_file() {
    let scene = import_file(&model(), &ImportLimits::default()).expect("import");
    let mut world = TrackedWorld::new();
    spawn_imported(&mut world, &scene, "assets/layers_quads.gltf", "layers", None).expect("spawn");
    let paint = world.material("layers_quads/car paint").expect("material").clone();
    assert_eq!(paint.layers.clearcoat, 1.0);
    let textured = world.material("layers_quads/textured").expect("material").clone();
    let coat = textured.layers.clearcoat_texture.as_ref().expect("coat texture");
    assert_eq!(coat.texture.path, "assets/layers_quads.gltf");

    let text = SceneFile::from_world(&world).to_ron().expect("serialise");
    let path = Path::new("layers.scene.ron");
    let reloaded = SceneFile::parse(path, &text).expect("parse").to_world(path).expect("world");
    assert_eq!(reloaded.material("layers_quads/car paint"), Some(&paint));
    assert_eq!(reloaded.material("layers_quads/textured"), Some(&textured));
    let velvet = reloaded.material("layers_quads/velvet").expect("material");
    assert_eq!(velvet.layers.sheen_color, [0.8, 0.1, 0.4]);
}

#[test]
fn the_validators_extension_samples_import_with_their_factors() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/testdata/gltf-validator/ext");
    if !root.exists() {
        assert!(std::env::var_os("CI").is_none(), "{} is missing", root.display());
        return;
    }
    let valid = |ext: &str| root.join(ext).join("data/material/valid.gltf");
    // Their textures have no images: the factors are what they test.
    let clearcoat = import_file(&valid("KHR_materials_clearcoat"), &ImportLimits::default()).expect("clearcoat");
    let l = clearcoat.materials[0].desc.layers;
    assert_eq!((l.clearcoat, l.clearcoat_roughness, l.clearcoat_normal_scale), (0.5, 1.0, 1.5));
    let sheen = import_file(&valid("KHR_materials_sheen"), &ImportLimits::default()).expect("sheen");
    assert_eq!(sheen.materials[0].desc.layers.sheen_color, Vec3::new(0.5, 0.0, 1.0));
    let specular = import_file(&valid("KHR_materials_specular"), &ImportLimits::default()).expect("specular");
    assert_eq!(specular.materials[0].desc.layers.specular, 1.0, "an empty extension is its defaults");
    assert_eq!(specular.materials[1].desc.layers.specular_color, Vec3::new(1.5, 0.0, 0.5));
    let ior = import_file(&valid("KHR_materials_ior"), &ImportLimits::default()).expect("ior");
    let iors: Vec<f32> = ior.materials.iter().map(|m| m.desc.layers.ior).collect();
    assert_eq!(&iors[..3], [2.0, 1.5, 0.0]);
    let out_of_range = root.join("KHR_materials_ior/data/material/out_of_range.gltf");
    let clamped = import_file(&out_of_range, &ImportLimits::default()).expect("out of range imports");
    assert!(clamped.materials.iter().all(|m| m.desc.layers.ior == 1.5));
    assert!(clamped.warnings.iter().any(|w| w.contains("KHR_materials_ior")), "{:?}", clamped.warnings);
}
