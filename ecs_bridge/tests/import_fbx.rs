//! FBX import through ufbx, on the hand-written files of `tests/data/fbx` (see its README):
//! geometry (triangulation, per-corner normals, two UV sets, vertex colours, one section per
//! material), classic and PBR materials, embedded and external textures, the node hierarchy,
//! unit and axis conversion, texture confinement, and truncated or flipped files.

mod support;

use std::path::{Path, PathBuf};

use ecs_bridge::import::{ImportLimits, ImportedScene, import_file};
use glam::{Quat, Vec2, Vec3};
use renderer::{AlphaMode, ColorSpace, WrapMode};
use support::TempDir;

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/fbx").join(name)
}

fn import(name: &str) -> ImportedScene {
    import_file(&data(name), &ImportLimits::default()).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn close(a: Vec3, b: Vec3) -> bool {
    (a - b).length() < 1e-4
}

/// The node called `name`.
fn node<'a>(scene: &'a ImportedScene, name: &str) -> &'a ecs_bridge::import::ImportedNode {
    scene.nodes.iter().find(|n| n.name == name).unwrap_or_else(|| panic!("no node '{name}' in {:?}", scene.nodes))
}

fn check_cube(scene: &ImportedScene) {
    assert_eq!(scene.meshes.len(), 1, "{:?}", scene.warnings);
    let mesh = &scene.meshes[0];
    assert_eq!(mesh.validate(), Ok(()));
    // Six quads, split by ufbx's triangulation: 12 triangles, 4 corners a face.
    assert_eq!(mesh.indices.len(), 36);
    assert_eq!(mesh.positions.len(), 24, "one vertex per polygon corner");
    // Two materials: five faces of the first, the top of the second, in that order.
    let sections: Vec<u32> = mesh.sections.iter().map(|s| s.index_count).collect();
    assert_eq!(sections, [30, 6]);
    let cube = node(scene, "Cube");
    assert_eq!(cube.mesh, Some(0));
    let names: Vec<&str> =
        cube.materials.iter().map(|m| m.map_or("default", |m| scene.materials[m].desc.label.as_str())).collect();
    assert_eq!(names, ["Checker", "Green"]);
    // The top face (second section): normals +Y, its vertex colour, UV set 1's tile.
    let top = mesh.indices[30..].iter().map(|&i| i as usize);
    for v in top {
        assert!(close(mesh.normals[v], Vec3::Y), "{:?}", mesh.normals[v]);
        assert!((mesh.colors[v] - glam::Vec4::new(0.5, 1.0, 0.5, 1.0)).length() < 1e-4);
        assert!(mesh.positions[v].y > 0.99);
        // Face 4's tile of set 1: u in 1/3..2/3, v (flipped) in 0..0.5.
        let uv1 = mesh.uv1[v];
        assert!((1.0 / 3.0 - 1e-4..=2.0 / 3.0 + 1e-4).contains(&uv1.x), "{uv1}");
        assert!((0.0 - 1e-4..=0.5 + 1e-4).contains(&uv1.y), "{uv1}");
    }
    // UV set 0 is the unit square on every face, v flipped from FBX's up to the renderer's down.
    let uvs: std::collections::BTreeSet<(i32, i32)> =
        mesh.uv0.iter().map(|uv| ((uv.x * 4.0).round() as i32, (uv.y * 4.0).round() as i32)).collect();
    assert_eq!(uvs.into_iter().collect::<Vec<_>>(), [(0, 0), (0, 4), (4, 0), (4, 4)]);
    assert!(mesh.uv0.contains(&Vec2::new(0.0, 1.0)));
    // Every triangle winds counter-clockwise seen from outside (its normal points away from the centre).
    for tri in mesh.indices.chunks_exact(3) {
        let [a, b, c] = [0, 1, 2].map(|k| mesh.positions[tri[k] as usize]);
        let face_normal = (b - a).cross(c - a);
        assert!(face_normal.dot((a + b + c) / 3.0) > 0.0, "triangle {tri:?} faces inwards");
    }
}

#[test]
fn cube_geometry_sections_and_attributes() {
    let scene = import("cube.fbx");
    check_cube(&scene);
    assert_eq!(scene.nodes.len(), 1, "ufbx's root (the identity) is left out: {:?}", scene.nodes);
    assert_eq!(scene.nodes[0].parent, None);
}

