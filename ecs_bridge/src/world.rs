//! The tracked world: owns the `hecs::World`, hands out read access, and performs every write
//! itself so each one lands in the change journal. There is no way to get a `&mut World`
//! from outside this crate, so an untracked write cannot happen.

use std::collections::{BTreeMap, HashMap};

use glam::Mat4;

use crate::components::{
    AssetRef, CameraComponent, Children, EntityId, GlobalTransform, Groups, Light, MaterialRef, MaterialVariants,
    MeshRef, MovabilityComponent, Name, Parent, RenderLink, Transform, Visible,
};
use crate::journal::{ChangeKind, Journal};
use crate::materials::MaterialDef;
use crate::records::EntityRecord;

/// A saved view: eye and target in world space, vertical field of view.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Viewpoint {
    pub eye: [f32; 3],
    pub target: [f32; 3],
    pub fov_y_deg: f32,
    /// Half the view's height in metres when it was orthographic (older files: perspective).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ortho_half_height_m: Option<f32>,
}

/// A named visibility group (a bit of the `Groups` mask).
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct GroupDef {
    pub name: String,
    /// sRGB tag colour shown in the outliner.
    pub color: [u8; 3],
    /// Entities of a locked group cannot be selected in the viewport.
    #[serde(default)]
    pub locked: bool,
}

#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum WorldError {
    #[error("entity {0:?} does not exist")]
    NoSuchEntity(hecs::Entity),
    #[error("entity id {0} does not exist")]
    NoSuchId(u64),
    #[error("cannot parent an entity to itself or to one of its descendants")]
    Cycle,
    #[error("entity id {0} is already in use")]
    DuplicateId(u64),
    #[error("entity id {0} is out of range (ids are 1 to {max})", max = crate::records::MAX_ENTITY_ID)]
    IdOutOfRange(u64),
}

/// The ECS world plus its journal, material table and stable ids.
#[derive(Default)]
pub struct TrackedWorld {
    world: hecs::World,
    pub(crate) journal: Journal,
    materials: BTreeMap<String, MaterialDef>,
    by_id: HashMap<EntityId, hecs::Entity>,
    next_id: u64,
    hidden_groups: u64,
    solo_groups: u64,
    groups: BTreeMap<u8, GroupDef>,
    /// The view saved with the scene (not an entity; never journaled).
    pub viewpoint: Option<Viewpoint>,
    /// Render settings saved with the scene (`None`: the renderer's, untouched).
    pub render_settings: Option<crate::RenderSettingsDef>,
    /// Render handles of despawned entities, released by the next sync.
    pub(crate) pending_removals: Vec<RenderLink>,
}

impl TrackedWorld {
    pub fn new() -> Self {
        Self { next_id: 1, ..Self::default() }
    }

    /// Read access to every component.
    pub fn world(&self) -> &hecs::World {
        &self.world
    }

    pub fn journal(&self) -> &Journal {
        &self.journal
    }

    pub fn len(&self) -> u32 {
        self.world.len()
    }

    pub fn is_empty(&self) -> bool {
        self.world.is_empty()
    }

    pub fn contains(&self, e: hecs::Entity) -> bool {
        self.world.contains(e)
    }

    /// A fresh stable id (never reused within this world).
    pub fn allocate_id(&mut self) -> u64 {
        let id = self.next_id.max(1);
        self.next_id = id + 1;
        id
    }

    pub fn entity(&self, id: u64) -> Option<hecs::Entity> {
        self.by_id.get(&EntityId(id)).copied()
    }

    pub fn id_of(&self, e: hecs::Entity) -> Option<u64> {
        self.world.get::<&EntityId>(e).ok().map(|id| id.0)
    }

    pub fn get<T: hecs::Component + Clone>(&self, e: hecs::Entity) -> Option<T> {
        self.world.get::<&T>(e).ok().map(|c| (*c).clone())
    }

    pub fn name(&self, e: hecs::Entity) -> String {
        self.world.get::<&Name>(e).map(|n| n.0.clone()).unwrap_or_default()
    }

    pub fn parent(&self, e: hecs::Entity) -> Option<hecs::Entity> {
        self.world.get::<&Parent>(e).ok().map(|p| p.0)
    }

    pub fn children(&self, e: hecs::Entity) -> Vec<hecs::Entity> {
        self.world.get::<&Children>(e).map(|c| c.0.clone()).unwrap_or_default()
    }

