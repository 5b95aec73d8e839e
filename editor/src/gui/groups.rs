//! The Visibility Groups panel (placeholder): the 64 group bits of the world's hidden mask,
//! each with a show/hide toggle and a count of the entities in it. The full panel (names,
//! solo, colours) is another issue.

use crate::core::{Editor, EditorCommand};

/// The Visibility Groups panel.
pub fn groups_ui(ui: &mut egui::Ui, editor: &mut Editor) {
    let hidden = editor.world.hidden_groups();
    let mut counts = [0u32; 64];
    for e in editor.world.hierarchy_order() {
        let g = editor.world.get::<ecs_bridge::Groups>(e).map_or(1, |g| g.0);
        for (bit, c) in counts.iter_mut().enumerate() {
            *c += u32::from(g & (1u64 << bit) != 0);
        }
    }
    ui.horizontal(|ui| {
        if ui.button("Show all").clicked() && hidden != 0 {
            let _ = editor.execute(EditorCommand::SetHiddenGroups { mask: 0 });
        }
        ui.weak(format!("hidden mask {hidden:#018x}"));
    });
    ui.separator();
    let mut new_mask = hidden;
    egui::ScrollArea::vertical().auto_shrink(false).show(ui, |ui| {
        egui::Grid::new("groups").striped(true).num_columns(3).show(ui, |ui| {
            for (bit, count) in counts.iter().enumerate() {
                let mut visible = hidden & (1u64 << bit) == 0;
                if ui.checkbox(&mut visible, format!("Group {bit}")).changed() {
                    new_mask ^= 1u64 << bit;
                }
                ui.weak(format!("{count} entities"));
                ui.end_row();
            }
        });
    });
    if new_mask != hidden
        && let Err(e) = editor.execute(EditorCommand::SetHiddenGroups { mask: new_mask })
    {
        super::console::report(log::Level::Error, &format!("{e:#}"));
    }
}
