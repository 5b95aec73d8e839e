//! The Outliner panel: the hierarchy as a tree with expand/collapse, search, multi-select
//! (ctrl toggles, shift selects ranges), rename (F2 / double click), drag to reparent, per-row
//! visibility, and a context menu to create, duplicate, delete and assign groups.

use std::collections::HashSet;

use egui::{RichText, Sense};

use super::console::report;
use crate::core::{CreateKind, Editor, EditorCommand, SelectMode};

/// State of the Outliner panel.
#[derive(Debug, Default)]
pub struct OutlinerState {
    pub search: String,
    pub collapsed: HashSet<u64>,
    /// Entity being renamed and the text typed so far.
    pub renaming: Option<(u64, String)>,
    /// Last row clicked, the anchor of shift ranges.
    anchor: Option<u64>,
}

struct Row {
    id: u64,
    depth: usize,
    name: String,
    has_children: bool,
    visible: bool,
    groups: u64,
}

/// Rows in hierarchy order, skipping collapsed subtrees; with a search, matching rows only.
fn rows(editor: &Editor, state: &OutlinerState) -> Vec<Row> {
    let needle = state.search.to_lowercase();
    let mut out = Vec::new();
    let mut stack: Vec<(hecs::Entity, usize)> = editor.world.roots().into_iter().rev().map(|e| (e, 0)).collect();
    while let Some((e, depth)) = stack.pop() {
        let Some(id) = editor.world.id_of(e) else {
            continue;
        };
        let name = editor.world.name(e);
        let children = editor.world.children(e);
        let matches = needle.is_empty() || name.to_lowercase().contains(&needle);
        if matches {
            out.push(Row {
                id,
                depth: if needle.is_empty() { depth } else { 0 },
                name,
                has_children: !children.is_empty(),
                visible: editor.world.get::<ecs_bridge::Visible>(e).is_none_or(|v| v.0),
                groups: editor.world.get::<ecs_bridge::Groups>(e).map_or(0, |g| g.0),
            });
        }
        if needle.is_empty() && state.collapsed.contains(&id) {
            continue;
        }
        for c in children.into_iter().rev() {
            stack.push((c, depth + 1));
        }
    }
    out
}

fn run(editor: &mut Editor, command: EditorCommand) {
    if let Err(e) = editor.execute(command) {
        report(log::Level::Error, &format!("{e:#}"));
    }
}

/// The create / duplicate / delete / groups menu (row context menu and the panel's "+").
pub fn entity_menu_ui(ui: &mut egui::Ui, editor: &mut Editor, parent: Option<u64>) {
    ui.menu_button("Create", |ui| {
        for kind in CreateKind::ALL {
            if ui.button(kind.label()).clicked() {
                run(editor, EditorCommand::Create { kind, parent, position: None });
            }
        }
    });
    let sel = editor.selection.clone();
    if sel.is_empty() {
        return;
    }
    if ui.button("Duplicate  (Ctrl+D)").clicked() {
        run(editor, EditorCommand::Duplicate { ids: sel.clone() });
    }
    if ui.button("Delete  (Del)").clicked() {
        run(editor, EditorCommand::Delete { ids: sel.clone() });
    }
    if ui.button("Unparent").clicked() {
        for id in &sel {
            run(editor, EditorCommand::Reparent { id: *id, parent: None, index: None });
        }
    }
    ui.menu_button("Groups", |ui| {
        let groups = sel
            .first()
            .and_then(|id| editor.world.entity(*id))
            .and_then(|e| editor.world.get::<ecs_bridge::Groups>(e))
            .map_or(0, |g| g.0);
        if let Some(g) = super::inspector::groups_editor_ui(ui, groups) {
            run(editor, EditorCommand::SetGroups { ids: sel.clone(), groups: g });
        }
    });
}

fn shortcuts(ui: &egui::Ui, editor: &mut Editor, state: &mut OutlinerState) {
    if ui.ctx().text_edit_focused() || state.renaming.is_some() {
        return;
    }
    let (delete, duplicate, rename) = ui.input(|i| {
        (
            i.key_pressed(egui::Key::Delete),
            i.modifiers.command && i.key_pressed(egui::Key::D),
            i.key_pressed(egui::Key::F2),
        )
    });
    let sel = editor.selection.clone();
    if sel.is_empty() {
        return;
    }
    if delete {
        run(editor, EditorCommand::Delete { ids: sel });
    } else if duplicate {
        run(editor, EditorCommand::Duplicate { ids: sel });
    } else if rename && let Some(e) = editor.world.entity(sel[0]) {
        state.renaming = Some((sel[0], editor.world.name(e)));
    }
}

fn click_select(ui: &egui::Ui, editor: &mut Editor, state: &mut OutlinerState, rows: &[Row], id: u64) {
    let m = ui.input(|i| i.modifiers);
    if m.shift
        && let Some(anchor) = state.anchor
    {
        let a = rows.iter().position(|r| r.id == anchor);
        let b = rows.iter().position(|r| r.id == id);
        if let (Some(a), Some(b)) = (a, b) {
            let ids = rows[a.min(b)..=a.max(b)].iter().map(|r| r.id).collect();
            let mode = if m.command { SelectMode::Add } else { SelectMode::Replace };
            run(editor, EditorCommand::Select { ids, mode });
            return;
        }
    }
    let mode = if m.command || m.ctrl { SelectMode::Toggle } else { SelectMode::Replace };
    run(editor, EditorCommand::Select { ids: vec![id], mode });
    state.anchor = Some(id);
}

