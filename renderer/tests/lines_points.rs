//! Line and point sections go through the GPU-driven path like triangles: drawn where their
//! vertices project (unlit in their base colour when they have no normals), culled by their
//! bounding sphere when off-screen, picked, and drawn alike in the full and portable tiers and
//! without `INDIRECT_FIRST_INSTANCE`; a scene without them issues no draw for their lists.

use glam::{Mat4, Vec2, Vec3, Vec4};
use renderer::device::DeviceOptions;
use renderer::preset::Preset;
use renderer::{
    Camera, MaterialDesc, MeshData, MeshSection, Movability, ObjectDesc, ObjectId, Renderer, Topology, ViewSettings,
    primitives,
};

const SIZE: (u32, u32) = (96, 96);

fn renderer_with(options: DeviceOptions) -> Option<Renderer> {
    let gpu = renderer::headless::test_gpu(options)?;
    let mut r = Renderer::new(gpu).expect("the renderer starts on the CPU adapter");
    // The reference look (flat 51 grey background, no tonemapping), the camera's own lens.
    r.settings = Preset::Reference.settings();
    r.settings.view = ViewSettings::default();
    r.settings.ao.enabled = false;
    Some(r)
}

/// Full tier, portable tier, and full tier without an indirect first instance.
fn every_path() -> Vec<(&'static str, Renderer)> {
    let paths = [
        ("full", DeviceOptions::default()),
        ("portable", DeviceOptions { force_portable: true, ..DeviceOptions::default() }),
        ("no first instance", DeviceOptions { force_no_first_instance: true, ..DeviceOptions::default() }),
    ];
    paths.into_iter().filter_map(|(name, options)| Some((name, renderer_with(options)?))).collect()
}

/// A mesh of one section of `topology` over `positions` (indices in order), without normals.
fn mesh(label: &str, positions: Vec<Vec3>, indices: Vec<u32>, topology: Topology) -> MeshData {
    let n = positions.len();
    MeshData {
        label: label.into(),
        normals: vec![Vec3::ZERO; n],
        tangents: vec![Vec4::X; n],
        uv0: vec![Vec2::ZERO; n],
        sections: vec![MeshSection { first_index: 0, index_count: indices.len() as u32, topology }],
        positions,
        indices,
        ..MeshData::default()
    }
}

/// The outline of a square of side `side` in the z = 0 plane, as a line list.
fn square_outline(side: f32) -> MeshData {
    let h = side / 2.0;
    let corners = vec![Vec3::new(-h, -h, 0.0), Vec3::new(h, -h, 0.0), Vec3::new(h, h, 0.0), Vec3::new(-h, h, 0.0)];
    mesh("square", corners, vec![0, 1, 1, 2, 2, 3, 3, 0], Topology::Lines)
}

/// A 5x5 grid of points spanning `side` in the z = 0 plane.
fn point_grid(side: f32) -> MeshData {
    let positions: Vec<Vec3> =
        (0..25).map(|i| Vec3::new((i % 5) as f32 / 4.0 - 0.5, (i / 5) as f32 / 4.0 - 0.5, 0.0) * side).collect();
    mesh("points", positions, (0..25).collect(), Topology::Points)
}

fn place(r: &mut Renderer, mesh: &MeshData, world_from_local: Mat4, color: Vec3) -> ObjectId {
    let mesh = r.scene.insert_mesh(mesh).expect("mesh");
    let material = r
        .scene
        .insert_material(MaterialDesc { base_color: color.extend(1.0), ..MaterialDesc::default() })
        .expect("material");
    r.scene
        .insert_object(ObjectDesc {
            mesh,
            materials: vec![material],
            world_from_local,
            movability: Movability::Movable,
            groups: 1,
        })
        .expect("object")
}

fn camera() -> Camera {
    Camera::look_at(Vec3::new(0.0, 0.0, 3.0), Vec3::ZERO)
}

