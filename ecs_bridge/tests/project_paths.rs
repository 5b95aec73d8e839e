//! Nothing read or written outside the project: hand-written malicious scene and project files
//! (absolute asset paths, `..`, symbolic links out, scene names with separators) are refused
//! with a clear error on read, the same names are refused on write, and entity ids near
//! `u64::MAX` are a clear error, never an overflow.

use std::path::{Path, PathBuf};

use ecs_bridge::project_path::PathError;
use ecs_bridge::records::MAX_ENTITY_ID;
use ecs_bridge::{AssetRef, EntityRecord, FileError, Project, SceneFile, TrackedWorld, WorldError};

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("project-paths-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

/// A scene file with one entity whose mesh is `mesh_path` and one material with a base colour
/// texture at `texture_path`.
fn scene_text(id: u64, parent: Option<u64>, mesh_path: &str, texture_path: &str) -> String {
    let parent = parent.map_or_else(|| "None".to_owned(), |p| format!("Some({p})"));
    // RON strings escape backslashes.
    let (mesh_path, texture_path) = (mesh_path.replace('\\', "\\\\"), texture_path.replace('\\', "\\\\"));
    format!(
        r#"(
  format: "scene-editor/scene",
  version: 1,
  materials: {{
    "robot/steel": (
      base_color: (1.0, 1.0, 1.0, 1.0),
      metallic: 0.0,
      roughness: 0.5,
      base_color_texture: Some((texture: (path: "{texture_path}", sub: "texture/0"))),
    ),
  }},
  entities: [
    (id: {id}, name: "Robot", parent: {parent}, mesh: Some((path: "{mesh_path}", sub: "mesh/0"))),
  ],
)
"#
    )
}

fn load_text(dir: &Path, text: &str) -> Result<SceneFile, FileError> {
    let path = dir.join("main.scene.ron");
    std::fs::write(&path, text).expect("write the scene");
    SceneFile::load(&path)
}

const SAFE: &str = "assets/robot/robot.gltf";

