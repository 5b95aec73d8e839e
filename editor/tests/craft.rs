//! Editor craft on a headless editor and in egui_kittest harnesses: "Frame all" frames the
//! content rather than a huge ground plane, rotation fields never show `-0`, an outliner filter
//! without matches says so, and the viewport overlay (gizmo, selection box) is drawn from the
//! camera and transforms the same frame renders, not the previous frame's.

use editor::core::{CreateKind, Editor, EditorCommand, SelectMode};
use editor::gui::inspector::{InspectorState, inspector_ui};
use editor::gui::outliner::{OutlinerState, outliner_ui};
use editor::gui::picking::{self, ViewProjection};
use editor::gui::{GuiState, shell_ui};
use egui::{Pos2, vec2};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use glam::Vec3;

/// A headless editor on the CPU adapter (see `renderer::headless::test_renderer`).
fn editor() -> Option<Editor> {
    renderer::headless::test_renderer(false).map(Editor::new)
}

fn create_at(ed: &mut Editor, kind: CreateKind, position: [f32; 3]) -> u64 {
    ed.execute(EditorCommand::Create { kind, parent: None, position: Some(position) }).expect("create");
    ed.selection[0]
}

fn set(ed: &mut Editor, id: u64, field: &str, value: &str) {
    ed.execute(EditorCommand::SetField { id, field: field.into(), value: value.into() }).expect("set field");
}

#[test]
fn frame_all_frames_the_objects_not_a_huge_ground_plane() {
    let Some(mut ed) = editor() else { return };
    let ground = create_at(&mut ed, CreateKind::Plane, [0.0, 0.0, 0.0]);
    set(&mut ed, ground, "scale", "(200.0, 1.0, 200.0)");
    ed.sync_now();
    ed.frame_all();
    assert!(ed.camera.distance_m > 100.0, "the plane alone is all there is: framed ({} m)", ed.camera.distance_m);
    for x in [-2.0, 0.0, 2.0] {
        create_at(&mut ed, CreateKind::Cube, [x, 0.5, 1.0]);
    }
    create_at(&mut ed, CreateKind::Sphere, [0.0, 0.5, -1.0]);
    ed.sync_now();
    ed.frame_all();
    assert!(ed.camera.distance_m < 15.0, "framed the objects, not the plane: {} m away", ed.camera.distance_m);
    assert!(ed.camera.target.distance(Vec3::new(0.0, 0.5, 0.0)) < 1.5, "looking at them: {}", ed.camera.target);
}

#[test]
fn the_demo_frames_its_content_and_still_loads_with_its_masks() {
    let Some(mut ed) = editor() else { return };
    let demo = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../projects/demo");
    ed.execute(EditorCommand::OpenProject { path: demo, scene: None }).expect("the demo opens");
    let mask = |name: &str| {
        let e = ed.world.hierarchy_order().into_iter().find(|e| ed.world.name(*e) == name).expect(name);
        ed.world.get::<ecs_bridge::Groups>(e).map_or(0, |g| g.0)
    };
    assert_eq!((mask("Sphere r0.05 m0.00"), mask("Crate"), mask("Ground")), (1, 2, 0));
    ed.frame_all();
    assert!(ed.camera.distance_m < 25.0, "the ground plane does not set the framing: {} m", ed.camera.distance_m);
}

/// The shown text of the inspector's rotation fields ("X 0", ...).
fn rotation_texts(h: &Harness<'_, (Editor, InspectorState)>) -> Vec<String> {
    ["X", "Y", "Z"].iter().map(|a| h.get_by_label(&format!("Rotation {a}")).value().unwrap_or_default()).collect()
}

#[test]
fn rotation_fields_never_show_negative_zero() {
    let Some(mut ed) = editor() else { return };
    let cube = create_at(&mut ed, CreateKind::Cube, [0.0, 0.0, 0.0]);
    let mut h = Harness::new_ui_state(
        |ui, s: &mut (Editor, InspectorState)| inspector_ui(ui, &mut s.0, &mut s.1),
        (ed, InspectorState::default()),
    );
    let rotations = [
        glam::Quat::from_xyzw(-0.0, -0.0, -0.0, 1.0),
        glam::Quat::from_xyzw(0.0, 0.0, 0.0, -1.0),
        glam::Quat::from_rotation_y(-1e-7),
        glam::Quat::from_rotation_y(std::f32::consts::FRAC_PI_2),
        glam::Quat::from_rotation_x(-std::f32::consts::FRAC_PI_2),
    ];
    for q in rotations {
        set(&mut h.state_mut().0, cube, "rotation", &format!("({:?}, {:?}, {:?}, {:?})", q.x, q.y, q.z, q.w));
        h.run();
        for text in rotation_texts(&h) {
            let number = text.split_whitespace().last().unwrap_or_default();
            assert!(!number.starts_with("-0") || number.parse::<f64>().is_ok_and(|v| v != 0.0), "{q:?} shows {text:?}");
        }
    }
    assert!(rotation_texts(&h)[0].starts_with("X -90"), "real negatives keep their sign: {:?}", rotation_texts(&h));
}

