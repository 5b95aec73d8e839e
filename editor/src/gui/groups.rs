//! The Visibility Groups panel: up to 64 groups (one bit of each entity's mask) with a name, a
//! colour tag, hide/show, solo (shows exactly the soloed groups' members; again restores), lock
//! and assigning the selection, plus the cost of the last toggle as the renderer measured it
//! (one uniform write, no per-entity work).

use anyhow::{Result, anyhow};
use ecs_bridge::{EntityId, GroupDef, Groups};
use egui::{Color32, RichText};

use super::console::report;
use crate::core::{Editor, EditorCommand};

/// Groups are the bits of a `u64`.
pub const MAX_GROUPS: u8 = 64;

/// State of the Visibility Groups panel.
#[derive(Debug, Default)]
pub struct GroupsState {
    /// Group being renamed and the text typed so far.
    pub renaming: Option<(u8, String)>,
    /// Renderer frame number when the hidden mask last changed; the next frame is its cost.
    toggled_after_frame: Option<u64>,
    /// What the first frame after the last hide / show / solo cost.
    pub toggle_cost: Option<ToggleCost>,
}

/// The renderer's and the sync's work in the first frame after a visibility toggle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ToggleCost {
    pub upload_writes: u32,
    pub bytes_uploaded: u64,
    pub changed_entities: usize,
}

/// One row of the panel: a named group, or an unnamed bit that has members.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct GroupRow {
    pub bit: u8,
    pub name: String,
    pub color: [u8; 3],
    pub locked: bool,
    pub named: bool,
    pub members: usize,
    pub hidden: bool,
    pub soloed: bool,
}

/// Default tag colours for new groups, picked by bit.
const PALETTE: [[u8; 3]; 8] = [
    [230, 120, 60],
    [80, 160, 230],
    [120, 200, 90],
    [220, 90, 160],
    [230, 200, 70],
    [150, 110, 230],
    [70, 200, 190],
    [200, 200, 200],
];

fn bit_mask(bit: u8) -> u64 {
    1u64 << (bit % MAX_GROUPS)
}

/// How many entities have each bit (an entity without a `Groups` component is in no group).
pub fn member_counts(editor: &Editor) -> [usize; 64] {
    let mut counts = [0usize; 64];
    for (_, (_, groups)) in editor.world.world().query::<(&EntityId, Option<&Groups>)>().iter() {
        let mut mask = groups.map_or(0, |g| g.0);
        while mask != 0 {
            counts[mask.trailing_zeros() as usize] += 1;
            mask &= mask - 1;
        }
    }
    counts
}

/// The rows the panel lists: every named group and every unnamed bit with members, by bit.
pub fn group_rows(editor: &Editor) -> Vec<GroupRow> {
    let counts = member_counts(editor);
    let defs = editor.world.group_defs();
    let hidden = editor.world.hidden_groups();
    let solo = editor.world.solo_groups();
    (0..MAX_GROUPS)
        .filter_map(|bit| {
            let def = defs.get(&bit);
            let members = counts[usize::from(bit)];
            if def.is_none() && members == 0 {
                return None;
            }
            Some(GroupRow {
                bit,
                name: def.map_or_else(|| format!("Group {bit}"), |d| d.name.clone()),
                color: def.map_or([128, 128, 128], |d| d.color),
                locked: def.is_some_and(|d| d.locked),
                named: def.is_some(),
                members,
                hidden: hidden & bit_mask(bit) != 0,
                soloed: solo & bit_mask(bit) != 0,
            })
        })
        .collect()
}

/// The solo mask after pressing Solo on `bit`: soloed groups are toggled in and out, so
/// pressing it again on the last soloed group ends the solo (the hidden mask is untouched).
pub fn solo_mask(editor: &Editor, bit: u8) -> u64 {
    editor.world.solo_groups() ^ bit_mask(bit)
}

/// Bits of the locked groups (their entities cannot be picked in the viewport).
pub fn locked_mask(editor: &Editor) -> u64 {
    editor.world.group_defs().iter().filter(|(_, d)| d.locked).fold(0, |m, (bit, _)| m | bit_mask(*bit))
}