#[test]
fn classic_materials_convert_to_metallic_roughness() {
    let scene = import("cube.fbx");
    let checker = &scene.materials.iter().find(|m| m.desc.label == "Checker").expect("Checker").desc;
    // The diffuse texture replaces the diffuse colour; the factor (1) scales it.
    assert_eq!(checker.base_color, glam::Vec4::ONE);
    assert_eq!(checker.metallic, 0.0);
    let expected = (2.0f32 / 52.0).sqrt().sqrt();
    assert!((checker.roughness - expected).abs() < 1e-5, "shininess 50 -> {}", checker.roughness);
    assert_eq!(checker.alpha_mode, AlphaMode::Opaque);
    let green = scene.materials.iter().find(|m| m.desc.label == "Green").expect("Green");
    assert!(close(green.desc.base_color.truncate(), Vec3::new(0.1, 0.6, 0.2)));
    assert_eq!(green.desc.roughness, 1.0, "a Lambert material has no highlight");
    assert!(close(green.desc.emissive, Vec3::new(0.0, 0.1, 0.0)));
    assert!(green.base_color_texture.is_none());
}

#[test]
fn external_texture_is_read_from_the_models_folder() {
    let scene = import("cube.fbx");
    let checker = scene.materials.iter().find(|m| m.desc.label == "Checker").expect("Checker");
    let reference = checker.base_color_texture.expect("a base colour texture");
    let texture = &scene.textures[reference.texture];
    assert_eq!((texture.width, texture.height), (4, 4));
    assert_eq!(texture.color_space, ColorSpace::Srgb);
    assert_eq!(texture.sampler.wrap_u, WrapMode::Repeat);
    assert_eq!(&texture.rgba8[4..8], &[200, 30, 30, 255], "pixel (1, 0) of the checker");
    assert!(scene.files_read.iter().any(|f| f.ends_with("checker.png")), "{:?}", scene.files_read);
    assert_eq!(scene.stats.images_decoded, 1);
}

#[test]
fn binary_file_with_an_embedded_texture() {
    let scene = import("cube_embedded_binary.fbx");
    check_cube(&scene);
    let checker = scene.materials.iter().find(|m| m.desc.label == "Checker").expect("Checker");
    let texture = &scene.textures[checker.base_color_texture.expect("a base colour texture").texture];
    assert_eq!(&texture.rgba8[4..8], &[200, 30, 30, 255]);
    assert_eq!(scene.files_read.len(), 1, "only the model is read: {:?}", scene.files_read);
}

#[test]
fn hierarchy_keeps_local_transforms() {
    let scene = import("hierarchy.fbx");
    let parent = node(&scene, "Parent");
    let child = node(&scene, "Child");
    let grandchild = node(&scene, "Grandchild");
    assert_eq!(parent.parent, None);
    assert_eq!(child.parent, scene.nodes.iter().position(|n| n.name == "Parent"));
    assert_eq!(grandchild.parent, scene.nodes.iter().position(|n| n.name == "Child"));
    for (i, n) in scene.nodes.iter().enumerate() {
        assert!(n.parent.is_none_or(|p| p < i), "parents come first");
    }
    assert!(close(parent.translation, Vec3::new(1.0, 2.0, 3.0)), "{}", parent.translation);
    assert!(parent.rotation.angle_between(Quat::from_rotation_y(90f32.to_radians())) < 1e-4, "{}", parent.rotation);
    assert!(close(child.translation, Vec3::Y));
    assert!(close(child.scale, Vec3::splat(2.0)));
    // The mesh is instanced by two nodes: one mesh, two users.
    assert_eq!(scene.meshes.len(), 1);
    assert_eq!(child.mesh, Some(0));
    assert_eq!(grandchild.mesh, Some(0));
    assert_eq!(child.materials.len(), 1);
    assert!(child.materials[0].is_some());
    // World position of the grandchild: parent * child * (0.5, 0, 0).
    let world = |n: &ecs_bridge::import::ImportedNode| {
        glam::Mat4::from_scale_rotation_translation(n.scale, n.rotation, n.translation)
    };
    let at = (world(parent) * world(child) * world(grandchild)).transform_point3(Vec3::ZERO);
    assert!(close(at, Vec3::new(1.0, 3.0, 2.0)), "{at}");
}