    /// Root entities ordered by stable id.
    pub fn roots(&self) -> Vec<hecs::Entity> {
        let mut roots: Vec<(u64, hecs::Entity)> = self
            .world
            .query::<(&EntityId, Option<&Parent>)>()
            .iter()
            .filter(|(_, (_, p))| p.is_none())
            .map(|(e, (id, _))| (id.0, e))
            .collect();
        roots.sort_unstable();
        roots.into_iter().map(|(_, e)| e).collect()
    }

    /// Entities in hierarchy order: each root then its subtree depth first.
    pub fn hierarchy_order(&self) -> Vec<hecs::Entity> {
        let mut out = Vec::with_capacity(self.world.len() as usize);
        let mut stack: Vec<hecs::Entity> = self.roots().into_iter().rev().collect();
        while let Some(e) = stack.pop() {
            out.push(e);
            stack.extend(self.children(e).into_iter().rev());
        }
        out
    }

    /// The entity's world transform as last propagated (identity before the first sync).
    pub fn global_transform(&self, e: hecs::Entity) -> Mat4 {
        self.world.get::<&GlobalTransform>(e).map_or(Mat4::IDENTITY, |g| g.0)
    }

    /// World transform computed now from the local transforms up the hierarchy.
    pub fn compute_world_transform(&self, e: hecs::Entity) -> Mat4 {
        let mut m = Mat4::IDENTITY;
        let mut cursor = Some(e);
        let mut guard = 0;
        while let Some(c) = cursor {
            let local = self.world.get::<&Transform>(c).map_or(Mat4::IDENTITY, |t| t.matrix());
            m = local * m;
            cursor = self.parent(c);
            guard += 1;
            if guard > 100_000 {
                break;
            }
        }
        m
    }

    // ----- tracked writes -------------------------------------------------------------

    fn record(&mut self, e: hecs::Entity, kind: ChangeKind) {
        self.journal.record(e, kind);
    }

    /// Journals every entity as spawned and every material as changed, so the next sync
    /// builds the whole world into a renderer that has never seen it (one made after many
    /// edits: the editor creates its renderer on first need). Call it only for a fresh
    /// renderer and a fresh [`crate::SyncSystem`].
    pub fn journal_everything(&mut self) {
        let entities: Vec<hecs::Entity> = self.world.iter().map(|e| e.entity()).collect();
        for e in entities {
            self.record(e, ChangeKind::SPAWNED);
        }
        let keys: Vec<String> = self.materials.keys().cloned().collect();
        for key in keys {
            self.journal.record_material(&key);
        }
    }

    fn exists(&self, e: hecs::Entity) -> Result<(), WorldError> {
        if self.world.contains(e) { Ok(()) } else { Err(WorldError::NoSuchEntity(e)) }
    }

    /// Spawns an entity from a record (its `parent` id must exist already, or be `None`).
    pub fn spawn_record(&mut self, record: &EntityRecord) -> Result<hecs::Entity, WorldError> {
        if record.id == 0 || record.id > crate::records::MAX_ENTITY_ID {
            return Err(WorldError::IdOutOfRange(record.id));
        }
        if self.by_id.contains_key(&EntityId(record.id)) {
            return Err(WorldError::DuplicateId(record.id));
        }
        let parent = match record.parent {
            Some(pid) => Some(self.entity(pid).ok_or(WorldError::NoSuchId(pid))?),
            None => None,
        };
        let mut builder = hecs::EntityBuilder::new();
        builder.add(EntityId(record.id));
        builder.add(Name(record.name.clone()));
        builder.add(record.transform());
        builder.add(MovabilityComponent(record.movability.into()));
        builder.add(Groups(record.groups));
        builder.add(Visible(record.visible));
        builder.add(RenderLink::default());
        if let Some(mesh) = &record.mesh {
            builder.add(MeshRef(mesh.clone()));
            builder.add(MaterialRef(record.materials.clone()));
        }
        if let Some(light) = &record.light {
            builder.add(Light::from(light));
        }
        if let Some(camera) = &record.camera {
            builder.add(CameraComponent::from(camera));
        }
        if let (Some(_), Some(variants)) = (&record.mesh, &record.material_variants) {
            builder.add(variants.clone());
        }
        let e = self.world.spawn(builder.build());
        self.by_id.insert(EntityId(record.id), e);
        self.next_id = self.next_id.max(record.id + 1);
        self.record(e, ChangeKind::SPAWNED);
        if let Some(p) = parent {
            self.link_child(p, e, None);
        }
        Ok(e)
    }

    /// Spawns a new entity with a fresh id; returns it.
    pub fn spawn(&mut self, mut record: EntityRecord) -> Result<hecs::Entity, WorldError> {
        record.id = self.allocate_id();
        self.spawn_record(&record)
    }