/// The lowest bit that is unnamed, has no members and is not hidden.
pub fn free_bit(editor: &Editor) -> Option<u8> {
    let counts = member_counts(editor);
    let defs = editor.world.group_defs();
    let in_use = editor.world.hidden_groups() | editor.world.solo_groups();
    (0..MAX_GROUPS).find(|b| !defs.contains_key(b) && counts[usize::from(*b)] == 0 && in_use & bit_mask(*b) == 0)
}

/// Names a free bit as a new group; returns its bit.
pub fn create_group(editor: &mut Editor, name: &str) -> Result<u8> {
    let bit = free_bit(editor).ok_or_else(|| anyhow!("all {MAX_GROUPS} groups are in use"))?;
    let def = GroupDef { name: name.to_owned(), color: PALETTE[usize::from(bit) % PALETTE.len()], locked: false };
    editor.execute(EditorCommand::SetGroupDef { bit, def: Some(def) })?;
    Ok(bit)
}

/// Changes a group's definition with `edit` (an unnamed bit gets a definition first).
pub fn edit_group(editor: &mut Editor, bit: u8, edit: impl FnOnce(&mut GroupDef)) -> Result<()> {
    let mut def = editor.world.group_defs().get(&bit).cloned().unwrap_or_else(|| GroupDef {
        name: format!("Group {bit}"),
        color: PALETTE[usize::from(bit) % PALETTE.len()],
        locked: false,
    });
    let before = def.clone();
    edit(&mut def);
    if editor.world.group_defs().get(&bit) == Some(&before) && def == before {
        return Ok(());
    }
    editor.execute(EditorCommand::SetGroupDef { bit, def: Some(def) })
}

/// Forgets a group's name, colour and lock; the entities keep their masks.
pub fn delete_group(editor: &mut Editor, bit: u8) -> Result<()> {
    editor.execute(EditorCommand::SetGroupDef { bit, def: None })
}

/// Adds the selection to group `bit` (or removes it); one command per resulting mask.
pub fn assign_selection(editor: &mut Editor, bit: u8, add: bool) -> Result<()> {
    let mut by_mask: std::collections::BTreeMap<u64, Vec<u64>> = std::collections::BTreeMap::new();
    for id in &editor.selection {
        let Some(e) = editor.world.entity(*id) else { continue };
        let old = editor.world.get::<Groups>(e).map_or(0, |g| g.0);
        let new = if add { old | bit_mask(bit) } else { old & !bit_mask(bit) };
        if new != old {
            by_mask.entry(new).or_default().push(*id);
        }
    }
    for (groups, ids) in by_mask {
        editor.execute(EditorCommand::SetGroups { ids, groups })?;
    }
    Ok(())
}

fn run(editor: &mut Editor, result: impl FnOnce(&mut Editor) -> Result<()>) {
    if let Err(e) = result(editor) {
        report(log::Level::Error, &format!("{e:#}"));
    }
}

/// A small toggle button drawn highlighted (selected) while `on`; its accessible state is the
/// toggle, so tests and screen readers see it too.
fn toggle_button(ui: &mut egui::Ui, icon: &str, on: bool, label: &str, hover: &str) -> bool {
    let text = if on { RichText::new(icon).strong() } else { RichText::new(icon).weak() };
    let response = ui.add(egui::Button::selectable(on, text).small()).on_hover_text(hover);
    response.widget_info(|| egui::WidgetInfo::selected(egui::Role::Button, true, on, label));
    if response.clicked() {
        // The row was laid out with the old state: draw again so the button shows the new one.
        ui.ctx().request_repaint();
    }
    response.clicked()
}

/// A small icon button whose accessible label says what it does (for tests and screen readers).
fn icon_button(ui: &mut egui::Ui, icon: &str, on: bool, label: &str) -> bool {
    let text = if on { RichText::new(icon).strong() } else { RichText::new(icon).weak() };
    let response = ui.add(egui::Button::new(text).small().frame(false)).on_hover_text(label);
    response.widget_info(|| egui::WidgetInfo::labeled(egui::Role::Button, true, label));
    response.clicked()
}

