//! Imports write only where a scene file can name them: a model whose file name holds a
//! backslash (legal on Unix, common in zips made on Windows) is copied under a plain name, so
//! the scene still saves and reloads; an `assets` folder that links out of the project is
//! refused, never written through.

use std::path::PathBuf;

use ecs_bridge::instantiate::{InstantiateError, import_into_project};
use ecs_bridge::{AssetLibrary, Project, SceneFile, TrackedWorld};

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("import-destination-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

const TRIANGLE_OBJ: &str = "mtllib tri.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl red\nf 1 2 3\n";
const TRIANGLE_MTL: &str = "newmtl red\nKd 1 0 0\n";

#[test]
fn a_backslash_in_the_model_name_is_copied_under_a_name_the_scene_can_save() {
    let root = temp_dir("backslash");
    let downloads = temp_dir("backslash-downloads");
    let model = downloads.join("Robot\\robot.obj");
    std::fs::write(&model, TRIANGLE_OBJ).expect("model");
    std::fs::write(downloads.join("tri.mtl"), TRIANGLE_MTL).expect("material library");
    let project = Project::create(&root, "backslash").expect("project");
    let mut world = TrackedWorld::new();
    let mut assets = AssetLibrary::new(&root);
    let summary = import_into_project(&project, &mut world, &mut assets, &model, None, &Default::default())
        .expect("the model imports");
    assert!(!summary.asset_path.contains('\\'), "{}", summary.asset_path);
    assert!(project.resolve(&summary.asset_path).expect("a plain path").is_file(), "{}", summary.asset_path);
    // The files the model names keep their names beside it.
    let folder = project.resolve(&summary.asset_path).expect("path").parent().expect("folder").to_owned();
    assert!(folder.join("tri.mtl").is_file());
    // Before the fix, every later save failed ("a '\' part").
    let path = project.scene_path("main").expect("scene path");
    SceneFile::from_world(&world).save(&path).expect("the scene saves");
    let reloaded = SceneFile::load(&path).expect("and reloads");
    assert!(reloaded.entities.iter().any(|e| e.mesh.as_ref().is_some_and(|m| m.path == summary.asset_path)));
    let _ = std::fs::remove_dir_all(&root);
    let _ = std::fs::remove_dir_all(&downloads);
}

#[test]
fn an_assets_folder_linked_out_of_the_project_is_refused_and_nothing_is_written_there() {
    let root = temp_dir("linked-assets");
    let outside = temp_dir("linked-assets-outside");
    let downloads = temp_dir("linked-assets-downloads");
    let model = downloads.join("tri.obj");
    std::fs::write(&model, TRIANGLE_OBJ).expect("model");
    std::fs::write(downloads.join("tri.mtl"), TRIANGLE_MTL).expect("material library");
    let project = Project::create(&root, "linked").expect("project");
    let _ = std::fs::remove_dir_all(root.join("assets"));
    std::os::unix::fs::symlink(&outside, root.join("assets")).expect("link assets out");
    let mut world = TrackedWorld::new();
    let mut assets = AssetLibrary::new(&root);
    let err = import_into_project(&project, &mut world, &mut assets, &model, None, &Default::default())
        .expect_err("the destination lies outside the project");
    assert!(matches!(err, InstantiateError::Destination { .. }), "{err}");
    assert!(err.to_string().contains("outside the project"), "{err}");
    assert_eq!(std::fs::read_dir(&outside).expect("outside").count(), 0, "nothing written outside");
    let _ = std::fs::remove_dir_all(&root);
    let _ = std::fs::remove_dir_all(&outside);
    let _ = std::fs::remove_dir_all(&downloads);
}
