//! Editor commands: the only way the world changes. The GUI, scripts and tests all build
//! [`EditorCommand`]s and hand them to [`crate::core::Editor::execute`]; every edit becomes one
//! undo entry of low-level [`Change`]s. Entities are addressed by stable id here; scripts
//! resolve outliner paths to ids before building commands.

use std::path::PathBuf;

use ecs_bridge::{EntityRecord, GroupDef, LightKindDef, LightRecord, MaterialDef};
use serde::{Deserialize, Serialize};

/// How a selection command combines with the current selection.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum SelectMode {
    #[default]
    Replace,
    Add,
    Toggle,
}

/// What the Create menu makes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum CreateKind {
    Empty,
    Cube,
    Sphere,
    Plane,
    PointLight,
    SpotLight,
    DirectionalLight,
}

impl CreateKind {
    pub const ALL: [Self; 7] =
        [Self::Empty, Self::Cube, Self::Sphere, Self::Plane, Self::PointLight, Self::SpotLight, Self::DirectionalLight];

    pub fn label(self) -> &'static str {
        match self {
            Self::Empty => "Empty",
            Self::Cube => "Cube",
            Self::Sphere => "Sphere",
            Self::Plane => "Plane",
            Self::PointLight => "Point Light",
            Self::SpotLight => "Spot Light",
            Self::DirectionalLight => "Directional Light",
        }
    }

    /// The record of a new entity of this kind (id 0: assigned on spawn).
    pub fn record(self) -> EntityRecord {
        let mut r = EntityRecord::named(0, self.label());
        let light = |kind| Some(LightRecord { kind, color: [1.0, 1.0, 1.0], casts_shadows: true });
        match self {
            Self::Empty => {}
            Self::Cube | Self::Sphere | Self::Plane => {
                let name = match self {
                    Self::Cube => "cube",
                    Self::Sphere => "sphere",
                    _ => "plane",
                };
                r.mesh = Some(ecs_bridge::AssetRef::builtin(name));
                r.materials = vec![super::DEFAULT_MATERIAL.to_owned()];
            }
            Self::PointLight => {
                r.light = light(LightKindDef::Point { intensity_cd: 20.0, range_m: 10.0 });
                r.translation = [0.0, 2.0, 0.0];
            }
            Self::SpotLight => {
                r.light = light(LightKindDef::Spot {
                    intensity_cd: 100.0,
                    range_m: 15.0,
                    inner_cone_deg: 15.0,
                    outer_cone_deg: 30.0,
                });
                r.translation = [0.0, 3.0, 0.0];
                // Point straight down: rotate -Z onto -Y.
                r.rotation = glam::Quat::from_rotation_x(-std::f32::consts::FRAC_PI_2).to_array();
            }
            Self::DirectionalLight => {
                r.light = light(LightKindDef::Directional { illuminance_lux: 5.0 });
                r.translation = [0.0, 5.0, 0.0];
                r.rotation = (glam::Quat::from_rotation_y(0.6) * glam::Quat::from_rotation_x(-0.9)).to_array();
            }
        }
        r
    }
}