/// The renderer's frame counter (0 before anything rendered).
fn rendered_frame(editor: &Editor) -> u64 {
    editor.renderer().map_or(0, |r| r.stats().frame)
}

fn stats_ui(ui: &mut egui::Ui, editor: &Editor, state: &mut GroupsState) {
    let stats = editor.renderer().map(renderer::Renderer::stats).unwrap_or_default();
    if let Some(after) = state.toggled_after_frame
        && stats.frame > after
    {
        state.toggled_after_frame = None;
        state.toggle_cost = Some(ToggleCost {
            upload_writes: stats.upload_writes,
            bytes_uploaded: stats.bytes_uploaded,
            changed_entities: editor.last_sync.changed_entities,
        });
    }
    ui.weak(format!(
        "{}/{} visible · last frame: {} writes, {} B",
        stats.visible_instances, stats.instances, stats.upload_writes, stats.bytes_uploaded
    ));
    if let Some(cost) = state.toggle_cost {
        ui.weak(format!(
            "last toggle: {} write{}, {} B, {} entities synced",
            cost.upload_writes,
            if cost.upload_writes == 1 { "" } else { "s" },
            cost.bytes_uploaded,
            cost.changed_entities
        ))
        .on_hover_text("Hiding a group changes one uniform (the hidden mask); the GPU culls the objects");
    }
}

fn row_ui(ui: &mut egui::Ui, editor: &mut Editor, state: &mut GroupsState, row: &GroupRow, new_mask: &mut u64) {
    let mut color = row.color;
    let swatch = ui.scope(|ui| {
        ui.spacing_mut().interact_size.x = 16.0;
        ui.color_edit_button_srgb(&mut color)
    });
    if swatch.inner.on_hover_text("Tag colour").changed() {
        run(editor, |ed| edit_group(ed, row.bit, |d| d.color = color));
    }
    let hide_label = format!("{} {}", if row.hidden { "Show" } else { "Hide" }, row.name);
    if icon_button(ui, if row.hidden { "—" } else { "👁" }, !row.hidden, &hide_label) {
        *new_mask ^= bit_mask(row.bit);
    }
    let solo_hover = if row.soloed {
        "Soloed: only the soloed groups' members are drawn; click to end"
    } else {
        "Solo: draw exactly this group's members (click again to restore)"
    };
    if toggle_button(ui, "S", row.soloed, &format!("Solo {}", row.name), solo_hover) {
        let mask = solo_mask(editor, row.bit);
        run(editor, |ed| ed.execute(EditorCommand::SetSoloGroups { mask }));
        state.toggled_after_frame = editor.renderer().map(|r| r.stats().frame);
    }
    let lock_hover = if row.locked {
        "Locked: cannot be picked in the viewport; click to unlock"
    } else {
        "Lock: no picking in the viewport"
    };
    if toggle_button(ui, if row.locked { "🔒" } else { "🔓" }, row.locked, &format!("Lock {}", row.name), lock_hover)
    {
        let locked = !row.locked;
        run(editor, |ed| edit_group(ed, row.bit, |d| d.locked = locked));
    }
    // The buttons on the right take what they need; the name gets the rest of the row.
    ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
        row_tail_ui(ui, editor, row);
        let size = egui::vec2(ui.available_width(), ui.spacing().interact_size.y);
        ui.allocate_ui_with_layout(size, egui::Layout::left_to_right(egui::Align::Center), |ui| {
            name_ui(ui, editor, state, row, color, size.x);
        });
    });
}

