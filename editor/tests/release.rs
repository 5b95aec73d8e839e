//! GPU memory follows what the scene uses. Importing and deleting FlightHelmet 20 times (the
//! undo history cleared each time) returns the renderer's scene memory, buffers plus
//! textures as allocated, to within 5% of the start, with no mesh, texture or material left
//! behind; an undo of the delete brings the model back, loaded again on demand.

use std::path::{Path, PathBuf};

use editor::core::{Editor, EditorCommand};

fn editor() -> Option<Editor> {
    renderer::headless::test_renderer(false).map(Editor::new)
}

fn flight_helmet() -> Option<PathBuf> {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/testdata/models/gltf/FlightHelmet/FlightHelmet.gltf");
    if path.exists() {
        return Some(path);
    }
    assert!(std::env::var_os("CI").is_none(), "CI needs {}", path.display());
    eprintln!("skipping: {} is absent", path.display());
    None
}

const SIZE: (u32, u32) = (32, 32);

#[test]
fn importing_and_deleting_a_model_twenty_times_returns_its_gpu_memory() {
    let Some(helmet) = flight_helmet() else { return };
    let Some(mut ed) = editor() else { return };
    let dir = std::env::temp_dir().join(format!("editor-release-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    ed.execute(EditorCommand::NewProject { path: dir.clone(), overwrite: false }).expect("new project");
    ed.frame(SIZE).expect("frame");
    let start = ed.renderer().expect("a renderer").scene_memory();
    let start_bytes = start.buffer_bytes + start.texture_bytes;

    for round in 0..20 {
        ed.execute(EditorCommand::Import { file: helmet.clone(), parent: None, position: None }).expect("import");
        let root = ed.selection[0];
        ed.frame(SIZE).expect("frame");
        let loaded = ed.renderer().expect("a renderer").scene_memory();
        assert!(ed.last_sync.errors.is_empty(), "{:?}", ed.last_sync.errors);
        assert_eq!((loaded.meshes, loaded.textures), (start.meshes + 6, start.textures + 15), "round {round}");
        assert!(loaded.texture_bytes > start.texture_bytes);

        ed.execute(EditorCommand::Delete { ids: vec![root] }).expect("delete");
        ed.frame(SIZE).expect("frame");
        if round == 0 {
            // Released at once; an undo loads it again (the CPU copy went too, so it is read
            // from the project), to the same memory.
            assert_eq!(ed.renderer().expect("a renderer").scene_memory().textures, start.textures);
            ed.execute(EditorCommand::Undo).expect("undo");
            ed.frame(SIZE).expect("frame");
            assert!(ed.last_sync.errors.is_empty(), "{:?}", ed.last_sync.errors);
            assert_eq!(ed.renderer().expect("a renderer").scene_memory(), loaded, "the undo brings everything back");
            ed.execute(EditorCommand::Redo).expect("redo the delete");
            ed.frame(SIZE).expect("frame");
        }
        ed.undo.clear();
    }

    let end = ed.renderer().expect("a renderer").scene_memory();
    let end_bytes = end.buffer_bytes + end.texture_bytes;
    println!("scene memory: start {start:?}, end {end:?}");
    assert_eq!((end.meshes, end.textures, end.materials), (start.meshes, start.textures, start.materials));
    assert!(
        end_bytes as f64 <= start_bytes as f64 * 1.05,
        "GPU buffer and texture bytes: {end_bytes} at the end, {start_bytes} at the start"
    );
    assert_eq!(ed.renderer().expect("a renderer").gpu.error_count(), 0);
    let _ = std::fs::remove_dir_all(dir);
}
