//! The change journal: every tracked write appends a [`ChangeEvent`]; the sync system drains
//! it once a frame, deduplicated per entity. Memory is bounded: past [`MAX_EVENTS`] events the
//! journal stops listing them and only remembers which entities changed how.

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

/// Events since the last drain.
#[derive(Default)]
pub struct Journal {
    events: Vec<ChangeEvent>,
    summary: HashMap<hecs::Entity, ChangeKind>,
    order: Vec<hecs::Entity>,
    changed_materials: Vec<String>,
    total: u64,
}

impl Journal {
    pub fn record(&mut self, entity: hecs::Entity, kind: ChangeKind) {
        self.total += 1;
        if self.events.len() < MAX_EVENTS {
            self.events.push(ChangeEvent { entity, kind });
        }
        let entry = self.summary.entry(entity).or_insert_with(|| {
            self.order.push(entity);
            ChangeKind::default()
        });
        *entry |= kind;
    }

    pub fn record_material(&mut self, key: &str) {
        self.total += 1;
        if !self.changed_materials.iter().any(|k| k == key) {
            self.changed_materials.push(key.to_owned());
        }
    }

    pub fn is_empty(&self) -> bool {
        self.summary.is_empty() && self.changed_materials.is_empty()
    }

    /// Raw events recorded since the last drain (capped at [`MAX_EVENTS`]).
    pub fn events(&self) -> &[ChangeEvent] {
        &self.events
    }

    /// Takes the deduplicated changes in first-touched order and the changed material keys.
    pub fn drain(&mut self) -> (Vec<(hecs::Entity, ChangeKind)>, Vec<String>) {
        self.events.clear();
        let order = std::mem::take(&mut self.order);
        let mut summary = std::mem::take(&mut self.summary);
        let changes = order.into_iter().filter_map(|e| summary.remove(&e).map(|k| (e, k))).collect();
        (changes, std::mem::take(&mut self.changed_materials))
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
    }
}
