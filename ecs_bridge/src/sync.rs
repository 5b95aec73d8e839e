//! The sync system: once a frame it drains the journal, re-propagates world transforms for
//! the changed subtrees only and applies the result to the renderer through handles. Its
//! cost follows the number of changes; a frame without changes does no work at all.
//!
//! Movability: the renderer ignores transform updates of Static and Stationary objects, as
//! designed for play. The editor still lets a user move them: the sync recreates such an
//! object (remove + insert) instead of updating it, which costs one object, not the scene.
//!
//! Release: each removed object's mesh and materials are noted; at the end of the sync those
//! that no object uses any more leave the GPU (materials here, meshes and textures in the
//! [`AssetLibrary`]), so the cost follows what was removed. Deferring to the end keeps an
//! object that is rebuilt (removed and inserted in one sync) from reloading its mesh. An
//! entity that comes back (undo) loads what it needs again on demand.

use std::collections::{HashMap, HashSet};

use glam::{Mat4, Vec3};
use renderer::{
    LightDesc, MaterialDesc, MaterialId, MeshId, Movability, ObjectDesc, ObjectId, Scene, SceneError, TextureId,
};

use crate::assets::{AssetError, AssetLibrary};
use crate::components::{
    Children, EntityId, GlobalTransform, Groups, Light, MaterialRef, MeshRef, MovabilityComponent, Parent, RenderLink,
    Transform, Visible,
};
use crate::journal::ChangeKind;
use crate::world::TrackedWorld;

/// What one sync did.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct SyncReport {
    /// Deduplicated entities that had changes.
    pub changed_entities: usize,
    /// World transforms recomputed (changed subtrees).
    pub transforms_recomputed: usize,
    /// Calls made into the renderer's scene API.
    pub renderer_calls: usize,
    /// Problems met (missing assets...), each also logged once.
    pub errors: Vec<String>,
}

impl SyncReport {
    pub fn did_work(&self) -> bool {
        self.changed_entities > 0 || self.renderer_calls > 0 || self.transforms_recomputed > 0
    }
}

/// Renderer-side state of the bridge: material handles by key.
#[derive(Default)]
pub struct SyncSystem {
    materials: HashMap<String, MaterialId>,
    /// The key of each renderer material this system created (to release it by handle).
    material_keys: HashMap<MaterialId, String>,
    /// What may have lost its last user in this sync (released at its end).
    unused: Unused,
    /// The (hidden, solo) group masks last given to the renderer.
    hidden_applied: Option<(u64, u64)>,
    /// Syncs that found nothing to do.
    pub idle_frames: u64,
    reported: HashSet<String>,
    scratch: Scratch,
}

/// Renderer resources that may have lost their last user during a sync.
#[derive(Default)]
struct Unused {
    meshes: Vec<MeshId>,
    materials: Vec<MaterialId>,
    textures: Vec<TextureId>,
}

/// Marks an entity index with no entry in [`Scratch::work`].
const NO_WORK: u32 = u32::MAX;

/// Everything the sync reads or writes of an entity, fetched through one hecs view: after the
/// view is built (once per sync, per archetype) each entity costs one array lookup.
type SyncQuery<'a> = (
    Option<&'a EntityId>,
    Option<&'a Parent>,
    Option<&'a Transform>,
    Option<&'a mut GlobalTransform>,
    Option<&'a Children>,
    Option<&'a RenderLink>,
    Option<&'a Visible>,
    Option<&'a MovabilityComponent>,
    Option<&'a Groups>,
    Option<&'a Light>,
);

/// One entity's row of [`SyncQuery`].
type SyncItem<'a> = <SyncQuery<'a> as hecs::Query>::Item<'a>;

/// What the sync applies for one entity: its changes and the components it needs.
#[derive(Clone, Copy, Debug)]
struct Work {
    entity: hecs::Entity,
    kind: ChangeKind,
    /// Its world transform was recomputed in this sync.
    propagated: bool,
    id: Option<u64>,
    link: RenderLink,
    global: Mat4,
    visible: bool,
    movability: Movability,
    groups: u64,
    has_light: bool,
}

