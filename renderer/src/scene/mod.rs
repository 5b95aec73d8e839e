//! The handle-based scene API and the GPU scene behind it.
//!
//! Everything goes in through [`Scene::insert_actor`] and comes back as a typed, generational
//! handle. Edits write a CPU mirror and mark slots dirty; [`Scene::flush`] uploads only dirty
//! runs, so a frame with no edits uploads zero bytes. Each object becomes one GPU instance per
//! mesh section; instances are grouped into draw buckets (section x double-sidedness) whose
//! visible lists the culling pass fills. A section's topology (triangles, lines, points) picks
//! the draw list its command goes to (`crate::frame::draw_list`); line and point sections use
//! their single-sided bucket only, so each section still has at most one command per view. What does not fit the device's limits
//! ([`SceneLimits`]) is refused with [`SceneError::Limit`]; what is removed frees its pool
//! ranges, table slots and texture layers for the next insert.

mod geometry;
mod limits;
mod table;
mod textures;

use glam::{Mat4, Vec3};

use crate::assets::{
    AlphaMode, LightDesc, LightKind, MaterialDesc, MeshData, TextureData, TextureRef, Topology, WrapMode,
};
use crate::gpu_types::{
    GpuInstance, GpuLight, GpuMaterial, GpuSection, GpuTextureSlot, INACTIVE_SECTION, NO_TEXTURE, PackedVertex,
};
use crate::handles::{
    LightId, LightMarker, MaterialId, MaterialMarker, MeshId, MeshMarker, ObjectId, ObjectMarker, SlotMap, StaleHandle,
    TextureId, TextureMarker,
};
pub use limits::{Limit, LimitExceeded, SceneLimits};
pub use table::FlushReport;
use table::GpuTable;
pub use textures::PORTABLE_ARRAYS;
use textures::TextureStore;

/// How an object or light may change after creation.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Movability {
    /// Never moves or changes; transform updates are warned no-ops.
    Static,
    /// Does not move, but may change other properties (a light's colour and intensity).
    Stationary,
    #[default]
    Movable,
}

/// Something the scene can hold.
#[derive(Clone, Debug)]
#[allow(
    clippy::large_enum_variant,
    reason = "an actor is built for one insert and moved in; none are kept in bulk, so boxing the material only adds an allocation"
)]
pub enum SceneActor {
    Mesh(MeshData),
    Material(MaterialDesc),
    Texture(TextureData),
    Object(ObjectDesc),
    Light(LightDesc, Movability),
}

/// The handle of an inserted actor.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SceneActorId {
    Mesh(MeshId),
    Material(MaterialId),
    Texture(TextureId),
    Object(ObjectId),
    Light(LightId),
}

/// A mesh placed in the world with one material per section.
#[derive(Clone, Debug)]
pub struct ObjectDesc {
    pub mesh: MeshId,
    /// One per mesh section; missing entries use the last given (or the default material).
    pub materials: Vec<MaterialId>,
    pub world_from_local: Mat4,
    pub movability: Movability,
    /// Visibility group mask; hidden when it intersects the scene's hidden mask.
    pub groups: u64,
}

