//! The windowless editor: world, renderer, assets, commands, undo stack and project I/O.
//! The window shell, the CLI, scripts and tests all drive this one type the same way:
//! build an [`EditorCommand`], call [`Editor::execute`], render with [`Editor::frame`].

pub mod builtin;
pub mod commands;
pub mod framing;
mod gpu;
mod render_settings;
pub mod undo;
pub mod view;

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, anyhow, bail};
use ecs_bridge::import::ImportLimits;
use ecs_bridge::instantiate::{PreparedImport, finish_import, prepare_import};
use ecs_bridge::project_copy::ProjectCopy;
use ecs_bridge::{AssetLibrary, EntityRecord, MaterialDef, Project, SceneFile, SyncReport, SyncSystem, TrackedWorld};
use glam::Vec3;
use renderer::{FrameStats, Renderer};

pub use commands::{CreateKind, EditorCommand, SelectMode};
pub use gpu::{RendererFactory, headless_renderer};
use undo::{Change, UndoEntry, UndoStack};
pub use view::OrbitCamera;

/// Starts the title of a scene with unsaved changes (window title and menu bar alike).
pub const UNSAVED_MARKER: &str = "* ";

/// Material every world has; primitives start with it.
pub const DEFAULT_MATERIAL: &str = "default";

/// The editor without a window. Its renderer may come later: see [`Editor::new_headless`].
pub struct Editor {
    /// `None` until a step renders, when the editor was made without one.
    renderer: Option<Renderer>,
    /// Makes the renderer on first need (editors made without one).
    make_renderer: Option<RendererFactory>,
    pub world: TrackedWorld,
    pub assets: AssetLibrary,
    pub sync: SyncSystem,
    pub undo: UndoStack,
    pub project: Option<Project>,
    pub scene_name: String,
    /// Selected entities by stable id, in selection order.
    pub selection: Vec<u64>,
    pub camera: OrbitCamera,
    /// Unsaved changes: the undo history is not at the position last saved or loaded.
    pub dirty: bool,
    /// Script steps of the commands executed while recording (Tools > Record script).
    pub recording: Option<Vec<crate::script::Step>>,
    /// How many steps the last recorded command added (a merged drag replaces them).
    recorded_last_steps: usize,
    pub last_sync: SyncReport,
    /// Limits and options of imports; opening a project points the texture cache at its
    /// `.editor/cache/textures` (`ecs_bridge::texture_cache`).
    pub limits: ImportLimits,
    /// What the last import brought in.
    pub last_import: Option<ecs_bridge::instantiate::ImportSummary>,
    /// A viewport light used while the scene has no light of its own (never saved).
    default_light: Option<renderer::LightId>,
    /// The scene's render settings as last applied to the renderer, and the preset's lights.
    applied_render: render_settings::AppliedRenderSettings,
}

fn fresh_world() -> TrackedWorld {
    let mut world = TrackedWorld::new();
    world.set_material(
        DEFAULT_MATERIAL,
        MaterialDef { label: "default".into(), base_color: [0.8, 0.8, 0.8, 1.0], ..MaterialDef::default() },
    );
    world
}

impl Editor {
    /// An editor with an empty, untitled scene, drawing with `renderer` (the window shell).
    pub fn new(renderer: Renderer) -> Self {
        Self::with_renderer(Some(renderer), None)
    }

    fn with_renderer(renderer: Option<Renderer>, make_renderer: Option<RendererFactory>) -> Self {
        Self {
            renderer,
            make_renderer,
            world: fresh_world(),
            assets: AssetLibrary::new(std::env::temp_dir()),
            sync: SyncSystem::new(),
            undo: UndoStack::default(),
            project: None,
            scene_name: "main".into(),
            selection: Vec::new(),
            camera: OrbitCamera::default(),
            dirty: false,
            recording: None,
            recorded_last_steps: 0,
            last_sync: SyncReport::default(),
            limits: ImportLimits::default(),
            default_light: None,
            last_import: None,
            applied_render: render_settings::AppliedRenderSettings::default(),
        }
    }

    /// Title for the window and the menu bar: project, scene and the unsaved marker.
    pub fn title(&self) -> String {
        let project = self.project.as_ref().map_or("untitled", |p| p.file.name.as_str());
        format!("{}{project} — {} — Scene Editor", if self.dirty { UNSAVED_MARKER } else { "" }, self.scene_name)
    }

