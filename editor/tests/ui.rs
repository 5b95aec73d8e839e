//! UI tests of the egui shell in an egui_kittest harness over a headless `Editor` on the CPU
//! adapter: outliner selection, inspector edits with undo, context-menu delete, File > Save.

use editor::core::{CreateKind, Editor, EditorCommand, SelectMode};
use editor::gui::inspector::{InspectorState, inspector_ui};
use editor::gui::outliner::{OutlinerState, outliner_ui};
use editor::gui::{GuiState, shell_ui};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;

/// A headless editor on the CPU adapter (see `renderer::headless::test_renderer`).
fn editor() -> Option<Editor> {
    renderer::headless::test_renderer(false).map(Editor::new)
}

fn create(ed: &mut Editor, kind: CreateKind) -> u64 {
    ed.execute(EditorCommand::Create { kind, parent: None, position: None }).expect("create");
    ed.selection[0]
}

fn x_of(ed: &Editor, id: u64) -> f32 {
    let e = ed.world.entity(id).expect("alive");
    ed.world.get::<ecs_bridge::Transform>(e).expect("transform").translation.x
}

#[test]
fn selecting_a_row_in_the_outliner_selects_the_entity() {
    let Some(mut ed) = editor() else { return };
    let cube = create(&mut ed, CreateKind::Cube);
    let light = create(&mut ed, CreateKind::PointLight);
    ed.execute(EditorCommand::Reparent { id: light, parent: Some(cube), index: None }).expect("reparent");
    ed.execute(EditorCommand::Select { ids: vec![], mode: SelectMode::Replace }).expect("clear");
    let mut h = Harness::new_ui_state(
        |ui, s: &mut (Editor, OutlinerState)| outliner_ui(ui, &mut s.0, &mut s.1),
        (ed, OutlinerState::default()),
    );
    h.run();
    h.get_by_label("Cube").click();
    h.run();
    assert_eq!(h.state().0.selection, vec![cube]);
}

#[test]
fn editing_a_transform_field_moves_the_object_and_undoes() {
    let Some(mut ed) = editor() else { return };
    let cube = create(&mut ed, CreateKind::Cube);
    let mut h = Harness::new_ui_state(
        |ui, s: &mut (Editor, InspectorState)| inspector_ui(ui, &mut s.0, &mut s.1),
        (ed, InspectorState::default()),
    );
    h.run();
    h.get_by_label("Position X").set_value_accesskit(2.5);
    h.run();
    assert_eq!(x_of(&h.state().0, cube), 2.5, "the field moved the cube");
    assert_eq!(h.state().0.undo.undo_label(), Some("Edit Cube"));
    h.state_mut().0.execute(EditorCommand::Undo).expect("undo");
    h.run();
    assert_eq!(x_of(&h.state().0, cube), 0.0, "undo puts it back");
}

#[test]
fn deleting_from_the_context_menu_and_undoing_restores_it() {
    let Some(mut ed) = editor() else { return };
    let cube = create(&mut ed, CreateKind::Cube);
    let mut h = Harness::new_ui_state(
        |ui, s: &mut (Editor, OutlinerState)| outliner_ui(ui, &mut s.0, &mut s.1),
        (ed, OutlinerState::default()),
    );
    h.run();
    h.get_by_label("Cube").click_secondary();
    h.run();
    h.get_by_label("Delete  (Del)").click();
    h.run();
    assert!(h.state().0.world.entity(cube).is_none(), "deleted");
    h.state_mut().0.execute(EditorCommand::Undo).expect("undo");
    h.run();
    assert!(h.state().0.world.entity(cube).is_some(), "undo restores it");
    h.get_by_label("Cube");
}

