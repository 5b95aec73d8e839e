//! The sync system: once a frame it drains the journal, re-propagates world transforms for
//! the changed subtrees only and applies the result to the renderer through handles. Its
//! cost follows the number of changes; a frame without changes does no work at all.
//!
//! Movability: the renderer ignores transform updates of Static and Stationary objects, as
//! designed for play. The editor still lets a user move them: the sync recreates such an
//! object (remove + insert) instead of updating it, which costs one object, not the scene.

use std::collections::{HashMap, HashSet};

use glam::{Mat4, Vec3};
use renderer::{LightDesc, MaterialId, Movability, ObjectDesc, Scene};

use crate::assets::AssetLibrary;
use crate::components::{
    GlobalTransform, Groups, Light, MaterialRef, MeshRef, MovabilityComponent, RenderLink, Transform, Visible,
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
    hidden_applied: Option<u64>,
    /// Syncs that found nothing to do.
    pub idle_frames: u64,
    reported: HashSet<String>,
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
        if self.reported.insert(message.clone()) {
            log::warn!("{message}");
        }
        report.errors.push(message);
    }

    /// The renderer material for a key, created (with its textures) on first use.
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
        let Some(def) = world.material(key) else {
            self.error(report, format!("material '{key}' is not in the scene's material table"));
            return None;
        };
        let mut failures = Vec::new();
        let desc = def.to_desc(|asset| match assets.texture(asset, scene) {
            Ok(id) => Some(id),
            Err(e) => {
                failures.push(e.to_string());
                None
            }
        });
        for f in failures {
            self.error(report, f);
        }
        report.renderer_calls += 1;
        match scene.insert_material(desc) {
            Ok(id) => {
                self.materials.insert(key.to_owned(), id);
                Some(id)
            }
            Err(e) => {
                self.error(report, format!("material '{key}': {e}"));
                None
            }
        }
    }

    /// Applies every change since the last sync.
    pub fn sync(&mut self, world: &mut TrackedWorld, scene: &mut Scene, assets: &mut AssetLibrary) -> SyncReport {
        let mut report = SyncReport::default();
        if self.hidden_applied != Some(world.hidden_groups()) {
            scene.set_hidden_groups(world.hidden_groups());
            self.hidden_applied = Some(world.hidden_groups());
            report.renderer_calls += 1;
        }
        if world.journal.is_empty() && world.pending_removals.is_empty() {
            self.idle_frames += u64::from(!report.did_work());
            return report;
        }
        let (changes, changed_materials) = world.journal.drain();
        report.changed_entities = changes.len();

        for link in std::mem::take(&mut world.pending_removals) {
            if let Some(o) = link.object {
                let _ = scene.remove_object(o);
                report.renderer_calls += 1;
            }
            if let Some(l) = link.light {
                let _ = scene.remove_light(l);
                report.renderer_calls += 1;
            }
        }

        for key in changed_materials {
            if let Some(&id) = self.materials.get(&key) {
                let Some(def) = world.material(&key).cloned() else {
                    continue;
                };
                let mut failures = Vec::new();
                let desc =
                    def.to_desc(|asset| assets.texture(asset, scene).map_err(|e| failures.push(e.to_string())).ok());
                for f in failures {
                    self.error(&mut report, f);
                }
                if let Err(e) = scene.set_material(id, desc) {
                    self.error(&mut report, format!("material '{key}': {e}"));
                }
                report.renderer_calls += 1;
            }
        }

        // Propagate world transforms over changed subtrees, each entity once.
        let mut moved: HashSet<hecs::Entity> = HashSet::with_capacity(changes.len());
        let mut kinds: HashMap<hecs::Entity, ChangeKind> = HashMap::with_capacity(changes.len());
        let mut stack = Vec::new();
        for (e, kind) in &changes {
            if !world.contains(*e) {
                continue;
            }
            kinds.entry(*e).or_default().0 |= kind.0;
            if kind.intersects(ChangeKind::TRANSFORM | ChangeKind::PARENT | ChangeKind::SPAWNED) && !moved.contains(e) {
                let parent_world = world.parent(*e).map_or(Mat4::IDENTITY, |p| world.compute_world_transform(p));
                stack.push((*e, parent_world));
                while let Some((x, parent)) = stack.pop() {
                    if !moved.insert(x) {
                        continue;
                    }
                    kinds.entry(x).or_default().0 |= ChangeKind::TRANSFORM.0;
                    let local = world.get::<Transform>(x).map_or(Mat4::IDENTITY, |t| t.matrix());
                    let global = parent * local;
                    world.set_global_transform(x, global);
                    report.transforms_recomputed += 1;
                    for c in world.children(x) {
                        stack.push((c, global));
                    }
                }
            }
        }

        let mut order: Vec<(hecs::Entity, ChangeKind)> = kinds.into_iter().collect();
        order.sort_by_cached_key(|(e, _)| world.id_of(*e));
        for (e, kind) in order {
            self.apply_entity(e, kind, world, scene, assets, &mut report);
        }
        report
    }

    fn apply_entity(
        &mut self,
        e: hecs::Entity,
        kind: ChangeKind,
        world: &mut TrackedWorld,
        scene: &mut Scene,
        assets: &mut AssetLibrary,
        report: &mut SyncReport,
    ) {
        // One lookup for everything the common case (a moved object) needs.
        let (mut link, global, visible, movability, groups) = {
            let mut query = world.world().query_one::<(
                Option<&RenderLink>,
                Option<&GlobalTransform>,
                Option<&Visible>,
                Option<&MovabilityComponent>,
                Option<&Groups>,
            )>(e);
            match query.as_mut().ok().and_then(|q| q.get()) {
                Some((l, g, v, m, gr)) => (
                    l.copied().unwrap_or_default(),
                    g.map_or(Mat4::IDENTITY, |g| g.0),
                    v.is_none_or(|v| v.0),
                    m.map_or(Movability::Movable, |m| m.0),
                    gr.map_or(1, |g| g.0),
                ),
                None => return,
            }
        };
        let link_before = link;

        // Objects. (The mesh reference is cloned only when the object is rebuilt.)
        let rebuild_object =
            kind.intersects(STRUCTURE) || (kind.contains(ChangeKind::TRANSFORM) && movability != Movability::Movable);
        if rebuild_object {
            let mesh = world.get::<MeshRef>(e);
            if let Some(o) = link.object.take() {
                let _ = scene.remove_object(o);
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
                            Err(err) => self.error(report, format!("{}: {err}", world.name(e))),
                        }
                    }
                    Err(err) => self.error(report, format!("{}: {err}", world.name(e))),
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
            let light = world.get::<Light>(e).filter(|_| visible);
            match (light, link.light) {
                (Some(l), Some(id)) if movability == Movability::Movable => {
                    let _ = scene.set_light(id, light_desc(&l, global, groups));
                    report.renderer_calls += 1;
                }
                (Some(l), existing) => {
                    if let Some(id) = existing {
                        let _ = scene.remove_light(id);
                    }
                    link.light = Some(scene.insert_light(light_desc(&l, global, groups), movability));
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

fn light_desc(light: &Light, world_from_local: Mat4, groups: u64) -> LightDesc {
    LightDesc {
        kind: light.kind,
        color: light.color,
        position: world_from_local.transform_point3(Vec3::ZERO),
        direction: world_from_local.transform_vector3(Vec3::NEG_Z).normalize_or(Vec3::NEG_Y),
        casts_shadows: light.casts_shadows,
        groups,
    }
}