    /// Recomputes [`Self::dirty`] from the undo history's saved position.
    fn refresh_dirty(&mut self) {
        self.dirty = !self.undo.is_at_saved();
    }

    /// Empties the renderer's scene so the current world syncs into it afresh (after a load).
    fn reset_renderer_scene(&mut self) -> Result<()> {
        if let Some(renderer) = &mut self.renderer {
            renderer.clear_scene()?;
        }
        self.default_light = None;
        self.applied_render = render_settings::AppliedRenderSettings::default();
        self.sync = SyncSystem::new();
        Ok(())
    }

    /// Opens a project and one of its scenes (default: the project's default scene).
    pub fn open_project(&mut self, root: &Path, scene: Option<&str>) -> Result<()> {
        let project = Project::open(root).with_context(|| format!("cannot open project {}", root.display()))?;
        let scene = scene.map_or_else(|| project.file.default_scene.clone(), str::to_owned);
        let path = project.scene_path(&scene)?;
        let world = if path.exists() {
            let file = SceneFile::load(&path)?;
            file.to_world(&path)?
        } else {
            fresh_world()
        };
        self.install_scene(project, scene, world)
    }

    /// Loads the scene file at `path` (the autosave's recovery file) in place of the open
    /// scene, keeping the scene's name; the result is unsaved.
    pub fn restore_scene_from(&mut self, path: &Path) -> Result<()> {
        let project = self.project.clone().ok_or_else(|| anyhow!("no project is open"))?;
        let world = SceneFile::load(path)?.to_world(path)?;
        let scene = self.scene_name.clone();
        self.install_scene(project, scene, world)?;
        self.undo.forget_saved();
        self.refresh_dirty();
        Ok(())
    }

    /// Makes `world` the open scene `scene` of `project`, with a fresh undo history.
    fn install_scene(&mut self, project: Project, scene: String, world: TrackedWorld) -> Result<()> {
        self.world = world;
        if self.world.material(DEFAULT_MATERIAL).is_none() {
            self.world.set_material(DEFAULT_MATERIAL, MaterialDef::default());
        }
        self.assets = AssetLibrary::new(&project.root);
        self.limits.textures.cache_dir = Some(ecs_bridge::texture_cache::cache_dir_of_project(&project.root));
        self.project = Some(project);
        self.scene_name = scene;
        self.selection.clear();
        self.undo.clear();
        self.dirty = false;
        self.reset_renderer_scene()?;
        self.sync_now();
        self.assets.release_cpu_data();
        match self.world.viewpoint {
            Some(v) => self.camera.set_viewpoint(&v),
            None => self.frame_all(),
        }
        Ok(())
    }

    /// Creates a project in `path` and opens it: an empty scene, or the built-in default
    /// environment when `starter`; `overwrite` first deletes a project already there.
    fn new_project(&mut self, path: &Path, starter: bool, overwrite: bool) -> Result<()> {
        if overwrite {
            Project::clear_for_new(path)?;
        }
        let name = path.file_name().map_or_else(|| "project".into(), |n| n.to_string_lossy().into_owned());
        let project = Project::create(path, &name)?;
        if starter {
            builtin::write_default_environment(&project.scene_path(&project.file.default_scene)?)?;
        }
        self.open_project(path, None)?;
        self.save()?;
        Ok(())
    }

    /// Writes the current scene into the open project.
    pub fn save(&mut self) -> Result<PathBuf> {
        let project = self.project.as_ref().ok_or_else(|| anyhow!("no project is open; use Save As"))?;
        let path = project.scene_path(&self.scene_name)?;
        self.world.viewpoint = Some(self.camera.viewpoint());
        SceneFile::from_world(&self.world).save(&path)?;
        self.undo.mark_saved();
        self.refresh_dirty();
        Ok(path)
    }

    /// The scene path the next save writes (`None` without a project or for a bad name).
    pub fn scene_path(&self) -> Option<PathBuf> {
        self.project.as_ref().and_then(|p| p.scene_path(&self.scene_name).ok())
    }

