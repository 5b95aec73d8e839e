//! Save As: the new project gets every scene, every asset the scenes use (a model imported in
//! place from outside `assets/` too, with the files it reads) and the current scene as its
//! default, and the editor goes on there. A folder inside the project (or a non-empty one) is
//! refused with a clear message and nothing is written.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use editor::core::{CreateKind, Editor, EditorCommand};

fn editor() -> Option<Editor> {
    renderer::headless::test_renderer(false).map(Editor::new)
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("editor-save-as-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

/// An OBJ with a material and a texture in a subfolder, at `dir/tri.obj`.
fn write_model(dir: &Path) {
    std::fs::create_dir_all(dir.join("textures")).expect("model folder");
    std::fs::write(
        dir.join("tri.obj"),
        "mtllib tri.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nusemtl red\nf 1/1 2/2 3/3\n",
    )
    .expect("obj");
    std::fs::write(dir.join("tri.mtl"), "newmtl red\nKd 1 0 0\nmap_Kd textures/red.png\n").expect("mtl");
    image::RgbaImage::from_pixel(4, 4, image::Rgba([255, 0, 0, 255]))
        .save(dir.join("textures").join("red.png"))
        .expect("png");
}

/// Every file under `dir`, relative, for before/after comparisons.
fn files_under(dir: &Path) -> BTreeSet<PathBuf> {
    let mut files = BTreeSet::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).into_iter().flatten().flatten() {
            if entry.file_type().is_ok_and(|t| t.is_dir()) {
                stack.push(entry.path());
            } else if let Ok(rel) = entry.path().strip_prefix(dir) {
                files.insert(rel.to_path_buf());
            }
        }
    }
    files
}

fn mesh_paths(ed: &Editor) -> BTreeSet<String> {
    let world = ed.world.world();
    let mut query = world.query::<&ecs_bridge::MeshRef>();
    query.iter().map(|(_, m)| m.0.path.clone()).collect()
}

fn names(ed: &Editor) -> BTreeSet<String> {
    ed.world.hierarchy_order().into_iter().map(|e| ed.world.name(e)).collect()
}

#[test]
fn save_as_copies_every_scene_and_model_and_makes_the_current_scene_the_default() {
    let Some(mut ed) = editor() else { return };
    let base = temp_dir("copy");
    let source = base.join("source");
    let target = base.join("copy");
    ed.execute(EditorCommand::NewProject { path: source.clone(), overwrite: false }).expect("new project");
    ed.execute(EditorCommand::Create { kind: CreateKind::Cube, parent: None, position: None }).expect("cube");
    ed.execute(EditorCommand::Save).expect("save main");

    // A second scene with a model imported in place from outside `assets/`.
    write_model(&source.join("models"));
    ed.execute(EditorCommand::OpenProject { path: source.clone(), scene: Some("second".into()) }).expect("second");
    let model = source.join("models").join("tri.obj");
    ed.execute(EditorCommand::Import { file: model, parent: None, position: None }).expect("import");
    assert!(mesh_paths(&ed).contains("models/tri.obj"), "imported in place: {:?}", mesh_paths(&ed));
    ed.execute(EditorCommand::Save).expect("save second");
    // An unsaved change: Save As keeps the world as it is now.
    ed.execute(EditorCommand::Create { kind: CreateKind::Sphere, parent: None, position: None }).expect("sphere");
    let second_names = names(&ed);

    ed.execute(EditorCommand::SaveAs { path: target.clone() }).expect("save as");
    assert!(!ed.dirty);
    let root = ed.project.as_ref().expect("project").root.clone();
    assert_eq!(root.canonicalize().ok(), target.canonicalize().ok(), "the editor works on the copy");
    assert!(ed.scene_path().expect("scene path").starts_with(&root));

    // Nothing may still lean on the source.
    std::fs::remove_dir_all(&source).expect("remove the source");
    for file in ["models/tri.obj", "models/tri.mtl", "models/textures/red.png", "scenes/main.scene.ron"] {
        assert!(target.join(file).is_file(), "{file} was copied");
    }
    let Some(mut fresh) = editor() else { return };
    fresh.open_project(&target, None).expect("open the copy");
    assert_eq!(fresh.scene_name, "second", "the current scene is the default");
    assert_eq!(names(&fresh), second_names, "the unsaved sphere came along");
    assert!(fresh.last_sync.errors.is_empty(), "the model resolves in the copy: {:?}", fresh.last_sync.errors);
    assert!(fresh.assets.mesh_count() >= 2 && fresh.assets.texture_count() == 1, "model mesh and texture loaded");
    fresh.open_project(&target, Some("main")).expect("open main");
    assert!(names(&fresh).iter().any(|n| n.contains("Cube")), "{:?}", names(&fresh));
    assert!(fresh.last_sync.errors.is_empty(), "{:?}", fresh.last_sync.errors);

    // Saving again writes into the copy.
    ed.execute(EditorCommand::Save).expect("save in the copy");
    assert!(!source.exists());
    let _ = std::fs::remove_dir_all(&base);
}

#[test]
fn save_as_into_the_project_or_a_non_empty_folder_is_refused_and_writes_nothing() {
    let Some(mut ed) = editor() else { return };
    let base = temp_dir("refuse");
    let source = base.join("source");
    ed.execute(EditorCommand::NewProject { path: source.clone(), overwrite: false }).expect("new project");
    ed.execute(EditorCommand::Create { kind: CreateKind::Cube, parent: None, position: None }).expect("cube");
    ed.execute(EditorCommand::Save).expect("save");
    write_model(&source.join("assets").join("tri"));
    let before = files_under(&base);

    let inside = [source.join("sub"), source.join("assets").join("tri").join("copy"), source.clone(), source.join(".")];
    for target in inside {
        let err = ed.execute(EditorCommand::SaveAs { path: target.clone() }).expect_err("inside the project");
        let message = format!("{err:#}");
        assert!(message.contains("inside the project") && message.contains("choose a folder outside"), "{message}");
        assert_eq!(files_under(&base), before, "{} wrote nothing", target.display());
    }
    let err = ed.execute(EditorCommand::SaveAs { path: base.clone() }).expect_err("holds the project");
    assert!(format!("{err:#}").contains("holds the project"), "{err:#}");
    let busy = base.join("busy");
    std::fs::create_dir_all(&busy).expect("busy");
    std::fs::write(busy.join("notes.txt"), "mine").expect("a user file");
    let err = ed.execute(EditorCommand::SaveAs { path: busy.clone() }).expect_err("not empty");
    assert!(format!("{err:#}").contains("not empty"), "{err:#}");
    assert_eq!(files_under(&busy), BTreeSet::from([PathBuf::from("notes.txt")]));
    assert_eq!(ed.project.as_ref().map(|p| p.root.clone()), Some(source.clone()), "the editor stays on its project");
    let _ = std::fs::remove_dir_all(&base);
}
