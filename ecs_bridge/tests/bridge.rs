//! The bridge end to end on a software GPU: scripted edits produce the expected renderer
//! calls, quiet frames do no work, hierarchies propagate, and scenes round-trip through
//! their files byte for byte.

use glam::{Mat4, Quat, Vec3};
use renderer::{AdapterPreference, GpuContext, LightKind, Renderer};

use ecs_bridge::records::LightKindDef;
use ecs_bridge::{
    AssetLibrary, AssetRef, EntityRecord, FileError, LightRecord, MaterialDef, Project, SceneFile, SyncSystem,
    TrackedWorld, Transform,
};

fn renderer() -> Option<Renderer> {
    match GpuContext::new_headless(AdapterPreference::Cpu) {
        Ok(gpu) => Some(Renderer::new(gpu).expect("renderer")),
        Err(e) if std::env::var_os("CI").is_none() => {
            eprintln!("skipping GPU test: {e}");
            None
        }
        Err(e) => panic!("CI needs a GPU adapter (lavapipe): {e}"),
    }
}

fn cube_record(name: &str, x: f32) -> EntityRecord {
    let mut r = EntityRecord::named(0, name);
    r.translation = [x, 0.0, 0.0];
    r.mesh = Some(AssetRef::builtin("cube"));
    r.materials = vec!["red".into()];
    r
}

fn world_with_material() -> TrackedWorld {
    let mut w = TrackedWorld::new();
    w.set_material("red", MaterialDef { base_color: [0.8, 0.1, 0.1, 1.0], ..MaterialDef::default() });
    w
}

#[test]
fn scripted_edits_make_exactly_the_expected_renderer_calls() {
    let Some(mut r) = renderer() else { return };
    let mut world = world_with_material();
    let mut assets = AssetLibrary::new(std::env::temp_dir());
    let mut sync = SyncSystem::new();

    let a = world.spawn(cube_record("a", 0.0)).expect("spawn");
    let b = world.spawn(cube_record("b", 2.0)).expect("spawn");
    let mut lamp = EntityRecord::named(0, "lamp");
    lamp.light = Some(LightRecord {
        kind: LightKindDef::Point { intensity_cd: 10.0, range_m: 5.0 },
        color: [1.0; 3],
        casts_shadows: false,
    });
    let lamp = world.spawn(lamp).expect("spawn");
    let report = sync.sync(&mut world, &mut r.scene, &mut assets);
    assert_eq!(report.changed_entities, 3);
    assert_eq!(r.scene.object_count(), 2);
    assert_eq!(r.scene.light_count(), 1);
    // Two objects, one light, one material (shared), one hidden-groups write.
    assert_eq!(report.renderer_calls, 5, "{report:?}");
    assert!(report.errors.is_empty(), "{:?}", report.errors);

    // Quiet frames do nothing.
    for _ in 0..3 {
        let quiet = sync.sync(&mut world, &mut r.scene, &mut assets);
        assert!(!quiet.did_work(), "{quiet:?}");
    }
    assert_eq!(sync.idle_frames, 3);

    // Two writes to one entity merge into one update call.
    world.set_transform(a, Transform::from_translation(Vec3::new(0.0, 1.0, 0.0))).expect("move");
    world.set_transform(a, Transform::from_translation(Vec3::new(0.0, 2.0, 0.0))).expect("move");
    let report = sync.sync(&mut world, &mut r.scene, &mut assets);
    assert_eq!((report.changed_entities, report.renderer_calls, report.transforms_recomputed), (1, 1, 1));
    let object = world.get::<ecs_bridge::RenderLink>(a).and_then(|l| l.object).expect("linked");
    assert_eq!(r.scene.object_transform(object).expect("alive"), Mat4::from_translation(Vec3::new(0.0, 2.0, 0.0)));

    // Groups, visibility, despawn.
    world.set_groups(b, 4).expect("groups");
    assert_eq!(sync.sync(&mut world, &mut r.scene, &mut assets).renderer_calls, 1);
    world.set_visible(b, false).expect("hide");
    sync.sync(&mut world, &mut r.scene, &mut assets);
    assert_eq!(r.scene.object_count(), 1);
    world.despawn_recursive(lamp).expect("despawn");
    let report = sync.sync(&mut world, &mut r.scene, &mut assets);
    assert_eq!(report.renderer_calls, 1);
    assert_eq!(r.scene.light_count(), 0);

    // A material edit is one renderer call, whatever uses it.
    world.set_material("red", MaterialDef { roughness: 0.9, ..MaterialDef::default() });
    assert_eq!(sync.sync(&mut world, &mut r.scene, &mut assets).renderer_calls, 1);
}

