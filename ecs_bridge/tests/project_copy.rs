//! Save As through linked folders: a model the scene names through a link inside the project
//! (`assets/alias` -> `models/robot`) arrives in the copy with its material library and
//! textures beside it, where the model looks for them; a link back up does not loop.

use std::path::PathBuf;

use ecs_bridge::project_copy::ProjectCopy;
use ecs_bridge::{Project, SceneFile};

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("project-copy-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

const SCENE: &str = r#"(
  format: "scene-editor/scene",
  version: 1,
  entities: [
    (id: 1, name: "Robot", mesh: Some((path: "assets/alias/tri.obj", sub: "mesh/0"))),
  ],
)
"#;

#[test]
fn a_model_named_through_a_linked_folder_keeps_its_files_beside_it() {
    let base = temp_dir("linked");
    let source = base.join("source");
    let target = base.join("copy");
    std::fs::create_dir_all(&source).expect("source");
    let project = Project::create(&source, "linked").expect("project");
    let robot = source.join("models").join("robot");
    std::fs::create_dir_all(robot.join("textures")).expect("model folder");
    std::fs::write(robot.join("tri.obj"), "mtllib tri.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl red\nf 1 2 3\n")
        .expect("obj");
    std::fs::write(robot.join("tri.mtl"), "newmtl red\nKd 1 0 0\nmap_Kd textures/red.png\n").expect("mtl");
    std::fs::write(robot.join("textures").join("red.png"), b"not decoded by the copy").expect("texture");
    std::os::unix::fs::symlink("../models/robot", source.join("assets").join("alias")).expect("link inside");
    std::os::unix::fs::symlink("..", source.join("assets").join("up")).expect("a link back up");
    let scene_path = project.scene_path("main").expect("scene path");
    std::fs::write(&scene_path, SCENE).expect("scene");
    let current = SceneFile::load(&scene_path).expect("the scene loads");

    let copy = ProjectCopy::plan(Some(&project), &target, "main", current, &Default::default()).expect("plan");
    copy.write().expect("write the copy");
    for file in ["assets/alias/tri.obj", "assets/alias/tri.mtl", "assets/alias/textures/red.png"] {
        assert!(target.join(file).is_file(), "{file} is beside the model in the copy ({:?})", copy.warnings);
    }
    assert!(!target.join("assets/up").exists(), "the link back up is not followed");
    let reopened = Project::open(&target).expect("the copy opens");
    assert!(reopened.resolve("assets/alias/tri.obj").expect("inside").is_file());
    let _ = std::fs::remove_dir_all(&base);
}