/// The world-space bounds of the node `name`'s mesh and its world matrix.
fn world_bounds(scene: &ImportedScene, name: &str) -> (Vec3, Vec3, glam::Mat4) {
    let mut world = glam::Mat4::IDENTITY;
    let mut at = scene.nodes.iter().position(|n| n.name == name);
    while let Some(i) = at {
        let n = &scene.nodes[i];
        world = glam::Mat4::from_scale_rotation_translation(n.scale, n.rotation, n.translation) * world;
        at = n.parent;
    }
    let mesh = &scene.meshes[node(scene, name).mesh.expect("a mesh")];
    let points: Vec<Vec3> = mesh.positions.iter().map(|&p| world.transform_point3(p)).collect();
    let lo = points.iter().fold(Vec3::splat(f32::MAX), |a, &p| a.min(p));
    let hi = points.iter().fold(Vec3::splat(f32::MIN), |a, &p| a.max(p));
    (lo, hi, world)
}

fn check_tower(scene: &ImportedScene, what: &str) {
    let (lo, hi, world) = world_bounds(scene, "Tower");
    // 100 x 100 x 200 cm, standing from z = 50 cm to 250 cm at x = 300 cm, Z up:
    // 1 x 2 x 1 m in metres, Y up, from y = 0.5 to 2.5 at x = 3.
    assert!(close(hi - lo, Vec3::new(1.0, 2.0, 1.0)), "{what}: size {}", hi - lo);
    assert!(close((lo + hi) / 2.0, Vec3::new(3.0, 1.5, 0.0)), "{what}: centre {}", (lo + hi) / 2.0);
    let mesh = &scene.meshes[node(scene, "Tower").mesh.expect("a mesh")];
    let centre = (lo + hi) / 2.0;
    for tri in mesh.indices.chunks_exact(3) {
        let [a, b, c] = [0, 1, 2].map(|k| world.transform_point3(mesh.positions[tri[k] as usize]));
        assert!((b - a).cross(c - a).dot((a + b + c) / 3.0 - centre) > 0.0, "{what}: a triangle faces inwards");
    }
    // The side facing +Z in the file (up) faces +Y now.
    assert!(mesh.normals.iter().any(|n| close(world.transform_vector3(*n).normalize(), Vec3::Y)), "{what}");
}

#[test]
fn centimetres_and_z_up_become_metres_and_y_up() {
    check_tower(&import("cm_z_up.fbx"), "right-handed");
    // The same axes with +Y as front are left-handed: mirrored, still Y up and outward-facing.
    let dir = TempDir::new("fbx-left-handed");
    let text = std::fs::read_to_string(data("cm_z_up.fbx")).expect("file");
    let left = text.replace(
        "\"FrontAxisSign\", \"int\", \"Integer\", \"\", -1",
        "\"FrontAxisSign\", \"int\", \"Integer\", \"\", 1",
    );
    assert_ne!(left, text);
    let path = dir.write("left.fbx", left.as_bytes());
    check_tower(&import_file(&path, &ImportLimits::default()).expect("imports"), "left-handed");
}

#[test]
fn pbr_material_with_embedded_metal_and_roughness_maps() {
    let scene = import("pbr_embedded.fbx");
    let metal = scene.materials.iter().find(|m| m.desc.label == "Metal").expect("Metal");
    assert!(close(metal.desc.base_color.truncate(), Vec3::new(0.5, 0.25, 1.0)), "{}", metal.desc.base_color);
    let packed = &scene.textures[metal.metallic_roughness_texture.expect("a metal-rough texture").texture];
    assert_eq!(packed.color_space, ColorSpace::Linear);
    assert_eq!((packed.width, packed.height), (2, 2));
    // Roughness (255 - 60 i) in green, metalness (64 i) in blue.
    let green_blue: Vec<(u8, u8)> = packed.rgba8.chunks_exact(4).map(|p| (p[1], p[2])).collect();
    assert_eq!(green_blue, [(255, 0), (195, 64), (135, 128), (75, 192)]);
    assert_eq!(scene.files_read.len(), 1, "embedded maps read no file");
}