#[test]
fn hierarchy_propagation_in_deep_and_wide_trees() {
    let Some(mut r) = renderer() else { return };
    let mut world = world_with_material();
    let mut assets = AssetLibrary::new(std::env::temp_dir());
    let mut sync = SyncSystem::new();
    // A chain 200 deep, each link 1 m along x.
    let mut parent = None;
    let mut chain = Vec::new();
    for i in 0..200 {
        let mut rec = cube_record(&format!("link {i}"), 1.0);
        rec.parent = parent.and_then(|p| world.id_of(p));
        let e = world.spawn(rec).expect("spawn");
        chain.push(e);
        parent = Some(e);
    }
    // A root with 1000 children.
    let hub = world.spawn(EntityRecord::named(0, "hub")).expect("hub");
    let hub_id = world.id_of(hub);
    for i in 0..1000 {
        let mut rec = cube_record(&format!("leaf {i}"), i as f32);
        rec.parent = hub_id;
        world.spawn(rec).expect("leaf");
    }
    let report = sync.sync(&mut world, &mut r.scene, &mut assets);
    assert_eq!(report.transforms_recomputed, 1201);
    let tip = *chain.last().expect("chain");
    assert!((world.global_transform(tip).w_axis.x - 200.0).abs() < 1e-3);

    // Moving the chain's root recomputes the chain only.
    world
        .set_transform(
            chain[0],
            Transform {
                rotation: Quat::from_rotation_z(std::f32::consts::FRAC_PI_2),
                ..Transform::from_translation(Vec3::X)
            },
        )
        .expect("rotate");
    let report = sync.sync(&mut world, &mut r.scene, &mut assets);
    assert_eq!(report.transforms_recomputed, 200);
    let tip_world = world.global_transform(tip).w_axis;
    assert!((tip_world.x - 1.0).abs() < 1e-2 && (tip_world.y - 199.0).abs() < 1e-2, "{tip_world}");

    // Moving the hub updates its 1000 leaves' objects.
    world.set_transform(hub, Transform::from_translation(Vec3::Y)).expect("move hub");
    let report = sync.sync(&mut world, &mut r.scene, &mut assets);
    assert_eq!(report.transforms_recomputed, 1001);
    assert_eq!(report.renderer_calls, 1000);

    // Reparenting keeps the world transform.
    let leaf = world.children(hub)[10];
    let before = world.compute_world_transform(leaf);
    world.set_parent(leaf, Some(tip), None, true).expect("reparent");
    let after = world.compute_world_transform(leaf);
    assert!(before.abs_diff_eq(after, 1e-3), "{before} vs {after}");
    assert!(world.set_parent(chain[0], Some(tip), None, true).is_err(), "cycles are refused");
}

#[test]
fn leaves_moved_with_their_parent_in_one_frame_end_where_the_hierarchy_says() {
    let Some(mut r) = renderer() else { return };
    let mut world = world_with_material();
    let mut assets = AssetLibrary::new(std::env::temp_dir());
    let mut sync = SyncSystem::new();
    let parent = world.spawn(cube_record("parent", 0.0)).expect("parent");
    let mut rec = cube_record("child", 1.0);
    rec.parent = world.id_of(parent);
    let child = world.spawn(rec).expect("child");
    let loose = world.spawn(cube_record("loose", 5.0)).expect("loose");
    sync.sync(&mut world, &mut r.scene, &mut assets);
    let object =
        |world: &TrackedWorld, e| world.get::<ecs_bridge::RenderLink>(e).and_then(|l| l.object).expect("object");
    // The child (a leaf) moves before its parent in the journal, then a loose leaf moves.
    world.set_transform(child, Transform::from_translation(Vec3::new(2.0, 0.0, 0.0))).expect("child");
    world.set_transform(parent, Transform::from_translation(Vec3::new(0.0, 3.0, 0.0))).expect("parent");
    world.set_transform(loose, Transform::from_translation(Vec3::new(0.0, 0.0, 7.0))).expect("loose");
    let report = sync.sync(&mut world, &mut r.scene, &mut assets);
    assert_eq!((report.changed_entities, report.transforms_recomputed, report.renderer_calls), (3, 3, 3));
    let expect = |world: &TrackedWorld, scene: &renderer::Scene, e, at: Vec3| {
        let got = scene.object_transform(object(world, e)).expect("alive");
        assert!(got.abs_diff_eq(Mat4::from_translation(at), 1e-6), "{got} vs {at}");
        assert!(world.global_transform(e).abs_diff_eq(Mat4::from_translation(at), 1e-6));
    };
    expect(&world, &r.scene, parent, Vec3::new(0.0, 3.0, 0.0));
    expect(&world, &r.scene, child, Vec3::new(2.0, 3.0, 0.0));
    expect(&world, &r.scene, loose, Vec3::new(0.0, 0.0, 7.0));
    // A deleted leaf and a new entity that reuses its index in the same frame stay apart.
    let loose_object = object(&world, loose);
    world.set_transform(loose, Transform::from_translation(Vec3::ONE)).expect("move");
    world.despawn_recursive(loose).expect("delete");
    let fresh = world.spawn(cube_record("fresh", 9.0)).expect("fresh");
    assert_eq!(fresh.id(), loose.id(), "hecs reuses the index");
    sync.sync(&mut world, &mut r.scene, &mut assets);
    assert!(r.scene.object_transform(loose_object).is_err(), "the deleted object is gone");
    expect(&world, &r.scene, fresh, Vec3::new(9.0, 0.0, 0.0));
    assert!(sync.sync(&mut world, &mut r.scene, &mut assets).changed_entities == 0, "a quiet frame after");
}

