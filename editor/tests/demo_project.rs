//! The demo project that `cargo run --release` opens: it must load, contain what the README
//! promises and render. `DEMO_REGENERATE=1 cargo test -p editor --test demo_project` rebuilds
//! it from the commands below; its models are imported from the built-in `assets/` folder.

use std::path::{Path, PathBuf};

use editor::core::{CreateKind, Editor, EditorCommand};

/// A headless editor on the CPU adapter (see `renderer::headless::test_renderer`).
fn editor() -> Option<Editor> {
    renderer::headless::test_renderer(false).map(Editor::new)
}

fn demo_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../projects/demo")
}

/// A quaternion as the RON tuple the records use.
fn quat_ron(q: glam::Quat) -> String {
    format!("({}, {}, {}, {})", q.x, q.y, q.z, q.w)
}

fn id_named(ed: &Editor, name: &str) -> u64 {
    let e = ed.world.hierarchy_order().into_iter().find(|e| ed.world.name(*e) == name).expect("entity by name");
    ed.world.id_of(e).expect("id")
}

fn set(ed: &mut Editor, id: u64, field: &str, value: &str) {
    ed.execute(EditorCommand::SetField { id, field: field.into(), value: value.into() }).expect("set field");
}

fn create(ed: &mut Editor, kind: CreateKind, name: &str, parent: Option<u64>, at: [f32; 3]) -> u64 {
    ed.execute(EditorCommand::Create { kind, parent, position: Some(at) }).expect("create");
    let id = ed.selection[0];
    ed.execute(EditorCommand::Rename { id, name: name.into() }).expect("rename");
    id
}

fn material(ed: &mut Editor, key: &str, base: [f32; 4], metallic: f32, roughness: f32) {
    let def =
        ecs_bridge::MaterialDef { label: key.into(), base_color: base, metallic, roughness, ..Default::default() };
    ed.execute(EditorCommand::SetMaterial { key: key.into(), def: Box::new(def), merge: None }).expect("material");
}