    /// The record of an entity (for saving, undo and duplication).
    pub fn record_of(&self, e: hecs::Entity) -> Option<EntityRecord> {
        let id = self.id_of(e)?;
        let mut r = EntityRecord::named(id, &self.name(e));
        r.parent = self.parent(e).and_then(|p| self.id_of(p));
        if let Some(t) = self.get::<Transform>(e) {
            r.set_transform(&t);
        }
        r.mesh = self.get::<MeshRef>(e).map(|m| m.0);
        r.materials = self.get::<MaterialRef>(e).map(|m| m.0).unwrap_or_default();
        r.light = self.get::<Light>(e).map(|l| (&l).into());
        r.camera = self.get::<CameraComponent>(e).map(|c| (&c).into());
        r.material_variants = self.get::<MaterialVariants>(e);
        r.movability = self.get::<MovabilityComponent>(e).map(|m| m.0.into()).unwrap_or_default();
        r.groups = self.get::<Groups>(e).map_or(0, |g| g.0);
        r.visible = self.get::<Visible>(e).is_none_or(|v| v.0);
        Some(r)
    }

    /// Records of an entity and its whole subtree, parents first.
    pub fn subtree_records(&self, e: hecs::Entity) -> Vec<EntityRecord> {
        self.subtree(e).into_iter().filter_map(|x| self.record_of(x)).collect()
    }

    /// The entity and its descendants, parents first.
    pub fn subtree(&self, e: hecs::Entity) -> Vec<hecs::Entity> {
        let mut out = Vec::new();
        let mut stack = vec![e];
        while let Some(x) = stack.pop() {
            if !self.world.contains(x) {
                continue;
            }
            out.push(x);
            stack.extend(self.children(x).into_iter().rev());
        }
        out
    }

    /// Despawns an entity and its descendants (documented choice: children go with their
    /// parent; the editor's delete keeps their records for undo). Returns what was removed.
    pub fn despawn_recursive(&mut self, e: hecs::Entity) -> Result<Vec<EntityRecord>, WorldError> {
        self.exists(e)?;
        let records = self.subtree_records(e);
        if let Some(p) = self.parent(e) {
            self.unlink_child(p, e);
        }
        for x in self.subtree(e).into_iter().rev() {
            // The sync system still needs the render handles: it reads them from the event.
            let link = self.get::<RenderLink>(x).unwrap_or_default();
            if let Some(id) = self.id_of(x) {
                self.by_id.remove(&EntityId(id));
            }
            let _ = self.world.despawn(x);
            self.journal.record(x, ChangeKind::DESPAWNED);
            self.pending_removals.push(link);
        }
        Ok(records)
    }

    fn link_child(&mut self, parent: hecs::Entity, child: hecs::Entity, index: Option<usize>) {
        let _ = self.world.insert_one(child, Parent(parent));
        let mut children = self.children(parent);
        let at = index.unwrap_or(children.len()).min(children.len());
        children.insert(at, child);
        let _ = self.world.insert_one(parent, Children(children));
    }

    fn unlink_child(&mut self, parent: hecs::Entity, child: hecs::Entity) {
        let mut children = self.children(parent);
        children.retain(|c| *c != child);
        let _ = self.world.insert_one(parent, Children(children));
        let _ = self.world.remove_one::<Parent>(child);
    }

    fn is_ancestor(&self, ancestor: hecs::Entity, e: hecs::Entity) -> bool {
        let mut cursor = Some(e);
        while let Some(c) = cursor {
            if c == ancestor {
                return true;
            }
            cursor = self.parent(c);
        }
        false
    }

    /// Moves `e` under `new_parent` (or to the root) at `index` among its siblings. With
    /// `keep_world` the local transform is recomputed so the world transform stays put.
    pub fn set_parent(
        &mut self,
        e: hecs::Entity,
        new_parent: Option<hecs::Entity>,
        index: Option<usize>,
        keep_world: bool,
    ) -> Result<(), WorldError> {
        self.exists(e)?;
        if let Some(p) = new_parent {
            self.exists(p)?;
            if self.is_ancestor(e, p) {
                return Err(WorldError::Cycle);
            }
        }
        let world_before = self.compute_world_transform(e);
        if let Some(old) = self.parent(e) {
            self.unlink_child(old, e);
        }
        if let Some(p) = new_parent {
            self.link_child(p, e, index);
        }
        if keep_world {
            let parent_world = new_parent.map_or(Mat4::IDENTITY, |p| self.compute_world_transform(p));
            let local = parent_world.inverse() * world_before;
            let _ = self.world.insert_one(e, Transform::from_matrix(local));
        }
        self.record(e, ChangeKind::PARENT | ChangeKind::TRANSFORM);
        Ok(())
    }

