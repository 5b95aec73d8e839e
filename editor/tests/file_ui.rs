//! UI tests (egui_kittest) of File > Import without a native dialog (the in-app browser) and
//! of Tools > Record script (the REC indicator, the save-where question, Save recorded in
//! sequence). The editor runs without a renderer: none of this draws the 3D view.

use std::path::PathBuf;

use editor::core::{CreateKind, Editor, EditorCommand};
use editor::gui::files::PathAction;
use editor::gui::{GuiState, shell_ui};
use editor::script::Step;
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;

fn project(name: &str) -> (Editor, PathBuf) {
    let dir = std::env::temp_dir().join(format!("editor-file-ui-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let mut ed = Editor::new_headless();
    ed.execute(EditorCommand::NewProject { path: dir.clone(), overwrite: false }).expect("project");
    (ed, dir)
}

fn harness(ed: Editor) -> Harness<'static, (Editor, GuiState)> {
    Harness::builder()
        .with_size([1280.0, 800.0])
        // Short steps: kittest runs a step per pointer event, and a double-click needs its two
        // clicks within 0.3 s.
        .with_step_dt(0.02)
        .with_accessibility_check(false)
        .build_ui_state(|ui, s: &mut (Editor, GuiState)| shell_ui(ui, &mut s.0, &mut s.1), (ed, GuiState::new(None)))
}

#[test]
fn import_without_a_native_dialog_browses_folders_and_models_in_the_app() {
    let (ed, dir) = project("browse");
    std::fs::create_dir_all(dir.join("downloads")).expect("folder");
    std::fs::copy(editor::core::builtin::asset("models/BoxTextured/BoxTextured.glb"), dir.join("downloads/Box.glb"))
        .expect("copy model");
    std::fs::write(dir.join("downloads/readme.txt"), "not a model").expect("text file");
    assert!(PathAction::Import.hint().ends_with(".glb"), "the path box's placeholder names a file");

    let mut h = harness(ed);
    h.run();
    h.get_by_label("File").click();
    h.run();
    h.get_by_label("Import…").click();
    h.run_steps(2);
    assert!(h.state().1.panels.files.dialog.as_ref().is_some_and(|d| d.browser.is_some()), "the browser opened");
    h.get_by_label("📁 downloads").click();
    h.run_steps(2);
    let shown = h
        .state()
        .1
        .panels
        .files
        .dialog
        .as_ref()
        .and_then(|d| d.browser.as_ref())
        .map(|b| (b.dir.clone(), b.selected.clone()));
    assert!(h.query_by_label("Box.glb").is_some(), "the model is listed in {shown:?}");
    assert!(h.query_by_label("readme.txt").is_none(), "other files are not");
    h.get_by_label("Box.glb").click();
    h.run();
    h.get_by_label("Import").click();
    h.run_steps(2);
    let started = std::time::Instant::now();
    while h.state().0.last_import.is_none() {
        assert!(started.elapsed().as_secs() < 60, "the import finishes");
        std::thread::sleep(std::time::Duration::from_millis(20));
        h.run_steps(1);
    }
    assert!(h.state().1.panels.files.dialog.is_none(), "the dialog closed");
    assert_eq!(h.state().0.undo.undo_label(), Some("Import Box.glb"));
    assert!(h.state().0.renderer().is_none(), "no renderer was needed");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn recording_shows_rec_asks_where_to_save_and_records_save_in_sequence() {
    let (ed, dir) = project("record");
    let mut h = harness(ed);
    h.run();
    assert!(h.query_by_label("REC").is_none());
    h.get_by_label("Tools").click();
    h.run();
    h.get_by_label("Record script").click();
    h.run();
    assert!(h.query_by_label("REC").is_some(), "the indicator shows while recording");
    h.state_mut()
        .0
        .execute(EditorCommand::Create { kind: CreateKind::Cube, parent: None, position: None })
        .expect("cube");
    h.run();
    h.get_by_label("File").click();
    h.run();
    // The button's label carries its shortcut ("Save  Ctrl+S"); "Save As…" comes after it.
    h.get_all_by_label_contains("Save").next().expect("a Save item").click();
    h.run();
    h.state_mut()
        .0
        .execute(EditorCommand::Create { kind: CreateKind::Sphere, parent: None, position: None })
        .expect("sphere");
    h.run();
    h.get_by_label("Tools").click();
    h.run();
    h.get_by_label_contains("Stop recording").click();
    h.run_steps(2);
    assert!(h.query_by_label("REC").is_none(), "the indicator goes with the recording");
    let dialog = h.state().1.panels.files.dialog.clone().expect("asks where to save");
    assert_eq!(dialog.action, PathAction::SaveScript);
    assert!(dialog.text.ends_with(".script.ron"), "a default path: {}", dialog.text);
    let target = dir.join("session.script.ron");
    h.state_mut().1.panels.files.dialog.as_mut().expect("dialog").text = target.display().to_string();
    h.run();
    h.get_by_label("OK").click();
    h.run_steps(2);
    let text = std::fs::read_to_string(&target).expect("the script was written where asked");
    let script: editor::script::Script = ron::from_str(&text).expect("parses");
    let names: Vec<String> = script.steps.iter().map(Step::name).collect();
    assert_eq!(names, ["Create", "Save", "Create"], "{text}");
    let _ = std::fs::remove_dir_all(&dir);
}