/// Buffers kept between syncs so that a frame allocates nothing and hashes nothing: the
/// entities to apply are deduplicated through a table indexed by entity index (only live
/// entities enter it, and live entities have distinct indices).
#[derive(Default)]
struct Scratch {
    changes: Vec<(hecs::Entity, ChangeKind)>,
    work: Vec<Work>,
    work_by_index: Vec<u32>,
    stack: Vec<(hecs::Entity, Mat4)>,
    /// World transforms of entities that have no `GlobalTransform` component yet.
    missing_globals: Vec<(hecs::Entity, Mat4)>,
}

/// Changes that only move an entity (a renamed entity's renderer state is unaffected).
const MOVE_ONLY: ChangeKind = ChangeKind(ChangeKind::TRANSFORM.0 | ChangeKind::PARENT.0 | ChangeKind::NAME.0);

/// Marks an entity index whose entity was moved and applied already (not in `work`).
const APPLIED: u32 = u32::MAX - 1;

/// Where an entity index stands in this sync.
enum Seen {
    No,
    Applied,
    Work(usize),
}

impl Scratch {
    fn seen(&self, e: hecs::Entity) -> Seen {
        match self.work_by_index.get(e.id() as usize).copied().unwrap_or(NO_WORK) {
            NO_WORK => Seen::No,
            APPLIED => Seen::Applied,
            w => Seen::Work(w as usize),
        }
    }

    fn mark(&mut self, e: hecs::Entity, value: u32) {
        let index = e.id() as usize;
        if index >= self.work_by_index.len() {
            self.work_by_index.resize((index + 1).next_power_of_two(), NO_WORK);
        }
        self.work_by_index[index] = value;
    }

    /// Adds `e` to `work` with the components read from `item`; returns its position.
    fn add(&mut self, e: hecs::Entity, item: &SyncItem<'_>) -> usize {
        let (id, _, _, global, _, link, visible, movability, groups, light) = item;
        self.work.push(Work {
            entity: e,
            kind: ChangeKind::default(),
            propagated: false,
            id: id.map(|i| i.0),
            link: link.copied().unwrap_or_default(),
            global: global.as_ref().map_or(Mat4::IDENTITY, |g| g.0),
            visible: visible.is_none_or(|v| v.0),
            movability: movability.map_or(Movability::Movable, |m| m.0),
            groups: groups.map_or(0, |g| g.0),
            has_light: light.is_some(),
        });
        self.mark(e, (self.work.len() - 1) as u32);
        self.work.len() - 1
    }

    /// Forgets the entities of this sync (costs one store per entity, not per world).
    fn reset(&mut self) {
        let entities = self.work.iter().map(|w| w.entity).chain(self.changes.iter().map(|c| c.0));
        for e in entities {
            if let Some(slot) = self.work_by_index.get_mut(e.id() as usize) {
                *slot = NO_WORK;
            }
        }
        // Keep the buffers for the next frame, but not the peak of a one-off (loading 10M
        // objects must not leave gigabytes of scratch behind).
        let keep = |used: usize| (used * 2).max(1 << 16);
        let (work_used, changes_used) = (self.work.len(), self.changes.len());
        self.work.clear();
        self.changes.clear();
        if self.work.capacity() > 2 * keep(work_used) {
            self.work.shrink_to(keep(work_used));
        }
        if self.changes.capacity() > 2 * keep(changes_used) {
            self.changes.shrink_to(keep(changes_used));
        }
    }