/// The Outliner panel.
pub fn outliner_ui(ui: &mut egui::Ui, editor: &mut Editor, state: &mut OutlinerState) {
    ui.horizontal(|ui| {
        ui.add(
            egui::TextEdit::singleline(&mut state.search)
                .hint_text("🔍 filter")
                .desired_width(ui.available_width() - 36.0),
        );
        ui.menu_button("➕", |ui| entity_menu_ui(ui, editor, None));
    });
    ui.separator();
    let rows = rows(editor, state);
    let row_h = ui.spacing().interact_size.y;
    egui::ScrollArea::vertical().auto_shrink(false).show(ui, |ui| {
        for row in &rows {
            row_ui(ui, editor, state, &rows, row);
        }
        if rows.is_empty() && !state.search.is_empty() {
            ui.weak(format!("No entities match '{}'", state.search));
        }
        // Dropping below the rows unparents.
        let (rect, resp) = ui.allocate_exact_size(
            egui::vec2(ui.available_width(), (ui.available_height()).max(row_h * 2.0)),
            Sense::click(),
        );
        if let Some(id) = resp.dnd_release_payload::<u64>() {
            run(editor, EditorCommand::Reparent { id: *id, parent: None, index: None });
        } else if resp.dnd_hover_payload::<u64>().is_some() {
            ui.painter().rect_stroke(rect, 2.0, ui.visuals().selection.stroke, egui::StrokeKind::Inside);
        }
        if resp.clicked() {
            run(editor, EditorCommand::Select { ids: vec![], mode: SelectMode::Replace });
        }
        resp.context_menu(|ui| entity_menu_ui(ui, editor, None));
    });
    shortcuts(ui, editor, state);
}

/// One small dot per named group the entity is in, in the group's colour; hover names them.
fn group_dots_ui(ui: &mut egui::Ui, editor: &Editor, groups: u64) {
    let defs: Vec<&ecs_bridge::GroupDef> =
        editor.world.group_defs().iter().filter(|(bit, _)| groups & (1u64 << **bit) != 0).map(|(_, d)| d).collect();
    let (radius, gap) = (3.5, 2.0);
    let width = (defs.len().max(1) as f32) * (2.0 * radius + gap);
    let (rect, resp) = ui.allocate_exact_size(egui::vec2(width, ui.spacing().interact_size.y), Sense::hover());
    for (i, def) in defs.iter().enumerate() {
        let centre = egui::pos2(rect.left() + radius + i as f32 * (2.0 * radius + gap), rect.center().y);
        let [r, g, b] = def.color;
        ui.painter().circle_filled(centre, radius, egui::Color32::from_rgb(r, g, b));
    }
    if !defs.is_empty() {
        let names: Vec<&str> = defs.iter().map(|d| d.name.as_str()).collect();
        resp.on_hover_text(format!("Groups: {}", names.join(", ")));
    }
}

fn row_ui(ui: &mut egui::Ui, editor: &mut Editor, state: &mut OutlinerState, rows: &[Row], row: &Row) {
    let id = row.id;
    ui.horizontal(|ui| {
        ui.add_space(row.depth as f32 * 14.0);
        if row.has_children {
            let open = !state.collapsed.contains(&id);
            if ui.add(egui::Button::new(if open { "⏷" } else { "⏵" }).frame(false).small()).clicked() {
                if open {
                    state.collapsed.insert(id);
                } else {
                    state.collapsed.remove(&id);
                }
            }
        } else {
            ui.add_space(16.0);
        }
        let eye = if row.visible { "👁" } else { "—" };
        if ui.add(egui::Button::new(eye).frame(false).small()).on_hover_text("Show / hide").clicked() {
            run(editor, EditorCommand::SetVisible { ids: vec![id], visible: !row.visible });
        }
        group_dots_ui(ui, editor, row.groups);
        if let Some((rid, text)) = &mut state.renaming
            && *rid == id
        {
            let resp = ui.add(egui::TextEdit::singleline(text).id_salt(("rename", id)));
            resp.request_focus();
            if ui.input(|i| i.key_pressed(egui::Key::Escape)) {
                state.renaming = None;
            } else if resp.lost_focus() {
                let name = text.trim().to_owned();
                state.renaming = None;
                if !name.is_empty() && name != row.name {
                    run(editor, EditorCommand::Rename { id, name });
                }
            }
            return;
        }
        let selected = editor.selection.contains(&id);
        let mut text = RichText::new(&row.name);
        if !row.visible {
            text = text.weak();
        }
        let resp = ui.add(egui::Button::selectable(selected, text).sense(Sense::click_and_drag()));
        resp.dnd_set_drag_payload(id);
        if let Some(dragged) = resp.dnd_release_payload::<u64>() {
            if *dragged != id {
                run(editor, EditorCommand::Reparent { id: *dragged, parent: Some(id), index: None });
                state.collapsed.remove(&id);
            }
        } else if resp.dnd_hover_payload::<u64>().is_some() {
            ui.painter().rect_stroke(resp.rect, 2.0, ui.visuals().selection.stroke, egui::StrokeKind::Outside);
        }
        if resp.double_clicked() {
            state.renaming = Some((id, row.name.clone()));
        } else if resp.clicked() {
            click_select(ui, editor, state, rows, id);
        }
        resp.context_menu(|ui| {
            if !editor.selection.contains(&id) {
                run(editor, EditorCommand::Select { ids: vec![id], mode: SelectMode::Replace });
            }
            if ui.button("Rename  (F2)").clicked() {
                state.renaming = Some((id, row.name.clone()));
            }
            entity_menu_ui(ui, editor, Some(id));
        });
    });
}