/// Where a world point lands in the image, in pixels (top-left origin).
fn project(p: Vec3) -> Vec2 {
    let clip = camera().clip_from_world(SIZE.0 as f32 / SIZE.1 as f32) * p.extend(1.0);
    let ndc = clip.truncate() / clip.w;
    Vec2::new((ndc.x * 0.5 + 0.5) * SIZE.0 as f32, (0.5 - ndc.y * 0.5) * SIZE.1 as f32)
}

/// Pixels whose channels are near `color` (8-bit display values), as positions.
fn pixels_of(image: &image::RgbaImage, color: [u8; 3]) -> Vec<Vec2> {
    image
        .enumerate_pixels()
        .filter(|(_, _, p)| p.0.iter().zip(color).all(|(&c, want)| c.abs_diff(want) <= 12))
        .map(|(x, y, _)| Vec2::new(x as f32, y as f32))
        .collect()
}

fn near_any(p: Vec2, targets: &[Vec2], within_px: f32) -> bool {
    targets.iter().any(|t| t.distance(p) <= within_px)
}

/// Distance from `p` to the segment a-b.
fn segment_distance(p: Vec2, a: Vec2, b: Vec2) -> f32 {
    let t = ((p - a).dot(b - a) / (b - a).length_squared()).clamp(0.0, 1.0);
    p.distance(a + (b - a) * t)
}

#[test]
fn lines_and_points_draw_where_they_project_and_cull_off_screen() {
    let line_at = Mat4::from_translation(Vec3::new(-0.6, 0.0, 0.0));
    let points_at = Mat4::from_translation(Vec3::new(0.6, 0.0, 0.0));
    for (path, mut r) in every_path() {
        // Unlit (no normals): exactly their base colours, red lines and green points.
        let lines = place(&mut r, &square_outline(0.8), line_at, Vec3::X);
        let points = place(&mut r, &point_grid(0.8), points_at, Vec3::Y);
        let image = r.render_to_image(&camera(), SIZE).expect("frame");
        let (red, green) = (pixels_of(&image, [255, 0, 0]), pixels_of(&image, [0, 255, 0]));

        let corners: Vec<Vec2> = [(-0.4, -0.4), (0.4, -0.4), (0.4, 0.4), (-0.4, 0.4)]
            .iter()
            .map(|&(x, y)| project(line_at.transform_point3(Vec3::new(x, y, 0.0))))
            .collect();
        let edge_distance =
            |p: Vec2| (0..4).map(|i| segment_distance(p, corners[i], corners[(i + 1) % 4])).fold(f32::MAX, f32::min);
        assert!(red.len() >= 4 * 20, "{path}: the square's four edges are drawn ({} px)", red.len());
        assert!(red.iter().all(|&p| edge_distance(p) <= 1.5), "{path}: every red pixel lies on an edge");
        for (i, c) in corners.iter().enumerate() {
            assert!(near_any(*c, &red, 2.0), "{path}: corner {i} at {c} is reached");
        }
        let expected_points: Vec<Vec2> =
            point_grid(0.8).positions.iter().map(|&p| project(points_at.transform_point3(p))).collect();
        assert!(green.iter().all(|&p| near_any(p, &expected_points, 1.5)), "{path}: green pixels are grid points only");
        let drawn = expected_points.iter().filter(|&&p| near_any(p, &green, 1.5)).count();
        assert_eq!(drawn, 25, "{path}: every point is drawn, 1 px each ({} px)", green.len());
        assert!(green.len() <= 25 * 2, "{path}: points are about a pixel wide ({} px)", green.len());
        r.wait_idle();
        assert_eq!(r.stats().visible_instances, 2, "{path}");

        // Off-screen, both are culled by their bounding spheres: nothing visible, nothing drawn.
        let away = Mat4::from_translation(Vec3::new(40.0, 0.0, 0.0));
        r.scene.update_object_transform(lines, away).expect("move");
        r.scene.update_object_transform(points, away).expect("move");
        let image = r.render_to_image(&camera(), SIZE).expect("frame");
        r.wait_idle();
        assert_eq!(r.stats().visible_instances, 0, "{path}: culled off-screen");
        assert!(pixels_of(&image, [255, 0, 0]).is_empty() && pixels_of(&image, [0, 255, 0]).is_empty(), "{path}");
        assert_eq!(r.gpu.error_count(), 0, "{path}");
    }
}

