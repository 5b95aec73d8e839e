//! glTF cameras end to end without a GPU: a hand-written file with a perspective camera (aspect
//! ratio and far plane) and an orthographic one imports both projections, they reach the world
//! as components, survive a scene file round trip, and a scene file written before projections
//! existed still loads (a perspective camera with an infinite far plane).

use std::path::Path;

use ecs_bridge::import::{ImportLimits, import_file};
use ecs_bridge::instantiate::spawn_imported;
use ecs_bridge::{CameraComponent, CameraProjection, SceneFile, TrackedWorld};

fn data(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(name)
}

fn camera_of(world: &TrackedWorld, name: &str) -> CameraComponent {
    let e = world.hierarchy_order().into_iter().find(|e| world.name(*e) == name).expect("the camera's node");
    world.get::<CameraComponent>(e).expect("a camera component")
}

fn expected_cameras(world: &TrackedWorld) {
    let shot = camera_of(world, "Shot");
    assert_eq!(
        shot.projection,
        CameraProjection::Perspective { yfov_rad: 0.8, aspect_ratio: Some(1.5), zfar_m: Some(100.0) }
    );
    assert!((shot.znear_m - 0.1).abs() < 1e-6);
    let plan = camera_of(world, "Plan");
    assert_eq!(plan.projection, CameraProjection::Orthographic { xmag_m: 3.0, ymag_m: 2.0, zfar_m: 50.0 });
    assert!((plan.znear_m - 0.5).abs() < 1e-6);
}

#[test]
fn perspective_and_orthographic_cameras_import_and_round_trip_through_scene_files() {
    let path = data("cameras.gltf");
    let scene = import_file(&path, &ImportLimits::default()).expect("the file imports");
    let camera_warnings: Vec<_> = scene.warnings.iter().filter(|w| w.contains("camera")).collect();
    assert!(camera_warnings.is_empty(), "valid cameras warn about nothing: {camera_warnings:?}");
    assert_eq!(scene.nodes.iter().filter(|n| n.camera.is_some()).count(), 2);

    let mut world = TrackedWorld::new();
    spawn_imported(&mut world, &scene, "assets/cameras/cameras.gltf", "cameras", None).expect("spawn");
    expected_cameras(&world);

    // The renderer camera: the orthographic one keeps ymag as its half height and its planes.
    let plan = camera_of(&world, "Plan").renderer_camera(glam::Vec3::ZERO, glam::Vec3::NEG_Z, glam::Vec3::Y);
    assert_eq!(plan.projection, renderer::Projection::Orthographic { half_height_m: 2.0 });
    assert_eq!((plan.near_m, plan.far_m), (0.5, Some(50.0)));

    let file = SceneFile::from_world(&world);
    let text = file.to_ron().expect("ron");
    assert!(text.contains("orthographic") && text.contains("xmag_m"), "{text}");
    let scene_path = Path::new("cameras.scene.ron");
    let loaded = SceneFile::parse(scene_path, &text).expect("parse").to_world(scene_path).expect("world");
    expected_cameras(&loaded);
    assert_eq!(SceneFile::from_world(&loaded).to_ron().expect("ron"), text, "save, load, save is identical");
}

/// A scene file of the format before projections: a camera of two fields, a viewpoint of three.
const OLD_SCENE: &str = r#"(
  format: "scene-editor/scene",
  version: 1,
  viewpoint: Some((eye: (0.0, 2.0, 8.0), target: (0.0, 0.0, 0.0), fov_y_deg: 50.0)),
  entities: [
    (
      id: 1,
      name: "Old",
      parent: None,
      translation: (0.0, 2.0, 10.0),
      rotation: (0.0, 0.0, 0.0, 1.0),
      scale: (1.0, 1.0, 1.0),
      mesh: None,
      materials: [],
      light: None,
      camera: Some((yfov_deg: 30.0, znear_m: 0.1)),
      movability: Movable,
      groups: 0,
      visible: true,
    ),
  ],
)"#;

#[test]
fn a_camera_written_before_projections_loads_as_perspective() {
    let path = Path::new("old.scene.ron");
    let file = SceneFile::parse(path, OLD_SCENE).expect("an older file parses");
    assert_eq!(file.viewpoint.map(|v| v.ortho_half_height_m), Some(None), "a perspective viewpoint");
    let world = file.to_world(path).expect("world");
    let camera = camera_of(&world, "Old");
    assert_eq!(camera, CameraComponent::perspective(30f32.to_radians(), 0.1));
    // Saved again, a perspective camera without far plane or aspect ratio writes the same two fields.
    let text = SceneFile::from_world(&world).to_ron().expect("ron");
    assert!(text.contains("yfov_deg: 30.0") && !text.contains("zfar_m") && !text.contains("aspect_ratio"), "{text}");
}