    /// Applies pending world changes to the renderer. Without a renderer (yet) it does
    /// nothing: the journal keeps the changes for the renderer's first sync.
    pub fn sync_now(&mut self) -> &SyncReport {
        let Some(renderer) = self.renderer.as_mut() else {
            return &self.last_sync;
        };
        self.assets.set_limits(&self.limits);
        self.last_sync = self.sync.sync(&mut self.world, &mut renderer.scene, &mut self.assets);
        self.apply_render_settings();
        let Some(renderer) = self.renderer.as_mut() else {
            return &self.last_sync;
        };
        // Keep a scene without lights readable: a default sun, removed once the scene has one.
        let own_lights = renderer.scene.light_count() - u32::from(self.default_light.is_some());
        match (own_lights, self.default_light) {
            (0, None) => {
                let sun =
                    renderer::LightDesc::directional(Vec3::new(-0.4, -1.0, -0.6), Vec3::new(1.0, 0.97, 0.92), 4.0);
                self.default_light = Some(renderer.scene.insert_light(sun, renderer::Movability::Static));
            }
            (n, Some(id)) if n > 0 => {
                let _ = renderer.scene.remove_light(id);
                self.default_light = None;
            }
            _ => {}
        }
        &self.last_sync
    }

    /// Syncs and renders one frame of the viewport camera at `size`.
    pub fn frame(&mut self, size: (u32, u32)) -> Result<FrameStats> {
        self.frame_then(size, |_, _| {})
    }

    /// Like [`Self::frame`], with `after` recording into the frame's encoder once it is drawn
    /// (see [`renderer::Renderer::render_then`]).
    pub fn frame_then(
        &mut self,
        size: (u32, u32),
        after: impl FnOnce(&mut wgpu::CommandEncoder, &wgpu::Texture),
    ) -> Result<FrameStats> {
        self.ensure_renderer()?;
        self.sync_now();
        let camera = self.camera.camera();
        Ok(self.ensure_renderer()?.render_then(&camera, size, after)?)
    }

    /// The entity whose renderer object is `object` (a scan, done once per click).
    pub fn entity_of_object(&self, object: renderer::ObjectId) -> Option<u64> {
        let world = self.world.world();
        let mut query = world.query::<&ecs_bridge::RenderLink>();
        let entity = query.iter().find(|(_, link)| link.object == Some(object)).map(|(e, _)| e)?;
        self.world.id_of(entity)
    }

    /// GPU pick: the entity drawn at `pixel` (top-left origin) of a `size` viewport frame,
    /// rendered now and read back (tests and scripts; the GUI polls asynchronously).
    pub fn pick_object_at(&mut self, size: (u32, u32), pixel: [u32; 2]) -> Result<Option<u64>> {
        self.ensure_renderer()?;
        self.sync_now();
        let camera = self.camera.camera();
        let object = self.ensure_renderer()?.pick_now(&camera, size, pixel)?;
        Ok(object.and_then(|o| self.entity_of_object(o)))
    }

    /// Reads WGSL from `dir` from now on (e.g. a copy of `shaders/`); with `watch`, shaders
    /// saved there are validated off the render thread and taken in by the next [`Self::frame`].
    pub fn use_shader_folder(&mut self, dir: &Path, watch: bool) -> Result<()> {
        if !dir.is_dir() {
            bail!("shader folder {} does not exist", dir.display());
        }
        let renderer = self.ensure_renderer()?;
        renderer.set_shader_source(renderer::shader::ShaderSource::folder(dir))?;
        if watch {
            renderer.shaders_mut().enable_hot_reload(None).map_err(|e| anyhow!(e))?;
        }
        Ok(())
    }

    /// Renders and reads back one frame.
    pub fn screenshot(&mut self, size: (u32, u32)) -> Result<image::RgbaImage> {
        self.ensure_renderer()?;
        self.sync_now();
        let camera = self.camera.camera();
        Ok(self.ensure_renderer()?.render_to_image(&camera, size)?)
    }

    /// World-space bounds of `ids` and their subtrees, or of everything (bounding spheres).
    pub fn bounds(&self, ids: Option<&[u64]>) -> Option<(Vec3, Vec3)> {
        let entities: Vec<hecs::Entity> = match ids {
            Some(ids) => {
                ids.iter().filter_map(|id| self.world.entity(*id)).flat_map(|e| self.world.subtree(e)).collect()
            }
            None => self.world.hierarchy_order(),
        };
        // Entities without a mesh (lights, empties) still count, as small spheres.
        ecs_bridge::model_view::world_bounds(&self.world, &self.assets, entities, Some(0.25))
    }