#[test]
fn file_save_writes_the_scene() {
    let Some(mut ed) = editor() else { return };
    let dir = std::env::temp_dir().join(format!("editor-ui-save-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    ed.execute(EditorCommand::NewProject { path: dir.clone(), overwrite: false }).expect("new project");
    create(&mut ed, CreateKind::Sphere);
    assert!(ed.dirty);
    let gui = GuiState::new(None);
    let mut h = Harness::builder()
        .with_size([1280.0, 720.0])
        .with_accessibility_check(false)
        .build_ui_state(|ui, s: &mut (Editor, GuiState)| shell_ui(ui, &mut s.0, &mut s.1), (ed, gui));
    h.run_steps(2);
    h.get_by_label("File").click();
    h.run_steps(2);
    // The button's label carries its shortcut ("Save  Ctrl+S"); "Save As…" comes after it.
    let save = h.get_all_by_label_contains("Save").next().expect("a Save item");
    save.click();
    h.run_steps(2);
    let (ed, _) = h.state();
    assert!(!ed.dirty, "saved");
    let path = ed.scene_path().expect("scene path");
    let text = std::fs::read_to_string(&path).expect("scene file");
    assert!(text.contains("Sphere"), "the scene file holds the new sphere");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Runs the same setup on a fresh editor in a new project folder.
fn recorded_setup(name: &str) -> Option<(Editor, std::path::PathBuf)> {
    let mut ed = editor()?;
    let dir = std::env::temp_dir().join(format!("editor-record-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    ed.execute(EditorCommand::NewProject { path: dir.clone(), overwrite: false }).expect("project");
    create(&mut ed, CreateKind::Cube);
    create(&mut ed, CreateKind::Sphere);
    ed.execute(EditorCommand::Select { ids: vec![], mode: SelectMode::Replace }).expect("clear");
    Some((ed, dir))
}

#[test]
fn a_recorded_ui_session_replays_to_the_same_scene() {
    let Some((mut ed, dir_a)) = recorded_setup("a") else { return };
    ed.start_recording();
    // Edits through the UI: select in the outliner, move in the inspector, delete via the menu.
    let mut h = Harness::new_ui_state(
        |ui, s: &mut (Editor, OutlinerState, InspectorState)| {
            ui.horizontal(|ui| {
                ui.vertical(|ui| outliner_ui(ui, &mut s.0, &mut s.1));
                ui.vertical(|ui| inspector_ui(ui, &mut s.0, &mut s.2));
            });
        },
        (ed, OutlinerState::default(), InspectorState::default()),
    );
    h.run();
    h.get_by_label("Cube").click();
    h.run();
    h.get_by_label("Position X").set_value_accesskit(3.25);
    h.run();
    h.get_by_label("Sphere").click_secondary();
    h.run();
    h.get_by_label("Delete  (Del)").click();
    h.run();
    let (mut ed, _, _) = h.into_state();
    let script = ed.stop_recording();
    assert!(script.steps.len() >= 3, "recorded {:?}", script.steps);
    ed.execute(EditorCommand::Save).expect("save a");

    let Some((mut replay, dir_b)) = recorded_setup("b") else { return };
    let loaded = editor::script::LoadedScript { path: dir_b.join("replay.ron"), script, step_positions: Vec::new() };
    let outcome = editor::script::run_script(&mut replay, &loaded, &mut Vec::new());
    assert!(matches!(outcome, editor::script::Outcome::Passed { .. }), "{outcome:?}");
    replay.execute(EditorCommand::Save).expect("save b");
    let a = std::fs::read_to_string(dir_a.join("scenes/main.scene.ron")).expect("scene a");
    let b = std::fs::read_to_string(dir_b.join("scenes/main.scene.ron")).expect("scene b");
    assert!(a.contains("3.25"), "the inspector edit is in the saved scene");
    assert_eq!(a, b, "the replay saves the same scene");
}

#[test]
fn a_dropped_model_imports_on_a_worker_thread_under_the_cursor() {
    let Some(mut ed) = editor() else { return };
    let model = editor::core::builtin::asset("models/BoxTextured/BoxTextured.glb");
    let dir = std::env::temp_dir().join(format!("editor-ui-drop-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    ed.execute(EditorCommand::NewProject { path: dir.clone(), overwrite: false }).expect("new project");
    let mut gui = GuiState::new(None);
    // As the viewport does for a drop: the file and the ground point under the cursor.
    gui.panels.viewport.dropped.push((model.clone(), Some([2.0, 0.0, -1.0])));
    gui.panels.viewport.dropped.push((dir.join("notes.txt"), None));
    let mut h = Harness::builder()
        .with_size([1280.0, 720.0])
        .with_accessibility_check(false)
        .build_ui_state(|ui, s: &mut (Editor, GuiState)| shell_ui(ui, &mut s.0, &mut s.1), (ed, gui));
    h.run_steps(2);
    let started = std::time::Instant::now();
    while h.state().0.last_import.is_none() {
        assert!(started.elapsed().as_secs() < 60, "the import finishes");
        // The window stays responsive and shows progress while the worker runs.
        if h.state().1.panels.files.running.is_some() {
            assert!(h.query_by_label_contains("BoxTextured.glb").is_some(), "the progress window names the file");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
        h.run_steps(1);
    }
    let (ed, gui) = h.state();
    assert!(gui.panels.files.running.is_none() && gui.panels.files.imports.is_empty());
    let root = ed.world.entity(ed.selection[0]).expect("the import's root is selected");
    let t = ed.world.get::<ecs_bridge::Transform>(root).expect("transform");
    assert_eq!(t.translation, glam::Vec3::new(2.0, 0.0, -1.0), "placed at the drop point");
    assert_eq!(ed.undo.undo_label(), Some("Import BoxTextured.glb"));
    assert!(dir.join("assets/BoxTextured/BoxTextured.glb").exists(), "copied into the project");
    // The text file was refused: only the model's entities exist.
    assert_eq!(ed.last_import.as_ref().map(|s| s.entities), Some(ed.world.len() as usize));
    let _ = std::fs::remove_dir_all(&dir);
}