    /// Finds every entity to apply and recomputes world transforms over changed subtrees,
    /// each entity once, with one lookup per entity. Returns the number of world transforms
    /// recomputed.
    ///
    /// The common case, a Movable object without children or light that only moved, is
    /// applied to the renderer right here, while its components are in cache: the renderer
    /// call is the same in any order, so it needs no place in the sorted `work`.
    fn propagate(&mut self, world: &mut hecs::World, scene: &mut Scene, report: &mut SyncReport) {
        let mut view = world.view_mut::<SyncQuery<'_>>();
        let changes = std::mem::take(&mut self.changes);
        for &(e, kind) in &changes {
            let moved = kind.intersects(ChangeKind::TRANSFORM | ChangeKind::PARENT | ChangeKind::SPAWNED);
            let (w, parent) = match self.seen(e) {
                // Another entity with the same index is live, so this one is not.
                Seen::Work(w) if self.work[w].entity != e => continue,
                Seen::Applied => continue,
                Seen::Work(w) => (w, None),
                Seen::No => {
                    let Some(item) = view.get_mut(e) else {
                        continue;
                    };
                    let (_, parent, _, _, children, link, _, movability, _, light) = &item;
                    let parent = parent.map(|p| p.0);
                    let leaf = children.is_none_or(|c| c.0.is_empty());
                    let link = link.copied().unwrap_or_default();
                    let plain = movability.is_none_or(|m| m.0 == Movability::Movable) && light.is_none();
                    if moved && !kind.intersects(ChangeKind(!MOVE_ONLY.0)) && leaf && plain && link.light.is_none() {
                        let parent_world = parent.map_or(Mat4::IDENTITY, |p| world_transform(&mut view, p));
                        if let Some(world_from_local) = self.store_world_transform(&mut view, e, parent_world) {
                            if let Some(o) = link.object {
                                let _ = scene.update_object_transform(o, world_from_local);
                                report.renderer_calls += 1;
                            }
                            report.transforms_recomputed += 1;
                            self.mark(e, APPLIED);
                        }
                        continue;
                    }
                    (self.add(e, &item), parent)
                }
            };
            self.work[w].kind |= kind;
            if !moved || self.work[w].propagated {
                continue;
            }
            // An entity seen before (as someone's descendant) is looked up again for its parent.
            let parent = parent.or_else(|| view.get_mut(e).and_then(|item| item.1.map(|p| p.0)));
            let parent_world = parent.map(|p| world_transform(&mut view, p));
            self.stack.push((e, parent_world.unwrap_or(Mat4::IDENTITY)));
            while let Some((x, parent_world)) = self.stack.pop() {
                let existing = match self.seen(x) {
                    Seen::Applied => continue,
                    Seen::Work(w) if self.work[w].propagated => continue,
                    Seen::Work(w) => Some(w),
                    Seen::No => None,
                };
                if existing.is_none() {
                    let Some(item) = view.get_mut(x) else {
                        continue;
                    };
                    self.add(x, &item);
                }
                let wx = existing.unwrap_or(self.work.len() - 1);
                let Some(world_from_local) = self.store_world_transform(&mut view, x, parent_world) else {
                    continue;
                };
                let work = &mut self.work[wx];
                work.propagated = true;
                work.kind |= ChangeKind::TRANSFORM;
                work.global = world_from_local;
                report.transforms_recomputed += 1;
            }
        }
        self.changes = changes;
        drop(view);
        for (e, m) in self.missing_globals.drain(..) {
            let _ = world.insert_one(e, GlobalTransform(m));
        }
    }

    /// Computes and stores `e`'s world transform from its parent's and pushes its children
    /// onto the stack; `None` when the entity does not exist.
    fn store_world_transform(
        &mut self,
        view: &mut hecs::View<'_, SyncQuery<'_>>,
        e: hecs::Entity,
        parent_world: Mat4,
    ) -> Option<Mat4> {
        let (_, _, local, global, children, ..) = view.get_mut(e)?;
        let world_from_local = parent_world * local.map_or(Mat4::IDENTITY, Transform::matrix);
        match global {
            Some(g) => g.0 = world_from_local,
            None => self.missing_globals.push((e, world_from_local)),
        }
        if let Some(children) = children {
            self.stack.extend(children.0.iter().map(|&c| (c, world_from_local)));
        }
        Some(world_from_local)
    }
}