#[test]
fn an_outliner_filter_without_matches_says_so() {
    let Some(mut ed) = editor() else { return };
    create_at(&mut ed, CreateKind::Cube, [0.0, 0.0, 0.0]);
    let mut h = Harness::new_ui_state(
        |ui, s: &mut (Editor, OutlinerState)| outliner_ui(ui, &mut s.0, &mut s.1),
        (ed, OutlinerState::default()),
    );
    h.run();
    assert!(h.query_by_label_contains("No entities match").is_none());
    h.state_mut().1.search = "lamp".into();
    h.run();
    h.get_by_label("No entities match 'lamp'");
    h.state_mut().1.search = "cu".into();
    h.run();
    assert!(h.query_by_label_contains("No entities match").is_none(), "a match hides the note");
    h.get_by_label("Cube");
}

/// Every filled white dot of radius 3.5 in the frame's shapes: the gizmo's centre.
fn gizmo_centres(h: &Harness<'_, (Editor, GuiState)>) -> Vec<Pos2> {
    fn walk(shape: &egui::Shape, out: &mut Vec<Pos2>) {
        match shape {
            egui::Shape::Vec(shapes) => shapes.iter().for_each(|s| walk(s, out)),
            egui::Shape::Circle(c) if c.fill == egui::Color32::WHITE && (c.radius - 3.5).abs() < 1e-3 => {
                out.push(c.center);
            }
            _ => {}
        }
    }
    let mut out = Vec::new();
    for clipped in &h.output().shapes {
        walk(&clipped.shape, &mut out);
    }
    out
}

/// Where the renderer draws the selected entity's origin this frame: its world position now,
/// through the camera the frame renders with, in the viewport's rect.
fn rendered_position(h: &Harness<'_, (Editor, GuiState)>, id: u64) -> Pos2 {
    let (ed, gui) = h.state();
    let rect = gui.panels.viewport.rect.expect("the viewport was shown");
    let world = ed.world.compute_world_transform(ed.world.entity(id).expect("alive")).w_axis.truncate();
    ViewProjection::new(&ed.camera, rect).project(world).expect("in front of the camera")
}

fn shell_with_selected_cube() -> Option<(Harness<'static, (Editor, GuiState)>, u64)> {
    let mut ed = editor()?;
    let cube = create_at(&mut ed, CreateKind::Cube, [0.0, 0.5, 0.0]);
    ed.execute(EditorCommand::Select { ids: vec![cube], mode: SelectMode::Replace }).expect("select");
    ed.sync_now();
    ed.frame_all();
    ed.camera.distance_m *= 3.0;
    let mut h = Harness::builder()
        .with_size([1280.0, 720.0])
        .with_accessibility_check(false)
        .build_ui_state(|ui, s: &mut (Editor, GuiState)| shell_ui(ui, &mut s.0, &mut s.1), (ed, GuiState::new(None)));
    h.run_steps(2);
    Some((h, cube))
}

/// End points of the selection box's segments (drawn in the primary selection's orange).
fn selection_box_points(h: &Harness<'_, (Editor, GuiState)>) -> Vec<Pos2> {
    fn walk(shape: &egui::Shape, out: &mut Vec<Pos2>) {
        match shape {
            egui::Shape::Vec(shapes) => shapes.iter().for_each(|s| walk(s, out)),
            egui::Shape::LineSegment { points, stroke } if stroke.color == egui::Color32::from_rgb(255, 160, 40) => {
                out.extend(points);
            }
            _ => {}
        }
    }
    let mut out = Vec::new();
    for clipped in &h.output().shapes {
        walk(&clipped.shape, &mut out);
    }
    out
}