    /// The outliner path of an entity: names from the root joined by `/`; a name shared by
    /// earlier siblings gets an index (`Cube[1]` is the second sibling named Cube).
    pub fn entity_path(&self, id: u64) -> Option<String> {
        let mut e = self.world.entity(id)?;
        let mut parts = Vec::new();
        loop {
            let name = self.world.name(e);
            let parent = self.world.parent(e);
            let siblings = parent.map_or_else(|| self.world.roots(), |p| self.world.children(p));
            let position = siblings.iter().position(|s| *s == e).unwrap_or(0);
            let earlier = siblings[..position].iter().filter(|s| self.world.name(**s) == name).count();
            parts.push(if earlier == 0 { name } else { format!("{name}[{earlier}]") });
            match parent {
                Some(p) => e = p,
                None => break,
            }
        }
        parts.reverse();
        Some(parts.join("/"))
    }

    /// The entity at an outliner path (see [`Self::entity_path`]).
    pub fn find_path(&self, path: &str) -> Option<u64> {
        let mut candidates = self.world.roots();
        let mut found = None;
        for part in path.split('/') {
            let (name, index) = match part.strip_suffix(']').and_then(|p| p.rsplit_once('[')) {
                Some((n, i)) => (n, i.parse::<usize>().ok()?),
                None => (part, 0),
            };
            let e = *candidates.iter().filter(|c| self.world.name(**c) == name).nth(index)?;
            found = Some(e);
            candidates = self.world.children(e);
        }
        found.and_then(|e| self.world.id_of(e))
    }

    /// Starts recording commands as script steps.
    pub fn start_recording(&mut self) {
        self.recording = Some(Vec::new());
        self.recorded_last_steps = 0;
    }

    /// Stops recording and returns the script of what was done.
    pub fn stop_recording(&mut self) -> crate::script::Script {
        crate::script::Script { size: (256, 256), steps: self.recording.take().unwrap_or_default() }
    }

    /// Puts the viewport camera where the camera entity named `name` is; `None` if there is none.
    pub fn look_through(&mut self, name: &str) -> Option<()> {
        let e = self
            .world
            .hierarchy_order()
            .into_iter()
            .find(|e| self.world.name(*e) == name && self.world.get::<ecs_bridge::CameraComponent>(*e).is_some())?;
        self.look_through_entity(e)
    }

    /// Puts the viewport camera where camera entity `e` is, with its projection (field of view
    /// or orthographic height) and clip planes; `None` if `e` has no camera. The viewport keeps
    /// its own aspect ratio (see [`ecs_bridge::CameraComponent::renderer_camera`]) and the
    /// projection stays through navigation (see [`OrbitCamera`]).
    pub fn look_through_entity(&mut self, e: hecs::Entity) -> Option<()> {
        let camera = self.world.get::<ecs_bridge::CameraComponent>(e)?;
        let m = self.world.compute_world_transform(e);
        let eye = m.transform_point3(Vec3::ZERO);
        let forward = m.transform_vector3(Vec3::NEG_Z).normalize_or(Vec3::NEG_Z);
        self.camera.distance_m = self.camera.distance_m.max(1.0);
        self.camera.target = eye + forward * self.camera.distance_m;
        self.camera.yaw_rad = (-forward.x).atan2(-forward.z);
        self.camera.pitch_rad = (-forward.y).asin();
        let far_m = match camera.projection {
            ecs_bridge::CameraProjection::Perspective { yfov_rad, zfar_m, .. } => {
                self.camera.fov_y_rad = yfov_rad.clamp(1e-3, std::f32::consts::PI - 1e-3);
                self.camera.ortho_half_height_m = None;
                zfar_m
            }
            ecs_bridge::CameraProjection::Orthographic { ymag_m, zfar_m, .. } => {
                self.camera.ortho_half_height_m = Some(ymag_m.abs().max(1e-6));
                Some(zfar_m)
            }
        };
        self.camera.clip_planes_m = Some((camera.znear_m, far_m));
        self.camera.through = self.world.id_of(e);
        Some(())
    }

