//! Visibility groups on a headless editor: hiding a group in a scene of thousands of entities
//! costs one uniform write and removes exactly its objects from the GPU's visible count; solo
//! (exactly the soloed groups' members, also those in other groups), delete and lock; new
//! entities and imports in no group while old files keep their masks; and the panel's hide,
//! solo and lock toggles clicked in an egui_kittest harness.

use editor::core::{CreateKind, Editor, EditorCommand};
use editor::gui::groups::{self, GroupsState, groups_ui};
use editor::gui::picking;
use egui_kittest::Harness;
use egui_kittest::kittest::{NodeT, Queryable};
use glam::{Mat4, Vec3};

/// A headless editor on the CPU adapter (see `renderer::headless::test_renderer`).
fn editor() -> Option<Editor> {
    renderer::headless::test_renderer(false).map(Editor::new)
}

fn create_at(ed: &mut Editor, kind: CreateKind, position: [f32; 3]) -> u64 {
    ed.execute(EditorCommand::Create { kind, parent: None, position: Some(position) }).expect("create");
    ed.selection[0]
}

/// A `columns` x `rows` grid of cubes on the ground.
fn grid(ed: &mut Editor, columns: usize, rows: usize) -> Vec<u64> {
    let mut ids = Vec::new();
    for r in 0..rows {
        for c in 0..columns {
            let p = [(c as f32 - columns as f32 / 2.0) * 2.0, 0.0, (r as f32 - rows as f32 / 2.0) * 2.0];
            ids.push(create_at(ed, CreateKind::Cube, p));
        }
    }
    ids
}

fn name_group(ed: &mut Editor, bit: u8, name: &str) {
    let def = ecs_bridge::GroupDef { name: name.into(), color: [200, 100, 50], locked: false };
    ed.execute(EditorCommand::SetGroupDef { bit, def: Some(def) }).expect("name group");
}

fn assign(ed: &mut Editor, ids: &[u64], bit: u8) {
    ed.execute(EditorCommand::SetGroups { ids: ids.to_vec(), groups: 1 << bit }).expect("assign");
}

fn mask_of(ed: &Editor, id: u64) -> u64 {
    ed.world.get::<ecs_bridge::Groups>(ed.world.entity(id).expect("alive")).expect("groups").0
}

#[test]
fn hiding_a_group_is_one_uniform_write_and_removes_exactly_its_objects() {
    let Some(mut ed) = editor() else { return };
    let ids = grid(&mut ed, 60, 50);
    let props = &ids[..1200];
    name_group(&mut ed, 1, "Props");
    assign(&mut ed, props, 1);
    ed.sync_now();
    ed.frame_all();
    let size = (320, 240);
    ed.frame(size).expect("frame");
    ed.frame(size).expect("steady frame");
    ed.renderer_mut().expect("a renderer").wait_idle();
    let before = ed.renderer().expect("a renderer").stats().visible_instances;
    assert_eq!(before, 3000, "the framed camera sees every cube");

    ed.execute(EditorCommand::SetHiddenGroups { mask: 1 << 1 }).expect("hide");
    let stats = ed.frame(size).expect("frame after hiding");
    assert_eq!(stats.upload_writes, 1, "only the frame uniform is written: {stats:?}");
    assert!(stats.bytes_uploaded < 1024, "{} bytes uploaded", stats.bytes_uploaded);
    assert_eq!(ed.last_sync.changed_entities, 0, "no per-entity sync work");
    ed.renderer_mut().expect("a renderer").wait_idle();
    assert_eq!(ed.renderer().expect("a renderer").stats().visible_instances, before - props.len() as u32);

    ed.execute(EditorCommand::SetHiddenGroups { mask: 0 }).expect("show");
    let stats = ed.frame(size).expect("frame after showing");
    assert_eq!(stats.upload_writes, 1);
    ed.renderer_mut().expect("a renderer").wait_idle();
    assert_eq!(ed.renderer().expect("a renderer").stats().visible_instances, before);
}