/// The group's name (double-click or the context menu renames it), `width` points wide.
fn name_ui(
    ui: &mut egui::Ui,
    editor: &mut Editor,
    state: &mut GroupsState,
    row: &GroupRow,
    color: [u8; 3],
    width: f32,
) {
    if let Some((bit, text)) = &mut state.renaming
        && *bit == row.bit
    {
        let field = egui::TextEdit::singleline(text).desired_width(width).id_salt(("group-rename", row.bit));
        let resp = ui.add(field).accessible_name(format!("Name of group {}", row.bit));
        // Focus the field when it opens; re-requesting it every frame would undo the
        // surrender that Enter or a click elsewhere makes, so the rename never committed.
        if !resp.has_focus() && !resp.lost_focus() {
            resp.request_focus();
        }
        if ui.input(|i| i.key_pressed(egui::Key::Escape)) {
            state.renaming = None;
        } else if resp.lost_focus() {
            let name = text.trim().to_owned();
            state.renaming = None;
            if !name.is_empty() && name != row.name {
                run(editor, |ed| edit_group(ed, row.bit, |d| d.name = name));
            }
        }
        return;
    }
    let mut text = RichText::new(&row.name).color(Color32::from_rgb(color[0], color[1], color[2]));
    if row.hidden {
        text = text.weak();
    }
    if !row.named {
        text = text.italics();
    }
    let resp = ui
        .add(egui::Label::new(text).truncate().sense(egui::Sense::click()))
        .on_hover_text(format!("{}: double-click to rename", row.name));
    if resp.double_clicked() {
        state.renaming = Some((row.bit, row.name.clone()));
    }
    resp.context_menu(|ui| {
        if ui.button("Rename").clicked() {
            state.renaming = Some((row.bit, row.name.clone()));
        }
        if ui.add_enabled(row.named, egui::Button::new("Delete group")).clicked() {
            run(editor, |ed| delete_group(ed, row.bit));
        }
    });
}

/// The right end of a row, laid out right to left: delete, remove / add the selection, count.
fn row_tail_ui(ui: &mut egui::Ui, editor: &mut Editor, row: &GroupRow) {
    if ui
        .add_enabled(row.named, egui::Button::new("🗑").small().frame(false))
        .on_hover_text("Delete the group's name, colour and lock (members keep their bit)")
        .clicked()
    {
        run(editor, |ed| delete_group(ed, row.bit));
    }
    let has_selection = !editor.selection.is_empty();
    ui.add_enabled_ui(has_selection, |ui| {
        if ui.small_button("−").on_hover_text("Remove the selection from this group").clicked() {
            run(editor, |ed| assign_selection(ed, row.bit, false));
        }
        if ui.small_button("+").on_hover_text("Add the selection to this group").clicked() {
            run(editor, |ed| assign_selection(ed, row.bit, true));
        }
    });
    ui.weak(format!("{}", row.members)).on_hover_text("Members");
}

/// The Visibility Groups panel.
pub fn groups_ui(ui: &mut egui::Ui, editor: &mut Editor, state: &mut GroupsState) {
    let hidden = editor.world.hidden_groups();
    let rows = group_rows(editor);
    ui.horizontal(|ui| {
        if ui.button("➕ New group").clicked() {
            let name = format!("Group {}", rows.iter().filter(|r| r.named).count() + 1);
            match create_group(editor, &name) {
                Ok(bit) => state.renaming = Some((bit, name)),
                Err(e) => report(log::Level::Error, &format!("{e:#}")),
            }
        }
        if ui.add_enabled(hidden != 0, egui::Button::new("Show all")).clicked() {
            run(editor, |ed| ed.execute(EditorCommand::SetHiddenGroups { mask: 0 }));
            state.toggled_after_frame = Some(rendered_frame(editor));
        }
        let solo = editor.world.solo_groups();
        if ui.add_enabled(solo != 0, egui::Button::new("End solo")).clicked() {
            run(editor, |ed| ed.execute(EditorCommand::SetSoloGroups { mask: 0 }));
            state.toggled_after_frame = editor.renderer().map(|r| r.stats().frame);
        }
    });
    stats_ui(ui, editor, state);
    ui.separator();
    let mut new_mask = hidden;
    egui::ScrollArea::vertical().auto_shrink(false).show(ui, |ui| {
        ui.spacing_mut().item_spacing = egui::vec2(4.0, 4.0);
        for row in &rows {
            ui.horizontal(|ui| row_ui(ui, editor, state, row, &mut new_mask));
        }
        if rows.is_empty() {
            ui.weak("No groups yet: “New group”, then add the selection with +.");
        }
    });
    if new_mask != hidden {
        run(editor, |ed| ed.execute(EditorCommand::SetHiddenGroups { mask: new_mask }));
        state.toggled_after_frame = Some(rendered_frame(editor));
    }
}
