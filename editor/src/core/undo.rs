//! The undo stack: each entry holds the low-level [`Change`]s that undo and redo one
//! command. Consecutive entries with the same merge key (one gizmo or slider drag) fold into
//! one, so a drag is one undo step however many frames it lasted. The stack also remembers
//! which position of the history was last saved, so the unsaved marker follows undo/redo.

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

/// An entry with the id of the history position it leads to.
#[derive(Clone, Debug)]
struct Slot {
    /// Names the state after this entry's redo; a merge gives the entry a new id.
    position: u64,
    entry: UndoEntry,
}

/// The history of undoable steps and which position in it the scene file holds.
///
/// Every state the history can reach has a position id: the state below the oldest entry
/// has `base`, each entry's state has its own. Saving remembers the current position; the
/// scene is unsaved exactly when the current position is not that one, so undoing back to
/// the save is clean again and redoing away from it is not.
pub struct UndoStack {
    done: Vec<Slot>,
    undone: Vec<Slot>,
    /// The next push may not merge into the top entry (a drag ended).
    sealed: bool,
    /// Position of the state below the oldest entry (trimmed entries move it up).
    base: u64,
    /// Position the scene file holds; `None` once no state in the history matches it.
    saved: Option<u64>,
    next_position: u64,
    /// Whether the last push folded into the top entry instead of adding one.
    last_push_merged: bool,
}

impl Default for UndoStack {
    fn default() -> Self {
        Self {
            done: Vec::new(),
            undone: Vec::new(),
            sealed: false,
            base: 0,
            saved: Some(0),
            next_position: 1,
            last_push_merged: false,
        }
    }
}

/// Most entries kept.
const MAX_ENTRIES: usize = 1000;

impl UndoStack {
    fn fresh_position(&mut self) -> u64 {
        let p = self.next_position;
        self.next_position += 1;
        p
    }

    /// Adds a step; a step with the top entry's merge key folds into it unless sealed.
    pub fn push(&mut self, entry: UndoEntry) {
        self.undone.clear();
        let position = self.fresh_position();
        if !self.sealed
            && let Some(top) = self.done.last_mut()
            && entry.merge_key.is_some()
            && top.entry.merge_key == entry.merge_key
        {
            // The merged entry leads to a new state: a save made at the old one no longer
            // matches any position (undoing it goes back before the drag).
            top.entry.redo = entry.redo;
            top.position = position;
            self.last_push_merged = true;
            return;
        }
        self.sealed = false;
        self.last_push_merged = false;
        self.done.push(Slot { position, entry });
        if self.done.len() > MAX_ENTRIES {
            let oldest = self.done.remove(0);
            self.base = oldest.position;
        }
    }

    /// Whether a [`Self::push`] folded into the entry before it (one drag) since the last
    /// call; resets the flag.
    pub fn take_last_push_merged(&mut self) -> bool {
        std::mem::take(&mut self.last_push_merged)
    }

    /// Ends the current merge run (call when a drag is released).
    pub fn seal(&mut self) {
        self.sealed = true;
    }

    pub fn pop_undo(&mut self) -> Option<UndoEntry> {
        let slot = self.done.pop()?;
        let entry = slot.entry.clone();
        self.undone.push(slot);
        self.sealed = true;
        Some(entry)
    }

    pub fn pop_redo(&mut self) -> Option<UndoEntry> {
        let slot = self.undone.pop()?;
        let entry = slot.entry.clone();
        self.done.push(slot);
        self.sealed = true;
        Some(entry)
    }

    pub fn undo_label(&self) -> Option<&str> {
        self.done.last().map(|s| s.entry.label.as_str())
    }

    pub fn redo_label(&self) -> Option<&str> {
        self.undone.last().map(|s| s.entry.label.as_str())
    }

    pub fn len(&self) -> usize {
        self.done.len()
    }

    pub fn is_empty(&self) -> bool {
        self.done.is_empty()
    }

    /// The id of the current state in the history.
    fn position(&self) -> u64 {
        self.done.last().map_or(self.base, |s| s.position)
    }

    /// The scene file now holds the current state.
    pub fn mark_saved(&mut self) {
        self.saved = Some(self.position());
    }

    /// No state of the history is the one on disk (e.g. a recovered autosave was loaded).
    pub fn forget_saved(&mut self) {
        self.saved = None;
    }

    /// Whether the current state is the one last saved (or loaded).
    pub fn is_at_saved(&self) -> bool {
        self.saved == Some(self.position())
    }

    /// Forgets every step; the current state becomes the saved one (a scene was loaded).
    pub fn clear(&mut self) {
        self.done.clear();
        self.undone.clear();
        self.sealed = false;
        self.last_push_merged = false;
        self.base = self.fresh_position();
        self.saved = Some(self.base);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn entry(label: &str, merge: Option<&str>) -> UndoEntry {
        UndoEntry { label: label.into(), undo: Vec::new(), redo: Vec::new(), merge_key: merge.map(str::to_owned) }
    }

    #[test]
    fn the_saved_position_follows_undo_and_redo() {
        let mut stack = UndoStack::default();
        assert!(stack.is_at_saved(), "a fresh history is the loaded scene");
        stack.push(entry("a", None));
        stack.mark_saved();
        stack.push(entry("b", None));
        assert!(!stack.is_at_saved());
        stack.pop_undo();
        assert!(stack.is_at_saved());
        stack.pop_undo();
        assert!(!stack.is_at_saved());
        stack.pop_redo();
        assert!(stack.is_at_saved());
        stack.forget_saved();
        assert!(!stack.is_at_saved());
        stack.clear();
        assert!(stack.is_at_saved(), "cleared on load: the loaded state is saved");
    }

    #[test]
    fn merging_into_the_saved_entry_leaves_the_saved_state() {
        let mut stack = UndoStack::default();
        stack.push(entry("drag", Some("k")));
        stack.mark_saved();
        stack.push(entry("drag", Some("k")));
        assert!(stack.take_last_push_merged());
        assert!(!stack.take_last_push_merged(), "taking resets the flag");
        assert_eq!(stack.len(), 1);
        assert!(!stack.is_at_saved());
        stack.pop_undo();
        assert!(!stack.is_at_saved());
    }

    #[test]
    fn trimming_the_oldest_entries_keeps_positions_apart() {
        let mut stack = UndoStack::default();
        for i in 0..=MAX_ENTRIES {
            stack.push(entry(&format!("{i}"), None));
        }
        assert_eq!(stack.len(), MAX_ENTRIES);
        while stack.pop_undo().is_some() {}
        assert!(!stack.is_at_saved(), "the oldest reachable state is one edit after the load");
    }
}
