//! The undo stack: each entry holds the low-level [`Change`]s that undo and redo one
//! command. Consecutive entries with the same merge key (one gizmo or slider drag) fold into
//! one, so a drag is one undo step however many frames it lasted.

use ecs_bridge::{EntityRecord, GroupDef, MaterialDef, TrackedWorld, WorldError};
use serde::{Deserialize, Serialize};

/// A reversible, low-level edit of the world.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Change {
    /// Spawn these records (parents first, ids preserved).
    Spawn(Vec<EntityRecord>),
    /// Despawn these entities and their subtrees.
    Despawn(Vec<u64>),
    /// Set every component of existing entities from records (and their sibling index).
    Restore(Vec<(EntityRecord, Option<usize>)>),
    /// Set or remove a material of the table.
    Material(String, Option<Box<MaterialDef>>),
    HiddenGroups(u64),
    SoloGroups(u64),
    /// Set or forget a named group.
    GroupDef(u8, Option<GroupDef>),
    /// Set or clear the scene's render settings.
    RenderSettings(Option<Box<ecs_bridge::RenderSettingsDef>>),
}

impl Change {
    pub fn apply(&self, world: &mut TrackedWorld) -> Result<(), WorldError> {
        match self {
            Self::Spawn(records) => {
                for r in records {
                    world.spawn_record(r)?;
                }
            }
            Self::Despawn(ids) => {
                for id in ids {
                    if let Some(e) = world.entity(*id) {
                        world.despawn_recursive(e)?;
                    }
                }
            }
            Self::Restore(records) => {
                for (r, index) in records {
                    world.restore_record(r, *index)?;
                }
            }
            Self::Material(key, Some(def)) => world.set_material(key, (**def).clone()),
            Self::Material(key, None) => {
                world.remove_material(key);
            }
            Self::HiddenGroups(mask) => world.set_hidden_groups(*mask),
            Self::SoloGroups(mask) => world.set_solo_groups(*mask),
            Self::GroupDef(bit, def) => world.set_group_def(*bit, def.clone()),
            Self::RenderSettings(def) => world.render_settings = def.as_deref().cloned(),
        }
        Ok(())
    }
}

/// One undoable step.
#[derive(Clone, Debug)]
pub struct UndoEntry {
    pub label: String,
    pub undo: Vec<Change>,
    pub redo: Vec<Change>,
    pub merge_key: Option<String>,
}

#[derive(Default)]
pub struct UndoStack {
    done: Vec<UndoEntry>,
    undone: Vec<UndoEntry>,
    /// The next push may not merge into the top entry (a drag ended).
    sealed: bool,
}

/// Most entries kept.
const MAX_ENTRIES: usize = 1000;

impl UndoStack {
    pub fn push(&mut self, entry: UndoEntry) {
        self.undone.clear();
        if !self.sealed
            && let Some(top) = self.done.last_mut()
            && entry.merge_key.is_some()
            && top.merge_key == entry.merge_key
        {
            top.redo = entry.redo;
            return;
        }
        self.sealed = false;
        self.done.push(entry);
        if self.done.len() > MAX_ENTRIES {
            self.done.remove(0);
        }
    }

    /// Ends the current merge run (call when a drag is released).
    pub fn seal(&mut self) {
        self.sealed = true;
    }

    pub fn pop_undo(&mut self) -> Option<UndoEntry> {
        let entry = self.done.pop()?;
        self.undone.push(entry.clone());
        self.sealed = true;
        Some(entry)
    }

    pub fn pop_redo(&mut self) -> Option<UndoEntry> {
        let entry = self.undone.pop()?;
        self.done.push(entry.clone());
        self.sealed = true;
        Some(entry)
    }

    pub fn undo_label(&self) -> Option<&str> {
        self.done.last().map(|e| e.label.as_str())
    }

    pub fn redo_label(&self) -> Option<&str> {
        self.undone.last().map(|e| e.label.as_str())
    }

    pub fn len(&self) -> usize {
        self.done.len()
    }

    pub fn is_empty(&self) -> bool {
        self.done.is_empty()
    }

    pub fn clear(&mut self) {
        self.done.clear();
        self.undone.clear();
    }
}