#[test]
fn lines_and_triangles_share_a_mesh_and_lines_pick() {
    for (path, mut r) in every_path() {
        // One mesh: a cube's triangles, then a line section framing it at z = 0.6.
        let mut combined = primitives::cube(0.6);
        let base = combined.positions.len() as u32;
        let first_index = combined.indices.len() as u32;
        let outline = square_outline(1.6);
        combined.positions.extend(outline.positions.iter().map(|p| *p + Vec3::Z * 0.6));
        combined.normals.extend(&outline.normals);
        combined.tangents.extend(&outline.tangents);
        combined.uv0.extend(&outline.uv0);
        combined.indices.extend(outline.indices.iter().map(|i| i + base));
        combined.sections.push(MeshSection { first_index, index_count: 8, topology: Topology::Lines });
        let object = place(&mut r, &combined, Mat4::IDENTITY, Vec3::new(0.0, 0.0, 1.0));
        let image = r.render_to_image(&camera(), SIZE).expect("frame");
        let blue = pixels_of(&image, [0, 0, 255]);
        assert!(blue.len() >= 4 * 20, "{path}: the unlit blue frame is drawn ({} px)", blue.len());
        let centre = image.get_pixel(SIZE.0 / 2, SIZE.1 / 2).0;
        assert_ne!(&centre[..3], &[51, 51, 51], "{path}: the cube is drawn too");
        r.wait_idle();
        let stats = r.stats();
        assert_eq!(stats.visible_instances, 2, "{path}: one instance per section");
        assert_eq!(stats.draw_commands, 2, "{path}: one triangle command and one line command");
        // A click on the frame's left edge picks the object.
        let left = project(Vec3::new(-0.8, 0.0, 0.6));
        let pixel = blue.iter().min_by(|a, b| a.distance(left).total_cmp(&b.distance(left))).expect("a blue pixel");
        let picked = r.pick_now(&camera(), SIZE, [pixel.x as u32, pixel.y as u32]).expect("pick");
        assert_eq!(picked, Some(object), "{path}: the line picks its object");
        assert_eq!(r.gpu.error_count(), 0, "{path}");
    }
}

/// The line and point lists cost nothing while the scene has none: the same draw calls as
/// before they existed (two per geometry pass and shadow cascade), one more per geometry pass
/// for each list that gets instances, and none for the shadow cascades.
#[test]
fn empty_line_and_point_lists_issue_no_draws() {
    for (path, mut r) in every_path() {
        let sun = renderer::LightDesc::directional(Vec3::new(0.3, -1.0, -0.2), Vec3::ONE, 5.0);
        r.settings.shadows.enabled = true;
        r.scene.insert_light(sun, Movability::Movable);
        place(&mut r, &primitives::cube(0.5), Mat4::IDENTITY, Vec3::ONE);
        let triangles_only = r.render(&camera(), SIZE).expect("frame").draw_calls;
        let views = 2 + 4;
        let per_view = if path == "no first instance" { 1 } else { 2 };
        assert_eq!(triangles_only, per_view * views, "{path}: no draws for empty line and point lists");
        let lines = place(&mut r, &square_outline(0.5), Mat4::IDENTITY, Vec3::ONE);
        assert_eq!(
            r.render(&camera(), SIZE).expect("frame").draw_calls,
            triangles_only + 2,
            "{path}: lines: +1 a geometry pass"
        );
        place(&mut r, &point_grid(0.5), Mat4::IDENTITY, Vec3::ONE);
        assert_eq!(r.render(&camera(), SIZE).expect("frame").draw_calls, triangles_only + 4, "{path}: points too");
        r.scene.remove_object(lines).expect("remove");
        assert_eq!(r.render(&camera(), SIZE).expect("frame").draw_calls, triangles_only + 2, "{path}: lines gone");
    }
}
