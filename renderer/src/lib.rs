//! A GPU-driven deferred renderer on wgpu.
//!
//! **The scene lives on the GPU.** Callers insert meshes, textures, materials, objects and
//! lights through [`Scene::insert_actor`] and get typed generational handles back
//! ([`MeshId`], [`ObjectId`], ...). Edits through those handles write a CPU mirror and mark
//! slots dirty; nothing is uploaded until [`Renderer::render`] flushes the dirty runs, so a
//! frame in which nothing changed uploads zero bytes ([`FrameStats::bytes_uploaded`]).
//!
//! **One frame** ([`Renderer::render`]): flush the scene; write the frame uniform if the view
//! changed; fit the shadow cascades of the first shadow-casting directional light on the CPU
//! ([`shadow`]: PSSM splits, bounding spheres snapped to texels) and write their uniforms when
//! they changed; run the [`graph::RenderGraph`]: `shadow_cull` (the culling compute once per
//! cascade with that cascade's planes), `shadow_atlas` (the same indirect draws into a
//! `Depth32Float` array, forward Z), `sky_lut` and `ibl` (only when the sun or the atmosphere
//! changed, see [`sky`] and [`environment`]: Hillaire's transmittance, multiple-scattering and
//! sky-view LUTs, then the prefiltered specular and irradiance cubemaps and the BRDF LUT; a
//! steady frame records neither), `cull` (compute: every instance's bounding sphere
//! against the frustum and the hidden groups, compacted into `DrawIndexedIndirect` commands,
//! one per mesh section and sidedness; with [`occlusion`] culling also phase 1 against last
//! frame's Hi-Z pyramid), `depth_prepass` (reverse-Z), `hiz` (the pyramid from that depth) and
//! `occlusion_cull` (phase 2: what phase 1 rejected, against the new pyramid, drawn this frame),
//! `gbuffer`, `gtao` ([`ao`]: ground-truth ambient occlusion, denoised and accumulated over
//! frames, applied to ambient light only), `lighting`
//! (Cook-Torrance with physical light units, cascaded PCF/PCSS shadows, the sun attenuated by
//! the atmosphere, image-based ambient with specular occlusion, the sky behind geometry) and
//! `tonemap` (ACES,
//! exposure from EV100) into an sRGB output texture. Geometry passes draw with `multi_draw_indexed_indirect_count` in
//! the full tier and `multi_draw_indexed_indirect` with zero instance counts in the portable
//! tier, so the CPU records the same handful of commands whether there are ten objects or a
//! million. Each pass is timed on the CPU and, where supported, with GPU timestamps.
//!
//! **Tiers** ([`device::Tier`]): *full* has bindless textures, indirect-count draws and
//! timestamps; *portable* has none and samples textures from 2D arrays grouped by size.
//! `RENDERER_TIER=portable` forces the portable tier.

pub mod ao;
pub mod assets;
pub mod baseline;
pub mod camera;
pub mod debug_view;
pub mod demo;
pub mod device;
pub mod environment;
pub mod feature_scenes;
pub mod frame;
pub mod gpu_types;
pub mod graph;
pub mod handles;
pub mod headless;
pub mod image_diff;
pub mod occlusion;
pub mod passes;
pub mod primitives;
pub mod quality;
mod renderer;
pub mod scene;
pub mod shader;
pub mod shadow;
pub mod sky;

pub use ao::{AoResolution, AoSettings};
pub use assets::*;
pub use camera::Camera;
pub use device::{AdapterPreference, Capabilities, GpuContext, Tier};
pub use handles::{LightId, MaterialId, MeshId, ObjectId, StaleHandle, TextureId};
pub use quality::QualityPreset;
pub use renderer::{DebugView, FrameStats, RenderError, RenderSettings, Renderer, TIMING_HISTORY};
pub use scene::{Movability, ObjectDesc, Scene, SceneActor, SceneActorId, SceneError};
pub use shadow::{ShadowQuality, ShadowSettings};
pub use sky::SkySettings;
