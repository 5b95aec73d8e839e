//! Typed generational handles and the slot map that issues them.
//!
//! A handle is `slot + generation`. Removing a value bumps its slot's generation, so an old
//! handle never reaches the slot's next occupant: every lookup with it is a `StaleHandle` error.

use std::fmt;
use std::marker::PhantomData;

/// Which kind of scene actor a handle names; used in error messages.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ActorKind {
    Mesh,
    Material,
    Texture,
    Object,
    Light,
}

impl fmt::Display for ActorKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let name = match self {
            Self::Mesh => "mesh",
            Self::Material => "material",
            Self::Texture => "texture",
            Self::Object => "object",
            Self::Light => "light",
        };
        f.write_str(name)
    }
}

/// Implemented by the marker types of the typed handles.
pub trait HandleKind: 'static {
    const KIND: ActorKind;
}

/// A `Copy` generational handle to a value of kind `K`.
pub struct Handle<K> {
    slot: u32,
    generation: u32,
    _kind: PhantomData<fn() -> K>,
}

impl<K> Handle<K> {
    pub const fn slot(self) -> u32 {
        self.slot
    }

    pub const fn generation(self) -> u32 {
        self.generation
    }

    /// Rebuilds a handle from its parts (for scene files and tests); it may well be stale.
    pub const fn from_raw(slot: u32, generation: u32) -> Self {
        Self { slot, generation, _kind: PhantomData }
    }
}

impl<K> Clone for Handle<K> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<K> Copy for Handle<K> {}
impl<K> PartialEq for Handle<K> {
    fn eq(&self, other: &Self) -> bool {
        self.slot == other.slot && self.generation == other.generation
    }
}
impl<K> Eq for Handle<K> {}
impl<K> std::hash::Hash for Handle<K> {
    fn hash<H: std::hash::Hasher>(&self, state: &mut H) {
        self.slot.hash(state);
        self.generation.hash(state);
    }
}
impl<K: HandleKind> fmt::Debug for Handle<K> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}#{}v{}", K::KIND, self.slot, self.generation)
    }
}

macro_rules! handle_kind {
    ($marker:ident, $alias:ident, $kind:ident) => {
        #[doc = concat!("Marker for [`", stringify!($alias), "`].")]
        #[derive(Debug)]
        pub enum $marker {}
        impl HandleKind for $marker {
            const KIND: ActorKind = ActorKind::$kind;
        }
        #[doc = concat!("Handle to a ", stringify!($kind), " in the renderer's scene.")]
        pub type $alias = Handle<$marker>;
    };
}

handle_kind!(MeshMarker, MeshId, Mesh);
handle_kind!(MaterialMarker, MaterialId, Material);
handle_kind!(TextureMarker, TextureId, Texture);
handle_kind!(ObjectMarker, ObjectId, Object);
handle_kind!(LightMarker, LightId, Light);

/// A stale or foreign handle was used.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error("stale {kind} handle (slot {slot}, generation {generation})")]
pub struct StaleHandle {
    pub kind: ActorKind,
    pub slot: u32,
    pub generation: u32,
}

struct Slot<T> {
    generation: u32,
    value: Option<T>,
}

/// Dense slot storage with free-list reuse and generation checks.
pub struct SlotMap<K, T> {
    slots: Vec<Slot<T>>,
    free: Vec<u32>,
    len: usize,
    _kind: PhantomData<fn() -> K>,
}

impl<K: HandleKind, T> Default for SlotMap<K, T> {
    fn default() -> Self {
        Self { slots: Vec::new(), free: Vec::new(), len: 0, _kind: PhantomData }
    }
}

impl<K: HandleKind, T> SlotMap<K, T> {
    pub fn insert(&mut self, value: T) -> Handle<K> {
        self.len += 1;
        if let Some(slot) = self.free.pop() {
            let entry = &mut self.slots[slot as usize];
            entry.value = Some(value);
            return Handle::from_raw(slot, entry.generation);
        }
        let slot = u32::try_from(self.slots.len()).expect("more than 4G handles");
        self.slots.push(Slot { generation: 0, value: Some(value) });
        Handle::from_raw(slot, 0)
    }

    fn stale(handle: Handle<K>) -> StaleHandle {
        StaleHandle { kind: K::KIND, slot: handle.slot, generation: handle.generation }
    }

    pub fn get(&self, handle: Handle<K>) -> Result<&T, StaleHandle> {
        self.slots
            .get(handle.slot as usize)
            .filter(|s| s.generation == handle.generation)
            .and_then(|s| s.value.as_ref())
            .ok_or(Self::stale(handle))
    }

    pub fn get_mut(&mut self, handle: Handle<K>) -> Result<&mut T, StaleHandle> {
        self.slots
            .get_mut(handle.slot as usize)
            .filter(|s| s.generation == handle.generation)
            .and_then(|s| s.value.as_mut())
            .ok_or(Self::stale(handle))
    }

    pub fn contains(&self, handle: Handle<K>) -> bool {
        self.get(handle).is_ok()
    }

    /// Removes the value; the slot's generation moves on so `handle` is stale from now on.
    pub fn remove(&mut self, handle: Handle<K>) -> Result<T, StaleHandle> {
        let entry = self
            .slots
            .get_mut(handle.slot as usize)
            .filter(|s| s.generation == handle.generation && s.value.is_some())
            .ok_or(Self::stale(handle))?;
        let value = entry.value.take().ok_or(Self::stale(handle))?;
        entry.generation = entry.generation.wrapping_add(1);
        self.free.push(handle.slot);
        self.len -= 1;
        Ok(value)
    }

    pub fn len(&self) -> usize {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    pub fn iter(&self) -> impl Iterator<Item = (Handle<K>, &T)> {
        self.slots
            .iter()
            .enumerate()
            .filter_map(|(i, s)| s.value.as_ref().map(|v| (Handle::from_raw(i as u32, s.generation), v)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stale_after_remove_and_generation_reuse() {
        let mut map: SlotMap<ObjectMarker, &str> = SlotMap::default();
        let a = map.insert("a");
        assert_eq!(map.get(a), Ok(&"a"));
        assert_eq!(map.remove(a), Ok("a"));
        let err = map.get(a).expect_err("must fail");
        assert_eq!(err.kind, ActorKind::Object);
        // The slot is reused with a new generation; the old handle stays stale.
        let b = map.insert("b");
        assert_eq!(b.slot(), a.slot());
        assert_ne!(b.generation(), a.generation());
        assert!(map.get(a).is_err());
        assert_eq!(map.get(b), Ok(&"b"));
        assert_eq!(map.len(), 1);
    }

    #[test]
    fn removing_twice_is_an_error() {
        let mut map: SlotMap<MeshMarker, u32> = SlotMap::default();
        let a = map.insert(7);
        assert!(map.remove(a).is_ok());
        assert!(map.remove(a).is_err());
        assert!(map.is_empty());
        // A handle from nowhere is stale too, never a panic.
        assert!(map.get(Handle::from_raw(99, 0)).is_err());
    }
}