/// Everything a user (or a script) can ask the editor to do.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum EditorCommand {
    /// Create a project folder and open it with an empty scene. With `overwrite`, a project
    /// already in the folder is deleted first (a folder that is not a project is refused).
    NewProject {
        path: PathBuf,
        #[serde(default)]
        overwrite: bool,
    },
    /// Create a project folder whose first scene is the built-in default environment (ground,
    /// sun, sky: `assets/environments/default.scene.ron`) and open it: File > New.
    NewStarterProject {
        path: PathBuf,
        #[serde(default)]
        overwrite: bool,
    },
    OpenProject {
        path: PathBuf,
        scene: Option<String>,
    },
    Save,
    /// Save the project (scene and assets) into another folder and continue there.
    SaveAs {
        path: PathBuf,
    },
    /// Import a glTF or OBJ file; `position` places its root (e.g. under the cursor).
    Import {
        file: PathBuf,
        parent: Option<u64>,
        position: Option<[f32; 3]>,
    },
    Select {
        ids: Vec<u64>,
        mode: SelectMode,
    },
    Create {
        kind: CreateKind,
        parent: Option<u64>,
        position: Option<[f32; 3]>,
    },
    Delete {
        ids: Vec<u64>,
    },
    Duplicate {
        ids: Vec<u64>,
    },
    /// Move an entity under another (or to the root), keeping its world transform.
    Reparent {
        id: u64,
        parent: Option<u64>,
        index: Option<usize>,
    },
    Rename {
        id: u64,
        name: String,
    },
    /// Replace entities' components with these records (the inspector's and gizmo's edit).
    /// Edits with the same `merge` key in a row are one undo step (a drag).
    Edit {
        records: Vec<EntityRecord>,
        label: String,
        merge: Option<String>,
    },
    /// Set one field of an entity by path, e.g. `translation.1` or `light.kind.Point.intensity_cd`,
    /// to a value written in RON (`3.5`, `(1.0, 0.5, 0.2)`, `Static`, `Point(intensity_cd: 5.0, range_m: 3.0)`).
    SetField {
        id: u64,
        field: String,
        value: String,
    },
    SetMaterial {
        key: String,
        def: Box<MaterialDef>,
        merge: Option<String>,
    },
    SetGroups {
        ids: Vec<u64>,
        groups: u64,
    },
    SetVisible {
        ids: Vec<u64>,
        visible: bool,
    },
    SetHiddenGroups {
        mask: u64,
    },
    /// Solo the groups of `mask` (0 ends the solo): only their members are drawn; the hidden
    /// mask is kept for when the solo ends.
    SetSoloGroups {
        mask: u64,
    },
    /// Name, recolour or lock a visibility group (bit 0..64); `None` forgets its name.
    SetGroupDef {
        bit: u8,
        def: Option<ecs_bridge::GroupDef>,
    },
    /// Set the scene's render settings (`None`: leave the renderer's as they are). Edits with
    /// the same `merge` key in a row are one undo step (a slider drag).
    SetRenderSettings {
        settings: Option<Box<ecs_bridge::RenderSettingsDef>>,
        merge: Option<String>,
    },
    Undo,
    Redo,
}

impl EditorCommand {
    /// Whether the command edits the scene (and so marks it unsaved).
    pub fn edits_scene(&self) -> bool {
        !matches!(
            self,
            Self::NewProject { .. }
                | Self::NewStarterProject { .. }
                | Self::OpenProject { .. }
                | Self::Save
                | Self::SaveAs { .. }
                | Self::Select { .. }
        )
    }
}

/// The undo label of a `SetGroupDef` that turns `old` into `new`: it names the one thing the
/// user did and the group it was done to, e.g. `Rename group 'Group 3' to 'Sweep'` or
/// `Lock group 'Sweep'`. An unnamed bit counts as the group `Group N`, unlocked.
pub fn group_def_label(bit: u8, old: Option<&GroupDef>, new: Option<&GroupDef>) -> String {
    let implicit = format!("Group {bit}");
    let Some(new) = new else {
        return format!("Delete group '{}'", old.map_or(implicit.as_str(), |d| d.name.as_str()));
    };
    let (old_name, old_locked, old_color) = match old {
        Some(d) => (d.name.as_str(), d.locked, Some(d.color)),
        // Locking or recolouring an unnamed bit names it implicitly; anything else creates it.
        None if new.name == implicit => (implicit.as_str(), false, None),
        None => return format!("Create group '{}'", new.name),
    };
    let mut actions = Vec::new();
    if new.name != old_name {
        actions.push(format!("Rename group '{old_name}' to '{}'", new.name));
    }
    if new.locked != old_locked {
        let verb = if new.locked { "Lock" } else { "Unlock" };
        actions.push(format!("{verb} group '{}'", new.name));
    }
    if old_color.is_some_and(|c| c != new.color) {
        actions.push(format!("Recolour group '{}'", new.name));
    }
    match actions.len() {
        0 if old.is_none() => format!("Create group '{}'", new.name),
        1 => actions.remove(0),
        _ => format!("Edit group '{}'", new.name),
    }
}

/// Sets `field` (a dot path into the record: struct fields, sequence indices and enum
/// variant names, e.g. `light.kind.Point.intensity_cd`) to `value`.
pub fn set_record_field(record: &EntityRecord, field: &str, value: &str) -> Result<EntityRecord, String> {
    // serde_json keeps enum variants as `{"Variant": ...}`, so the tree round-trips exactly.
    let mut tree = serde_json::to_value(record).map_err(|e| e.to_string())?;
    let slot = walk(&mut tree, field)?;
    *slot = ron_to_json(value)?;
    serde_json::from_value(tree).map_err(|e| format!("'{field}': {e}"))
}