fn sample_world() -> TrackedWorld {
    let mut world = world_with_material();
    let root = world.spawn(EntityRecord::named(0, "Props")).expect("root");
    for i in 0..5 {
        let mut rec = cube_record(&format!("Crate {i}"), i as f32 * 1.5);
        rec.parent = world.id_of(root);
        rec.rotation = Quat::from_rotation_y(i as f32 * 0.3).to_array();
        rec.groups = 1 << (i % 3);
        world.spawn(rec).expect("crate");
    }
    let mut sun = EntityRecord::named(0, "Sun");
    sun.light = Some(LightRecord {
        kind: LightKindDef::Directional { illuminance_lux: 5.0 },
        color: [1.0, 0.9, 0.8],
        casts_shadows: true,
    });
    world.spawn(sun).expect("sun");
    world.set_hidden_groups(4);
    // A converted specular-glossiness white dielectric: base colour over 1 (1/0.96).
    world.set_material(
        "overbright",
        MaterialDef { base_color: [1.0 / 0.96, 1.0 / 0.96, 1.0, 1.0], ..MaterialDef::default() },
    );
    world
}

#[test]
fn save_load_save_is_byte_identical() {
    let dir = std::env::temp_dir().join(format!("bridge-roundtrip-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let project = Project::create(&dir, "roundtrip").expect("project");
    let path = project.scene_path("main").expect("scene path");
    let world = sample_world();
    let file = SceneFile::from_world(&world);
    file.save(&path).expect("save");
    let first = std::fs::read(&path).expect("read");
    let loaded = SceneFile::load(&path).expect("load").to_world(&path).expect("world");
    SceneFile::from_world(&loaded).save(&path).expect("save again");
    let second = std::fs::read(&path).expect("read");
    assert_eq!(String::from_utf8_lossy(&first), String::from_utf8_lossy(&second));
    assert_eq!(SceneFile::from_world(&loaded), file, "equal worlds");
    assert_eq!(loaded.len(), world.len());
    let crate3 = loaded.entity(world.id_of(world.roots()[0]).expect("id") + 4).expect("by id");
    assert_eq!(loaded.name(crate3), "Crate 3");
    let overbright = loaded.material("overbright").expect("overbright material").base_color;
    assert_eq!(overbright, [1.0 / 0.96, 1.0 / 0.96, 1.0, 1.0], "a base colour over 1 is kept as it is");
    // No temporary files left behind.
    let leftovers: Vec<_> = std::fs::read_dir(path.parent().expect("dir"))
        .expect("ls")
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().contains(".tmp"))
        .collect();
    assert!(leftovers.is_empty());
    assert_eq!(Project::open(&dir).expect("reopen").file.name, "roundtrip");
}

#[test]
fn newer_or_damaged_files_are_clear_errors_and_untouched() {
    let dir = std::env::temp_dir().join(format!("bridge-bad-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&dir);
    let newer = dir.join("newer.scene.ron");
    std::fs::write(&newer, "(format: \"scene-editor/scene\", version: 99, entities: [])\n").expect("write");
    let err = SceneFile::load(&newer).expect_err("newer");
    assert!(matches!(err, FileError::NewerVersion { found: 99, .. }), "{err}");
    assert!(err.to_string().contains("newer editor"));

    let damaged = dir.join("damaged.scene.ron");
    let good = SceneFile::from_world(&sample_world()).to_ron().expect("ron");
    let cut = &good[..good.len() / 2];
    std::fs::write(&damaged, cut).expect("write");
    let err = SceneFile::load(&damaged).expect_err("damaged");
    assert!(matches!(err, FileError::Parse { .. }), "{err}");
    assert!(err.to_string().starts_with(&damaged.display().to_string()), "{err}");
    assert_eq!(std::fs::read_to_string(&damaged).expect("still there"), cut, "never overwritten");

    let other = dir.join("other.scene.ron");
    std::fs::write(&other, "(format: \"something-else\", version: 1)").expect("write");
    assert!(matches!(SceneFile::load(&other), Err(FileError::WrongFormat { .. })));
}

#[test]
fn lights_follow_their_entity() {
    let Some(mut r) = renderer() else { return };
    let mut world = world_with_material();
    let mut assets = AssetLibrary::new(std::env::temp_dir());
    let mut sync = SyncSystem::new();
    let mut spot = EntityRecord::named(0, "spot");
    spot.light = Some(LightRecord {
        kind: LightKindDef::Spot { intensity_cd: 100.0, range_m: 10.0, inner_cone_deg: 10.0, outer_cone_deg: 20.0 },
        color: [1.0; 3],
        casts_shadows: false,
    });
    let e = world.spawn(spot).expect("spot");
    sync.sync(&mut world, &mut r.scene, &mut assets);
    let light = world.get::<ecs_bridge::Light>(e).expect("light");
    assert!(matches!(light.kind, LightKind::Spot { .. }));
    world.set_transform(e, Transform::from_translation(Vec3::new(0.0, 3.0, 0.0))).expect("move");
    assert_eq!(sync.sync(&mut world, &mut r.scene, &mut assets).renderer_calls, 1);
}
