//! The change journal: every tracked write appends a [`ChangeEvent`]; the sync system drains
//! it once a frame, deduplicated per entity. Memory is bounded: past [`MAX_EVENTS`] events the
//! journal stops listing them and only remembers which entities changed how.
//!
//! Deduplication is dense, not hashed: a per-entity-index table points at the entity's entry
//! in the list of changes, so recording and draining cost a few array accesses per entity.
//! An index that hecs reuses within one frame (despawn, then spawn) keeps both entities
//! apart through a small side map.

use std::collections::HashMap;

/// Above this many raw events, new events only update the per-entity summary.
pub const MAX_EVENTS: usize = 65_536;

/// What changed about an entity (bit flags so events merge).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct ChangeKind(pub u16);

impl ChangeKind {
    pub const SPAWNED: Self = Self(1);
    pub const DESPAWNED: Self = Self(1 << 1);
    pub const TRANSFORM: Self = Self(1 << 2);
    pub const PARENT: Self = Self(1 << 3);
    pub const MESH: Self = Self(1 << 4);
    pub const MATERIAL: Self = Self(1 << 5);
    pub const LIGHT: Self = Self(1 << 6);
    pub const MOVABILITY: Self = Self(1 << 7);
    pub const GROUPS: Self = Self(1 << 8);
    pub const VISIBLE: Self = Self(1 << 9);
    pub const NAME: Self = Self(1 << 10);
    /// The camera component (the renderer draws nothing for it; the editor reads it).
    pub const CAMERA: Self = Self(1 << 11);

    pub fn contains(self, other: Self) -> bool {
        self.0 & other.0 == other.0
    }

    pub fn intersects(self, other: Self) -> bool {
        self.0 & other.0 != 0
    }
}

impl std::ops::BitOr for ChangeKind {
    type Output = Self;
    fn bitor(self, rhs: Self) -> Self {
        Self(self.0 | rhs.0)
    }
}

impl std::ops::BitOrAssign for ChangeKind {
    fn bitor_assign(&mut self, rhs: Self) {
        self.0 |= rhs.0;
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ChangeEvent {
    pub entity: hecs::Entity,
    pub kind: ChangeKind,
}

/// Marks an entity index with no entry in `changes`.
const NO_ENTRY: u32 = u32::MAX;

/// Events since the last drain.
#[derive(Default)]
pub struct Journal {
    events: Vec<ChangeEvent>,
    /// Deduplicated changes in first-touched order.
    changes: Vec<(hecs::Entity, ChangeKind)>,
    /// By entity index: the entry in `changes` of the last entity with that index, or `NO_ENTRY`.
    entry_by_index: Vec<u32>,
    /// Entries of entities whose index a newer entity took over within the same frame.
    displaced: HashMap<hecs::Entity, u32>,
    changed_materials: Vec<String>,
    total: u64,
}

impl Journal {
    pub fn record(&mut self, entity: hecs::Entity, kind: ChangeKind) {
        self.total += 1;
        if self.events.len() < MAX_EVENTS {
            self.events.push(ChangeEvent { entity, kind });
        }
        let index = entity.id() as usize;
        if index >= self.entry_by_index.len() {
            self.entry_by_index.resize((index + 1).next_power_of_two(), NO_ENTRY);
        }
        let slot = self.entry_by_index[index];
        if let Some(entry) = self.changes.get_mut(slot as usize) {
            if entry.0 == entity {
                entry.1 |= kind;
                return;
            }
            if let Some(&other) = self.displaced.get(&entity) {
                if let Some(entry) = self.changes.get_mut(other as usize) {
                    entry.1 |= kind;
                }
                return;
            }
            // A new entity took over the index: the older one keeps its entry on the side.
            let older = entry.0;
            self.displaced.insert(older, slot);
        }
        self.entry_by_index[index] = self.changes.len() as u32;
        self.changes.push((entity, kind));
    }

    pub fn record_material(&mut self, key: &str) {
        self.total += 1;
        if !self.changed_materials.iter().any(|k| k == key) {
            self.changed_materials.push(key.to_owned());
        }
    }

    pub fn is_empty(&self) -> bool {
        self.changes.is_empty() && self.changed_materials.is_empty()
    }

    /// Raw events recorded since the last drain (capped at [`MAX_EVENTS`]).
    pub fn events(&self) -> &[ChangeEvent] {
        &self.events
    }

    /// Takes the deduplicated changes in first-touched order and the changed material keys.
    pub fn drain(&mut self) -> (Vec<(hecs::Entity, ChangeKind)>, Vec<String>) {
        let mut changes = Vec::new();
        let materials = self.drain_into(&mut changes);
        (changes, materials)
    }

    /// Like [`Journal::drain`], but swaps the changes into `out` (cleared first) so that a
    /// caller that keeps `out` between frames allocates nothing.
    pub fn drain_into(&mut self, out: &mut Vec<(hecs::Entity, ChangeKind)>) -> Vec<String> {
        self.events.clear();
        for (entity, _) in &self.changes {
            if let Some(slot) = self.entry_by_index.get_mut(entity.id() as usize) {
                *slot = NO_ENTRY;
            }
        }
        self.displaced.clear();
        out.clear();
        std::mem::swap(out, &mut self.changes);
        std::mem::take(&mut self.changed_materials)
    }

    /// Events recorded since creation (for statistics).
    pub fn total(&self) -> u64 {
        self.total
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn events_merge_per_entity_in_first_touched_order() {
        let mut world = hecs::World::new();
        let (a, b) = (world.spawn(()), world.spawn(()));
        let mut j = Journal::default();
        j.record(b, ChangeKind::TRANSFORM);
        j.record(a, ChangeKind::GROUPS);
        j.record(b, ChangeKind::TRANSFORM);
        j.record(b, ChangeKind::MATERIAL);
        assert_eq!(j.events().len(), 4);
        let (changes, _) = j.drain();
        assert_eq!(changes, vec![(b, ChangeKind::TRANSFORM | ChangeKind::MATERIAL), (a, ChangeKind::GROUPS)]);
        assert!(j.is_empty());
        j.record(a, ChangeKind::NAME);
        assert_eq!(j.drain().0, vec![(a, ChangeKind::NAME)], "a drained entity starts afresh");
    }

    #[test]
    fn a_reused_entity_index_keeps_both_entities_apart() {
        let mut world = hecs::World::new();
        let old = world.spawn(());
        let mut j = Journal::default();
        j.record(old, ChangeKind::TRANSFORM);
        world.despawn(old).expect("exists");
        j.record(old, ChangeKind::DESPAWNED);
        let new = world.spawn(());
        assert_eq!(new.id(), old.id(), "hecs reuses the index");
        j.record(new, ChangeKind::SPAWNED);
        j.record(old, ChangeKind::NAME);
        j.record(new, ChangeKind::TRANSFORM);
        let (changes, _) = j.drain();
        assert_eq!(
            changes,
            vec![
                (old, ChangeKind::TRANSFORM | ChangeKind::DESPAWNED | ChangeKind::NAME),
                (new, ChangeKind::SPAWNED | ChangeKind::TRANSFORM)
            ]
        );
    }
}