#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    #[error(transparent)]
    Stale(#[from] StaleHandle),
    #[error("invalid {what}: {reason}")]
    Invalid { what: &'static str, reason: String },
    #[error("{what} is still used by {users} object(s)")]
    InUse { what: String, users: u32 },
    #[error("section {section} out of range for a mesh with {sections} section(s)")]
    NoSuchSection { section: usize, sections: usize },
    /// The resource does not fit a device limit; the rest of the scene is unaffected.
    #[error(transparent)]
    Limit(#[from] LimitExceeded),
}

/// GPU memory the scene holds, for statistics and leak tests.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SceneMemory {
    /// Allocated bytes of the scene's buffers: vertex and index pools and the instance,
    /// section, bucket, material and light tables (whole buffers, used or not).
    pub buffer_bytes: u64,
    /// Allocated bytes of material textures (every mip level; portable arrays count all layers).
    pub texture_bytes: u64,
    /// Bytes of the pools in use by meshes (a part of `buffer_bytes`).
    pub pool_used_bytes: u64,
    pub meshes: usize,
    pub textures: usize,
    pub materials: usize,
}

struct MeshRecord {
    label: String,
    sections: Vec<u32>,
    vertices: std::ops::Range<u32>,
    indices: std::ops::Range<u32>,
    local_sphere: (Vec3, f32),
    users: u32,
}

struct MaterialRecord {
    desc: MaterialDesc,
    slot: u32,
    users: u32,
}

struct TextureRecord {
    reference: u32,
    wrap_flags: u32,
    users: u32,
    /// The format the texture is sampled from (a BC format, or RGBA8 where blocks were decoded).
    format: wgpu::TextureFormat,
}

/// The visibility rule of groups (the cull shader's too): with a solo mask, an object is
/// shown exactly when it is in a soloed group; without one, when it is in no hidden group.
pub fn groups_shown(groups: u64, hidden: u64, solo: u64) -> bool {
    if solo == 0 { groups & hidden == 0 } else { groups & solo != 0 }
}

struct ObjectRecord {
    mesh: MeshId,
    /// The mesh's bounding sphere, kept here so that moving an object needs no mesh lookup.
    local_sphere: (Vec3, f32),
    materials: Vec<MaterialId>,
    world_from_local: Mat4,
    movability: Movability,
    groups: u64,
    instances: Vec<u32>,
    warned_static: bool,
}

struct LightRecord {
    desc: LightDesc,
    movability: Movability,
    warned: bool,
}

/// CPU state and GPU buffers of everything drawn.
pub struct Scene {
    device: wgpu::Device,
    queue: wgpu::Queue,
    meshes: SlotMap<MeshMarker, MeshRecord>,
    materials: SlotMap<MaterialMarker, MaterialRecord>,
    textures_by_id: SlotMap<TextureMarker, TextureRecord>,
    objects: SlotMap<ObjectMarker, ObjectRecord>,
    lights: SlotMap<LightMarker, LightRecord>,
    pub(crate) instances: GpuTable<GpuInstance>,
    free_instances: Vec<u32>,
    pub(crate) sections: GpuTable<GpuSection>,
    free_sections: Vec<u32>,
    /// Instances per draw bucket (`section * 2 + double_sided`), maintained on add/remove.
    bucket_instances: Vec<u32>,
    /// Active instances per draw list (`crate::frame::DRAW_LISTS`): a list without any is
    /// not drawn at all, so scenes without lines or points issue no draws for them.
    list_instances: [u32; crate::frame::DRAW_LISTS],
    pub(crate) bucket_offsets: GpuTable<u32>,
    buckets_dirty: bool,
    pub(crate) materials_table: GpuTable<GpuMaterial>,
    free_material_slots: Vec<u32>,
    pub(crate) lights_table: GpuTable<GpuLight>,
    lights_dirty: bool,
    pub(crate) vertex_pool: geometry::Pool,
    pub(crate) index_pool: geometry::Pool,
    pub(crate) textures: TextureStore,
    default_material: u32,
    limits: SceneLimits,
    /// The lights table is full: lights past it are not drawn (warned once).
    warned_lights: bool,
    hidden_groups: u64,
    /// Soloed groups: when non-zero, only objects in one of them are drawn.
    solo_groups: u64,
    pending_upload_bytes: u64,
    active_instances: u32,
    /// Instance slots whose material blends (drawn by the transparent pass, not the opaque ones).
    blended_instances: std::collections::BTreeSet<u32>,
    /// Who owned the instance slots released while a pick is in flight.
    pub(crate) pick_slot_owners: crate::picking::SlotOwnersAtPick,
}

fn instance_usage() -> wgpu::BufferUsages {
    wgpu::BufferUsages::STORAGE
}

/// `v` clamped to [0, 1], or `default` when it is not finite.
fn finite_unit(v: f32, default: f32) -> f32 {
    if v.is_finite() { v.clamp(0.0, 1.0) } else { default }
}

/// Bit 8 of a texture slot's flags: the slot reads the second UV set. Sets past 1 read set 0.
fn uv_set_bit(tex_coord: u32) -> u32 {
    u32::from(tex_coord == 1) << 8
}

fn wrap_bits(mode: WrapMode) -> u32 {
    match mode {
        WrapMode::Repeat => 0,
        WrapMode::MirroredRepeat => 1,
        WrapMode::ClampToEdge => 2,
    }
}

impl Scene {
    /// An empty scene allocating at most what `limits` allow (see [`SceneLimits::of_device`]).
    pub(crate) fn new(device: &wgpu::Device, queue: &wgpu::Queue, bindless: bool, limits: SceneLimits) -> Self {
        let storage = wgpu::BufferUsages::STORAGE;
        let slots = |stride: usize| limits.table_slots(stride as u64);
        let mut materials_table =
            GpuTable::new(device, "materials", storage, 64, slots(std::mem::size_of::<GpuMaterial>()));
        let textures = TextureStore::new(device, queue, bindless, limits);
        // Every table holds at least one slot, so the first push of each cannot be refused.
        let default_material =
            materials_table.push(Self::pack_material_static(&MaterialDesc::default(), &[])).unwrap_or_default();
        let mut lights_table = GpuTable::new(device, "lights", storage, 16, slots(std::mem::size_of::<GpuLight>()));
        let _ = lights_table.push(bytemuck::Zeroable::zeroed());
        let max_sections = limits.max_sections();
        let mut bucket_offsets = GpuTable::new(device, "bucket offsets", storage, 64, max_sections.saturating_mul(2));
        let _ = bucket_offsets.push(0);
        let mut sections = GpuTable::new(device, "sections", storage, 32, max_sections);
        let _ = sections.push(GpuSection::default());
        let mut instances = GpuTable::new(device, "instances", instance_usage(), 1024, limits.max_instances());
        let _ = instances.push(GpuInstance::inactive());
        Self {
            device: device.clone(),
            queue: queue.clone(),
            meshes: SlotMap::default(),
            materials: SlotMap::default(),
            textures_by_id: SlotMap::default(),
            objects: SlotMap::default(),
            lights: SlotMap::default(),
            instances,
            free_instances: vec![0],
            sections,
            free_sections: vec![0],
            bucket_instances: vec![0, 0],
            list_instances: [0; crate::frame::DRAW_LISTS],
            bucket_offsets,
            buckets_dirty: true,
            materials_table,
            free_material_slots: Vec::new(),
            lights_table,
            lights_dirty: true,
            vertex_pool: geometry::Pool::new(
                device,
                "vertex pool",
                wgpu::BufferUsages::VERTEX,
                std::mem::size_of::<PackedVertex>() as u64,
                1 << 16,
                limits.buffer_bytes,
            ),
            index_pool: geometry::Pool::new(
                device,
                "index pool",
                wgpu::BufferUsages::INDEX,
                4,
                1 << 18,
                limits.buffer_bytes,
            ),
            textures,
            default_material,
            limits,
            warned_lights: false,
            hidden_groups: 0,
            solo_groups: 0,
            pending_upload_bytes: 0,
            active_instances: 0,
            blended_instances: std::collections::BTreeSet::new(),
            pick_slot_owners: crate::picking::SlotOwnersAtPick::default(),
        }
    }

    /// Inserts any actor; see the typed `insert_*` helpers.
    pub fn insert_actor(&mut self, actor: SceneActor) -> Result<SceneActorId, SceneError> {
        Ok(match actor {
            SceneActor::Mesh(m) => SceneActorId::Mesh(self.insert_mesh(&m)?),
            SceneActor::Material(m) => SceneActorId::Material(self.insert_material(m)?),
            SceneActor::Texture(t) => SceneActorId::Texture(self.insert_texture(&t)?),
            SceneActor::Object(o) => SceneActorId::Object(self.insert_object(o)?),
            SceneActor::Light(l, m) => SceneActorId::Light(self.insert_light(l, m)),
        })
    }

    /// Removes any actor; meshes, materials and textures still in use are refused.
    pub fn remove_actor(&mut self, id: SceneActorId) -> Result<(), SceneError> {
        match id {
            SceneActorId::Mesh(m) => self.remove_mesh(m),
            SceneActorId::Material(m) => self.remove_material(m),
            SceneActorId::Texture(t) => self.remove_texture(t),
            SceneActorId::Object(o) => self.remove_object(o),
            SceneActorId::Light(l) => self.remove_light(l),
        }
    }

    pub fn insert_mesh(&mut self, mesh: &MeshData) -> Result<MeshId, SceneError> {
        mesh.validate().map_err(|reason| SceneError::Invalid { what: "mesh", reason })?;
        let white = glam::Vec4::ONE;
        let vertices: Vec<PackedVertex> = (0..mesh.positions.len())
            .map(|i| {
                PackedVertex::pack(
                    mesh.positions[i],
                    mesh.normals[i],
                    mesh.tangents[i],
                    [mesh.uv0[i], mesh.uv1.get(i).copied().unwrap_or(mesh.uv0[i])],
                    mesh.colors.get(i).copied().unwrap_or(white),
                )
            })
            .collect();
        let vertex_bytes: &[u8] = bytemuck::cast_slice(&vertices);
        let index_bytes: &[u8] = bytemuck::cast_slice(&mesh.indices);
        let what = || format!("mesh '{}'", mesh.label);
        let free_sections = self.free_sections.len() as u64 + u64::from(self.sections.room());
        if (mesh.sections.len() as u64) > free_sections {
            let in_use = u64::from(self.sections.len()) - self.free_sections.len() as u64;
            return Err(LimitExceeded {
                what: what(),
                container: "the mesh section table and the per-frame draw commands",
                limit: Limit::StorageBindingSize,
                value: self.limits.storage_binding_bytes,
                needed: (in_use + mesh.sections.len() as u64) * limits::FRAME_BYTES_PER_SECTION,
            }
            .into());
        }
        let pool_refused = |container, full: geometry::PoolFull| LimitExceeded {
            what: what(),
            container,
            limit: Limit::BufferSize,
            value: self.limits.buffer_bytes,
            needed: full.needed_bytes,
        };
        let vertex_range = self
            .vertex_pool
            .insert(&self.device, &self.queue, vertex_bytes)
            .map_err(|full| pool_refused("the vertex pool", full))?;
        let index_range = match self.index_pool.insert(&self.device, &self.queue, index_bytes) {
            Ok(range) => range,
            Err(full) => {
                let refused = pool_refused("the index pool", full);
                self.vertex_pool.release(&self.device, &self.queue, vertex_range);
                return Err(refused.into());
            }
        };
        self.pending_upload_bytes += (vertex_bytes.len() + index_bytes.len()) as u64;
        let sections = mesh
            .sections
            .iter()
            .map(|s| {
                let record = GpuSection {
                    index_count: s.index_count,
                    first_index: index_range.start + s.first_index,
                    base_vertex: vertex_range.start as i32,
                    topology: s.topology.gpu_code(),
                };
                self.alloc_section(record)
            })
            .collect();
        Ok(self.meshes.insert(MeshRecord {
            label: mesh.label.clone(),
            sections,
            vertices: vertex_range,
            indices: index_range,
            local_sphere: mesh.bounding_sphere(),
            users: 0,
        }))
    }

    /// A section slot (the caller checked that one is free or the table has room).
    fn alloc_section(&mut self, record: GpuSection) -> u32 {
        if let Some(slot) = self.free_sections.pop() {
            self.sections.set(slot, record);
            return slot;
        }
        let slot = self.sections.push(record).unwrap_or_default();
        self.bucket_instances.resize(self.sections.len() as usize * 2, 0);
        self.buckets_dirty = true;
        slot
    }

    pub fn remove_mesh(&mut self, id: MeshId) -> Result<(), SceneError> {
        let record = self.meshes.get(id)?;
        if record.users > 0 {
            return Err(SceneError::InUse { what: format!("mesh '{}'", record.label), users: record.users });
        }
        let record = self.meshes.remove(id)?;
        self.vertex_pool.release(&self.device, &self.queue, record.vertices);
        self.index_pool.release(&self.device, &self.queue, record.indices);
        for s in record.sections {
            self.sections.set(s, GpuSection::default());
            self.free_sections.push(s);
        }
        Ok(())
    }

    pub fn insert_texture(&mut self, texture: &TextureData) -> Result<TextureId, SceneError> {
        texture.validate().map_err(|reason| SceneError::Invalid { what: "texture", reason })?;
        let inserted = self.textures.insert(&self.device, &self.queue, texture)?;
        let reference = inserted.reference;
        self.pending_upload_bytes += inserted.uploaded_bytes;
        let s = &texture.sampler;
        // Bits 0-3 wrap u and v; 4 magnify nearest, 5 minify nearest, 6 no mipmaps, 7 nearest
        // mip level (see `sample_material` in shaders/common/material.inc.wgsl); bit 8, the
        // UV set, is the material's (`pack_material_static`); bit 9: a two-channel normal map
        // (BC5, or its decoded copy) whose z the shader rebuilds.
        let two_channel_normal = texture.compressed.as_ref().is_some_and(|c| c.format.is_two_channel_normal());
        let wrap_flags = wrap_bits(s.wrap_u)
            | (u32::from(two_channel_normal) << 9)
            | (wrap_bits(s.wrap_v) << 2)
            | (u32::from(!s.mag_linear) << 4)
            | (u32::from(!s.min_linear) << 5)
            | (u32::from(!s.mipmaps) << 6)
            | (u32::from(s.mipmaps && !s.mipmap_linear) << 7);
        let format = inserted.format;
        Ok(self.textures_by_id.insert(TextureRecord { reference, wrap_flags, users: 0, format }))
    }

    pub fn remove_texture(&mut self, id: TextureId) -> Result<(), SceneError> {
        let record = self.textures_by_id.get(id)?;
        if record.users > 0 {
            return Err(SceneError::InUse { what: format!("{id:?}"), users: record.users });
        }
        let record = self.textures_by_id.remove(id)?;
        self.textures.remove(record.reference);
        Ok(())
    }

    fn pack_material_static(desc: &MaterialDesc, refs: &[Option<(u32, u32, TextureRef)>]) -> GpuMaterial {
        let mut textures =
            [GpuTextureSlot { row0: [1.0, 0.0, 0.0, f32::from_bits(NO_TEXTURE)], row1: [0.0, 1.0, 0.0, 0.0] };
                crate::MATERIAL_TEXTURE_SLOTS];
        for (slot, entry) in refs.iter().enumerate().take(crate::MATERIAL_TEXTURE_SLOTS) {
            if let Some((reference, wrap, tex)) = entry {
                let t = tex.transform;
                let (s, c) = t.rotation_rad.sin_cos();
                // KHR_texture_transform: T * R * S with R = [c s; -s c].
                textures[slot] = GpuTextureSlot {
                    row0: [c * t.scale.x, s * t.scale.y, t.offset.x, f32::from_bits(*reference)],
                    row1: [
                        -s * t.scale.x,
                        c * t.scale.y,
                        t.offset.y,
                        f32::from_bits(*wrap | uv_set_bit(tex.tex_coord)),
                    ],
                };
            }
        }
        let layers = &desc.layers;
        let cutoff = match desc.alpha_mode {
            AlphaMode::Opaque => 0.0,
            AlphaMode::Mask { cutoff } => cutoff,
            AlphaMode::Blend => 0.0,
        };
        GpuMaterial {
            base_color: desc.base_color.into(),
            emissive: (desc.emissive * desc.emissive_strength).extend(0.0).into(),
            params: [desc.metallic, desc.roughness, desc.normal_scale, desc.occlusion_strength],
            alpha: [
                cutoff,
                if desc.double_sided { 1.0 } else { 0.0 },
                if desc.alpha_mode == AlphaMode::Blend { 1.0 } else { 0.0 },
                // Alpha-tested (a cutoff of 0 keeps every fragment, as glTF says).
                if matches!(desc.alpha_mode, AlphaMode::Mask { .. }) { 1.0 } else { 0.0 },
            ],
            textures,
            shading: [u32::from(desc.unlit), 0, 0, 0],
            specular: layers.dielectric_f0().extend(finite_unit(layers.specular, 1.0)).into(),
            clearcoat: [
                finite_unit(layers.clearcoat, 0.0),
                finite_unit(layers.clearcoat_roughness, 0.0),
                if layers.clearcoat_normal_scale.is_finite() { layers.clearcoat_normal_scale } else { 1.0 },
                0.0,
            ],
            sheen: (layers.sheen_color.max(glam::Vec3::ZERO).min(glam::Vec3::ONE))
                .extend(finite_unit(layers.sheen_roughness, 0.0))
                .into(),
        }
    }

    fn pack_material(&self, desc: &MaterialDesc) -> Result<GpuMaterial, SceneError> {
        let slots = desc.texture_slots();
        let mut refs = [None; crate::MATERIAL_TEXTURE_SLOTS];
        for (i, slot) in slots.iter().enumerate() {
            if let Some(tex) = slot {
                let record = self.textures_by_id.get(tex.texture)?;
                refs[i] = Some((record.reference, record.wrap_flags, *tex));
            }
        }
        Ok(Self::pack_material_static(desc, &refs))
    }

    fn retain_textures(&mut self, desc: &MaterialDesc, delta: i32) {
        for t in desc.textures() {
            if let Ok(r) = self.textures_by_id.get_mut(t) {
                r.users = r.users.saturating_add_signed(delta);
            }
        }
    }

    pub fn insert_material(&mut self, desc: MaterialDesc) -> Result<MaterialId, SceneError> {
        let packed = self.pack_material(&desc)?;
        let slot = match self.free_material_slots.pop() {
            Some(slot) => {
                self.materials_table.set(slot, packed);
                slot
            }
            None => self.materials_table.push(packed).map_err(|full| LimitExceeded {
                what: format!("material '{}'", desc.label),
                container: "the material table",
                limit: Limit::StorageBindingSize,
                value: self.limits.storage_binding_bytes,
                needed: (u64::from(full.max_len) + 1) * std::mem::size_of::<GpuMaterial>() as u64,
            })?,
        };
        self.retain_textures(&desc, 1);
        Ok(self.materials.insert(MaterialRecord { desc, slot, users: 0 }))
    }

    /// Replaces a material's parameters; objects using it see the change next frame.
    pub fn set_material(&mut self, id: MaterialId, desc: MaterialDesc) -> Result<(), SceneError> {
        let packed = self.pack_material(&desc)?;
        let record = self.materials.get(id)?;
        let (slot, old) = (record.slot, record.desc.clone());
        // Instances move between single- and double-sided draw buckets, or into the blended set.
        let sidedness_changed = old.double_sided != desc.double_sided
            || (old.alpha_mode == AlphaMode::Blend) != (desc.alpha_mode == AlphaMode::Blend);
        self.retain_textures(&desc, 1);
        self.retain_textures(&old, -1);
        self.materials_table.set(slot, packed);
        self.materials.get_mut(id)?.desc = desc;
        if sidedness_changed {
            let users: Vec<ObjectId> =
                self.objects.iter().filter(|(_, o)| o.materials.contains(&id)).map(|(h, _)| h).collect();
            for object in users {
                self.rebuild_instances(object)?;
            }
        }
        Ok(())
    }

    pub fn material(&self, id: MaterialId) -> Result<&MaterialDesc, SceneError> {
        Ok(&self.materials.get(id)?.desc)
    }

    pub fn remove_material(&mut self, id: MaterialId) -> Result<(), SceneError> {
        let record = self.materials.get(id)?;
        if record.users > 0 {
            return Err(SceneError::InUse { what: format!("material '{}'", record.desc.label), users: record.users });
        }
        let record = self.materials.remove(id)?;
        self.retain_textures(&record.desc, -1);
        self.free_material_slots.push(record.slot);
        Ok(())
    }

    fn material_slot_and_sidedness(&self, id: Option<MaterialId>) -> Result<(u32, bool), SceneError> {
        match id {
            Some(id) => {
                let r = self.materials.get(id)?;
                Ok((r.slot, r.desc.double_sided))
            }
            None => Ok((self.default_material, false)),
        }
    }

    fn instance_records(&self, object: &ObjectRecord) -> Result<Vec<(u32, GpuInstance)>, SceneError> {
        let mesh = self.meshes.get(object.mesh)?;
        mesh.sections
            .iter()
            .enumerate()
            .map(|(i, &section)| {
                let material = object.materials.get(i).or(object.materials.last()).copied();
                let (slot, double_sided) = self.material_slot_and_sidedness(material)?;
                // A mirroring transform flips the winding: such instances draw without culling and
                // their fragment shaders discard the back faces of single-sided materials.
                let mirrored = crate::gpu_types::is_mirrored(&object.world_from_local);
                // Lines and points have no faces: they always use the single-sided bucket.
                let triangles = self.section_topology(section) == Topology::Triangles;
                let bucket = section * 2 + u32::from(triangles && (double_sided || mirrored));
                Ok((bucket, GpuInstance::new(object.world_from_local, mesh.local_sphere, bucket, slot, object.groups)))
            })
            .collect()
    }

    pub fn insert_object(&mut self, desc: ObjectDesc) -> Result<ObjectId, SceneError> {
        if !desc.world_from_local.is_finite() {
            return Err(SceneError::Invalid { what: "object", reason: "non-finite transform".into() });
        }
        for m in &desc.materials {
            self.materials.get(*m)?;
        }
        let mut record = ObjectRecord {
            mesh: desc.mesh,
            local_sphere: self.meshes.get(desc.mesh)?.local_sphere,
            materials: desc.materials,
            world_from_local: desc.world_from_local,
            movability: desc.movability,
            groups: desc.groups,
            instances: Vec::new(),
            warned_static: false,
        };
        let packed = self.instance_records(&record)?;
        record.instances = self.place_instances(&packed)?;
        self.meshes.get_mut(record.mesh)?.users += 1;
        for m in &record.materials {
            self.materials.get_mut(*m)?.users += 1;
        }
        Ok(self.objects.insert(record))
    }

    /// The object that owns GPU instance `slot` (what the picking pass reports). A scan over
    /// the objects, done once per click, so no per-frame reverse map is maintained.
    pub fn object_of_instance(&self, slot: u32) -> Option<ObjectId> {
        self.objects.iter().find(|(_, o)| o.instances.contains(&slot)).map(|(id, _)| id)
    }

    /// Instance slots for an object's sections: recycled ones first, then new ones while the
    /// instance table has room; refused (nothing placed) when they do not all fit.
    fn place_instances(&mut self, packed: &[(u32, GpuInstance)]) -> Result<Vec<u32>, SceneError> {
        let available = self.free_instances.len() as u64 + u64::from(self.instances.room());
        if packed.len() as u64 > available {
            let stride = std::mem::size_of::<GpuInstance>() as u64;
            return Err(LimitExceeded {
                what: format!("object with {} section(s)", packed.len()),
                container: "the instance table",
                limit: Limit::StorageBindingSize,
                value: self.limits.storage_binding_bytes,
                needed: (u64::from(self.active_instances) + packed.len() as u64) * stride,
            }
            .into());
        }
        Ok(packed
            .iter()
            .map(|(bucket, inst)| {
                self.bucket_instances[*bucket as usize] += 1;
                self.list_instances[self.bucket_list(*bucket)] += 1;
                self.buckets_dirty = true;
                self.active_instances += 1;
                let slot = match self.free_instances.pop() {
                    Some(slot) => {
                        self.instances.set(slot, *inst);
                        slot
                    }
                    // Room was checked above.
                    None => self.instances.push(*inst).unwrap_or_default(),
                };
                if self.materials_table.get(inst.material).is_some_and(|m| m.alpha[2] > 0.5) {
                    self.blended_instances.insert(slot);
                }
                slot
            })
            .collect())
    }

    /// Instance slots whose material blends.
    pub(crate) fn blended_instances(&self) -> &std::collections::BTreeSet<u32> {
        &self.blended_instances
    }

    fn release_instances(&mut self, slots: &[u32]) {
        for &slot in slots {
            if let Some(inst) = self.instances.get(slot)
                && inst.bucket != INACTIVE_SECTION
            {
                self.bucket_instances[inst.bucket as usize] -= 1;
                let list = self.bucket_list(inst.bucket);
                self.list_instances[list] -= 1;
                self.active_instances -= 1;
            }
            self.instances.set(slot, GpuInstance::inactive());
            self.blended_instances.remove(&slot);
            self.free_instances.push(slot);
            self.buckets_dirty = true;
        }
    }

    fn rebuild_instances(&mut self, id: ObjectId) -> Result<(), SceneError> {
        let object = self.objects.get(id)?;
        let packed = self.instance_records(object)?;
        let old = object.instances.clone();
        self.pick_slot_owners.released(id, &old);
        self.release_instances(&old);
        // As many slots as were just released: cannot be refused.
        let slots = self.place_instances(&packed)?;
        self.objects.get_mut(id)?.instances = slots;
        Ok(())
    }

    pub fn remove_object(&mut self, id: ObjectId) -> Result<(), SceneError> {
        let record = self.objects.remove(id)?;
        self.pick_slot_owners.released(id, &record.instances);
        self.release_instances(&record.instances);
        if let Ok(mesh) = self.meshes.get_mut(record.mesh) {
            mesh.users -= 1;
        }
        for m in &record.materials {
            if let Ok(mat) = self.materials.get_mut(*m) {
                mat.users -= 1;
            }
        }
        Ok(())
    }

    /// Moves a Movable object. For Static and Stationary objects this is a no-op with one
    /// logged warning per object.
    pub fn update_object_transform(&mut self, id: ObjectId, world_from_local: Mat4) -> Result<(), SceneError> {
        if !world_from_local.is_finite() {
            return Err(SceneError::Invalid { what: "transform", reason: "non-finite matrix".into() });
        }
        let object = self.objects.get_mut(id)?;
        if object.movability != Movability::Movable {
            if !object.warned_static {
                object.warned_static = true;
                log::warn!("{id:?} is {:?}; its transform update is ignored", object.movability);
            }
            return Ok(());
        }
        let flipped =
            crate::gpu_types::is_mirrored(&object.world_from_local) != crate::gpu_types::is_mirrored(&world_from_local);
        let old = std::mem::replace(&mut object.world_from_local, world_from_local);
        if flipped {
            // The winding changed: the instances move between draw buckets.
            return self.rebuild_instances(id);
        }
        for &slot in &object.instances {
            if let Some(inst) = self.instances.get_mut(slot) {
                *inst = inst.moved(&old, world_from_local, object.local_sphere);
            }
        }
        Ok(())
    }

    pub fn set_object_movability(&mut self, id: ObjectId, movability: Movability) -> Result<(), SceneError> {
        let object = self.objects.get_mut(id)?;
        object.movability = movability;
        object.warned_static = false;
        Ok(())
    }

    /// Sets the material of one section of an object.
    pub fn set_object_material(
        &mut self,
        id: ObjectId,
        section: usize,
        material: MaterialId,
    ) -> Result<(), SceneError> {
        self.materials.get(material)?;
        let object = self.objects.get(id)?;
        let sections = self.meshes.get(object.mesh)?.sections.len();
        if section >= sections {
            return Err(SceneError::NoSuchSection { section, sections });
        }
        let mut materials = object.materials.clone();
        let fill = materials.last().copied().unwrap_or(material);
        materials.resize(sections.max(materials.len()), fill);
        let old = std::mem::replace(&mut materials[section], material);
        self.materials.get_mut(material)?.users += 1;
        if let Ok(m) = self.materials.get_mut(old) {
            m.users = m.users.saturating_sub(1);
        }
        if object.materials.len() < sections {
            // Newly filled entries reference `fill` too.
            for _ in object.materials.len()..sections {
                self.materials.get_mut(fill)?.users += 1;
            }
        }
        self.objects.get_mut(id)?.materials = materials;
        self.rebuild_instances(id)
    }

    pub fn set_object_groups(&mut self, id: ObjectId, groups: u64) -> Result<(), SceneError> {
        let object = self.objects.get_mut(id)?;
        object.groups = groups;
        for &slot in &object.instances.clone() {
            if let Some(inst) = self.instances.get_mut(slot) {
                inst.groups_lo = groups as u32;
                inst.groups_hi = (groups >> 32) as u32;
            }
        }
        Ok(())
    }

    pub fn object_transform(&self, id: ObjectId) -> Result<Mat4, SceneError> {
        Ok(self.objects.get(id)?.world_from_local)
    }

    pub fn insert_light(&mut self, desc: LightDesc, movability: Movability) -> LightId {
        self.lights_dirty = true;
        self.lights.insert(LightRecord { desc, movability, warned: false })
    }

    /// Updates a light. Static lights ignore every change and Stationary lights ignore a new
    /// position or direction (one warning each); Movable lights take everything.
    pub fn set_light(&mut self, id: LightId, desc: LightDesc) -> Result<(), SceneError> {
        let record = self.lights.get_mut(id)?;
        let moved = record.desc.position != desc.position || record.desc.direction != desc.direction;
        let refuse = match record.movability {
            Movability::Static => true,
            Movability::Stationary => moved,
            Movability::Movable => false,
        };
        if refuse {
            if !record.warned {
                record.warned = true;
                log::warn!("{id:?} is {:?}; the update is ignored", record.movability);
            }
            return Ok(());
        }
        record.desc = desc;
        self.lights_dirty = true;
        Ok(())
    }

    pub fn remove_light(&mut self, id: LightId) -> Result<(), SceneError> {
        self.lights.remove(id)?;
        self.lights_dirty = true;
        Ok(())
    }

    /// Sets the hidden group mask: one uniform write, no per-object work.
    pub fn set_hidden_groups(&mut self, mask: u64) {
        self.hidden_groups = mask;
    }

    pub fn hide_groups(&mut self, mask: u64) {
        self.hidden_groups |= mask;
    }

    pub fn show_groups(&mut self, mask: u64) {
        self.hidden_groups &= !mask;
    }

    pub fn hidden_groups(&self) -> u64 {
        self.hidden_groups
    }

    /// Solos the groups in `mask` (0: no solo): while set, exactly the objects in one of them
    /// are drawn, whatever the hidden mask says. Like hiding, one uniform write.
    pub fn set_solo_groups(&mut self, mask: u64) {
        self.solo_groups = mask;
    }

    pub fn solo_groups(&self) -> u64 {
        self.solo_groups
    }

    /// Whether an object with group mask `groups` is drawn under the hidden and solo masks.
    pub fn groups_shown(&self, groups: u64) -> bool {
        groups_shown(groups, self.hidden_groups, self.solo_groups)
    }

    pub fn object_count(&self) -> usize {
        self.objects.len()
    }

    /// The sun: the shadow-casting directional light with the highest illuminance; ties go to
    /// the lower [`LightDesc::stable_key`], then to the lower slot. A rule on what the user
    /// sets, so editing or re-creating a light never hands the sun to another one. Returns its
    /// index in the packed GPU light array, its handle and its description. Loops over the
    /// lights only (a handful).
    fn sun(&self) -> Option<(u32, LightId, &LightDesc)> {
        let lux = |desc: &LightDesc| match desc.kind {
            LightKind::Directional { illuminance_lux } if illuminance_lux.is_finite() => illuminance_lux,
            _ => 0.0,
        };
        self.lights
            .iter()
            .enumerate()
            .filter(|(_, (_, l))| matches!(l.desc.kind, LightKind::Directional { .. }) && l.desc.casts_shadows)
            .min_by(|(a_index, (_, a)), (b_index, (_, b))| {
                lux(&b.desc)
                    .total_cmp(&lux(&a.desc))
                    .then(a.desc.stable_key.cmp(&b.desc.stable_key))
                    .then(a_index.cmp(b_index))
            })
            .map(|(index, (id, light))| (index as u32, id, &light.desc))
    }

    /// The light whose shadows are drawn (the sun, see [`Self::sun_light_id`]): its index in
    /// the packed GPU light array and the direction its light travels.
    pub fn shadow_casting_light(&self) -> Option<(u32, Vec3)> {
        self.sun().map(|(index, _, desc)| (index, desc.direction))
    }

    /// The sun of the sky and of the shadows: the shadow-casting directional light with the
    /// highest illuminance, ties to the lower [`LightDesc::stable_key`] (then the lower slot).
    pub fn sun_light_id(&self) -> Option<LightId> {
        self.sun().map(|(_, id, _)| id)
    }

    /// The sun's index in the packed GPU light array, travel direction and colour times
    /// illuminance (lux).
    pub fn sun_light(&self) -> Option<(u32, Vec3, Vec3)> {
        let (index, _, desc) = self.sun()?;
        match desc.kind {
            LightKind::Directional { illuminance_lux } => Some((index, desc.direction, desc.color * illuminance_lux)),
            _ => None,
        }
    }

    pub fn light_count(&self) -> u32 {
        self.lights.len() as u32
    }

    /// Active GPU instances (object sections).
    pub fn instance_count(&self) -> u32 {
        self.active_instances
    }

    pub(crate) fn instance_slots(&self) -> u32 {
        self.instances.len()
    }

    pub(crate) fn section_capacity(&self) -> u32 {
        self.sections.len()
    }

    /// The topology of section slot `section` (triangles for a free or unknown slot).
    pub(crate) fn section_topology(&self, section: u32) -> Topology {
        self.sections.get(section).map_or(Topology::Triangles, |s| Topology::from_gpu_code(s.topology))
    }

    /// The draw list (`crate::frame::DRAW_LISTS`) of bucket `bucket`'s command.
    pub(crate) fn bucket_list(&self, bucket: u32) -> usize {
        crate::frame::draw_list(bucket, self.section_topology(bucket / 2))
    }

    /// Active instances whose commands go to draw list `list` (0 past the lists).
    pub(crate) fn list_instances(&self, list: usize) -> u32 {
        self.list_instances.get(list).copied().unwrap_or(0)
    }

    /// Instances per draw bucket (`section * 2 + double_sided`), of every section slot.
    pub(crate) fn bucket_instance_counts(&self) -> &[u32] {
        &self.bucket_instances
    }

    /// Uploads everything that changed since the last flush.
    pub(crate) fn flush(&mut self) -> FlushReport {
        let mut report = FlushReport { bytes: std::mem::take(&mut self.pending_upload_bytes), writes: 0 };
        if self.buckets_dirty {
            self.buckets_dirty = false;
            // Prefix sums over buckets: O(sections), only on frames that add or remove objects.
            self.bucket_offsets.resize(self.bucket_instances.len() as u32, 0);
            let mut offset = 0;
            for (bucket, &count) in self.bucket_instances.iter().enumerate() {
                if self.bucket_offsets.get(bucket as u32) != Some(&offset) {
                    self.bucket_offsets.set(bucket as u32, offset);
                }
                offset += count;
            }
        }
        if self.lights_dirty {
            self.lights_dirty = false;
            let packed: Vec<GpuLight> = self.lights.iter().map(|(_, l)| pack_light(&l.desc)).collect();
            for (i, light) in packed.iter().enumerate() {
                if i as u32 >= self.lights_table.len() {
                    if self.lights_table.push(*light).is_err() {
                        if !std::mem::replace(&mut self.warned_lights, true) {
                            log::error!(
                                "{} lights do not fit the light table ({} = {} B): only the first {} are drawn",
                                packed.len(),
                                Limit::StorageBindingSize.wgpu_name(),
                                self.limits.storage_binding_bytes,
                                self.lights_table.max_len()
                            );
                        }
                        break;
                    }
                } else {
                    self.lights_table.set(i as u32, *light);
                }
            }
        }
        report += self.instances.flush(&self.device, &self.queue);
        report += self.sections.flush(&self.device, &self.queue);
        report += self.bucket_offsets.flush(&self.device, &self.queue);
        report += self.materials_table.flush(&self.device, &self.queue);
        report += self.lights_table.flush(&self.device, &self.queue);
        report
    }

    /// Bytes of GPU buffers and textures the scene owns (see [`SceneMemory`]).
    pub fn gpu_bytes(&self) -> u64 {
        let memory = self.memory();
        memory.buffer_bytes + memory.texture_bytes
    }

    /// GPU memory the scene holds now.
    pub fn memory(&self) -> SceneMemory {
        SceneMemory {
            buffer_bytes: self.vertex_pool.size_bytes()
                + self.index_pool.size_bytes()
                + self.instances.buffer().size()
                + self.sections.buffer().size()
                + self.bucket_offsets.buffer().size()
                + self.materials_table.buffer().size()
                + self.lights_table.buffer().size(),
            texture_bytes: self.textures.allocated_bytes(),
            pool_used_bytes: self.vertex_pool.used_bytes() + self.index_pool.used_bytes(),
            meshes: self.meshes.len(),
            textures: self.textures_by_id.len(),
            materials: self.materials.len(),
        }
    }

    /// The caps this scene allocates within.
    pub fn limits(&self) -> SceneLimits {
        self.limits
    }

    /// Objects using a mesh (a mesh with none may be removed).
    pub fn mesh_users(&self, id: MeshId) -> Result<u32, SceneError> {
        Ok(self.meshes.get(id)?.users)
    }

    /// Object sections using a material.
    pub fn material_users(&self, id: MaterialId) -> Result<u32, SceneError> {
        Ok(self.materials.get(id)?.users)
    }

    /// The mesh and the materials an object draws with.
    pub fn object_uses(&self, id: ObjectId) -> Result<(MeshId, &[MaterialId]), SceneError> {
        let object = self.objects.get(id)?;
        Ok((object.mesh, &object.materials))
    }

    /// Materials using a texture.
    pub fn texture_users(&self, id: TextureId) -> Result<u32, SceneError> {
        Ok(self.textures_by_id.get(id)?.users)
    }

    /// The GPU format a texture is sampled from: its BC format where it was uploaded as
    /// blocks, else RGBA8 (sRGB or linear).
    pub fn texture_format(&self, id: TextureId) -> Result<wgpu::TextureFormat, SceneError> {
        Ok(self.textures_by_id.get(id)?.format)
    }
}

fn pack_light(desc: &LightDesc) -> GpuLight {
    let (kind, intensity, range, cones) = match desc.kind {
        LightKind::Directional { illuminance_lux } => (0.0, illuminance_lux, 0.0, (0.0, 0.0)),
        LightKind::Point { intensity_cd, range_m } => (1.0, intensity_cd, range_m, (-2.0, 1.0)),
        LightKind::Spot { intensity_cd, range_m, inner_cone_rad, outer_cone_rad } => {
            let cos_outer = outer_cone_rad.cos();
            let cos_inner = inner_cone_rad.min(outer_cone_rad - 1e-3).cos();
            (2.0, intensity_cd, range_m, (cos_outer, 1.0 / (cos_inner - cos_outer).max(1e-4)))
        }
    };
    let color = desc.color * intensity;
    GpuLight {
        position_range: desc.position.extend(range.max(1e-3)).into(),
        direction_kind: desc.direction.normalize_or(Vec3::NEG_Y).extend(kind).into(),
        color_intensity: color.extend(0.0).into(),
        cone_groups: [cones.0, cones.1, f32::from_bits(desc.groups as u32), f32::from_bits((desc.groups >> 32) as u32)],
    }
}