    /// Whether the hidden or solo group mask changed since the renderer last got them (the
    /// window loop renders a frame then; neither touches the journal).
    pub fn group_visibility_pending(&self) -> bool {
        let Some(scene) = self.renderer.as_ref().map(|r| &r.scene) else {
            return false;
        };
        scene.hidden_groups() != self.world.hidden_groups() || scene.solo_groups() != self.world.solo_groups()
    }

    /// Points the viewport camera at the whole scene, leaving out objects far larger than the
    /// rest (a ground plane) unless they are all there is (see [`framing::framing_bounds`]).
    pub fn frame_all(&mut self) {
        let entities = self.world.hierarchy_order();
        if let Some((lo, hi)) = framing::framing_bounds(&self.world, &self.assets, entities, 0.25) {
            self.camera.frame_bounds(lo, hi);
        }
    }

    /// Points the viewport camera at the selection (F).
    pub fn frame_selection(&mut self) {
        let ids = self.selection.clone();
        if let Some((lo, hi)) = self.bounds(Some(&ids)) {
            self.camera.frame_bounds(lo, hi);
        }
    }

    fn push(
        &mut self,
        label: impl Into<String>,
        undo: Vec<Change>,
        redo: Vec<Change>,
        merge_key: Option<String>,
    ) -> Result<()> {
        for change in &redo {
            change.apply(&mut self.world)?;
        }
        self.undo.push(UndoEntry { label: label.into(), undo, redo, merge_key });
        self.refresh_dirty();
        Ok(())
    }

    fn records(&self, ids: &[u64]) -> Result<Vec<(EntityRecord, Option<usize>)>> {
        ids.iter()
            .map(|id| {
                let e = self.world.entity(*id).ok_or_else(|| anyhow!("no entity with id {id}"))?;
                let r = self.world.record_of(e).ok_or_else(|| anyhow!("no entity with id {id}"))?;
                Ok((r, self.world.sibling_index(e)))
            })
            .collect()
    }

    /// Ids among `ids` whose ancestors are not also in `ids` (so subtrees count once).
    fn top_level(&self, ids: &[u64]) -> Vec<u64> {
        ids.iter()
            .copied()
            .filter(|id| {
                let mut cursor = self.world.entity(*id).and_then(|e| self.world.parent(e));
                while let Some(p) = cursor {
                    if self.world.id_of(p).is_some_and(|pid| ids.contains(&pid)) {
                        return false;
                    }
                    cursor = self.world.parent(p);
                }
                true
            })
            .collect()
    }

    /// Runs one command. Errors are returned (the GUI shows them as toasts), never panics.
    ///
    /// While recording, a command that succeeded becomes the steps that replay it, in the
    /// order the commands ran (entity paths as they were before it ran); a command that
    /// merged into the previous undo entry (one drag) replaces that command's steps, so a
    /// drag or a typed value records one step.
    pub fn execute(&mut self, command: EditorCommand) -> Result<()> {
        let steps = self.recording.is_some().then(|| crate::script::step_from_command(self, &command));
        self.undo.take_last_push_merged();
        self.run_command(command)?;
        let merged = self.undo.take_last_push_merged();
        if let (Some(steps), Some(rec)) = (steps, &mut self.recording) {
            let steps = if merged {
                let previous = rec.split_off(rec.len().saturating_sub(self.recorded_last_steps));
                crate::script::merge_steps(&previous, steps)
            } else {
                steps
            };
            self.recorded_last_steps = steps.len();
            rec.extend(steps);
        }
        Ok(())
    }