#[test]
fn a_texture_outside_the_models_folder_is_not_read() {
    let dir = TempDir::new("fbx-confine");
    std::fs::create_dir_all(dir.path().join("model")).expect("folder");
    dir.write("secret.png", &std::fs::read(data("checker.png")).expect("png"));
    let cube = std::fs::read_to_string(data("cube.fbx")).expect("cube");
    let escaping = cube.replace("\"checker.png\"", "\"../secret.png\"");
    assert_ne!(escaping, cube);
    let model = dir.write("model/cube.fbx", escaping.as_bytes());
    let scene = import_file(&model, &ImportLimits::default()).expect("imports without the texture");
    assert!(scene.textures.is_empty());
    assert!(!scene.files_read.iter().any(|f| f.ends_with("secret.png")), "{:?}", scene.files_read);
    assert!(scene.warnings.iter().any(|w| w.contains("leaves the model's folder")), "{:?}", scene.warnings);
    // An absolute path outside is refused too (its bare name is looked for inside, and is not there).
    let absolute = cube.replace("\"checker.png\"", &format!("\"{}\"", dir.path().join("secret.png").display()));
    let model = dir.write("model/absolute.fbx", absolute.as_bytes());
    let scene = import_file(&model, &ImportLimits::default()).expect("imports without the texture");
    assert!(!scene.files_read.iter().any(|f| f.ends_with("secret.png")), "{:?}", scene.files_read);
    assert!(scene.textures.is_empty());
}

#[test]
fn truncated_and_flipped_files_give_errors_or_warnings() {
    let dir = TempDir::new("fbx-mutants");
    dir.write("checker.png", &std::fs::read(data("checker.png")).expect("png"));
    let limits = ImportLimits { time_limit: std::time::Duration::from_secs(10), ..ImportLimits::default() };
    for name in ["cube.fbx", "cube_embedded_binary.fbx", "hierarchy.fbx", "cm_z_up.fbx", "pbr_embedded.fbx"] {
        let bytes = std::fs::read(data(name)).expect("file");
        let mut mutants: Vec<(String, Vec<u8>)> = Vec::new();
        for cut in (0..bytes.len()).step_by((bytes.len() / 40).max(1)) {
            mutants.push((format!("truncated to {cut}"), bytes[..cut].to_vec()));
        }
        for at in (0..bytes.len()).step_by((bytes.len() / 60).max(1)) {
            let mut flipped = bytes.clone();
            flipped[at] ^= 0x5A;
            mutants.push((format!("byte {at} flipped"), flipped));
        }
        for (what, mutant) in mutants {
            let path = dir.write("mutant.fbx", &mutant);
            let outcome = std::panic::catch_unwind(|| import_file(&path, &limits));
            match outcome {
                Err(_) => panic!("{name}, {what}: the import panicked"),
                Ok(Ok(scene)) => {
                    for mesh in &scene.meshes {
                        assert_eq!(mesh.validate(), Ok(()), "{name}, {what}");
                    }
                }
                Ok(Err(e)) => assert!(e.to_string().contains("mutant.fbx"), "{name}, {what}: {e}"),
            }
        }
    }
}

#[test]
fn an_empty_or_garbage_file_names_the_file_and_the_problem() {
    let dir = TempDir::new("fbx-garbage");
    for (name, bytes) in [
        ("empty.fbx", &b""[..]),
        ("text.fbx", b"hello, this is not FBX"),
        ("cut.fbx", b"Kaydara FBX Binary  \x00\x1a\x00"),
    ] {
        let path = dir.write(name, bytes);
        let error = import_file(&path, &ImportLimits::default()).expect_err(name);
        let message = error.to_string();
        assert!(message.starts_with(&path.display().to_string()), "{message}");
        assert_eq!(error.kind(), "malformed", "{message}");
        println!("{message}");
    }
}