fn visible_after_frame(ed: &mut Editor) -> u32 {
    ed.frame((128, 128)).expect("frame");
    ed.renderer_mut().expect("a renderer").wait_idle();
    ed.renderer().expect("a renderer").stats().visible_instances
}

#[test]
fn solo_draws_exactly_the_soloed_groups_members_and_ends_where_it_began() {
    let Some(mut ed) = editor() else { return };
    let ids = grid(&mut ed, 6, 4);
    for (bit, name) in [(0, "Sweep"), (1, "Walls"), (2, "Props")] {
        name_group(&mut ed, bit, name);
    }
    // Six cubes in Sweep and Props (as imports of old files are in bit 0 too), six in Sweep
    // only, six in Walls, six in no group.
    ed.execute(EditorCommand::SetGroups { ids: ids[..6].to_vec(), groups: 0b101 }).expect("assign");
    assign(&mut ed, &ids[6..12], 0);
    assign(&mut ed, &ids[12..18], 1);
    ed.execute(EditorCommand::SetHiddenGroups { mask: 1 << 1 }).expect("hide walls");
    ed.sync_now();
    ed.frame_all();
    assert_eq!(visible_after_frame(&mut ed), 18, "walls hidden");

    assert!(!ed.group_visibility_pending());
    ed.execute(EditorCommand::SetSoloGroups { mask: groups::solo_mask(&ed, 2) }).expect("solo");
    assert!(ed.group_visibility_pending(), "the window loop renders the solo");
    assert_eq!(ed.world.solo_groups(), 1 << 2);
    let soloed: Vec<String> = groups::group_rows(&ed).into_iter().filter(|r| r.soloed).map(|r| r.name).collect();
    assert_eq!(soloed, ["Props"]);
    assert_eq!(visible_after_frame(&mut ed), 6, "exactly Props' members, though they are in Sweep too");
    // Soloing a hidden group shows it too; the hidden mask waits for the solo to end.
    ed.execute(EditorCommand::SetSoloGroups { mask: groups::solo_mask(&ed, 1) }).expect("solo walls too");
    assert_eq!(visible_after_frame(&mut ed), 12);
    ed.execute(EditorCommand::SetSoloGroups { mask: groups::solo_mask(&ed, 1) }).expect("unsolo walls");
    ed.execute(EditorCommand::SetSoloGroups { mask: groups::solo_mask(&ed, 2) }).expect("unsolo props");
    assert_eq!(ed.world.solo_groups(), 0, "pressing solo again ends it");
    assert_eq!(ed.world.hidden_groups(), 1 << 1);
    assert_eq!(visible_after_frame(&mut ed), 18, "back to what was shown before the solo");
    ed.execute(EditorCommand::Undo).expect("undo");
    assert_eq!(ed.world.solo_groups(), 1 << 2, "solo is undoable");
}

