//! The Inspector's edits in an egui_kittest harness over a headless `Editor`: showing a value
//! never writes it (selecting the demo's Pillar keeps the scene saved and its material exact),
//! a typed number is one command on Enter or focus loss, and a drag is one undo step and one
//! recorded script step.

use std::path::{Path, PathBuf};

use editor::core::{CreateKind, Editor, EditorCommand, UNSAVED_MARKER};
use editor::gui::inspector::{InspectorState, inspector_ui};
use editor::gui::{GuiState, shell_ui};
use editor::script::Step;
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;

/// A headless editor on the CPU adapter (see `renderer::headless::test_renderer`).
fn editor() -> Option<Editor> {
    renderer::headless::test_renderer(false).map(Editor::new)
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).expect("mkdir");
    for entry in std::fs::read_dir(from).expect("read dir") {
        let entry = entry.expect("entry");
        let target = to.join(entry.file_name());
        if entry.file_type().expect("type").is_dir() {
            copy_dir(&entry.path(), &target);
        } else {
            std::fs::copy(entry.path(), &target).expect("copy");
        }
    }
}

/// A copy of `projects/demo` in a temporary folder (tests save into it).
fn demo_copy(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("editor-inspector-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    copy_dir(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../projects/demo"), &dir);
    dir
}

fn x_of(ed: &Editor, id: u64) -> f32 {
    let e = ed.world.entity(id).expect("alive");
    ed.world.get::<ecs_bridge::Transform>(e).expect("transform").translation.x
}

fn inspector_harness<'a>(ed: Editor) -> Harness<'a, (Editor, InspectorState)> {
    Harness::builder().with_size([420.0, 700.0]).with_accessibility_check(false).build_ui_state(
        |ui, s: &mut (Editor, InspectorState)| inspector_ui(ui, &mut s.0, &mut s.1),
        (ed, InspectorState::default()),
    )
}

fn position_steps(steps: &[Step]) -> Vec<f32> {
    steps
        .iter()
        .filter_map(|s| match s {
            Step::SetRecord { record, .. } => Some(record.translation[0]),
            _ => None,
        })
        .collect()
}