    fn run_command(&mut self, command: EditorCommand) -> Result<()> {
        match command {
            EditorCommand::NewProject { path, overwrite } => self.new_project(&path, false, overwrite)?,
            EditorCommand::NewStarterProject { path, overwrite } => self.new_project(&path, true, overwrite)?,
            EditorCommand::OpenProject { path, scene } => {
                self.open_project(&path, scene.as_deref())?;
            }
            EditorCommand::Save => {
                self.save()?;
            }
            EditorCommand::SaveAs { path } => self.save_as(&path)?,
            EditorCommand::Import { file, parent, position } => self.import(&file, parent, position)?,
            EditorCommand::Select { ids, mode } => {
                let known: Vec<u64> = ids.into_iter().filter(|id| self.world.entity(*id).is_some()).collect();
                match mode {
                    SelectMode::Replace => self.selection = known,
                    SelectMode::Add => {
                        for id in known {
                            if !self.selection.contains(&id) {
                                self.selection.push(id);
                            }
                        }
                    }
                    SelectMode::Toggle => {
                        for id in known {
                            if let Some(i) = self.selection.iter().position(|s| *s == id) {
                                self.selection.remove(i);
                            } else {
                                self.selection.push(id);
                            }
                        }
                    }
                }
            }
            EditorCommand::Create { kind, parent, position } => {
                let mut record = kind.record();
                record.id = self.world.allocate_id();
                record.parent = parent.filter(|p| self.world.entity(*p).is_some());
                if let Some(p) = position {
                    record.translation = p;
                }
                let id = record.id;
                self.push(
                    format!("Create {}", kind.label()),
                    vec![Change::Despawn(vec![id])],
                    vec![Change::Spawn(vec![record])],
                    None,
                )?;
                self.selection = vec![id];
            }
            EditorCommand::Delete { ids } => {
                let top = self.top_level(&ids);
                if top.is_empty() {
                    return Ok(());
                }
                let mut records = Vec::new();
                let mut restore_order = Vec::new();
                for id in &top {
                    let e = self.world.entity(*id).ok_or_else(|| anyhow!("no entity with id {id}"))?;
                    records.extend(self.world.subtree_records(e));
                    restore_order.push((
                        self.world.record_of(e).ok_or_else(|| anyhow!("entity {id} vanished"))?,
                        self.world.sibling_index(e),
                    ));
                }
                let label = if top.len() == 1 {
                    format!("Delete {}", records[0].name)
                } else {
                    format!("Delete {} entities", top.len())
                };
                self.push(
                    label,
                    vec![Change::Spawn(records), Change::Restore(restore_order)],
                    vec![Change::Despawn(top)],
                    None,
                )?;
                self.selection.retain(|id| self.world.entity(*id).is_some());
            }
            EditorCommand::Duplicate { ids } => {
                let top = self.top_level(&ids);
                let mut spawned = Vec::new();
                let mut new_roots = Vec::new();
                for id in top {
                    let e = self.world.entity(id).ok_or_else(|| anyhow!("no entity with id {id}"))?;
                    let originals = self.world.subtree_records(e);
                    let mut remap = std::collections::HashMap::new();
                    for r in &originals {
                        remap.insert(r.id, self.world.allocate_id());
                    }
                    for (i, r) in originals.iter().enumerate() {
                        let mut copy = r.clone();
                        copy.id = remap[&r.id];
                        copy.parent = r.parent.map(|p| remap.get(&p).copied().unwrap_or(p));
                        if i == 0 {
                            copy.name = format!("{} copy", r.name);
                            new_roots.push(copy.id);
                        }
                        spawned.push(copy);
                    }
                }
                if spawned.is_empty() {
                    return Ok(());
                }
                self.push("Duplicate", vec![Change::Despawn(new_roots.clone())], vec![Change::Spawn(spawned)], None)?;
                self.selection = new_roots;
            }
            EditorCommand::Reparent { id, parent, index } => {
                let e = self.world.entity(id).ok_or_else(|| anyhow!("no entity with id {id}"))?;
                let parent_e = match parent {
                    Some(p) => Some(self.world.entity(p).ok_or_else(|| anyhow!("no entity with id {p}"))?),
                    None => None,
                };
                let before = self.records(&[id])?;
                // Apply on the world first to compute the kept world transform, then record.
                self.world.set_parent(e, parent_e, index, true)?;
                let after = self.records(&[id])?;
                self.undo.push(UndoEntry {
                    label: format!("Reparent {}", before[0].0.name),
                    undo: vec![Change::Restore(before)],
                    redo: vec![Change::Restore(after)],
                    merge_key: None,
                });
                self.refresh_dirty();
            }
            EditorCommand::Rename { id, name } => {
                let before = self.records(&[id])?;
                let mut after = before.clone();
                after[0].0.name = name.clone();
                self.push(
                    format!("Rename to {name}"),
                    vec![Change::Restore(before)],
                    vec![Change::Restore(after)],
                    None,
                )?;
            }
            EditorCommand::Edit { records, label, merge } => {
                let ids: Vec<u64> = records.iter().map(|r| r.id).collect();
                let before = self.records(&ids)?;
                let after: Vec<(EntityRecord, Option<usize>)> =
                    records.into_iter().zip(&before).map(|(r, (_, i))| (r, *i)).collect();
                self.push(label, vec![Change::Restore(before)], vec![Change::Restore(after)], merge)?;
            }
            EditorCommand::SetField { id, field, value } => {
                let before = self.records(&[id])?;
                let updated = commands::set_record_field(&before[0].0, &field, &value).map_err(|e| anyhow!("{e}"))?;
                self.push(
                    format!("Set {field}"),
                    vec![Change::Restore(before.clone())],
                    vec![Change::Restore(vec![(updated, before[0].1)])],
                    None,
                )?;
            }
            EditorCommand::SetMaterial { key, def, merge } => {
                let old = self.world.material(&key).cloned().map(Box::new);
                self.push(
                    format!("Edit material {key}"),
                    vec![Change::Material(key.clone(), old)],
                    vec![Change::Material(key, Some(def))],
                    merge,
                )?;
            }
            EditorCommand::SetGroups { ids, groups } => {
                let before = self.records(&ids)?;
                let after = before.iter().cloned().map(|(mut r, i)| {
                    r.groups = groups;
                    (r, i)
                });
                self.push(
                    "Assign groups",
                    vec![Change::Restore(before.clone())],
                    vec![Change::Restore(after.collect())],
                    None,
                )?;
            }
            EditorCommand::SetVisible { ids, visible } => {
                let before = self.records(&ids)?;
                let after = before.iter().cloned().map(|(mut r, i)| {
                    r.visible = visible;
                    (r, i)
                });
                let label = if visible { "Show" } else { "Hide" };
                self.push(label, vec![Change::Restore(before.clone())], vec![Change::Restore(after.collect())], None)?;
            }
            EditorCommand::SetHiddenGroups { mask } => {
                let old = self.world.hidden_groups();
                self.push("Group visibility", vec![Change::HiddenGroups(old)], vec![Change::HiddenGroups(mask)], None)?;
            }
            EditorCommand::SetSoloGroups { mask } => {
                let old = self.world.solo_groups();
                let label = if mask == 0 { "End solo" } else { "Solo groups" };
                self.push(label, vec![Change::SoloGroups(old)], vec![Change::SoloGroups(mask)], None)?;
            }
            EditorCommand::SetGroupDef { bit, def } => {
                if bit >= 64 {
                    bail!("group {bit} does not exist (groups are 0..64)");
                }
                let old = self.world.group_defs().get(&bit).cloned();
                let label = commands::group_def_label(bit, old.as_ref(), def.as_ref());
                self.push(label, vec![Change::GroupDef(bit, old)], vec![Change::GroupDef(bit, def)], None)?;
            }
            EditorCommand::SetRenderSettings { settings, merge } => {
                let old = self.world.render_settings.clone().map(Box::new);
                self.push(
                    "Render settings",
                    vec![Change::RenderSettings(old)],
                    vec![Change::RenderSettings(settings)],
                    merge,
                )?;
            }
            EditorCommand::Undo => {
                if let Some(entry) = self.undo.pop_undo() {
                    for change in &entry.undo {
                        change.apply(&mut self.world)?;
                    }
                    self.refresh_dirty();
                    self.selection.retain(|id| self.world.entity(*id).is_some());
                }
            }
            EditorCommand::Redo => {
                if let Some(entry) = self.undo.pop_redo() {
                    for change in &entry.redo {
                        change.apply(&mut self.world)?;
                    }
                    self.refresh_dirty();
                    self.selection.retain(|id| self.world.entity(*id).is_some());
                }
            }
        }
        Ok(())
    }