#[test]
fn new_entities_and_imports_are_in_no_group_and_old_files_keep_their_masks() {
    let Some(mut ed) = editor() else { return };
    let dir = std::env::temp_dir().join(format!("craft-groups-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    ed.execute(EditorCommand::NewProject { path: dir.join("project"), overwrite: false }).expect("project");
    let cube = create_at(&mut ed, CreateKind::Cube, [0.0, 0.0, 0.0]);
    assert_eq!(mask_of(&ed, cube), 0, "a created entity is in no group");
    ed.execute(EditorCommand::Import {
        file: editor::core::builtin::asset("models/bench/bench.obj"),
        parent: None,
        position: None,
    })
    .expect("import");
    let root = ed.world.entity(ed.selection[0]).expect("imported root");
    let masks: Vec<u64> =
        ed.world.subtree(root).into_iter().map(|e| ed.world.get::<ecs_bridge::Groups>(e).map_or(0, |g| g.0)).collect();
    assert!(masks.len() > 1 && masks.iter().all(|m| *m == 0), "imports are in no group: {masks:?}");
    assert!(groups::group_rows(&ed).is_empty(), "no group is listed for ungrouped entities");

    // An older scene file: explicit masks are kept, a record without one is in group 0.
    let path = dir.join("old.scene.ron");
    let old = r#"(format: "scene-editor/scene", version: 1, hidden_groups: 0,
        entities: [(id: 1, name: "Ground", groups: 1), (id: 2, name: "Crate", groups: 6), (id: 3, name: "Old")])"#;
    std::fs::write(&path, old).expect("write");
    let world = ecs_bridge::SceneFile::load(&path).expect("load").to_world(&path).expect("world");
    let mask = |id: u64| world.get::<ecs_bridge::Groups>(world.entity(id).expect("entity")).expect("groups").0;
    assert_eq!((mask(1), mask(2), mask(3)), (1, 6, 1));
    assert_eq!(world.solo_groups(), 0);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn deleting_a_group_keeps_the_masks_and_new_groups_take_free_bits() {
    let Some(mut ed) = editor() else { return };
    let ids = grid(&mut ed, 4, 1);
    assign(&mut ed, &ids[..2], 0);
    let bit = groups::create_group(&mut ed, "Trees").expect("create");
    assert_eq!(bit, 1, "bit 0 has members");
    ed.selection = ids[1..3].to_vec();
    groups::assign_selection(&mut ed, bit, true).expect("assign");
    assert_eq!(mask_of(&ed, ids[1]), 0b11, "added to the group, kept in group 0");
    assert_eq!(mask_of(&ed, ids[2]), 0b10, "an ungrouped entity is in the new group only");
    groups::delete_group(&mut ed, bit).expect("delete");
    assert!(!ed.world.group_defs().contains_key(&bit));
    assert_eq!(mask_of(&ed, ids[1]), 0b11, "deleting the name does not touch the masks");
    assert_eq!(mask_of(&ed, ids[3]), 0);
    let row = groups::group_rows(&ed).into_iter().find(|r| r.bit == bit).expect("still listed");
    assert!(!row.named && row.members == 2);
    assert_eq!(groups::create_group(&mut ed, "Rocks").expect("create"), 2, "bit 1 still has members");
    groups::assign_selection(&mut ed, 1, false).expect("remove");
    assert_eq!(mask_of(&ed, ids[1]), 0b01);
}

#[test]
fn locked_groups_cannot_be_picked() {
    let Some(mut ed) = editor() else { return };
    let cube = create_at(&mut ed, CreateKind::Cube, [0.0, 0.0, 0.0]);
    name_group(&mut ed, 0, "Sweep");
    assign(&mut ed, &[cube], 0);
    ed.frame_all();
    // A click at the centre of the viewport: the GPU pick sees the cube.
    let (size, centre) = ((64, 64), [32, 32]);
    let gpu_hit = ed.pick_object_at(size, centre).expect("pick");
    assert_eq!(gpu_hit, Some(cube));
    let vp =
        picking::ViewProjection::new(&ed.camera, egui::Rect::from_min_size(egui::Pos2::ZERO, egui::vec2(64.0, 64.0)));
    let (origin, dir) = vp.ray(egui::pos2(32.0, 32.0));
    assert_eq!(picking::resolve_click(&ed, gpu_hit, origin, dir), Some(cube));
    groups::edit_group(&mut ed, 0, |d| d.locked = true).expect("lock");
    assert_eq!(groups::locked_mask(&ed), 1);
    assert_eq!(picking::resolve_click(&ed, gpu_hit, origin, dir), None, "locked: the click selects nothing");
    assert!(picking::pick(&ed, origin, dir).is_some(), "still a focus point for zooming");
    assert!(picking::ray_box(origin, dir, Mat4::IDENTITY, Vec3::splat(-0.5), Vec3::splat(0.5)).is_some());
}

fn toggled(h: &Harness<'_, (Editor, GroupsState)>, label: &str) -> Option<egui::accesskit::Toggled> {
    h.get_by_label(label).accesskit_node().toggled()
}

#[test]
fn clicking_the_hide_toggle_in_the_panel_hides_the_group() {
    let Some(mut ed) = editor() else { return };
    let ids = grid(&mut ed, 3, 1);
    name_group(&mut ed, 1, "Props");
    assign(&mut ed, &ids[..1], 1);
    let mut h = Harness::builder().with_size([520.0, 300.0]).build_ui_state(
        |ui, s: &mut (Editor, GroupsState)| groups_ui(ui, &mut s.0, &mut s.1),
        (ed, GroupsState::default()),
    );
    h.run();
    h.get_by_label("Hide Props").click();
    h.run();
    assert_eq!(h.state().0.world.hidden_groups(), 1 << 1);
    h.get_by_label("Show Props").click();
    h.run();
    assert_eq!(h.state().0.world.hidden_groups(), 0);
}

#[test]
fn solo_in_the_panel_shows_exactly_the_group_says_so_and_restores() {
    let Some(mut ed) = editor() else { return };
    let ids = grid(&mut ed, 4, 2);
    // As in the demo: everything in Sweep (bit 0), two cubes also in a second group.
    name_group(&mut ed, 0, "Sweep");
    name_group(&mut ed, 3, "Environment lights and props");
    assign(&mut ed, &ids, 0);
    ed.execute(EditorCommand::SetGroups { ids: ids[..2].to_vec(), groups: 0b1001 }).expect("assign");
    ed.sync_now();
    ed.frame_all();
    assert_eq!(visible_after_frame(&mut ed), 8);
    let mut h = Harness::builder().with_size([420.0, 300.0]).build_ui_state(
        |ui, s: &mut (Editor, GroupsState)| groups_ui(ui, &mut s.0, &mut s.1),
        (ed, GroupsState::default()),
    );
    h.run();
    let solo = "Solo Environment lights and props";
    assert_eq!(toggled(&h, solo), Some(egui::accesskit::Toggled::False));
    h.get_by_label(solo).click();
    h.run();
    assert_eq!(visible_after_frame(&mut h.state_mut().0), 2, "the soloed group's members, not 0");
    assert_eq!(toggled(&h, solo), Some(egui::accesskit::Toggled::True), "the button shows solo is on");
    // The rendered frame adds the toggle's cost line: lay the panel out again before clicking.
    h.run();
    h.get_by_label(solo).click();
    h.run();
    assert_eq!(visible_after_frame(&mut h.state_mut().0), 8, "pressing it again restores");
    assert_eq!(h.state().0.world.solo_groups(), 0);
    assert_eq!(toggled(&h, solo), Some(egui::accesskit::Toggled::False));

    assert_eq!(toggled(&h, "Lock Sweep"), Some(egui::accesskit::Toggled::False));
    h.get_by_label("Lock Sweep").click();
    h.run();
    assert_eq!(toggled(&h, "Lock Sweep"), Some(egui::accesskit::Toggled::True), "the lock shows it is on");
    assert_eq!(groups::locked_mask(&h.state().0), 1);
}

#[test]
fn the_group_name_is_wide_enough_to_read() {
    let Some(mut ed) = editor() else { return };
    let ids = grid(&mut ed, 2, 1);
    let name = "Environment lights";
    name_group(&mut ed, 2, name);
    assign(&mut ed, &ids, 2);
    // About the width the default layout gives the panel.
    let mut h = Harness::builder().with_size([330.0, 240.0]).build_ui_state(
        |ui, s: &mut (Editor, GroupsState)| groups_ui(ui, &mut s.0, &mut s.1),
        (ed, GroupsState::default()),
    );
    h.run();
    let font = egui::TextStyle::Body.resolve(&h.ctx.global_style());
    let galley_width = h.ctx.fonts_mut(|f| f.layout_no_wrap(name.to_owned(), font, egui::Color32::WHITE).size().x);
    let label = h.get_by_label(name);
    let rect = label.rect();
    assert!(rect.width() >= galley_width, "the name gets {} of the {galley_width} points it needs", rect.width());
    assert!(rect.height() < 24.0, "on one line: {rect:?}");
    // Renaming: the field is as wide as the label.
    h.state_mut().1.renaming = Some((2, name.to_owned()));
    h.run();
    let field = h.get_by_label("Name of group 2");
    let field_width = field.rect().width();
    assert!(field_width >= galley_width, "the rename field is {field_width} wide");
}