    fn set_component<T: hecs::Component>(
        &mut self,
        e: hecs::Entity,
        value: T,
        kind: ChangeKind,
    ) -> Result<(), WorldError> {
        self.exists(e)?;
        self.write(e, value);
        self.record(e, kind);
        Ok(())
    }

    pub fn set_name(&mut self, e: hecs::Entity, name: &str) -> Result<(), WorldError> {
        self.set_component(e, Name(name.to_owned()), ChangeKind::NAME)
    }

    pub fn set_transform(&mut self, e: hecs::Entity, t: Transform) -> Result<(), WorldError> {
        self.set_component(e, t, ChangeKind::TRANSFORM)
    }

    /// Sets (or with `None` removes) the mesh and its per-section materials.
    pub fn set_mesh(&mut self, e: hecs::Entity, mesh: Option<(AssetRef, Vec<String>)>) -> Result<(), WorldError> {
        self.exists(e)?;
        match mesh {
            Some((m, materials)) => {
                let _ = self.world.insert(e, (MeshRef(m), MaterialRef(materials)));
            }
            None => {
                let _ = self.world.remove::<(MeshRef, MaterialRef)>(e);
            }
        }
        self.record(e, ChangeKind::MESH | ChangeKind::MATERIAL);
        Ok(())
    }

    pub fn set_materials(&mut self, e: hecs::Entity, materials: Vec<String>) -> Result<(), WorldError> {
        self.set_component(e, MaterialRef(materials), ChangeKind::MATERIAL)
    }

    pub fn set_light(&mut self, e: hecs::Entity, light: Option<Light>) -> Result<(), WorldError> {
        self.exists(e)?;
        match light {
            Some(l) => {
                let _ = self.world.insert_one(e, l);
            }
            None => {
                let _ = self.world.remove_one::<Light>(e);
            }
        }
        self.record(e, ChangeKind::LIGHT);
        Ok(())
    }

    pub fn set_camera(&mut self, e: hecs::Entity, camera: Option<CameraComponent>) -> Result<(), WorldError> {
        self.exists(e)?;
        match camera {
            Some(c) => {
                let _ = self.world.insert_one(e, c);
            }
            None => {
                let _ = self.world.remove_one::<CameraComponent>(e);
            }
        }
        self.record(e, ChangeKind::CAMERA);
        Ok(())
    }

    pub fn set_movability(&mut self, e: hecs::Entity, m: renderer::Movability) -> Result<(), WorldError> {
        self.set_component(e, MovabilityComponent(m), ChangeKind::MOVABILITY)
    }

    pub fn set_groups(&mut self, e: hecs::Entity, groups: u64) -> Result<(), WorldError> {
        self.set_component(e, Groups(groups), ChangeKind::GROUPS)
    }

    pub fn set_visible(&mut self, e: hecs::Entity, visible: bool) -> Result<(), WorldError> {
        self.set_component(e, Visible(visible), ChangeKind::VISIBLE)
    }

    pub(crate) fn set_render_link(&mut self, e: hecs::Entity, link: RenderLink) {
        self.write(e, link);
    }

    /// Write access for the sync system, which writes only what it owns and never journals:
    /// `GlobalTransform` (derived from the local transforms) and `RenderLink`.
    pub(crate) fn world_mut(&mut self) -> &mut hecs::World {
        &mut self.world
    }

    /// Overwrites a component in place when the entity has it (cheap), else inserts it
    /// (an archetype move).
    fn write<T: hecs::Component>(&mut self, e: hecs::Entity, value: T) {
        if let Ok(mut slot) = self.world.get::<&mut T>(e) {
            *slot = value;
            return;
        }
        let _ = self.world.insert_one(e, value);
    }

    // ----- materials ------------------------------------------------------------------

    pub fn materials(&self) -> &BTreeMap<String, MaterialDef> {
        &self.materials
    }

    pub fn material(&self, key: &str) -> Option<&MaterialDef> {
        self.materials.get(key)
    }

    /// Adds or replaces a material; every entity using the key sees it next sync.
    pub fn set_material(&mut self, key: &str, def: MaterialDef) {
        self.materials.insert(key.to_owned(), def);
        self.journal.record_material(key);
    }

