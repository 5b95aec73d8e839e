//! A model read again from disk (its CPU copy went with its last user; an undo or unhide
//! brings it back) is read under the editor's import limits (what `--memory-budget` sets),
//! not the built-in ones, so a model imported under a raised budget comes back on undo. The
//! test lowers the editor's budget after the import: the re-read must follow it.

use editor::core::{Editor, EditorCommand};

const SIZE: (u32, u32) = (32, 32);

#[test]
fn an_undo_reads_the_model_again_with_the_editors_limits() {
    let Some(mut ed) = renderer::headless::test_renderer(false).map(Editor::new) else { return };
    let model = editor::core::builtin::assets_dir().join("models/BoxTextured/BoxTextured.glb");
    let dir = std::env::temp_dir().join(format!("editor-reload-limits-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    ed.execute(EditorCommand::NewProject { path: dir.clone(), overwrite: false }).expect("new project");
    ed.execute(EditorCommand::Import { file: model, parent: None, position: None }).expect("import");
    let root = ed.selection[0];
    ed.frame(SIZE).expect("frame");
    assert!(ed.last_sync.errors.is_empty(), "{:?}", ed.last_sync.errors);
    let loaded = ed.renderer().expect("a renderer").scene_memory();

    ed.execute(EditorCommand::Delete { ids: vec![root] }).expect("delete");
    ed.frame(SIZE).expect("frame");
    let limits = ed.limits.clone();
    ed.limits.memory_budget_bytes = 1024;
    ed.execute(EditorCommand::Undo).expect("undo");
    ed.frame(SIZE).expect("frame");
    let errors = ed.last_sync.errors.join("\n");
    assert!(errors.contains("budget of 1.0 KiB"), "the re-read follows the editor's limits: {errors}");

    // Limits that fit bring it back in full (what failed under other limits is tried again).
    // The project's own limits: they name its texture cache, so the texture comes back
    // block-compressed as it was imported (the built-in ones keep RGBA8).
    ed.limits = limits;
    ed.execute(EditorCommand::Redo).expect("redo the delete");
    ed.execute(EditorCommand::Undo).expect("undo it again");
    ed.frame(SIZE).expect("frame");
    assert!(ed.last_sync.errors.is_empty(), "{:?}", ed.last_sync.errors);
    assert_eq!(ed.renderer().expect("a renderer").scene_memory(), loaded, "everything is back");
    let _ = std::fs::remove_dir_all(&dir);
}