#[test]
fn a_plain_scene_file_loads() {
    let dir = temp_dir("plain");
    let scene = load_text(&dir, &scene_text(7, None, SAFE, "builtin:")).expect("a plain scene loads");
    assert_eq!(scene.entities[0].mesh, Some(AssetRef::new(SAFE, "mesh/0")));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn asset_paths_out_of_the_project_are_refused_on_read() {
    let dir = temp_dir("read");
    let cases = [
        ("/etc/passwd", "Absolute"),
        ("C:/Windows/win.ini", "Absolute"),
        ("../../secrets/robot.gltf", "ParentDir"),
        ("assets/../../robot.gltf", "ParentDir"),
        ("assets\\..\\..\\robot.gltf", "NotPlain"),
    ];
    for (bad, kind) in cases {
        for (mesh, texture, owner) in [(bad, "builtin:", "entity 'Robot'"), (SAFE, bad, "material 'robot/steel'")] {
            let err = load_text(&dir, &scene_text(7, None, mesh, texture)).expect_err(bad);
            let FileError::AssetPath { path, owner: found, error } = &err else {
                panic!("{bad}: expected an asset path error, got {err}");
            };
            assert!(format!("{error:?}").starts_with(kind), "{bad}: {error:?}");
            assert!(found.starts_with(owner), "{bad}: {found}");
            assert!(path.ends_with("main.scene.ron"), "{err}");
            // The message names the file, the entity or material, and the offending path.
            let message = err.to_string();
            assert!(message.contains("main.scene.ron") && message.contains(owner), "{message}");
            assert!(message.contains(bad), "{message}");
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn asset_paths_out_of_the_project_are_refused_on_write() {
    let dir = temp_dir("write");
    let path = dir.join("main.scene.ron");
    let mut world = TrackedWorld::new();
    let mut robot = EntityRecord::named(0, "Robot");
    robot.mesh = Some(AssetRef::new("../outside/robot.gltf", "mesh/0"));
    world.spawn(robot).expect("spawn");
    let err = SceneFile::from_world(&world).save(&path).expect_err("a path with '..' is not written");
    assert!(matches!(err, FileError::AssetPath { error: PathError::ParentDir { .. }, .. }), "{err}");
    assert!(!path.exists(), "nothing was written");
    assert_eq!(std::fs::read_dir(&dir).expect("dir").count(), 0, "no temporary either");
    let _ = std::fs::remove_dir_all(&dir);
}

fn project_text(default_scene: &str) -> String {
    format!("(format: \"scene-editor/project\", version: 1, name: \"evil\", default_scene: \"{default_scene}\")\n")
}

#[test]
fn scene_names_with_separators_are_refused_on_read_and_write() {
    let dir = temp_dir("names");
    for bad in ["../../etc/passwd", "sub/main", "..\\main", ".."] {
        std::fs::write(dir.join("project.ron"), project_text(&bad.replace('\\', "\\\\"))).expect("project");
        let err = Project::open(&dir).expect_err(bad);
        assert!(matches!(err, FileError::Path { error: PathError::SceneName { .. }, .. }), "{bad}: {err}");
        assert!(err.to_string().contains("project.ron") && err.to_string().contains("not a scene name"), "{err}");
    }
    std::fs::write(dir.join("project.ron"), project_text("main")).expect("project");
    let mut project = Project::open(&dir).expect("a plain default scene opens");
    for bad in ["../main", "a/b", "a\\b", ""] {
        let err = project.scene_path(bad).expect_err(bad);
        assert!(matches!(err, FileError::Path { error: PathError::SceneName { .. }, .. }), "{bad}: {err}");
    }
    project.file.default_scene = "../escape".into();
    let before = std::fs::read_to_string(dir.join("project.ron")).expect("read");
    assert!(matches!(project.save(), Err(FileError::Path { .. })));
    assert_eq!(std::fs::read_to_string(dir.join("project.ron")).expect("read"), before, "not overwritten");
    let _ = std::fs::remove_dir_all(&dir);
}

#[cfg(unix)]
#[test]
fn symbolic_links_out_of_the_project_are_refused_on_read_and_write() {
    let root = temp_dir("links");
    let outside = temp_dir("links-outside");
    std::fs::write(outside.join("main.scene.ron"), scene_text(1, None, SAFE, "builtin:")).expect("outside scene");
    std::fs::write(outside.join("robot.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").expect("outside model");
    let project = Project::create(&root, "links").expect("project");
    std::fs::remove_dir(root.join("scenes")).expect("remove scenes");
    std::os::unix::fs::symlink(&outside, root.join("scenes")).expect("link scenes out");
    std::os::unix::fs::symlink(outside.join("robot.obj"), root.join("assets").join("robot.obj")).expect("link");
    std::os::unix::fs::symlink(root.join("assets").join("gone.obj"), root.join("assets").join("dangling.obj"))
        .expect("dangling link");
    std::fs::create_dir_all(root.join("assets").join("inside")).expect("inside");
    std::os::unix::fs::symlink(root.join("assets").join("inside"), root.join("assets").join("alias")).expect("link");

    // Read: the scene the project names lies outside through `scenes/`.
    let err = project.scene_path("main").expect_err("scenes/ links out");
    assert!(matches!(err, FileError::Path { error: PathError::OutsideProject { .. }, .. }), "{err}");
    assert!(err.to_string().contains("symbolic link"), "{err}");
    // Write: a scene file that does not exist yet, in a folder that links out.
    let err = project.scene_path("new").expect_err("scenes/ links out");
    assert!(matches!(err, FileError::Path { error: PathError::OutsideProject { .. }, .. }), "{err}");
    // A model linked in from outside, and a dangling link.
    let err = project.resolve("assets/robot.obj").expect_err("the model links out");
    assert!(matches!(err, FileError::Path { error: PathError::OutsideProject { .. }, .. }), "{err}");
    let err = project.resolve("assets/dangling.obj").expect_err("dangling");
    assert!(matches!(err, FileError::Path { error: PathError::Unresolvable { .. }, .. }), "{err}");
    // Links that stay inside are fine, and so are files not written yet.
    assert!(project.resolve("assets/alias/new.obj").is_ok());
    assert!(project.resolve("assets/not yet/model.gltf").is_ok());

    // The asset library refuses the linked model when a scene names it.
    if let Some(mut renderer) = renderer::headless::test_renderer(false) {
        let mut assets = ecs_bridge::AssetLibrary::new(&root);
        let err = assets
            .mesh(&AssetRef::new("assets/robot.obj", "mesh/0"), &mut renderer.scene)
            .expect_err("the library does not read outside the project");
        assert!(err.to_string().contains("outside the project"), "{err}");
        std::fs::copy(outside.join("robot.obj"), root.join("assets").join("inside").join("robot.obj")).expect("copy");
        assets
            .mesh(&AssetRef::new("assets/alias/robot.obj", "mesh/0"), &mut renderer.scene)
            .expect("a link inside the project resolves");
    }
    let _ = std::fs::remove_dir_all(&root);
    let _ = std::fs::remove_dir_all(&outside);
}

#[test]
fn entity_ids_near_u64_max_are_a_clear_error() {
    let dir = temp_dir("ids");
    for (id, parent) in
        [(u64::MAX, None), (u64::MAX - 1, None), (MAX_ENTITY_ID + 1, None), (0, None), (5, Some(u64::MAX))]
    {
        let err = load_text(&dir, &scene_text(id, parent, SAFE, "builtin:")).expect_err("out of range");
        let bad = parent.unwrap_or(id);
        assert!(matches!(err, FileError::IdOutOfRange { id, .. } if id == bad), "{id}: {err}");
        let message = err.to_string();
        assert!(message.contains(&bad.to_string()) && message.contains("out of range"), "{message}");
        assert!(message.contains("Robot"), "{message}");
    }
    // The largest id loads, and the next one allocated is refused rather than wrapping.
    let scene = load_text(&dir, &scene_text(MAX_ENTITY_ID, None, SAFE, "builtin:")).expect("the largest id");
    let mut world = scene.to_world(&dir.join("main.scene.ron")).expect("world");
    let next = world.allocate_id();
    assert_eq!(next, MAX_ENTITY_ID + 1);
    let err = world.spawn(EntityRecord::named(0, "one too many")).expect_err("no id left");
    assert!(matches!(err, WorldError::IdOutOfRange(_)), "{err}");
    // Records that do not come from a file are checked by the world itself.
    let mut world = TrackedWorld::new();
    let err = world.spawn_record(&EntityRecord::named(u64::MAX, "max")).expect_err("u64::MAX");
    assert!(matches!(err, WorldError::IdOutOfRange(u64::MAX)), "{err}");
    assert_eq!(world.allocate_id(), 1, "a refused record does not move the id counter");
    let _ = std::fs::remove_dir_all(&dir);
}