#[test]
fn budget_and_vertex_limits_hold() {
    let tiny = ImportLimits { memory_budget_bytes: 4 << 10, ..ImportLimits::default() };
    let error = import_file(&data("cube.fbx"), &tiny).expect_err("4 KiB is not enough");
    assert_eq!(error.kind(), "budget-exceeded", "{error}");
    // Room for the file but little more: ufbx's own allocations hit their cap.
    let file_bytes = std::fs::metadata(data("cube.fbx")).expect("file").len();
    let small = ImportLimits { memory_budget_bytes: file_bytes + (16 << 10), ..ImportLimits::default() };
    let error = import_file(&data("cube.fbx"), &small).expect_err("ufbx needs more than 8 KiB");
    assert_eq!(error.kind(), "budget-exceeded", "{error}");
    assert!(error.to_string().contains("ufbx"), "{error}");
    let few = ImportLimits { max_total_vertices: 10, ..ImportLimits::default() };
    let error = import_file(&data("cube.fbx"), &few).expect_err("24 corners > 10");
    assert_eq!(error.kind(), "limit-exceeded", "{error}");
}

#[test]
fn a_texture_on_the_second_uv_set_with_a_uv_scale() {
    let dir = TempDir::new("fbx-uv-set");
    dir.write("checker.png", &std::fs::read(data("checker.png")).expect("png"));
    let cube = std::fs::read_to_string(data("cube.fbx")).expect("cube");
    let edited = cube.replace(
        "P: \"UVSet\", \"KString\", \"\", \"\", \"UVMap\"",
        "P: \"UVSet\", \"KString\", \"\", \"\", \"Lightmap\"\n\t\t\tP: \"Scaling\", \"Vector\", \"\", \"A\", 2.0, 4.0, 1.0",
    );
    assert_ne!(edited, cube);
    let scene = import_file(&dir.write("cube.fbx", edited.as_bytes()), &ImportLimits::default()).expect("imports");
    let checker = scene.materials.iter().find(|m| m.desc.label == "Checker").expect("Checker");
    let reference = checker.base_color_texture.expect("a base colour texture");
    assert_eq!(reference.tex_coord, 1, "the texture names the second UV set");
    // ufbx's UV-to-texture matrix of a texture scaled 2 x 4 (the image drawn larger), in the
    // renderer's flipped v: the scale, and the offset that keeps v = 1 (FBX's v = 0) in place.
    assert_eq!(reference.transform.scale, Vec2::new(0.5, 0.25));
    assert_eq!(reference.transform.offset, Vec2::new(0.0, 0.75));
}

#[test]
fn a_big_file_past_the_time_limit_is_cancelled() {
    // A 300 x 300 grid of quads as ASCII text (some MB): ufbx's progress callback sees the
    // limit pass while it parses.
    let n = 300;
    let vertices: Vec<String> = (0..=n).flat_map(|y| (0..=n).map(move |x| format!("{x},0,{y}"))).collect();
    let faces: Vec<String> = (0..n)
        .flat_map(|y| (0..n).map(move |x| (x, y)))
        .map(|(x, y)| {
            let i = y * (n + 1) + x;
            format!("{},{},{},{}", i, i + n + 1, i + n + 2, -(i as i64 + 1) - 1)
        })
        .collect();
    let text = format!(
        "; FBX 7.4.0 project file\nFBXHeaderExtension: {{\n\tFBXVersion: 7400\n}}\nObjects: {{\n\tGeometry: 1, \"Geometry::Grid\", \"Mesh\" {{\n\t\tVertices: *{} {{\n\t\t\ta: {}\n\t\t}}\n\t\tPolygonVertexIndex: *{} {{\n\t\t\ta: {}\n\t\t}}\n\t}}\n\tModel: 2, \"Model::Grid\", \"Mesh\" {{\n\t}}\n}}\nConnections: {{\n\tC: \"OO\", 2, 0\n\tC: \"OO\", 1, 2\n}}\n",
        vertices.len() * 3,
        vertices.join(","),
        faces.len() * 4,
        faces.join(","),
    );
    let dir = TempDir::new("fbx-big");
    let path = dir.write("grid.fbx", text.as_bytes());
    let scene = import_file(&path, &ImportLimits::default()).expect("the grid imports within the default limits");
    assert_eq!(scene.meshes[0].indices.len(), n * n * 6);
    let limits = ImportLimits { time_limit: std::time::Duration::ZERO, ..ImportLimits::default() };
    let error = import_file(&path, &limits).expect_err("no time at all");
    assert_eq!(error.kind(), "timed-out", "{error}");
}