/// World transform of `e` computed now from the local transforms up the hierarchy.
fn world_transform(view: &mut hecs::View<'_, SyncQuery<'_>>, e: hecs::Entity) -> Mat4 {
    let mut m = Mat4::IDENTITY;
    let mut cursor = Some(e);
    let mut guard = 0;
    while let Some(c) = cursor {
        let Some((_, parent, local, ..)) = view.get_mut(c) else {
            break;
        };
        m = local.map_or(Mat4::IDENTITY, Transform::matrix) * m;
        cursor = parent.map(|p| p.0);
        guard += 1;
        if guard > 100_000 {
            break;
        }
    }
    m
}

const STRUCTURE: ChangeKind = ChangeKind(
    ChangeKind::SPAWNED.0
        | ChangeKind::MESH.0
        | ChangeKind::MATERIAL.0
        | ChangeKind::VISIBLE.0
        | ChangeKind::MOVABILITY.0,
);

impl SyncSystem {
    pub fn new() -> Self {
        Self::default()
    }

    fn error(&mut self, report: &mut SyncReport, message: String) {
        self.problem(report, log::Level::Warn, message);
    }

    /// Logs a problem once (a refusal at a device limit as an error: the editor raises a
    /// toast for it) and adds it to the report.
    fn problem(&mut self, report: &mut SyncReport, level: log::Level, message: String) {
        if self.reported.insert(message.clone()) {
            log::log!(level, "{message}");
        }
        report.errors.push(message);
    }

    /// Removes an object, noting its mesh and materials for release at the end of the sync.
    fn remove_object(&mut self, scene: &mut Scene, object: ObjectId) {
        if let Ok((mesh, materials)) = scene.object_uses(object) {
            self.unused.meshes.push(mesh);
            self.unused.materials.extend_from_slice(materials);
        }
        let _ = scene.remove_object(object);
    }

    /// Releases what this sync left without users: materials here (noting their textures),
    /// then meshes and textures in the library.
    fn release_unused(&mut self, scene: &mut Scene, assets: &mut AssetLibrary) {
        let mut unused = std::mem::take(&mut self.unused);
        for id in unused.materials.drain(..) {
            match scene.material_users(id) {
                Ok(0) => {}
                Ok(_) => continue,
                // Removed already (listed twice, or by someone else).
                Err(_) => {
                    self.material_keys.remove(&id);
                    continue;
                }
            }
            let Some(key) = self.material_keys.remove(&id) else {
                continue;
            };
            if self.materials.get(&key) == Some(&id) {
                self.materials.remove(&key);
            }
            if let Ok(desc) = scene.material(id) {
                unused.textures.extend(desc.textures());
            }
            let _ = scene.remove_material(id);
        }
        if !unused.meshes.is_empty() || !unused.textures.is_empty() {
            assets.release_unused(scene, unused.meshes.drain(..), unused.textures.drain(..));
        }
        self.unused = unused;
    }

    /// The renderer material for a key, created (with its textures) on first use. A key the
    /// table does not hold gets the default material's parameters, kept under its key: the
    /// section keeps its place, and the key's later arrival in the table updates it in place.
    fn material(
        &mut self,
        key: &str,
        world: &TrackedWorld,
        scene: &mut Scene,
        assets: &mut AssetLibrary,
        report: &mut SyncReport,
    ) -> Option<MaterialId> {
        if let Some(id) = self.materials.get(key) {
            return Some(*id);
        }
        if world.material(key).is_none() {
            self.error(
                report,
                format!("material '{key}' is not in the scene's material table; drawn with the default"),
            );
        }
        let desc = self.material_desc(key, world, scene, assets, report);
        let textures: Vec<TextureId> = desc.textures().collect();
        report.renderer_calls += 1;
        match scene.insert_material(desc) {
            Ok(id) => {
                self.materials.insert(key.to_owned(), id);
                self.material_keys.insert(id, key.to_owned());
                // Unused until an object takes it (released at the end of the sync if none does).
                self.unused.materials.push(id);
                Some(id)
            }
            Err(e) => {
                let level = if matches!(e, SceneError::Limit(_)) { log::Level::Error } else { log::Level::Warn };
                self.problem(report, level, format!("material '{key}': {e}"));
                self.unused.textures.extend(textures);
                None
            }
        }
    }

