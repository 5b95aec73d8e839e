//! Taking a material away from an entity leaves it with the default material in the renderer,
//! never with the old one: whether the entity stops naming it, or the key leaves the scene's
//! material table while the entity still names it (what undoing a new material does).

use glam::Vec3;
use renderer::{Camera, LightDesc, Movability, Renderer};

use ecs_bridge::{AssetLibrary, AssetRef, EntityRecord, MaterialDef, SyncSystem, TrackedWorld};

const SIZE: (u32, u32) = (32, 32);
const RED: [f32; 4] = [0.9, 0.05, 0.05, 1.0];

fn renderer() -> Option<Renderer> {
    renderer::headless::test_renderer(false)
}

/// A world with a red material and a cube in front of the camera that names it.
fn red_cube() -> (TrackedWorld, hecs::Entity) {
    let mut world = TrackedWorld::new();
    world.set_material("red", MaterialDef { base_color: RED, ..MaterialDef::default() });
    let mut cube = EntityRecord::named(0, "cube");
    cube.translation = [0.0, 0.0, -3.0];
    cube.mesh = Some(AssetRef::builtin("cube"));
    cube.materials = vec!["red".into()];
    let e = world.spawn(cube).expect("spawn");
    (world, e)
}

/// The centre pixel of a frame looking at the cube, in sRGB bytes.
fn centre_colour(r: &mut Renderer) -> [u8; 4] {
    let camera = Camera::look_at(Vec3::ZERO, Vec3::new(0.0, 0.0, -1.0));
    let image = r.render_to_image(&camera, SIZE).expect("render");
    image.get_pixel(SIZE.0 / 2, SIZE.1 / 2).0
}

fn is_red(px: [u8; 4]) -> bool {
    i32::from(px[0]) > i32::from(px[1]) + 60 && i32::from(px[0]) > i32::from(px[2]) + 60
}

/// The default material's look (grey), drawn by the same renderer in the same light.
fn is_grey(px: [u8; 4]) -> bool {
    let (r, g, b) = (i32::from(px[0]), i32::from(px[1]), i32::from(px[2]));
    (r - g).abs() < 12 && (r - b).abs() < 12 && r > 20
}

fn setup(r: &mut Renderer) {
    r.settings.sky.enabled = false;
    r.scene.insert_light(LightDesc::directional(Vec3::new(0.3, -0.5, -1.0), Vec3::ONE, 4.0), Movability::Movable);
}

#[test]
fn an_entity_that_stops_naming_its_material_gets_the_default_one() {
    let Some(mut r) = renderer() else { return };
    setup(&mut r);
    let (mut world, e) = red_cube();
    let mut assets = AssetLibrary::new(std::env::temp_dir());
    let mut sync = SyncSystem::new();
    sync.sync(&mut world, &mut r.scene, &mut assets);
    assert!(is_red(centre_colour(&mut r)), "the cube starts red");

    world.set_materials(e, Vec::new()).expect("tracked write");
    let report = sync.sync(&mut world, &mut r.scene, &mut assets);
    assert!(report.errors.is_empty(), "{:?}", report.errors);
    let px = centre_colour(&mut r);
    assert!(is_grey(px), "the default material is drawn, not the old red: {px:?}");
}

#[test]
fn a_material_removed_from_the_table_falls_back_to_the_default() {
    let Some(mut r) = renderer() else { return };
    setup(&mut r);
    let (mut world, _) = red_cube();
    let mut assets = AssetLibrary::new(std::env::temp_dir());
    let mut sync = SyncSystem::new();
    sync.sync(&mut world, &mut r.scene, &mut assets);
    assert!(is_red(centre_colour(&mut r)), "the cube starts red");

    // What undoing "new material" does: the key leaves the table, the entity still names it.
    world.remove_material("red");
    sync.sync(&mut world, &mut r.scene, &mut assets);
    let px = centre_colour(&mut r);
    assert!(is_grey(px), "the default material is drawn, not the old red: {px:?}");

    // Redo: the key comes back and the entity is red again.
    world.set_material("red", MaterialDef { base_color: RED, ..MaterialDef::default() });
    sync.sync(&mut world, &mut r.scene, &mut assets);
    assert!(is_red(centre_colour(&mut r)), "the restored key is drawn again");
}

#[test]
fn a_key_missing_from_the_table_keeps_its_section_and_is_picked_up_when_added() {
    let Some(mut r) = renderer() else { return };
    setup(&mut r);
    let mut world = TrackedWorld::new();
    let mut cube = EntityRecord::named(0, "cube");
    cube.translation = [0.0, 0.0, -3.0];
    cube.mesh = Some(AssetRef::builtin("cube"));
    cube.materials = vec!["later".into()];
    world.spawn(cube).expect("spawn");
    let mut assets = AssetLibrary::new(std::env::temp_dir());
    let mut sync = SyncSystem::new();
    let report = sync.sync(&mut world, &mut r.scene, &mut assets);
    assert_eq!(report.errors.len(), 1, "the missing key is reported: {:?}", report.errors);
    let px = centre_colour(&mut r);
    assert!(is_grey(px), "a missing key draws the default material: {px:?}");

    world.set_material("later", MaterialDef { base_color: RED, ..MaterialDef::default() });
    sync.sync(&mut world, &mut r.scene, &mut assets);
    assert!(is_red(centre_colour(&mut r)), "adding the key later gives the entity its material");
}
