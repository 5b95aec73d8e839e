//! Every editor command and its undo/redo on a headless editor, including reparenting,
//! multi-select edits, drags merged into one step, import and save/reopen.

use editor::core::{CreateKind, Editor, EditorCommand, SelectMode};
use glam::Vec3;

/// A headless editor on the CPU adapter (see `renderer::headless::test_renderer`).
fn editor() -> Option<Editor> {
    renderer::headless::test_renderer(false).map(Editor::new)
}

fn temp_project(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("editor-cmd-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn create(ed: &mut Editor, kind: CreateKind) -> u64 {
    ed.execute(EditorCommand::Create { kind, parent: None, position: None }).expect("create");
    ed.selection[0]
}

fn translation(ed: &Editor, id: u64) -> Vec3 {
    let e = ed.world.entity(id).expect("alive");
    ed.world.get::<ecs_bridge::Transform>(e).expect("transform").translation
}

#[test]
fn create_delete_duplicate_and_their_undo() {
    let Some(mut ed) = editor() else { return };
    let cube = create(&mut ed, CreateKind::Cube);
    let light = create(&mut ed, CreateKind::PointLight);
    assert_eq!(ed.world.len(), 2);
    ed.sync_now();
    assert_eq!(ed.renderer().expect("a renderer").scene.object_count(), 1);

    ed.execute(EditorCommand::Delete { ids: vec![cube] }).expect("delete");
    assert!(ed.world.entity(cube).is_none());
    ed.sync_now();
    assert_eq!(ed.renderer().expect("a renderer").scene.object_count(), 0);
    ed.execute(EditorCommand::Undo).expect("undo");
    assert!(ed.world.entity(cube).is_some(), "undo restores the deleted entity with its id");
    ed.sync_now();
    assert_eq!(ed.renderer().expect("a renderer").scene.object_count(), 1);
    ed.execute(EditorCommand::Redo).expect("redo");
    assert!(ed.world.entity(cube).is_none());
    ed.execute(EditorCommand::Undo).expect("undo again");

    ed.execute(EditorCommand::Duplicate { ids: vec![cube, light] }).expect("duplicate");
    assert_eq!(ed.world.len(), 4);
    let copies = ed.selection.clone();
    assert_eq!(copies.len(), 2);
    assert!(ed.world.name(ed.world.entity(copies[0]).expect("copy")).ends_with("copy"));
    ed.execute(EditorCommand::Undo).expect("undo duplicate");
    assert_eq!(ed.world.len(), 2);
    assert_eq!(ed.undo.undo_label(), Some("Create Point Light"));
}

#[test]
fn multi_select_edits_and_drags_are_one_step() {
    let Some(mut ed) = editor() else { return };
    let a = create(&mut ed, CreateKind::Cube);
    let b = create(&mut ed, CreateKind::Sphere);
    ed.execute(EditorCommand::Select { ids: vec![a], mode: SelectMode::Replace }).expect("select");
    ed.execute(EditorCommand::Select { ids: vec![b], mode: SelectMode::Add }).expect("extend");
    assert_eq!(ed.selection, vec![a, b]);
    let steps_before = ed.undo.len();
    // A drag: 20 frames of edits to both selected entities, same merge key.
    for frame in 1..=20 {
        let records = [a, b]
            .iter()
            .map(|id| {
                let e = ed.world.entity(*id).expect("alive");
                let mut r = ed.world.record_of(e).expect("record");
                r.translation[0] = frame as f32 * 0.1;
                r
            })
            .collect();
        ed.execute(EditorCommand::Edit { records, label: "Move".into(), merge: Some("drag-1".into()) }).expect("edit");
    }
    ed.undo.seal();
    assert_eq!(ed.undo.len(), steps_before + 1, "one undo step per drag");
    assert!((translation(&ed, a).x - 2.0).abs() < 1e-5 && (translation(&ed, b).x - 2.0).abs() < 1e-5);
    ed.execute(EditorCommand::Undo).expect("undo drag");
    assert_eq!(translation(&ed, a).x, 0.0);
    assert_eq!(translation(&ed, b).x, 0.0);

    ed.execute(EditorCommand::SetField { id: a, field: "translation.1".into(), value: "3.5".into() })
        .expect("set field");
    assert_eq!(translation(&ed, a).y, 3.5);
    ed.execute(EditorCommand::SetGroups { ids: vec![a, b], groups: 0b110 }).expect("groups");
    ed.execute(EditorCommand::SetVisible { ids: vec![b], visible: false }).expect("hide");
    ed.sync_now();
    assert_eq!(ed.renderer().expect("a renderer").scene.object_count(), 1);
    ed.execute(EditorCommand::Undo).expect("undo hide");
    ed.sync_now();
    assert_eq!(ed.renderer().expect("a renderer").scene.object_count(), 2);
    ed.execute(EditorCommand::Rename { id: a, name: "Crate".into() }).expect("rename");
    assert_eq!(ed.world.name(ed.world.entity(a).expect("a")), "Crate");
    ed.execute(EditorCommand::Select { ids: vec![a], mode: SelectMode::Toggle }).expect("toggle");
    assert_eq!(ed.selection, vec![b]);
}

#[test]
fn reparent_keeps_world_transform_and_undoes() {
    let Some(mut ed) = editor() else { return };
    let parent = create(&mut ed, CreateKind::Empty);
    let child = create(&mut ed, CreateKind::Cube);
    ed.execute(EditorCommand::SetField { id: parent, field: "translation.0".into(), value: "5.0".into() })
        .expect("move");
    ed.execute(EditorCommand::SetField { id: child, field: "translation.2".into(), value: "2.0".into() })
        .expect("move");
    ed.execute(EditorCommand::Reparent { id: child, parent: Some(parent), index: None }).expect("reparent");
    let c = ed.world.entity(child).expect("child");
    assert_eq!(ed.world.parent(c), ed.world.entity(parent));
    let world_pos = ed.world.compute_world_transform(c).w_axis.truncate();
    assert!(world_pos.abs_diff_eq(Vec3::new(0.0, 0.0, 2.0), 1e-4), "{world_pos}");
    assert!((translation(&ed, child).x + 5.0).abs() < 1e-4, "local transform compensates");
    ed.execute(EditorCommand::Undo).expect("undo");
    assert_eq!(ed.world.parent(c), None);
    assert_eq!(translation(&ed, child), Vec3::new(0.0, 0.0, 2.0));
    ed.execute(EditorCommand::Redo).expect("redo");
    assert_eq!(ed.world.parent(c), ed.world.entity(parent));
    // Deleting the parent deletes the child; undo brings both back, hierarchy intact.
    ed.execute(EditorCommand::Delete { ids: vec![parent] }).expect("delete");
    assert_eq!(ed.world.len(), 0);
    ed.execute(EditorCommand::Undo).expect("undo delete");
    assert_eq!(ed.world.len(), 2);
    assert_eq!(ed.world.parent(ed.world.entity(child).expect("child")), ed.world.entity(parent));
    assert!(ed.execute(EditorCommand::Reparent { id: parent, parent: Some(child), index: None }).is_err(), "no cycles");
}

#[test]
fn import_save_and_reopen_restore_the_scene() {
    let Some(mut ed) = editor() else { return };
    let dir = temp_project("io");
    ed.execute(EditorCommand::NewProject { path: dir.clone(), overwrite: false }).expect("new project");
    // A built-in starter model: this test needs nothing outside the repository.
    let model = editor::core::builtin::asset("models/BoxTextured/BoxTextured.glb");
    ed.execute(EditorCommand::Import { file: model, parent: None, position: Some([1.0, 0.0, 0.0]) }).expect("import");
    assert!(ed.world.len() >= 2);
    ed.execute(EditorCommand::Undo).expect("undo import");
    assert_eq!(ed.world.len(), 0);
    ed.execute(EditorCommand::Redo).expect("redo import");
    assert!(ed.world.len() >= 2);
    assert!(dir.join("assets/BoxTextured/BoxTextured.glb").exists(), "the model is copied into the project");
    let cube = create(&mut ed, CreateKind::Cube);
    ed.execute(EditorCommand::SetField { id: cube, field: "translation.1".into(), value: "1.25".into() })
        .expect("move");
    assert!(ed.dirty);
    assert!(ed.title().starts_with(editor::core::UNSAVED_MARKER));
    ed.execute(EditorCommand::Save).expect("save");
    assert!(!ed.dirty);
    let count = ed.world.len();
    let image_before = ed.screenshot((64, 64)).expect("render");

    let Some(mut reopened) = editor() else { return };
    reopened.execute(EditorCommand::OpenProject { path: dir.clone(), scene: None }).expect("open");
    assert_eq!(reopened.world.len(), count);
    assert_eq!(translation(&reopened, cube).y, 1.25);
    reopened.camera = ed.camera;
    let image_after = reopened.screenshot((64, 64)).expect("render");
    let differing = image_before.pixels().zip(image_after.pixels()).filter(|(a, b)| a != b).count();
    assert!(differing < 64, "the reopened scene renders the same ({differing} pixels differ)");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_new_starter_project_opens_on_the_built_in_default_environment() {
    let Some(mut ed) = editor() else { return };
    let dir = temp_project("starter");
    ed.execute(EditorCommand::NewStarterProject { path: dir.clone(), overwrite: false }).expect("new project");
    let names: Vec<String> = ed.world.hierarchy_order().into_iter().map(|e| ed.world.name(e).to_string()).collect();
    assert_eq!(names, ["Ground", "Sun"], "File > New starts from assets/environments/default.scene.ron");
    assert!(!ed.dirty, "a new project is saved");
    assert!(ed.undo.is_empty(), "and has nothing to undo");
    let report = ed.sync_now().clone();
    assert!(report.errors.is_empty(), "{:?}", report.errors);
    assert!(ed.renderer().expect("a renderer").scene.light_count() >= 1, "the sun is a light");
    let saved = ecs_bridge::SceneFile::load(&dir.join("scenes/main.scene.ron")).expect("saved scene");
    assert_eq!(saved.entities.len(), 2);
    let image = ed.screenshot((96, 96)).expect("render");
    let mean = image.pixels().map(|p| u32::from(p[0]) + u32::from(p[1]) + u32::from(p[2])).sum::<u32>() / (96 * 96 * 3);
    assert!(mean > 30, "the default environment is lit (mean {mean})");
    let _ = std::fs::remove_dir_all(dir);
}

/// A fresh folder holding a new project (`project/`) for `ed`, with room beside it for the
/// model files a test writes.
fn project_beside_a_model(ed: &mut Editor, name: &str) -> std::path::PathBuf {
    let dir = temp_project(name);
    std::fs::create_dir_all(&dir).expect("dir");
    ed.execute(EditorCommand::NewProject { path: dir.join("project"), overwrite: false }).expect("project");
    dir
}

/// A GLB of one triangle drawn by `EXT_mesh_gpu_instancing` at `translations` (rotated about
/// Y by `yaw_rad` and scaled by `scale` each), under a node at `node_translation` scaled 2x.
fn instanced_glb(translations: &[[f32; 3]], yaw_rad: f32, scale: f32, node_translation: [f32; 3]) -> Vec<u8> {
    instanced_glb_with(
        translations,
        yaw_rad,
        scale,
        node_translation,
        r#"{"TRANSLATION": 1, "ROTATION": 2, "SCALE": 3, "_ID": 1}"#,
    )
}

/// Like [`instanced_glb`], naming the instancing `attributes` (accessors 1 to 3 hold the
/// translations, rotations and scales).
fn instanced_glb_with(
    translations: &[[f32; 3]],
    yaw_rad: f32,
    scale: f32,
    node_translation: [f32; 3],
    attributes: &str,
) -> Vec<u8> {
    let count = translations.len();
    let mut bin: Vec<u8> =
        [0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0].iter().flat_map(|f| f.to_le_bytes()).collect();
    let (s, c) = (yaw_rad * 0.5).sin_cos();
    let t_offset = bin.len();
    bin.extend(translations.iter().flatten().flat_map(|f| f.to_le_bytes()));
    let r_offset = bin.len();
    bin.extend((0..count).flat_map(|_| [0.0f32, s, 0.0, c]).flat_map(f32::to_le_bytes));
    let s_offset = bin.len();
    bin.extend((0..count).flat_map(|_| [scale; 3]).flat_map(f32::to_le_bytes));
    let [nx, ny, nz] = node_translation;
    let json = format!(
        r#"{{"asset": {{"version": "2.0"}}, "extensionsUsed": ["EXT_mesh_gpu_instancing"],
        "extensionsRequired": ["EXT_mesh_gpu_instancing"], "scene": 0, "scenes": [{{"nodes": [0]}}],
        "nodes": [{{"name": "Forest", "mesh": 0, "translation": [{nx}, {ny}, {nz}], "scale": [2, 2, 2],
            "extensions": {{"EXT_mesh_gpu_instancing": {{"attributes": {attributes}}}}}}}],
        "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0}}}}]}}],
        "buffers": [{{"byteLength": {len}}}],
        "bufferViews": [{{"buffer": 0, "byteLength": 36}},
                        {{"buffer": 0, "byteOffset": {t_offset}, "byteLength": {tl}}},
                        {{"buffer": 0, "byteOffset": {r_offset}, "byteLength": {rl}}},
                        {{"buffer": 0, "byteOffset": {s_offset}, "byteLength": {tl}}}],
        "accessors": [{{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                        "min": [0, 0, 0], "max": [1, 1, 0]}},
                      {{"bufferView": 1, "componentType": 5126, "count": {count}, "type": "VEC3"}},
                      {{"bufferView": 2, "componentType": 5126, "count": {count}, "type": "VEC4"}},
                      {{"bufferView": 3, "componentType": 5126, "count": {count}, "type": "VEC3"}}]}}"#,
        len = bin.len(),
        tl = count * 12,
        rl = count * 16,
    );
    let mut json = json.into_bytes();
    json.resize(json.len().next_multiple_of(4), b' ');
    bin.resize(bin.len().next_multiple_of(4), 0);
    let mut out = Vec::new();
    out.extend(b"glTF");
    out.extend(2u32.to_le_bytes());
    out.extend(u32::try_from(28 + json.len() + bin.len()).expect("size").to_le_bytes());
    out.extend(u32::try_from(json.len()).expect("size").to_le_bytes());
    out.extend(b"JSON");
    out.extend(&json);
    out.extend(u32::try_from(bin.len()).expect("size").to_le_bytes());
    out.extend(b"BIN\0");
    out.extend(&bin);
    out
}

