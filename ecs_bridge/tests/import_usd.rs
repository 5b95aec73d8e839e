//! USD import through openusd, on the hand-written files of `tests/data/usd` (see its README):
//! geometry (fan triangulation, face-varying indexed UVs, left-handed winding), the
//! UsdPreviewSurface material, the Xform hierarchy and instances, upAxis and metersPerUnit,
//! and broken, truncated or byte-flipped files giving errors, not panics.

mod support;

use std::path::{Path, PathBuf};

use ecs_bridge::import::{ImportLimits, ImportedNode, ImportedScene, import_file, is_model_file};
use glam::{Mat4, Vec2, Vec3};
use support::TempDir;

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/usd").join(name)
}

fn import(name: &str) -> ImportedScene {
    import_file(&data(name), &ImportLimits::default()).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn node<'a>(scene: &'a ImportedScene, name: &str) -> &'a ImportedNode {
    scene.nodes.iter().find(|n| n.name == name).unwrap_or_else(|| panic!("no node '{name}' in {:?}", scene.nodes))
}

/// The node's transform to the scene root.
fn world(scene: &ImportedScene, mut index: usize) -> Mat4 {
    let mut m = Mat4::IDENTITY;
    loop {
        let n = &scene.nodes[index];
        m = Mat4::from_scale_rotation_translation(n.scale, n.rotation, n.translation) * m;
        match n.parent {
            Some(p) => index = p,
            None => return m,
        }
    }
}

fn close(a: Vec3, b: Vec3) -> bool {
    (a - b).length() < 1e-4
}

#[test]
fn usd_extensions_are_model_files() {
    for name in ["a.usda", "a.USDC", "a.usdz", "a.usd"] {
        assert!(is_model_file(Path::new(name)), "{name}");
    }
}

#[test]
fn cube_quads_are_fans_with_face_varying_uvs_and_its_preview_surface() {
    let scene = import("cube.usda");
    assert_eq!(scene.meshes.len(), 1, "{:?}", scene.warnings);
    let mesh = &scene.meshes[0];
    assert_eq!(mesh.indices.len(), 36, "six quads, two triangles each");
    // No normals in the file: flat normals, one vertex per triangle corner.
    assert_eq!(mesh.positions.len(), 36);
    assert!(scene.warnings.iter().any(|w| w.contains("flat normals")), "{:?}", scene.warnings);
    assert!(mesh.uv0.contains(&Vec2::new(1.0, 0.0)) && mesh.uv0.contains(&Vec2::new(0.0, 1.0)));
    // Outward winding: the first face (+Z) has its normal along +Z.
    assert!(mesh.normals[..3].iter().all(|n| close(*n, Vec3::Z)), "{:?}", &mesh.normals[..3]);
    let cube = scene.nodes.iter().position(|n| n.name == "Cube").expect("present");
    assert_eq!(scene.nodes[cube].mesh, Some(0));
    let material = scene.nodes[cube].materials[0].expect("bound material");
    let desc = &scene.materials[material].desc;
    assert!(close(desc.base_color.truncate(), Vec3::new(0.8, 0.1, 0.05)));
    assert_eq!((desc.metallic, desc.roughness), (0.25, 0.6));
    assert!(close(desc.emissive, Vec3::new(0.0, 0.0, 0.5)));
    assert!(desc.label.ends_with("/Red"), "{}", desc.label);
    assert!(scene.nodes.iter().all(|n| n.name != "Red" && n.name != "Surface"), "materials are not nodes");
}

#[test]
fn z_up_centimetres_become_y_up_metres() {
    let scene = import("zup_cm.usda");
    let tri = scene.nodes.iter().position(|n| n.name == "Tri").expect("present");
    let m = world(&scene, tri);
    let mesh = &scene.meshes[scene.nodes[tri].mesh.expect("present")];
    let corners: Vec<Vec3> = mesh.positions.iter().map(|p| m.transform_point3(*p)).collect();
    // (100, 0, 0) cm at z = 100 cm -> (1, 1, 0) m; (0, 100, 0) cm -> (0, 1, -1) m.
    assert!(corners.iter().any(|c| close(*c, Vec3::new(1.0, 1.0, 0.0))), "{corners:?}");
    assert!(corners.iter().any(|c| close(*c, Vec3::new(0.0, 1.0, -1.0))), "{corners:?}");
    let up = m.transform_vector3(mesh.normals[0]).normalize();
    assert!(close(up, Vec3::Y), "{up}");
}

#[test]
fn hierarchy_transforms_left_handed_winding_and_instances() {
    let scene = import("hierarchy.usda");
    for (i, n) in scene.nodes.iter().enumerate() {
        assert!(n.parent.is_none_or(|p| p < i), "parents first");
    }
    let parent = node(&scene, "Parent");
    assert!(close(parent.translation, Vec3::new(1.0, 2.0, 3.0)));
    assert!(close(parent.scale, Vec3::splat(2.0)));
    assert!(close(parent.rotation * Vec3::X, -Vec3::Z), "rotateY 90");
    let quad = scene.nodes.iter().position(|n| n.name == "Quad").expect("present");
    assert_eq!(scene.nodes[scene.nodes[quad].parent.expect("present")].name, "Child");
    let world_origin = world(&scene, quad).transform_point3(Vec3::ZERO);
    assert!(close(world_origin, Vec3::new(1.0, 4.0, 3.0)), "{world_origin}");
    // Left-handed: the quad faces -Z (clockwise seen from +Z), so its computed normals do.
    let mesh = &scene.meshes[scene.nodes[quad].mesh.expect("present")];
    assert_eq!(mesh.indices.len(), 6);
    assert!(mesh.normals.iter().all(|n| close(*n, -Vec3::Z)), "{:?}", mesh.normals);
    // The instance holds a copy of Parent's subtree.
    let copy = scene.nodes.iter().position(|n| n.name == "Copy").expect("present");
    let under_copy = scene.nodes.iter().filter(|n| n.parent == Some(copy)).count();
    assert!(under_copy > 0, "instance expanded: {:?}", scene.nodes);
    assert_eq!(scene.nodes.iter().filter(|n| n.mesh.is_some()).count(), 2);
}

#[test]
fn bad_point_index_is_an_error_naming_the_mesh() {
    let error = import_file(&data("bad_index.usda"), &ImportLimits::default()).expect_err("an error").to_string();
    assert!(error.contains("/Bad") && error.contains("point 7"), "{error}");
}

#[test]
fn truncated_and_flipped_files_give_errors_not_panics() {
    let dir = TempDir::new("usd_broken");
    for name in ["cube.usda", "hierarchy.usda", "zup_cm.usda"] {
        let bytes = std::fs::read(data(name)).expect("present");
        for cut in (0..bytes.len()).step_by(37) {
            let path = dir.write("cut.usda", &bytes[..cut]);
            let _ = import_file(&path, &ImportLimits::default());
        }
        for at in (0..bytes.len()).step_by(29) {
            let mut flipped = bytes.clone();
            flipped[at] ^= 0x5a;
            let path = dir.write("flip.usda", &flipped);
            let _ = import_file(&path, &ImportLimits::default());
        }
    }
    let path = dir.write("garbage.usdc", b"PXR-USDC\x00\x00\xff\xff garbage");
    assert!(import_file(&path, &ImportLimits::default()).is_err());
}