    fn import(&mut self, file: &Path, parent: Option<u64>, position: Option<[f32; 3]>) -> Result<()> {
        let prepared = self.import_job(file)?.run()?;
        // `execute` recorded this command already.
        let recording = self.recording.take();
        let result = self.finish_import(file, prepared, parent, position);
        self.recording = recording;
        result
    }

    /// The slow part of importing `file` as a job that may run on another thread (it reads
    /// and decodes the model and copies it into the project); pass its result to
    /// [`Self::finish_import`]. Fails at once without an open project.
    pub fn import_job(&self, file: &Path) -> Result<ImportJob> {
        let project = self.project.clone().ok_or_else(|| anyhow!("open or create a project before importing"))?;
        Ok(ImportJob { project, file: file.to_path_buf(), limits: self.limits.clone() })
    }

    /// Spawns a prepared import under `parent` at `position` as one undoable step (the
    /// `Import` command does both halves at once).
    pub fn finish_import(
        &mut self,
        file: &Path,
        prepared: PreparedImport,
        parent: Option<u64>,
        position: Option<[f32; 3]>,
    ) -> Result<()> {
        if self.recording.is_some() {
            // Imports run through here from the GUI's worker; record them like the command.
            let command = EditorCommand::Import { file: file.to_path_buf(), parent, position };
            let steps = crate::script::step_from_command(self, &command);
            self.recorded_last_steps = steps.len();
            if let Some(rec) = &mut self.recording {
                rec.extend(steps);
            }
        }
        let parent_e = parent.and_then(|p| self.world.entity(p));
        let summary = finish_import(&mut self.world, &mut self.assets, prepared, parent_e)?;
        for w in &summary.warnings {
            log::warn!("{}: {w}", file.display());
        }
        let root = summary.root;
        if let Some(p) = position {
            let mut t = self.world.get::<ecs_bridge::Transform>(root).unwrap_or_default();
            t.translation = Vec3::from(p);
            self.world.set_transform(root, t)?;
        }
        let root_id = self.world.id_of(root).ok_or_else(|| anyhow!("import produced no root"))?;
        let records = self.world.subtree_records(root);
        let materials: Vec<(String, MaterialDef)> = self
            .world
            .materials()
            .iter()
            .filter(|(k, _)| {
                k.starts_with(&format!(
                    "{}/",
                    Path::new(&summary.asset_path)
                        .file_stem()
                        .map_or_else(String::new, |s| s.to_string_lossy().into_owned())
                ))
            })
            .map(|(k, v)| (k.clone(), v.clone()))
            .collect();
        let mut redo: Vec<Change> =
            materials.iter().map(|(k, v)| Change::Material(k.clone(), Some(Box::new(v.clone())))).collect();
        redo.push(Change::Spawn(records));
        self.undo.push(UndoEntry {
            label: format!(
                "Import {}",
                file.file_name().map_or_else(String::new, |n| n.to_string_lossy().into_owned())
            ),
            undo: vec![Change::Despawn(vec![root_id])],
            redo,
            merge_key: None,
        });
        self.refresh_dirty();
        self.selection = vec![root_id];
        log::debug!(
            "imported {}: {} entities, {} meshes, {} materials, {} textures in {:.0} ms",
            file.display(),
            summary.entities,
            summary.meshes,
            summary.materials,
            summary.textures,
            summary.duration.as_secs_f64() * 1e3
        );
        self.last_import = Some(summary);
        Ok(())
    }