/// RON text to a JSON tree with serde's external enum tagging. Self-describing RON drops
/// enum names, so a leading `Variant` or `Variant(...)` is turned into `"Variant"` or
/// `{"Variant": ...}` here.
pub fn ron_to_json(text: &str) -> Result<serde_json::Value, String> {
    let t = text.trim();
    if t == "None" {
        return Ok(serde_json::Value::Null);
    }
    let ident_len = t.chars().take_while(|c| c.is_ascii_alphanumeric() || *c == '_').count();
    let starts_upper = t.chars().next().is_some_and(|c| c.is_ascii_uppercase());
    if starts_upper && !t.starts_with("Some(") {
        let (name, rest) = t.split_at(ident_len);
        if rest.is_empty() {
            return Ok(serde_json::Value::String(name.to_owned()));
        }
        if rest.starts_with('(') && rest.ends_with(')') {
            let inner = ron_to_json(rest)?;
            return Ok(serde_json::json!({ name: inner }));
        }
    }
    ron::from_str::<serde_json::Value>(t).map_err(|e| format!("'{t}' is not a RON value: {e}"))
}

/// Reads `field` of a record (same paths as [`set_record_field`]).
pub fn get_record_field(record: &EntityRecord, field: &str) -> Result<serde_json::Value, String> {
    let mut tree = serde_json::to_value(record).map_err(|e| e.to_string())?;
    walk(&mut tree, field).map(|v| v.clone())
}

fn walk<'a>(tree: &'a mut serde_json::Value, field: &str) -> Result<&'a mut serde_json::Value, String> {
    let mut cursor = tree;
    for part in field.split('.') {
        cursor = match cursor {
            serde_json::Value::Object(map) => map.get_mut(part),
            serde_json::Value::Array(items) => part.parse::<usize>().ok().and_then(move |i| items.get_mut(i)),
            _ => None,
        }
        .ok_or_else(|| format!("no field '{part}' in '{field}'"))?;
    }
    Ok(cursor)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn group_labels_name_the_one_action_and_the_group() {
        let def = |name: &str, locked| GroupDef { name: name.into(), color: [1, 2, 3], locked };
        let g3 = def("Group 3", false);
        let sweep = def("Sweep", false);
        let locked = def("Sweep", true);
        assert_eq!(group_def_label(3, None, Some(&g3)), "Create group 'Group 3'");
        assert_eq!(group_def_label(3, Some(&g3), Some(&sweep)), "Rename group 'Group 3' to 'Sweep'");
        assert_eq!(group_def_label(3, Some(&sweep), Some(&locked)), "Lock group 'Sweep'");
        assert_eq!(group_def_label(3, Some(&locked), Some(&sweep)), "Unlock group 'Sweep'");
        let red = GroupDef { color: [200, 0, 0], ..sweep.clone() };
        assert_eq!(group_def_label(3, Some(&sweep), Some(&red)), "Recolour group 'Sweep'");
        assert_eq!(group_def_label(3, Some(&sweep), None), "Delete group 'Sweep'");
        assert_eq!(group_def_label(5, None, Some(&def("Group 5", true))), "Lock group 'Group 5'");
        assert_eq!(group_def_label(3, Some(&g3), Some(&locked)), "Edit group 'Sweep'");
    }

    #[test]
    fn fields_are_set_by_path() {
        let r = CreateKind::PointLight.record();
        let moved = set_record_field(&r, "translation.1", "7.5").expect("set");
        assert_eq!(moved.translation[1], 7.5);
        assert!(set_record_field(&r, "nope", "1").is_err());
        let fixed = set_record_field(&r, "movability", "Static").expect("unit variant");
        assert_eq!(fixed.movability, ecs_bridge::MovabilityDef::Static);
        let spot = set_record_field(
            &r,
            "light.kind",
            "Spot(intensity_cd: 5.0, range_m: 2.0, inner_cone_deg: 10.0, outer_cone_deg: 20.0)",
        )
        .expect("variant with fields");
        assert!(matches!(spot.light.map(|l| l.kind), Some(ecs_bridge::LightKindDef::Spot { .. })));
        let v = get_record_field(&moved, "name").expect("name");
        assert_eq!(v, serde_json::json!("Point Light"));
        let brighter = set_record_field(&moved, "light.kind.Point.intensity_cd", "50.0").expect("enum field");
        assert_eq!(get_record_field(&brighter, "light.kind.Point.intensity_cd").expect("get"), serde_json::json!(50.0));
    }
}
