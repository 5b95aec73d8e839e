//! The undo history on a headless editor: one user action is one undo step with a label that
//! names it (renaming then locking a group in the panel are two steps), and the history knows
//! the saved position, so undoing back to a save clears the unsaved marker and redoing away
//! sets it again, in the window title and the menu bar alike.

use editor::core::{CreateKind, Editor, EditorCommand, UNSAVED_MARKER};
use editor::gui::groups::{GroupsState, groups_ui};
use editor::gui::{GuiState, shell_ui};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;

/// A headless editor on the CPU adapter (see `renderer::headless::test_renderer`).
fn editor() -> Option<Editor> {
    renderer::headless::test_renderer(false).map(Editor::new)
}

fn temp_project(ed: &mut Editor, name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("editor-undo-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    ed.execute(EditorCommand::NewProject { path: dir.clone(), overwrite: false }).expect("new project");
    dir
}

fn create(ed: &mut Editor, kind: CreateKind) -> u64 {
    ed.execute(EditorCommand::Create { kind, parent: None, position: None }).expect("create");
    ed.selection[0]
}

fn move_to(ed: &mut Editor, id: u64, x: &str) {
    ed.execute(EditorCommand::SetField { id, field: "translation.0".into(), value: x.into() }).expect("move");
}

fn unsaved(ed: &Editor) -> bool {
    assert_eq!(ed.dirty, ed.title().starts_with(UNSAVED_MARKER), "the title agrees: {}", ed.title());
    ed.dirty
}

#[test]
fn undoing_back_to_the_save_clears_the_unsaved_marker() {
    let Some(mut ed) = editor() else { return };
    let dir = temp_project(&mut ed, "saved");
    let cube = create(&mut ed, CreateKind::Cube);
    move_to(&mut ed, cube, "1.0");
    ed.execute(EditorCommand::Save).expect("save");
    assert!(!unsaved(&ed));
    move_to(&mut ed, cube, "2.0");
    assert!(unsaved(&ed));
    ed.execute(EditorCommand::Undo).expect("undo");
    assert!(!unsaved(&ed), "back at the saved state");
    ed.execute(EditorCommand::Undo).expect("undo past the save");
    assert!(unsaved(&ed), "before the save");
    ed.execute(EditorCommand::Redo).expect("redo");
    assert!(!unsaved(&ed), "redone to the saved state");
    ed.execute(EditorCommand::Redo).expect("redo away");
    assert!(unsaved(&ed));
    // A new edit after undoing past the save makes the saved state unreachable.
    ed.execute(EditorCommand::Undo).expect("undo");
    ed.execute(EditorCommand::Undo).expect("undo");
    move_to(&mut ed, cube, "5.0");
    ed.execute(EditorCommand::Undo).expect("undo");
    assert!(unsaved(&ed), "the state before the save is not the saved one");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_drag_that_continues_past_a_save_is_unsaved_on_both_sides() {
    let Some(mut ed) = editor() else { return };
    let dir = temp_project(&mut ed, "merge");
    let cube = create(&mut ed, CreateKind::Cube);
    let edit = |ed: &mut Editor, x: f32| {
        let e = ed.world.entity(cube).expect("alive");
        let mut r = ed.world.record_of(e).expect("record");
        r.translation[0] = x;
        ed.execute(EditorCommand::Edit { records: vec![r], label: "Move".into(), merge: Some("drag".into()) })
            .expect("edit");
    };
    edit(&mut ed, 1.0);
    ed.execute(EditorCommand::Save).expect("save mid-drag");
    edit(&mut ed, 2.0);
    assert!(unsaved(&ed), "the merged step moved past the saved state");
    ed.execute(EditorCommand::Undo).expect("undo");
    assert!(unsaved(&ed), "undoing the drag goes before it, not to the save");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn the_menu_bar_shows_the_window_title_and_its_marker() {
    let Some(mut ed) = editor() else { return };
    let dir = temp_project(&mut ed, "menu");
    create(&mut ed, CreateKind::Cube);
    let mut h = Harness::builder()
        .with_size([1280.0, 720.0])
        .with_accessibility_check(false)
        .build_ui_state(|ui, s: &mut (Editor, GuiState)| shell_ui(ui, &mut s.0, &mut s.1), (ed, GuiState::new(None)));
    h.run_steps(2);
    let title = h.state().0.title();
    assert!(title.starts_with(UNSAVED_MARKER));
    h.get_by_label(&title);
    h.state_mut().0.execute(EditorCommand::Undo).expect("undo to the new project's save");
    h.run_steps(2);
    let title = h.state().0.title();
    assert!(!title.starts_with(UNSAVED_MARKER), "{title}");
    h.get_by_label(&title);
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn renaming_then_locking_a_group_in_the_panel_are_two_named_steps() {
    let Some(ed) = editor() else { return };
    let mut h = Harness::builder().with_size([520.0, 300.0]).with_accessibility_check(false).build_ui_state(
        |ui, s: &mut (Editor, GroupsState)| groups_ui(ui, &mut s.0, &mut s.1),
        (ed, GroupsState::default()),
    );
    h.run();
    h.get_by_label("➕ New group").click();
    h.run();
    let bit = h.state().1.renaming.as_ref().map(|(bit, _)| *bit).expect("the new group is being renamed");
    // Replace the proposed name and press Enter.
    if let Some((_, text)) = &mut h.state_mut().1.renaming {
        text.clear();
    }
    h.run();
    h.get_by_role(egui::accesskit::Role::TextInput).type_text("Sweep");
    h.run();
    h.key_press(egui::Key::Enter);
    h.run_steps(2);
    assert_eq!(h.state().0.world.group_defs()[&bit].name, "Sweep", "Enter renames the group");
    assert_eq!(h.state().0.undo.undo_label(), Some("Rename group 'Group 1' to 'Sweep'"));
    h.get_by_label("Lock Sweep").click();
    h.run();
    let ed = &mut h.state_mut().0;
    assert!(ed.world.group_defs()[&bit].locked);
    assert_eq!(ed.undo.undo_label(), Some("Lock group 'Sweep'"));
    ed.execute(EditorCommand::Undo).expect("undo the lock");
    let def = &ed.world.group_defs()[&bit];
    assert!(!def.locked && def.name == "Sweep", "one undo takes back the lock only: {def:?}");
    assert_eq!(ed.undo.undo_label(), Some("Rename group 'Group 1' to 'Sweep'"));
    ed.execute(EditorCommand::Undo).expect("undo the rename");
    assert_eq!(ed.world.group_defs()[&bit].name, "Group 1");
    assert_eq!(ed.undo.undo_label(), Some("Create group 'Group 1'"));
}