    /// What the renderer draws for a material key: the table's definition with its textures
    /// resolved, or the default material when the table has no such key.
    fn material_desc(
        &mut self,
        key: &str,
        world: &TrackedWorld,
        scene: &mut Scene,
        assets: &mut AssetLibrary,
        report: &mut SyncReport,
    ) -> MaterialDesc {
        let Some(def) = world.material(key) else {
            return MaterialDesc::default();
        };
        let mut failures = Vec::new();
        let desc = def.to_desc(|asset| assets.texture(asset, scene).map_err(|e| failures.push(e)).ok());
        self.texture_failures(report, failures);
        desc
    }

    /// Reports textures a material goes without (it draws with the slot's default instead).
    fn texture_failures(&mut self, report: &mut SyncReport, failures: Vec<AssetError>) {
        for failure in failures {
            let level = match failure {
                AssetError::Refused { .. } => log::Level::Error,
                AssetError::Unavailable { .. } => log::Level::Warn,
            };
            self.problem(report, level, failure.to_string());
        }
    }

    /// Applies every change since the last sync.
    pub fn sync(&mut self, world: &mut TrackedWorld, scene: &mut Scene, assets: &mut AssetLibrary) -> SyncReport {
        let mut report = SyncReport::default();
        let masks = (world.hidden_groups(), world.solo_groups());
        if self.hidden_applied != Some(masks) {
            scene.set_hidden_groups(masks.0);
            scene.set_solo_groups(masks.1);
            self.hidden_applied = Some(masks);
            report.renderer_calls += 1;
        }
        if world.journal.is_empty() && world.pending_removals.is_empty() {
            self.idle_frames += u64::from(!report.did_work());
            return report;
        }
        let mut scratch = std::mem::take(&mut self.scratch);
        let changed_materials = world.journal.drain_into(&mut scratch.changes);
        report.changed_entities = scratch.changes.len();

        for link in std::mem::take(&mut world.pending_removals) {
            if let Some(o) = link.object {
                self.remove_object(scene, o);
                report.renderer_calls += 1;
            }
            if let Some(l) = link.light {
                let _ = scene.remove_light(l);
                report.renderer_calls += 1;
            }
        }

        for key in changed_materials {
            if let Some(&id) = self.materials.get(&key) {
                // A key that left the table falls back to the default material (as
                // `TrackedWorld::remove_material` promises) and comes back with it.
                let desc = self.material_desc(&key, world, scene, assets, &mut report);
                // The textures it used before may have lost their last user.
                if let Ok(old) = scene.material(id) {
                    self.unused.textures.extend(old.textures());
                }
                self.unused.textures.extend(desc.textures());
                if let Err(e) = scene.set_material(id, desc) {
                    self.error(&mut report, format!("material '{key}': {e}"));
                }
                report.renderer_calls += 1;
            }
        }

        // Propagate world transforms over changed subtrees, then apply in stable-id order
        // (so renderer slots are assigned deterministically; usually it is sorted already).
        scratch.propagate(world.world_mut(), scene, &mut report);
        if !scratch.work.is_sorted_by_key(|w| w.id) {
            scratch.work.sort_by_key(|w| w.id);
        }
        for w in &scratch.work {
            self.apply_entity(w, world, scene, assets, &mut report);
        }
        scratch.reset();
        self.scratch = scratch;
        self.release_unused(scene, assets);
        report
    }