#[test]
fn gpu_instances_become_entities_placed_by_the_instance_then_the_node() {
    let Some(mut ed) = editor() else { return };
    let dir = project_beside_a_model(&mut ed, "instancing");
    let file = dir.join("forest.glb");
    let translations = [[0.0, 0.0, 0.0], [3.0, 0.0, 0.0], [0.0, 0.0, -5.0]];
    let yaw = std::f32::consts::FRAC_PI_2;
    std::fs::write(&file, instanced_glb(&translations, yaw, 0.5, [10.0, 0.0, 0.0])).expect("write");
    ed.execute(EditorCommand::Import { file, parent: None, position: None }).expect("import");
    ed.sync_now();
    let world = &ed.world;
    let root = world.entity(ed.selection[0]).expect("imported root");
    let meshes: Vec<_> =
        world.subtree(root).into_iter().filter(|e| world.get::<ecs_bridge::MeshRef>(*e).is_some()).collect();
    assert_eq!(meshes.len(), 3, "one entity with the mesh per instance");
    let forest = world.subtree(root).into_iter().find(|e| world.name(*e) == "Forest").expect("the node");
    assert!(world.get::<ecs_bridge::MeshRef>(forest).is_none(), "the instanced node itself draws nothing");
    let mut got: Vec<Vec3> =
        meshes.iter().map(|e| world.global_transform(*e).transform_point3(Vec3::new(1.0, 0.0, 0.0))).collect();
    got.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.z.total_cmp(&b.z)));
    // The triangle's (1, 0, 0) corner: instance scale 0.5 and a quarter turn about Y give
    // (0, 0, -0.5), plus the instance translation, then the node's scale 2 and translation.
    let mut want: Vec<Vec3> = translations
        .iter()
        .map(|t| (Vec3::from_array(*t) + Vec3::new(0.0, 0.0, -0.5)) * 2.0 + Vec3::X * 10.0)
        .collect();
    want.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.z.total_cmp(&b.z)));
    for (g, w) in got.iter().zip(&want) {
        assert!(g.abs_diff_eq(*w, 1e-4), "instance corner at {g}, expected {w}");
    }
    assert_eq!(ed.renderer().expect("a renderer").scene.object_count(), 3, "three GPU-scene objects");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_forest_of_100k_gpu_instances_imports_and_draws_in_seconds() {
    let Some(mut ed) = editor() else { return };
    let dir = project_beside_a_model(&mut ed, "forest");
    let file = dir.join("forest.glb");
    let side = 316usize;
    let translations: Vec<[f32; 3]> =
        (0..side * side).map(|i| [(i % side) as f32 * 2.0, 0.0, (i / side) as f32 * 2.0]).collect();
    std::fs::write(&file, instanced_glb(&translations, 0.3, 1.0, [0.0; 3])).expect("write");
    let started = std::time::Instant::now();
    ed.execute(EditorCommand::Import { file, parent: None, position: None }).expect("import");
    let imported = started.elapsed();
    ed.frame((64, 64)).expect("frame");
    let total = started.elapsed();
    eprintln!("100k instances: import {imported:.2?}, import + sync + first frame {total:.2?}");
    assert_eq!(ed.renderer().expect("a renderer").scene.object_count(), side * side);
    // Debug build on two shared cores; a release build is several times faster.
    assert!(total.as_secs_f64() < 60.0, "took {total:.1?}");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn instances_named_only_by_a_custom_attribute_are_still_drawn() {
    let Some(mut ed) = editor() else { return };
    let dir = project_beside_a_model(&mut ed, "instancing-id");
    let file = dir.join("ids.glb");
    let translations = [[0.0; 3]; 5];
    std::fs::write(&file, instanced_glb_with(&translations, 0.0, 1.0, [0.0; 3], r#"{"_ID": 1}"#)).expect("write");
    ed.execute(EditorCommand::Import { file, parent: None, position: None }).expect("import");
    ed.sync_now();
    assert_eq!(ed.renderer().expect("a renderer").scene.object_count(), 5, "five identity instances");
    let _ = std::fs::remove_dir_all(dir);
}
