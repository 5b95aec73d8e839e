//! The Inspector's material-variant picker (KHR_materials_variants): the variants of the
//! selected entity and its descendants, switched together as one undoable edit of their
//! material sets ("Default" is each mesh's own materials).

use ecs_bridge::{EntityRecord, MaterialVariants};

use super::console::report;
use crate::core::{Editor, EditorCommand};

/// The entities under `root` (itself included) that have variants, with their records.
fn with_variants(editor: &Editor, root: hecs::Entity) -> Vec<(EntityRecord, MaterialVariants)> {
    editor
        .world
        .subtree(root)
        .into_iter()
        .filter_map(|e| Some((editor.world.record_of(e)?, editor.world.get::<MaterialVariants>(e)?)))
        .collect()
}

/// The variant names across `entities`, in first-seen order.
fn variant_names(entities: &[(EntityRecord, MaterialVariants)]) -> Vec<String> {
    let mut names: Vec<String> = Vec::new();
    for (name, _) in entities.iter().flat_map(|(_, v)| &v.variants) {
        if !names.contains(name) {
            names.push(name.clone());
        }
    }
    names
}

/// The variant every entity shows (`Some(None)`: the default), or `None` when they differ
/// or were edited by hand.
fn current(entities: &[(EntityRecord, MaterialVariants)], names: &[String]) -> Option<Option<String>> {
    let shows = |name: Option<&str>| {
        entities.iter().all(|(r, v)| v.keys(name).is_none_or(|keys| keys == r.materials.as_slice()))
    };
    if shows(None) {
        return Some(None);
    }
    names.iter().find(|n| shows(Some(n))).map(|n| Some(n.clone()))
}

/// The records with `name`'s material sets (`None`: the defaults); entities without that
/// variant keep their own materials.
fn switched(entities: &[(EntityRecord, MaterialVariants)], name: Option<&str>) -> Vec<EntityRecord> {
    entities
        .iter()
        .map(|(r, v)| {
            let materials = v.keys(name).or(v.keys(None)).map_or_else(|| r.materials.clone(), <[String]>::to_vec);
            EntityRecord { materials, ..r.clone() }
        })
        .collect()
}

/// The picker, when the entity `root` or its descendants have variants.
pub fn variants_ui(ui: &mut egui::Ui, editor: &mut Editor, root: hecs::Entity) {
    let entities = with_variants(editor, root);
    if entities.is_empty() {
        return;
    }
    let names = variant_names(&entities);
    let shown = current(&entities, &names);
    let label = match &shown {
        Some(None) => "Default".to_owned(),
        Some(Some(name)) => name.clone(),
        None => "(edited)".to_owned(),
    };
    let mut picked: Option<Option<String>> = None;
    ui.horizontal(|ui| {
        ui.label("Variant");
        egui::ComboBox::from_id_salt("material variant").selected_text(label).show_ui(ui, |ui| {
            for choice in std::iter::once(None).chain(names.iter().cloned().map(Some)) {
                let text = choice.clone().unwrap_or_else(|| "Default".to_owned());
                if ui.selectable_label(shown.as_ref() == Some(&choice), text).clicked() {
                    picked = Some(choice);
                }
            }
        });
    })
    .response
    .on_hover_text("Material variants of this model (KHR_materials_variants)");
    let Some(choice) = picked.filter(|c| shown.as_ref() != Some(c)) else { return };
    let records = switched(&entities, choice.as_deref());
    let label = format!("Variant {}", choice.as_deref().unwrap_or("Default"));
    if let Err(e) = editor.execute(EditorCommand::Edit { records, label, merge: None }) {
        report(log::Level::Error, &format!("variant switch failed: {e:#}"));
    }
}