#[test]
fn selecting_the_pillar_after_a_save_writes_nothing() {
    let Some(mut ed) = editor() else { return };
    let dir = demo_copy("pillar");
    ed.execute(EditorCommand::OpenProject { path: dir.clone(), scene: None }).expect("open demo");
    ed.execute(EditorCommand::Save).expect("save");
    let blue = ed.world.material("props/blue").cloned().expect("the demo's blue material");
    let gui = GuiState::new(None);
    let mut h = Harness::builder()
        .with_size([1400.0, 900.0])
        .with_accessibility_check(false)
        .build_ui_state(|ui, s: &mut (Editor, GuiState)| shell_ui(ui, &mut s.0, &mut s.1), (ed, gui));
    h.run_steps(3);
    h.get_by_label("Pillar").click();
    // Frames of the Inspector showing the Pillar and its material (the colour buttons too).
    h.run_steps(6);
    let (ed, _) = h.state();
    assert_eq!(ed.selection.len(), 1, "the Pillar is selected");
    assert_eq!(ed.undo.undo_label(), None, "showing the Pillar recorded no edit");
    assert!(!ed.dirty, "the scene is still saved");
    assert!(!ed.title().starts_with(UNSAVED_MARKER), "{}", ed.title());
    assert_eq!(ed.world.material("props/blue"), Some(&blue), "the material is exactly as loaded");
    h.state_mut().0.execute(EditorCommand::Save).expect("save again");
    let text = std::fs::read_to_string(dir.join("scenes/main.scene.ron")).expect("scene");
    assert!(text.contains("base_color: (0.15, 0.35, 0.8, 1.0)"), "the saved colour did not drift");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn showing_a_base_colour_over_one_keeps_it() {
    // A converted specular-glossiness white dielectric has a base colour of 1/0.96.
    let Some(mut ed) = editor() else { return };
    let dir = demo_copy("overbright");
    ed.execute(EditorCommand::OpenProject { path: dir.clone(), scene: None }).expect("open demo");
    let mut blue = ed.world.material("props/blue").cloned().expect("the demo's blue material");
    blue.base_color = [1.0 / 0.96, 1.0 / 0.96, 1.0, 1.0];
    ed.world.set_material("props/blue", blue.clone());
    ed.execute(EditorCommand::Save).expect("save");
    let gui = GuiState::new(None);
    let mut h = Harness::builder()
        .with_size([1400.0, 900.0])
        .with_accessibility_check(false)
        .build_ui_state(|ui, s: &mut (Editor, GuiState)| shell_ui(ui, &mut s.0, &mut s.1), (ed, gui));
    h.run_steps(3);
    h.get_by_label("Pillar").click();
    h.run_steps(6);
    let (ed, _) = h.state();
    assert_eq!(ed.undo.undo_label(), None, "showing the Pillar recorded no edit");
    assert_eq!(ed.world.material("props/blue"), Some(&blue), "the colour over 1 is shown, not clamped");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_typed_number_is_one_command_on_enter() {
    let Some(mut ed) = editor() else { return };
    ed.execute(EditorCommand::Create { kind: CreateKind::Cube, parent: None, position: None }).expect("create");
    let cube = ed.selection[0];
    let steps_before = ed.undo.len();
    ed.start_recording();
    let mut h = inspector_harness(ed);
    h.run();
    h.get_by_label("Position X").click();
    h.run();
    for key in ["2", ".", "2", "5"] {
        h.get_by_label("Position X").type_text(key);
        h.run();
    }
    assert_eq!(x_of(&h.state().0, cube), 0.0, "typing alone changes nothing yet");
    h.key_press(egui::Key::Enter);
    h.run();
    let (ed, _) = h.state_mut();
    assert_eq!(x_of(ed, cube), 2.25, "Enter commits the typed value");
    assert_eq!(ed.undo.len(), steps_before + 1, "one undo step");
    assert_eq!(ed.undo.undo_label(), Some("Edit Cube"));
    let script = ed.stop_recording();
    assert_eq!(position_steps(&script.steps), [2.25], "one recorded step: {:?}", script.steps);
    ed.execute(EditorCommand::Undo).expect("undo");
    assert_eq!(x_of(ed, cube), 0.0, "one undo takes the whole edit back");
}

#[test]
fn a_typed_number_commits_on_focus_loss() {
    let Some(mut ed) = editor() else { return };
    ed.execute(EditorCommand::Create { kind: CreateKind::Cube, parent: None, position: None }).expect("create");
    let cube = ed.selection[0];
    ed.start_recording();
    let mut h = inspector_harness(ed);
    h.run();
    h.get_by_label("Position X").click();
    h.run();
    h.get_by_label("Position X").type_text("-1.5");
    h.run();
    // Clicking another field moves the focus away: the typed value is committed.
    h.get_by_label("Position Z").click();
    h.run();
    let (ed, _) = h.state_mut();
    assert_eq!(x_of(ed, cube), -1.5);
    let script = ed.stop_recording();
    assert_eq!(position_steps(&script.steps), [-1.5], "{:?}", script.steps);
}

#[test]
fn a_drag_is_one_undo_step_and_one_recorded_step() {
    let Some(mut ed) = editor() else { return };
    ed.execute(EditorCommand::Create { kind: CreateKind::Cube, parent: None, position: None }).expect("create");
    let cube = ed.selection[0];
    let steps_before = ed.undo.len();
    ed.start_recording();
    let mut h = inspector_harness(ed);
    h.run();
    let start = h.get_by_label("Position X").rect().center();
    h.hover_at(start);
    h.run();
    h.drag_at(start);
    h.run();
    for i in 1..=8 {
        h.hover_at(start + egui::vec2(10.0 * i as f32, 0.0));
        h.run();
    }
    h.drop_at(start + egui::vec2(80.0, 0.0));
    h.run();
    let (ed, _) = h.state_mut();
    let x = x_of(ed, cube);
    assert!(x > 0.3, "the drag moved the cube (x = {x})");
    assert_eq!(ed.undo.len(), steps_before + 1, "one undo step per drag");
    let script = ed.stop_recording();
    assert_eq!(position_steps(&script.steps), [x], "one recorded step with the final value: {:?}", script.steps);
    ed.execute(EditorCommand::Undo).expect("undo");
    assert_eq!(x_of(ed, cube), 0.0);
}

#[test]
fn typing_a_name_records_one_step_that_replays() {
    let Some(mut ed) = editor() else { return };
    ed.execute(EditorCommand::Create { kind: CreateKind::Cube, parent: None, position: None }).expect("create");
    let cube = ed.selection[0];
    ed.start_recording();
    let mut h = inspector_harness(ed);
    h.run();
    h.get_by_role_and_label(egui::accesskit::Role::TextInput, "Name").click();
    h.run();
    for key in ["a", "b", "c"] {
        h.get_by_role_and_label(egui::accesskit::Role::TextInput, "Name").type_text(key);
        h.run();
    }
    h.key_press(egui::Key::Enter);
    h.run();
    let (ed, _) = h.state_mut();
    let name = ed.world.name(ed.world.entity(cube).expect("alive"));
    assert!(name.contains("abc"), "{name}");
    let script = ed.stop_recording();
    let [Step::SetRecord { entity, record }] = script.steps.as_slice() else {
        panic!("one recorded step: {:?}", script.steps);
    };
    assert_eq!((entity.as_str(), record.name.as_str()), ("Cube", name.as_str()), "addressed by the name before");
}

#[test]
fn a_texture_slots_uv_set_is_one_undoable_click() {
    let Some(mut ed) = editor() else { return };
    ed.execute(EditorCommand::Create { kind: CreateKind::Cube, parent: None, position: None }).expect("create");
    let cube = ed.world.entity(ed.selection[0]).expect("alive");
    let key = ed.world.get::<ecs_bridge::MaterialRef>(cube).expect("material").0[0].clone();
    let mut def = ed.world.material(&key).cloned().expect("the cube's material");
    def.emissive_texture = Some(ecs_bridge::materials::TextureSlot::new(ecs_bridge::AssetRef::new("glow.png", "")));
    ed.execute(EditorCommand::SetMaterial { key: key.clone(), def: Box::new(def), merge: None }).expect("texture");
    let steps_before = ed.undo.len();
    let mut h = inspector_harness(ed);
    h.run();
    h.get_by_label("Emissive tex UV set 1").click();
    h.run();
    let (ed, _) = h.state_mut();
    let tex_coord =
        |ed: &Editor| ed.world.material(&key).and_then(|m| m.emissive_texture.as_ref()).map(|t| t.tex_coord);
    assert_eq!(tex_coord(ed), Some(1), "the click sets the slot's UV set");
    assert_eq!(ed.undo.len(), steps_before + 1, "one undo step");
    ed.execute(EditorCommand::Undo).expect("undo");
    assert_eq!(tex_coord(ed), Some(0), "undo restores set 0");
}

#[test]
fn unlit_is_one_undoable_click_in_the_inspector() {
    let Some(mut ed) = editor() else { return };
    ed.execute(EditorCommand::Create { kind: CreateKind::Cube, parent: None, position: None }).expect("create");
    let cube = ed.world.entity(ed.selection[0]).expect("alive");
    let key = ed.world.get::<ecs_bridge::MaterialRef>(cube).expect("material").0[0].clone();
    let steps_before = ed.undo.len();
    let mut h = inspector_harness(ed);
    h.run();
    h.get_by_role_and_label(egui::accesskit::Role::CheckBox, "Unlit").click();
    h.run();
    let (ed, _) = h.state_mut();
    let unlit = |ed: &Editor| ed.world.material(&key).map(|m| m.unlit);
    assert_eq!(unlit(ed), Some(true), "the click makes the material unlit");
    assert_eq!(ed.undo.len(), steps_before + 1, "one undo step");
    ed.execute(EditorCommand::Undo).expect("undo");
    assert_eq!(unlit(ed), Some(false), "undo makes it lit again");
}

#[test]
fn a_layer_parameter_is_one_undoable_edit_in_the_inspector() {
    let Some(mut ed) = editor() else { return };
    ed.execute(EditorCommand::Create { kind: CreateKind::Cube, parent: None, position: None }).expect("create");
    let cube = ed.world.entity(ed.selection[0]).expect("alive");
    let key = ed.world.get::<ecs_bridge::MaterialRef>(cube).expect("material").0[0].clone();
    let steps_before = ed.undo.len();
    let mut h = inspector_harness(ed);
    h.run();
    h.get_by_label("Layers").click();
    h.run();
    h.get_by_label("Index of refraction").click();
    h.run();
    for key in ["1", ".", "8"] {
        h.get_by_label("Index of refraction").type_text(key);
        h.run();
    }
    h.key_press(egui::Key::Enter);
    h.run();
    let (ed, _) = h.state_mut();
    let ior = |ed: &Editor| ed.world.material(&key).map(|m| m.layers.ior);
    assert_eq!(ior(ed), Some(1.8), "Enter commits the typed index of refraction");
    assert_eq!(ed.undo.len(), steps_before + 1, "one undo step");
    ed.execute(EditorCommand::Undo).expect("undo");
    assert_eq!(ior(ed), Some(1.5), "undo restores glass");
}

#[test]
fn picking_a_material_variant_switches_the_model_in_one_undoable_step() {
    let Some(mut ed) = editor() else { return };
    let dir = std::env::temp_dir().join(format!("editor-variants-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    ed.execute(EditorCommand::NewProject { path: dir.clone(), overwrite: false }).expect("new project");
    let model = Path::new(env!("CARGO_MANIFEST_DIR")).join("../ecs_bridge/tests/data/variants_quad.gltf");
    ed.execute(EditorCommand::Import { file: model, parent: None, position: None }).expect("import");
    let quad = ed.world.hierarchy_order().into_iter().find(|&e| ed.world.name(e) == "switching").expect("quad");
    let colour = |ed: &Editor| {
        let key = ed.world.get::<ecs_bridge::MaterialRef>(quad).expect("materials").0[0].clone();
        ed.world.material(&key).map(|m| m.base_color)
    };
    assert_eq!(colour(&ed), Some([1.0, 0.0, 0.0, 1.0]), "imported in its own (red) material");
    let steps_before = ed.undo.len();
    let mut h = inspector_harness(ed);
    h.run();
    h.get_by_role(egui::accesskit::Role::ComboBox).click();
    h.run();
    h.get_by_label("Green").click();
    h.run();
    let (ed, _) = h.state_mut();
    assert_eq!(colour(ed), Some([0.0, 1.0, 0.0, 1.0]), "the Green variant's material");
    assert_eq!(ed.undo.len(), steps_before + 1, "one undo step");
    assert_eq!(ed.undo.undo_label(), Some("Variant Green"));
    ed.execute(EditorCommand::Undo).expect("undo");
    assert_eq!(colour(ed), Some([1.0, 0.0, 0.0, 1.0]), "undo restores the default");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn look_through_puts_the_viewport_where_an_imported_camera_is() {
    let Some(mut ed) = editor() else { return };
    let mut record = ecs_bridge::EntityRecord::named(0, "Shot camera");
    record.translation = [0.0, 2.0, 10.0];
    record.camera = Some(ecs_bridge::records::CameraRecord::perspective(30.0, 0.1));
    let camera = ed.world.spawn(record).expect("camera entity");
    ed.selection = vec![ed.world.id_of(camera).expect("id")];
    let mut h = inspector_harness(ed);
    h.run();
    h.get_by_label("Look through").click();
    h.run();
    let (ed, _) = h.state_mut();
    assert!((ed.camera.fov_y_rad - 30f32.to_radians()).abs() < 1e-5, "the camera's field of view");
    let eye = ed.camera.eye();
    assert!((eye - glam::Vec3::new(0.0, 2.0, 10.0)).length() < 1e-3, "the viewport eye is at the camera: {eye}");
}

fn orthographic_camera_record() -> ecs_bridge::EntityRecord {
    let mut record = ecs_bridge::EntityRecord::named(0, "Plan camera");
    record.translation = [0.0, 10.0, 0.0];
    record.rotation = glam::Quat::from_rotation_x(-std::f32::consts::FRAC_PI_2).to_array();
    record.camera = Some(ecs_bridge::CameraRecord {
        yfov_deg: 0.0,
        znear_m: 0.5,
        aspect_ratio: None,
        zfar_m: Some(50.0),
        orthographic: Some(ecs_bridge::OrthographicRecord { xmag_m: 3.0, ymag_m: 2.0 }),
    });
    record
}

#[test]
fn an_orthographic_cameras_height_is_one_undoable_edit_and_looking_through_keeps_it() {
    let Some(mut ed) = editor() else { return };
    let camera = ed.world.spawn(orthographic_camera_record()).expect("camera entity");
    ed.selection = vec![ed.world.id_of(camera).expect("id")];
    let steps_before = ed.undo.len();
    let mut h = inspector_harness(ed);
    h.run();
    h.get_by_label("Camera Half height (ymag)").click();
    h.run();
    h.get_by_label("Camera Half height (ymag)").type_text("5");
    h.run();
    h.key_press(egui::Key::Enter);
    h.run();
    let ymag = |ed: &Editor| match ed.world.get::<ecs_bridge::CameraComponent>(camera).expect("camera").projection {
        ecs_bridge::CameraProjection::Orthographic { ymag_m, .. } => ymag_m,
        other => panic!("still orthographic: {other:?}"),
    };
    assert_eq!(ymag(&h.state().0), 5.0, "Enter commits the typed height");
    assert_eq!(h.state().0.undo.len(), steps_before + 1, "one undo step");
    h.state_mut().0.execute(EditorCommand::Undo).expect("undo");
    h.run();
    assert_eq!(ymag(&h.state().0), 2.0, "undo restores the camera");
    h.get_by_label("Look through").click();
    h.run();
    let (ed, _) = h.state_mut();
    assert_eq!(ed.camera.ortho_half_height_m, Some(2.0), "the viewport is orthographic with the camera's ymag");
    assert_eq!(ed.camera.clip_planes_m, Some((0.5, Some(50.0))), "and its clip planes");
    let view = ed.camera.camera();
    assert!((view.forward() - glam::Vec3::NEG_Y).length() < 1e-4, "looking down: {}", view.forward());
    // Navigation keeps the projection: zooming scales the orthographic height.
    ed.camera.orbit(0.3, 0.1);
    ed.camera.zoom_towards(0.5, None);
    assert_eq!(ed.camera.ortho_half_height_m, Some(1.0));
    assert!(
        matches!(ed.camera.camera().projection, renderer::Projection::Orthographic { half_height_m } if half_height_m == 1.0)
    );
}
