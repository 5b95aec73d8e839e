//! Visibility groups on a headless editor: hiding a group in a scene of thousands of entities
//! costs one uniform write and removes exactly its objects from the GPU's visible count; solo,
//! delete and lock; and the panel's hide toggle clicked in an egui_kittest harness.

use editor::core::{CreateKind, Editor, EditorCommand};
use editor::gui::groups::{self, GroupsState, groups_ui};
use editor::gui::picking;
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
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

#[test]
fn solo_hides_exactly_the_other_named_groups() {
    let Some(mut ed) = editor() else { return };
    let ids = grid(&mut ed, 6, 3);
    for (bit, name) in [(1, "Walls"), (2, "Props"), (3, "Lights")] {
        name_group(&mut ed, bit, name);
        assign(&mut ed, &ids[usize::from(bit - 1) * 6..usize::from(bit) * 6], bit);
    }
    name_group(&mut ed, 9, "Empty");
    let mask = groups::solo_mask(&ed, 2);
    assert_eq!(mask, (1 << 1) | (1 << 3) | (1 << 9));
    ed.execute(EditorCommand::SetHiddenGroups { mask }).expect("solo");
    let rows = groups::group_rows(&ed);
    let shown: Vec<&str> = rows.iter().filter(|r| !r.hidden).map(|r| r.name.as_str()).collect();
    assert_eq!(shown, ["Props"]);
    ed.sync_now();
    ed.frame_all();
    ed.frame((128, 128)).expect("frame");
    ed.renderer_mut().expect("a renderer").wait_idle();
    assert_eq!(
        ed.renderer().expect("a renderer").stats().visible_instances,
        6,
        "only the soloed group's cubes are drawn"
    );
}

#[test]
fn deleting_a_group_keeps_the_masks_and_new_groups_take_free_bits() {
    let Some(mut ed) = editor() else { return };
    let ids = grid(&mut ed, 4, 1);
    let bit = groups::create_group(&mut ed, "Trees").expect("create");
    assert_eq!(bit, 1, "bit 0 holds the default members");
    ed.selection = ids[..2].to_vec();
    groups::assign_selection(&mut ed, bit, true).expect("assign");
    assert_eq!(mask_of(&ed, ids[0]), 0b11, "added to the group, kept in group 0");
    groups::delete_group(&mut ed, bit).expect("delete");
    assert!(!ed.world.group_defs().contains_key(&bit));
    assert_eq!(mask_of(&ed, ids[0]), 0b11, "deleting the name does not touch the masks");
    assert_eq!(mask_of(&ed, ids[2]), 0b01);
    let row = groups::group_rows(&ed).into_iter().find(|r| r.bit == bit).expect("still listed");
    assert!(!row.named && row.members == 2);
    assert_eq!(groups::create_group(&mut ed, "Rocks").expect("create"), 2, "bit 1 still has members");
    groups::assign_selection(&mut ed, 1, false).expect("remove");
    assert_eq!(mask_of(&ed, ids[0]), 0b01);
}

#[test]
fn locked_groups_cannot_be_picked() {
    let Some(mut ed) = editor() else { return };
    let cube = create_at(&mut ed, CreateKind::Cube, [0.0, 0.0, 0.0]);
    name_group(&mut ed, 0, "Sweep");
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
    h.get_by_label("Solo Props").click();
    h.run();
    assert_eq!(h.state().0.world.hidden_groups(), 1, "group 0 (the other members) is hidden");
}
