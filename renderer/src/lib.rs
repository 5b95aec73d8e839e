//! A GPU-driven deferred renderer on wgpu.
//!
//! **The scene lives on the GPU.** Callers insert meshes, textures, materials, objects and
//! lights through [`Scene::insert_actor`] and get typed generational handles back
//! ([`MeshId`], [`ObjectId`], ...). Edits through those handles write a CPU mirror and mark
//! slots dirty; nothing is uploaded until [`Renderer::render`] flushes the dirty runs, so a
//! frame in which nothing changed uploads zero bytes ([`FrameStats::bytes_uploaded`]).
//!
//! **One frame** ([`Renderer::render`]): flush the scene; write the frame uniform if the view
//! changed; fit the shadow cascades of the sun (the brightest shadow-casting directional
//! light, [`Scene::sun_light_id`]) on the CPU ([`shadow`]: PSSM splits, bounding spheres
//! snapped to texels) and write their uniforms when they changed; run the [`graph::RenderGraph`]: `shadow_cull` (the culling compute once per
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
//! `tonemap` (exposure from EV100; none, ACES fitted, Khronos PBR Neutral or AgX; sRGB or
//! gamma 2.2; see [`output`]) into an sRGB output texture, then `transparent` (blended
//! instances sorted back to front on the CPU, see [`transparent`]). Geometry passes draw with `multi_draw_indexed_indirect_count` in
//! the full tier and `multi_draw_indexed_indirect` with zero instance counts in the portable
//! tier, so the CPU records the same handful of commands whether there are ten objects or a
//! million. Each pass is timed on the CPU and, where supported, with GPU timestamps.
//!
//! **Tiers** ([`device::Tier`]): *full* has bindless textures, indirect-count draws and
//! timestamps; *portable* has none and samples textures from 2D arrays grouped by size.
//! `RENDERER_TIER=portable` forces the portable tier.
//!
//! **Shaders** ([`shader`], [`shader_library`], [`shader_watch`], [`reloadable`]): WGSL comes
//! from the shader folder (`RENDERER_SHADER_DIR`, else the source tree's `shaders/`) or the
//! embedded copies. With hot reload on, a watcher thread validates saved shaders and their
//! importers with naga; [`Renderer::render`] takes the results in, and each pass's
//! [`reloadable::Reloadable`] pipelines rebuild inside an error scope, keeping the last good
//! ones on failure.

pub mod ao;
pub mod assets;
pub mod baseline;
pub mod block_texture;
pub mod camera;
pub mod convergence;
pub mod debug_view;
pub mod demo;
pub mod device;
pub mod environment;
pub mod feature_scenes;
pub mod frame;
pub mod gpu_errors;
pub mod gpu_types;
pub mod graph;
pub mod handles;
pub mod headless;
pub mod image_diff;
pub mod mips;
pub mod occlusion;
pub mod output;
pub mod passes;
pub mod picking;
pub mod preset;
pub mod primitives;
pub mod quality;
pub mod reloadable;
mod renderer;
pub mod scene;
pub mod shader;
pub mod shader_cost;
pub mod shader_library;
pub mod shader_watch;
pub mod shadow;
pub mod sky;
pub mod transparent;

pub use ao::{AoResolution, AoSettings};
pub use assets::*;
pub use camera::{Camera, ORTHOGRAPHIC_DEFAULT_DEPTH_M, Projection};
pub use device::{AdapterPreference, Capabilities, DeviceOptions, GpuContext, Tier};
pub use handles::{LightId, MaterialId, MeshId, ObjectId, StaleHandle, TextureId};
pub use output::{DisplaySettings, OutputEncoding, Tonemapper, ViewSettings};
pub use picking::PickResult;
pub use quality::QualityPreset;
pub use renderer::{DebugView, FrameSpan, FrameStats, RenderError, RenderSettings, Renderer, TIMING_HISTORY};
pub use scene::{
    Limit, LimitExceeded, Movability, ObjectDesc, Scene, SceneActor, SceneActorId, SceneError, SceneLimits, SceneMemory,
};
pub use shader_library::{ShaderLibrary, ShaderState, ShaderStatus};
pub use shadow::{ShadowQuality, ShadowSettings};
pub use sky::SkySettings;