    fn apply_entity(
        &mut self,
        work: &Work,
        world: &mut TrackedWorld,
        scene: &mut Scene,
        assets: &mut AssetLibrary,
        report: &mut SyncReport,
    ) {
        let Work { entity: e, kind, id: entity_id, mut link, global, visible, movability, groups, has_light, .. } =
            *work;
        let link_before = link;

        // Objects. (The mesh reference is cloned only when the object is rebuilt.)
        let rebuild_object =
            kind.intersects(STRUCTURE) || (kind.contains(ChangeKind::TRANSFORM) && movability != Movability::Movable);
        if rebuild_object {
            let mesh = world.get::<MeshRef>(e);
            if let Some(o) = link.object.take() {
                self.remove_object(scene, o);
                report.renderer_calls += 1;
            }
            if let (Some(mesh), true) = (mesh, visible) {
                match assets.mesh(&mesh.0, scene) {
                    Ok((mesh_id, sections)) => {
                        let keys = world.get::<MaterialRef>(e).unwrap_or_default().0;
                        let materials: Vec<MaterialId> = (0..sections.max(1))
                            .filter_map(|i| keys.get(i).or(keys.last()))
                            .filter_map(|k| self.material(k, world, scene, assets, report))
                            .collect();
                        report.renderer_calls += 1;
                        match scene.insert_object(ObjectDesc {
                            mesh: mesh_id,
                            materials,
                            world_from_local: global,
                            movability,
                            groups,
                        }) {
                            Ok(id) => link.object = Some(id),
                            Err(err) => {
                                // Not drawn; the rest of the scene is unaffected. Its mesh
                                // may have been loaded for it alone (new materials are noted
                                // when created).
                                self.unused.meshes.push(mesh_id);
                                let level = if matches!(err, SceneError::Limit(_)) {
                                    log::Level::Error
                                } else {
                                    log::Level::Warn
                                };
                                self.problem(report, level, format!("{}: {err}", world.name(e)));
                            }
                        }
                    }
                    Err(err) => {
                        let level = if matches!(err, AssetError::Refused { .. }) {
                            log::Level::Error
                        } else {
                            log::Level::Warn
                        };
                        self.problem(report, level, format!("{}: {err}", world.name(e)));
                    }
                }
            }
        } else if let Some(o) = link.object {
            if kind.contains(ChangeKind::TRANSFORM) {
                let _ = scene.update_object_transform(o, global);
                report.renderer_calls += 1;
            }
            if kind.contains(ChangeKind::GROUPS) {
                let _ = scene.set_object_groups(o, groups);
                report.renderer_calls += 1;
            }
        }

        // Lights.
        if kind.intersects(STRUCTURE | ChangeKind::LIGHT | ChangeKind::TRANSFORM | ChangeKind::GROUPS) {
            let light = if has_light && visible { world.get::<Light>(e) } else { None };
            match (light, link.light) {
                (Some(l), Some(id)) if movability == Movability::Movable => {
                    let _ = scene.set_light(id, light_desc(&l, global, groups, entity_id));
                    report.renderer_calls += 1;
                }
                (Some(l), existing) => {
                    if let Some(id) = existing {
                        let _ = scene.remove_light(id);
                    }
                    link.light = Some(scene.insert_light(light_desc(&l, global, groups, entity_id), movability));
                    report.renderer_calls += 1;
                }
                (None, Some(id)) => {
                    let _ = scene.remove_light(id);
                    link.light = None;
                    report.renderer_calls += 1;
                }
                (None, None) => {}
            }
        }
        if link != link_before {
            world.set_render_link(e, link);
        }
    }
}

/// The renderer's light for an entity; its stable id is the light's `stable_key`, so the sun
/// (the brightest shadow-casting directional light, ties to the lower key) stays the same
/// light when an edit re-creates it.
fn light_desc(light: &Light, world_from_local: Mat4, groups: u64, id: Option<u64>) -> LightDesc {
    LightDesc {
        kind: light.kind,
        color: light.color,
        position: world_from_local.transform_point3(Vec3::ZERO),
        direction: world_from_local.transform_vector3(Vec3::NEG_Z).normalize_or(Vec3::NEG_Y),
        casts_shadows: light.casts_shadows,
        groups,
        stable_key: id.unwrap_or(u64::MAX),
    }
}
