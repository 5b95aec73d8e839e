//! The bridge between the ECS world and the renderer.
//!
//! **Writes are tracked.** [`TrackedWorld`] owns the `hecs::World`; callers read it freely
//! but write only through its setters (`set_transform`, `set_parent`, `spawn_record`,
//! `despawn_recursive`, ...), each of which appends a [`journal::ChangeEvent`] to the journal.
//!
//! **Sync once a frame.** [`SyncSystem::sync`] drains the journal, merges the events per
//! entity, recomputes world transforms for the changed subtrees only, and calls the
//! renderer's handle API (insert, update, remove objects and lights; materials by key).
//! Meshes and textures are resolved by [`AssetLibrary`] from project-relative asset
//! references, importing each model file once. A frame without changes costs nothing
//! (`SyncSystem::idle_frames` counts them).
//!
//! **Files.** A project is a folder with `project.ron`, `scenes/*.scene.ron` and `assets/`
//! ([`Project`], [`SceneFile`]); saves are deterministic and atomic. [`import`] reads glTF
//! and OBJ files; [`instantiate`] copies a model into a project and spawns its entities.

pub mod assets;
pub mod atomic_file;
pub mod components;
pub mod import;
pub mod instantiate;
pub mod journal;
pub mod materials;
pub mod model_view;
pub mod project;
pub mod project_copy;
pub mod project_path;
pub mod records;
pub mod render_settings;
pub mod scene_file;
pub mod sync;
pub mod texture_cache;
pub mod world;

pub use assets::AssetLibrary;
pub use components::*;
pub use materials::MaterialDef;
pub use project::Project;
pub use records::{CameraRecord, EntityRecord, LightKindDef, LightRecord, MovabilityDef, OrthographicRecord};
pub use render_settings::RenderSettingsDef;
pub use scene_file::{FileError, SceneFile};
pub use sync::{SyncReport, SyncSystem};
pub use world::{GroupDef, TrackedWorld, Viewpoint, WorldError};