    /// Removes a material from the table (entities still naming it fall back to the default).
    pub fn remove_material(&mut self, key: &str) -> Option<MaterialDef> {
        let old = self.materials.remove(key);
        self.journal.record_material(key);
        old
    }

    /// Applies every component of `record` to the existing entity with its id, including the
    /// parent (the local transform is taken as is). Used by undo/redo.
    pub fn restore_record(
        &mut self,
        record: &EntityRecord,
        sibling_index: Option<usize>,
    ) -> Result<hecs::Entity, WorldError> {
        let e = self.entity(record.id).ok_or(WorldError::NoSuchId(record.id))?;
        let parent = match record.parent {
            Some(pid) => Some(self.entity(pid).ok_or(WorldError::NoSuchId(pid))?),
            None => None,
        };
        if self.parent(e) != parent || sibling_index.is_some() {
            self.set_parent(e, parent, sibling_index, false)?;
        }
        self.set_name(e, &record.name)?;
        self.set_transform(e, record.transform())?;
        let mesh = record.mesh.clone().map(|m| (m, record.materials.clone()));
        if self.get::<MeshRef>(e).map(|m| m.0) != record.mesh
            || self.get::<MaterialRef>(e).map(|m| m.0).unwrap_or_default() != record.materials
        {
            self.set_mesh(e, mesh)?;
        }
        let light = record.light.as_ref().map(Light::from);
        if self.get::<Light>(e) != light {
            self.set_light(e, light)?;
        }
        let camera = record.camera.as_ref().map(CameraComponent::from);
        if self.get::<CameraComponent>(e) != camera {
            self.set_camera(e, camera)?;
        }
        if self.get::<MovabilityComponent>(e).map(|m| m.0) != Some(record.movability.into()) {
            self.set_movability(e, record.movability.into())?;
        }
        if self.get::<Groups>(e).map(|g| g.0) != Some(record.groups) {
            self.set_groups(e, record.groups)?;
        }
        if self.get::<Visible>(e).map(|v| v.0) != Some(record.visible) {
            self.set_visible(e, record.visible)?;
        }
        // The variants' sets only name materials; the renderer sees the one in use (above).
        if self.get::<MaterialVariants>(e) != record.material_variants {
            let _ = self.world.remove_one::<MaterialVariants>(e);
            if let (Some(_), Some(variants)) = (&record.mesh, &record.material_variants) {
                let _ = self.world.insert_one(e, variants.clone());
            }
        }
        Ok(e)
    }

    /// Index of `e` among its parent's children (roots: `None`).
    pub fn sibling_index(&self, e: hecs::Entity) -> Option<usize> {
        let p = self.parent(e)?;
        self.children(p).iter().position(|c| *c == e)
    }

    /// A key not used yet, derived from `base`.
    pub fn unique_material_key(&self, base: &str) -> String {
        if !self.materials.contains_key(base) {
            return base.to_owned();
        }
        (2..).map(|i| format!("{base} {i}")).find(|k| !self.materials.contains_key(k)).unwrap_or_default()
    }

    // ----- groups -------------------------------------------------------------------

    pub fn hidden_groups(&self) -> u64 {
        self.hidden_groups
    }

    /// Hides exactly the groups in `mask` (one renderer uniform, no per-entity work).
    pub fn set_hidden_groups(&mut self, mask: u64) {
        self.hidden_groups = mask;
    }

    pub fn solo_groups(&self) -> u64 {
        self.solo_groups
    }

    /// Solos the groups in `mask` (0: none): while set, exactly their members are drawn and the
    /// hidden mask is kept for when the solo ends (one renderer uniform, no per-entity work).
    pub fn set_solo_groups(&mut self, mask: u64) {
        self.solo_groups = mask;
    }

    /// Whether an entity with group mask `groups` is drawn under the hidden and solo masks.
    pub fn groups_shown(&self, groups: u64) -> bool {
        renderer::scene::groups_shown(groups, self.hidden_groups, self.solo_groups)
    }

    /// Named visibility groups by bit index (0..64); unnamed bits still work as groups.
    pub fn group_defs(&self) -> &BTreeMap<u8, GroupDef> {
        &self.groups
    }

    /// Names, recolours or (with `None`) forgets a group; bits >= 64 are ignored.
    pub fn set_group_def(&mut self, bit: u8, def: Option<GroupDef>) {
        if bit >= 64 {
            return;
        }
        match def {
            Some(d) => {
                self.groups.insert(bit, d);
            }
            None => {
                self.groups.remove(&bit);
            }
        }
    }
}