fn assert_gizmo_at_rendered_position(h: &Harness<'_, (Editor, GuiState)>, id: u64, what: &str) {
    let (ed, gui) = h.state();
    let e = ed.world.entity(id).expect("alive");
    let (lo, hi) = picking::local_box(ed, e);
    let m = ed.world.compute_world_transform(e);
    let vp = ViewProjection::new(&ed.camera, gui.panels.viewport.rect.expect("viewport"));
    let drawn = selection_box_points(h);
    assert!(!drawn.is_empty(), "{what}: a selection box is drawn");
    for corner in picking::corners(lo, hi) {
        let expected = vp.project(m.transform_point3(corner)).expect("in front");
        let nearest = drawn.iter().map(|p| p.distance(expected)).fold(f32::MAX, f32::min);
        assert!(nearest < 0.5, "{what}: the box's corner is drawn {nearest} px from where the frame renders it");
    }
    let centres = gizmo_centres(h);
    let expected = rendered_position(h, id);
    assert_eq!(centres.len(), 1, "one gizmo: {centres:?}");
    assert!(
        centres[0].distance(expected) < 0.5,
        "{what}: the gizmo is at {:?}, the frame draws the object at {expected:?}",
        centres[0]
    );
}

#[test]
fn the_gizmo_follows_a_camera_orbit_in_the_same_frame() {
    let Some((mut h, cube)) = shell_with_selected_cube() else { return };
    assert_gizmo_at_rendered_position(&h, cube, "at rest");
    let centre = h.state().1.panels.viewport.rect.expect("viewport").center() + vec2(0.0, 120.0);
    let camera_before = h.state().0.camera;
    h.hover_at(centre);
    h.event(egui::Event::PointerButton {
        pos: centre,
        button: egui::PointerButton::Middle,
        pressed: true,
        modifiers: egui::Modifiers::NONE,
    });
    h.step();
    for i in 1..=3 {
        h.hover_at(centre + vec2(40.0 * i as f32, 0.0));
        h.step();
        assert_ne!(h.state().0.camera, camera_before, "the middle drag orbits");
        assert_gizmo_at_rendered_position(&h, cube, "orbiting");
    }
}

#[test]
fn the_gizmo_and_the_selection_box_follow_a_gizmo_drag_in_the_same_frame() {
    let Some((mut h, cube)) = shell_with_selected_cube() else { return };
    let (start, along) = {
        let (ed, gui) = h.state();
        let vp = ViewProjection::new(&ed.camera, gui.panels.viewport.rect.expect("viewport"));
        let pivot = Vec3::new(0.0, 0.5, 0.0);
        let len = vp.pixel_size_at(pivot) * 90.0;
        let (c, tip) = (vp.project(pivot).expect("pivot"), vp.project(pivot + Vec3::X * len).expect("tip"));
        (c + (tip - c) * 0.7, (tip - c).normalized())
    };
    h.hover_at(start);
    h.step();
    h.drag_at(start);
    h.step();
    let x_of = |h: &Harness<'_, (Editor, GuiState)>| {
        let ed = &h.state().0;
        ed.world.get::<ecs_bridge::Transform>(ed.world.entity(cube).expect("alive")).expect("t").translation.x
    };
    let mut moved = 0.0;
    for i in 1..=4 {
        h.hover_at(start + along * (15.0 * i as f32));
        h.step();
        assert!(x_of(&h) >= moved, "the drag moves the cube along +X");
        moved = x_of(&h);
        assert_gizmo_at_rendered_position(&h, cube, "dragging");
    }
    assert!(moved > 0.05, "the cube moved {moved} m");
    h.drop_at(start + along * 60.0);
    h.step();
    assert_eq!(h.state().0.undo.undo_label(), Some("Move"), "one drag, one undo step");
}

#[test]
fn an_edit_made_in_the_frame_moves_the_overlay_in_that_frame() {
    let Some((mut h, cube)) = shell_with_selected_cube() else { return };
    // The inspector (a panel drawn after or before the viewport) moves the cube this frame.
    h.get_by_label("Position X").set_value_accesskit(1.25);
    h.step();
    let ed = &h.state().0;
    let t = ed.world.get::<ecs_bridge::Transform>(ed.world.entity(cube).expect("alive")).expect("t").translation;
    assert_eq!(t.x, 1.25, "the field moved the cube");
    assert_gizmo_at_rendered_position(&h, cube, "after an inspector edit");
}
