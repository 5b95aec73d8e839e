//! KHR_materials_variants end to end below the editor: the importer reads the variant names and
//! each section's material per variant (`tests/data/variants_quad.gltf`, written by
//! `tests/data/make_variants.py`), the entities carry them, and they survive a scene file.

use std::path::{Path, PathBuf};

use ecs_bridge::import::{ImportLimits, import_file};
use ecs_bridge::instantiate::spawn_imported;
use ecs_bridge::{MaterialRef, MaterialVariants, SceneFile, TrackedWorld};
use gltf::json::Value;

fn model() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/variants_quad.gltf")
}

#[test]
fn variants_are_imported_per_section_and_unmapped_ones_keep_their_material() {
    let scene = import_file(&model(), &ImportLimits::default()).expect("import");
    assert!(scene.warnings.iter().all(|w| !w.contains("variant")), "{:?}", scene.warnings);
    assert_eq!(scene.variants, ["Red", "Green", "Blue"]);
    let switching = &scene.nodes[0];
    assert_eq!(switching.materials, [Some(0)]);
    assert_eq!(switching.material_variants, [vec![Some(0)], vec![Some(1)], vec![Some(2)]], "Red maps nothing");
    assert!(scene.nodes[1].material_variants.is_empty(), "a mesh without mappings has no variants");
}

#[test]
fn entities_carry_their_variants_through_a_scene_file() {
    let scene = import_file(&model(), &ImportLimits::default()).expect("import");
    let mut world = TrackedWorld::new();
    spawn_imported(&mut world, &scene, "assets/variants_quad.gltf", "variants", None).expect("spawn");
    let switching = world.hierarchy_order().into_iter().find(|&e| world.name(e) == "switching").expect("node");
    let variants = world.get::<MaterialVariants>(switching).expect("variants");
    let own = world.get::<MaterialRef>(switching).expect("materials").0;
    assert_eq!(variants.default, own);
    let green = variants.keys(Some("Green")).expect("Green").to_vec();
    assert_eq!(world.material(&green[0]).map(|m| m.base_color), Some([0.0, 1.0, 0.0, 1.0]));

    let text = SceneFile::from_world(&world).to_ron().expect("serialise");
    let path = Path::new("variants.scene.ron");
    let reloaded = SceneFile::parse(path, &text).expect("parse").to_world(path).expect("world");
    let again = reloaded.hierarchy_order().into_iter().find(|&e| reloaded.name(e) == "switching").expect("node");
    assert_eq!(reloaded.get::<MaterialVariants>(again), Some(variants));
    let plain = reloaded.hierarchy_order().into_iter().find(|&e| reloaded.name(e) == "plain").expect("node");
    assert_eq!(reloaded.get::<MaterialVariants>(plain), None);
    assert!(!text.contains("material_variants: None"), "entities without variants write nothing new");
}

#[test]
fn mappings_to_missing_materials_or_variants_are_errors() {
    let text = std::fs::read_to_string(model()).expect("read");
    let dir = std::env::temp_dir().join(format!("variants-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("mkdir");
    // The second mapping of the first primitive ("Blue" -> material 2), broken two ways.
    for (what, field, value) in [("material", "material", 9), ("variant", "variants", 7)] {
        let mut doc: Value = gltf::json::deserialize::from_str(&text).expect("json");
        let mapping = &mut doc["meshes"][0]["primitives"][0]["extensions"]["KHR_materials_variants"]["mappings"][1];
        mapping[field] = if field == "variants" { Value::from(vec![value]) } else { Value::from(value) };
        let bad = dir.join(format!("bad_{what}.gltf"));
        std::fs::write(&bad, gltf::json::serialize::to_string(&doc).expect("json")).expect("write");
        let error = import_file(&bad, &ImportLimits::default()).expect_err("a broken mapping");
        assert!(error.to_string().contains("KHR_materials_variants"), "{what}: {error}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
