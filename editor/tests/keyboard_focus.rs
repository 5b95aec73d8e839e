//! Keys typed into a text field go to the field only: with the Inspector's Name field focused
//! and the pointer over the viewport, the viewport's W/E/R/F, the outliner's Delete and the
//! global Ctrl+Z do nothing to the scene (egui_kittest over the whole shell).

use editor::core::{CreateKind, Editor, EditorCommand};
use editor::gui::gizmo::GizmoMode;
use editor::gui::{GuiState, shell_ui};
use egui::{Event, Key, Modifiers};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;

/// A headless editor on the CPU adapter (see `renderer::headless::test_renderer`).
fn editor() -> Option<Editor> {
    renderer::headless::test_renderer(false).map(Editor::new)
}

/// A key typed the way a window delivers it: the key press, its text, the release.
fn type_key(h: &Harness<'_, (Editor, GuiState)>, key: Key, text: &str) {
    h.key_down(key);
    h.event(Event::Text(text.into()));
    h.key_up(key);
}

#[test]
fn keys_typed_in_a_text_field_never_reach_shortcuts() {
    let Some(mut ed) = editor() else { return };
    ed.execute(EditorCommand::Create { kind: CreateKind::Cube, parent: None, position: Some([3.0, 0.0, 0.0]) })
        .expect("create");
    let cube = ed.selection[0];
    let mut h = Harness::builder()
        .with_size([1280.0, 720.0])
        .with_accessibility_check(false)
        .build_ui_state(|ui, s: &mut (Editor, GuiState)| shell_ui(ui, &mut s.0, &mut s.1), (ed, GuiState::new(None)));
    h.run_steps(2);
    h.get_by_role_and_label(egui::accesskit::Role::TextInput, "Name").click();
    h.run_steps(2);
    let camera = h.state().0.camera;
    let viewport = h.state().1.panels.viewport.rect.expect("the viewport was laid out");
    h.hover_at(viewport.center());
    h.run_steps(2);
    for (key, text) in [(Key::W, "w"), (Key::R, "r"), (Key::E, "e"), (Key::F, "f")] {
        type_key(&h, key, text);
        h.run_steps(2);
    }
    h.key_press(Key::Delete);
    h.run_steps(2);
    h.event_modifiers(
        Event::Key { key: Key::Z, physical_key: None, pressed: true, repeat: false, modifiers: Modifiers::COMMAND },
        Modifiers::COMMAND,
    );
    h.run_steps(2);
    let (ed, gui) = h.state();
    assert_eq!(gui.panels.viewport.gizmo.mode, GizmoMode::Translate, "R and E did not switch the gizmo");
    assert_eq!(ed.camera, camera, "F did not frame the selection");
    let e = ed.world.entity(cube).expect("Delete did not delete the cube");
    assert!(ed.world.name(e).contains('r'), "the field got the keys: {:?}", ed.world.name(e));
}