    /// Copies the project to the new or empty folder `path` (every scene, `assets/`, the models
    /// the scenes use from elsewhere in the project; the current scene, as it is now, becomes
    /// the default) and continues there. A folder inside the project is refused; on any
    /// refusal nothing is written.
    fn save_as(&mut self, path: &Path) -> Result<()> {
        self.world.viewpoint = Some(self.camera.viewpoint());
        let current = SceneFile::from_world(&self.world);
        let copy = ProjectCopy::plan(self.project.as_ref(), path, &self.scene_name, current, &self.limits)?;
        let project = copy.write().with_context(|| format!("saving the project as {}", path.display()))?;
        for warning in &copy.warnings {
            log::warn!("save as {}: {warning}", path.display());
        }
        // Asset references are project-relative and every file kept its place: the renderer's
        // meshes and textures stay valid, and later loads resolve inside the new folder.
        self.assets.set_root(&project.root);
        self.limits.textures.cache_dir = Some(ecs_bridge::texture_cache::cache_dir_of_project(&project.root));
        self.project = Some(project);
        self.undo.mark_saved();
        self.refresh_dirty();
        Ok(())
    }
}

/// The thread-safe half of an import ([`Editor::import_job`]).
#[derive(Debug, Clone)]
pub struct ImportJob {
    project: Project,
    file: PathBuf,
    limits: ImportLimits,
}

impl ImportJob {
    pub fn file(&self) -> &Path {
        &self.file
    }

    /// Reads, decodes and copies the model into the project (seconds for a large file).
    pub fn run(&self) -> Result<PreparedImport> {
        Ok(prepare_import(&self.project, &self.file, &self.limits)?)
    }
}
