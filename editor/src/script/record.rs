//! Recording: turns each command the user issues into the script step that replays it,
//! naming entities by outliner path as they are *before* the command runs.

use super::Step;
use crate::core::{Editor, EditorCommand, SelectMode};

fn paths(editor: &Editor, ids: &[u64]) -> Vec<String> {
    ids.iter().filter_map(|id| editor.entity_path(*id)).collect()
}

fn path(editor: &Editor, id: u64) -> String {
    editor.entity_path(id).unwrap_or_default()
}

fn text(p: &std::path::Path) -> String {
    p.display().to_string()
}

/// The steps that replay `command` on the editor's current state.
pub fn step_from_command(editor: &Editor, command: &EditorCommand) -> Vec<Step> {
    let step = match command {
        EditorCommand::NewProject { path, overwrite } => Step::NewProject { path: text(path), overwrite: *overwrite },
        EditorCommand::NewStarterProject { path, overwrite } => {
            Step::NewStarterProject { path: text(path), overwrite: *overwrite }
        }
        EditorCommand::OpenProject { path, scene: None } => Step::OpenProject(text(path)),
        EditorCommand::OpenProject { path, scene: Some(scene) } => {
            return vec![Step::OpenProject(text(path)), Step::OpenScene(scene.clone())];
        }
        EditorCommand::Save => Step::Save,
        EditorCommand::SaveAs { path } => Step::SaveAs(text(path)),
        EditorCommand::Import { file, parent, position } => {
            Step::Import { file: text(file), parent: parent.map(|p| path(editor, p)), at: *position }
        }
        EditorCommand::Select { ids, mode: SelectMode::Replace } => Step::Select(paths(editor, ids)),
        EditorCommand::Select { ids, mode: SelectMode::Add } => Step::SelectAdd(paths(editor, ids)),
        EditorCommand::Select { ids, mode: SelectMode::Toggle } => {
            let mut selection = editor.selection.clone();
            for id in ids {
                if let Some(i) = selection.iter().position(|s| s == id) {
                    selection.remove(i);
                } else {
                    selection.push(*id);
                }
            }
            Step::Select(paths(editor, &selection))
        }
        EditorCommand::Create { kind, parent, position } => {
            Step::Create { kind: *kind, name: None, parent: parent.map(|p| path(editor, p)), at: *position }
        }
        EditorCommand::Delete { ids } => Step::Delete(paths(editor, ids)),
        EditorCommand::Duplicate { ids } => Step::Duplicate(paths(editor, ids)),
        EditorCommand::Reparent { id, parent, .. } => {
            Step::Reparent { entity: path(editor, *id), parent: parent.map(|p| path(editor, p)) }
        }
        EditorCommand::Rename { id, name } => Step::Rename { entity: path(editor, *id), name: name.clone() },
        EditorCommand::Edit { records, .. } => {
            return records
                .iter()
                .map(|r| Step::SetRecord { entity: path(editor, r.id), record: Box::new(r.clone()) })
                .collect();
        }
        EditorCommand::SetField { id, field, value } => {
            Step::Set { entity: path(editor, *id), field: field.clone(), value: value.clone() }
        }
        EditorCommand::SetMaterial { key, def, .. } => Step::SetMaterial { key: key.clone(), material: def.clone() },
        EditorCommand::SetGroups { ids, groups } => Step::SetGroups { entities: paths(editor, ids), groups: *groups },
        EditorCommand::SetVisible { ids, visible } => {
            Step::SetVisible { entities: paths(editor, ids), visible: *visible }
        }
        EditorCommand::SetHiddenGroups { mask } => Step::HideGroups(*mask),
        EditorCommand::SetSoloGroups { mask } => Step::SoloGroups(*mask),
        EditorCommand::SetGroupDef { bit, def } => Step::SetGroup { bit: *bit, def: def.clone() },
        EditorCommand::SetRenderSettings { settings, .. } => Step::RenderSettings(settings.clone()),
        EditorCommand::Undo => Step::Undo,
        EditorCommand::Redo => Step::Redo,
    };
    vec![step]
}

/// The steps of a command that merged into the previous one (one drag, one typed name):
/// the new values, addressed as the first command of the run addressed them, since a replay
/// applies the merged step to the state before the whole run.
pub fn merge_steps(previous: &[Step], next: Vec<Step>) -> Vec<Step> {
    if previous.len() != next.len() {
        return next;
    }
    previous
        .iter()
        .zip(next)
        .map(|(before, step)| match (before, step) {
            (Step::SetRecord { entity, .. }, Step::SetRecord { record, .. }) => {
                Step::SetRecord { entity: entity.clone(), record }
            }
            (_, step) => step,
        })
        .collect()
}