fn build_demo(ed: &mut Editor, dir: &Path) {
    let _ = std::fs::remove_dir_all(dir);
    ed.execute(EditorCommand::NewProject { path: dir.to_owned(), overwrite: false }).expect("new project");
    for (bit, name, color) in [(0u8, "Sweep", [230u8, 120, 60]), (1, "Props", [80, 160, 230])] {
        ed.execute(EditorCommand::SetGroupDef {
            bit,
            def: Some(ecs_bridge::GroupDef { name: name.into(), color, locked: false }),
        })
        .expect("group");
    }
    material(ed, "ground", [0.32, 0.33, 0.35, 1.0], 0.0, 0.85);
    let ground = create(ed, CreateKind::Plane, "Ground", None, [0.0, 0.0, 0.0]);
    set(ed, ground, "materials", "[\"ground\"]");
    set(ed, ground, "scale", "(2.0, 1.0, 2.0)");
    set(ed, ground, "movability", "Static");

    let sweep = create(ed, CreateKind::Empty, "Material sweep", None, [0.0, 0.0, -1.0]);
    for row in 0..5 {
        for col in 0..5 {
            let roughness = 0.05 + 0.95 * col as f32 / 4.0;
            let metallic = row as f32 / 4.0;
            let key = format!("sweep/r{roughness:.2} m{metallic:.2}");
            let base = [0.9 + 0.05 * metallic, 0.3 + 0.5 * metallic, 0.15 + 0.25 * metallic, 1.0];
            material(ed, &key, base, metallic, roughness);
            let at = [(col as f32 - 2.0) * 1.05, 0.5, (row as f32 - 2.0) * 1.05];
            let s = create(ed, CreateKind::Sphere, &format!("Sphere r{roughness:.2} m{metallic:.2}"), Some(sweep), at);
            set(ed, s, "materials", &format!("[\"{key}\"]"));
            ed.execute(EditorCommand::SetGroups { ids: vec![s], groups: 1 }).expect("groups");
        }
    }

    let props = create(ed, CreateKind::Empty, "Props", None, [4.5, 0.0, 0.5]);
    material(ed, "props/crate", [0.62, 0.45, 0.25, 1.0], 0.0, 0.7);
    material(ed, "props/steel", [0.8, 0.8, 0.82, 1.0], 1.0, 0.3);
    material(ed, "props/blue", [0.15, 0.35, 0.8, 1.0], 0.0, 0.4);
    for (name, kind, at, scale, key) in [
        ("Crate", CreateKind::Cube, [0.0, 0.5, 0.0], "(1.0, 1.0, 1.0)", "props/crate"),
        ("Small crate", CreateKind::Cube, [0.2, 1.3, 0.1], "(0.6, 0.6, 0.6)", "props/crate"),
        ("Steel ball", CreateKind::Sphere, [1.1, 0.35, 0.9], "(0.7, 0.7, 0.7)", "props/steel"),
        ("Pillar", CreateKind::Cube, [-1.2, 1.0, -1.0], "(0.4, 2.0, 0.4)", "props/blue"),
    ] {
        let id = create(ed, kind, name, Some(props), at);
        set(ed, id, "scale", scale);
        set(ed, id, "materials", &format!("[\"{key}\"]"));
    }
    let prop_ids: Vec<u64> = ["Crate", "Small crate", "Steel ball", "Pillar"].iter().map(|n| id_named(ed, n)).collect();
    ed.execute(EditorCommand::SetGroups { ids: prop_ids, groups: 2 }).expect("groups");

    ed.execute(EditorCommand::Import {
        file: editor::core::builtin::asset("models/bench/bench.obj"),
        parent: None,
        position: Some([-4.5, 0.0, 0.8]),
    })
    .expect("import bench");
    let bench = ed.selection[0];
    set(ed, bench, "rotation", &quat_ron(glam::Quat::from_rotation_y(0.5)));
    let bench_parts: Vec<u64> = ed
        .world
        .subtree(ed.world.entity(bench).expect("bench"))
        .into_iter()
        .filter_map(|e| ed.world.id_of(e))
        .collect();
    ed.execute(EditorCommand::SetGroups { ids: bench_parts, groups: 2 }).expect("groups");

    let sun = create(ed, CreateKind::DirectionalLight, "Sun", None, [0.0, 8.0, 0.0]);
    // The sun shines from behind the scene towards the camera, so shadows fall into view.
    let sun_travel = glam::Vec3::new(0.35, -0.75, 0.55).normalize();
    set(ed, sun, "rotation", &quat_ron(glam::Quat::from_rotation_arc(glam::Vec3::NEG_Z, sun_travel)));
    let warm = create(ed, CreateKind::PointLight, "Warm lamp", None, [-2.8, 1.5, 2.0]);
    set(ed, warm, "light.color", "(1.0, 0.45, 0.15)");
    let cool = create(ed, CreateKind::PointLight, "Cool lamp", None, [2.8, 1.3, 2.2]);
    set(ed, cool, "light.color", "(0.2, 0.45, 1.0)");
    let spot = create(ed, CreateKind::SpotLight, "Spot", None, [4.5, 4.0, 2.5]);
    set(ed, spot, "light.color", "(0.4, 1.0, 0.35)");
    set(ed, spot, "rotation", &quat_ron(glam::Quat::from_rotation_x(-1.05)));
    ed.camera.set_viewpoint(&ecs_bridge::Viewpoint {
        eye: [0.0, 5.5, 11.0],
        target: [0.0, 0.6, 0.0],
        fov_y_deg: 50.0,
        ortho_half_height_m: None,
    });
    ed.execute(EditorCommand::Save).expect("save");
}

#[test]
fn demo_project_opens_and_renders() {
    let Some(mut ed) = editor() else { return };
    if std::env::var_os("DEMO_REGENERATE").is_some() {
        build_demo(&mut ed, &demo_dir());
    }
    ed.execute(EditorCommand::OpenProject { path: demo_dir(), scene: None }).expect("the demo project opens");
    assert!(ed.world.len() > 35, "{} entities", ed.world.len());
    assert_eq!(ed.world.group_defs().len(), 2);
    let report = ed.sync_now().clone();
    assert!(report.errors.is_empty(), "{:?}", report.errors);
    assert!(ed.renderer().expect("a renderer").scene.light_count() >= 4);
    let image = ed.screenshot((640, 360)).expect("render");
    let mean =
        image.pixels().map(|p| u32::from(p[0]) + u32::from(p[1]) + u32::from(p[2])).sum::<u32>() / (640 * 360 * 3);
    assert!(mean > 30, "the demo is lit (mean {mean})");
    if std::env::var_os("DEMO_REGENERATE").is_some() {
        image.save(std::env::temp_dir().join("demo_project.png")).expect("save preview");
    }
}

#[test]
fn the_demo_models_are_the_built_in_ones() {
    for file in ["bench.obj", "bench.mtl"] {
        let shipped = std::fs::read(editor::core::builtin::asset(&format!("models/bench/{file}"))).expect("built-in");
        let demo = std::fs::read(demo_dir().join("assets/bench").join(file)).expect("the demo's copy");
        assert!(shipped == demo, "projects/demo/assets/bench/{file} differs from assets/models/bench/{file}");
    }
}
