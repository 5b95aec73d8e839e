//! Adapter choice, device creation and capability tiers.
//!
//! A real GPU is preferred, then software Vulkan (lavapipe), then the GL backend. Tests ask
//! for a CPU adapter so their images are stable. The tier decides which code paths run:
//! *full* needs bindless textures, indirect-count draws and timestamps; *portable* needs none.

use std::fmt;
use std::sync::Arc;

use crate::gpu_errors::UncapturedErrors;

/// Environment variable that forces the portable tier when set to `portable`.
pub const TIER_ENV: &str = "RENDERER_TIER";
/// Environment variable choosing the adapter: `gpu`, `cpu` or `gl`.
pub const ADAPTER_ENV: &str = "RENDERER_ADAPTER";
/// Environment variable that, set to `1`, runs as if the adapter lacked
/// `INDIRECT_FIRST_INSTANCE` (the per-bucket draw fallback of `passes::bucket_draws`).
pub const NO_FIRST_INSTANCE_ENV: &str = "RENDERER_NO_FIRST_INSTANCE";
/// Environment variable that, set to `1`, runs as if the adapter lacked
/// `TEXTURE_COMPRESSION_BC` (block-compressed textures are decoded to RGBA8).
pub const NO_BC_ENV: &str = "RENDERER_NO_BC";

/// What device creation may be told to leave out, whatever the adapter offers (tests cover
/// the portable tier and the fallbacks this way on any machine).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct DeviceOptions {
    /// The portable tier (also forced by [`TIER_ENV`]).
    pub force_portable: bool,
    /// No `INDIRECT_FIRST_INSTANCE` (also forced by [`NO_FIRST_INSTANCE_ENV`]).
    pub force_no_first_instance: bool,
    /// No `TEXTURE_COMPRESSION_BC`: block-compressed textures are decoded to RGBA8 (also
    /// forced by [`NO_BC_ENV`]).
    pub force_no_bc: bool,
}

impl DeviceOptions {
    /// These options with whatever the environment variables force added.
    fn with_env(self) -> Self {
        Self {
            force_portable: self.force_portable
                || std::env::var(TIER_ENV).is_ok_and(|v| v.eq_ignore_ascii_case("portable")),
            force_no_first_instance: self.force_no_first_instance
                || std::env::var(NO_FIRST_INSTANCE_ENV).is_ok_and(|v| v == "1"),
            force_no_bc: self.force_no_bc || std::env::var(NO_BC_ENV).is_ok_and(|v| v == "1"),
        }
    }
}

/// Which adapters to try first.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum AdapterPreference {
    /// Discrete or integrated GPU, then CPU Vulkan, then GL.
    #[default]
    HighPerformance,
    /// Software Vulkan first: deterministic images for tests.
    Cpu,
    /// Only the GL backend.
    Gl,
}

impl AdapterPreference {
    /// Reads [`ADAPTER_ENV`], falling back to `default`.
    pub fn from_env_or(default: Self) -> Self {
        match std::env::var(ADAPTER_ENV).as_deref() {
            Ok("cpu") => Self::Cpu,
            Ok("gl") => Self::Gl,
            Ok("gpu") => Self::HighPerformance,
            _ => default,
        }
    }
}

/// Capability tier the renderer runs in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Tier {
    Full,
    Portable,
}

impl fmt::Display for Tier {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Full => "full",
            Self::Portable => "portable",
        })
    }
}

/// What the device can do, decided once at start-up.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Capabilities {
    pub tier: Tier,
    /// Binding arrays of textures with non-uniform indexing.
    pub bindless_textures: bool,
    pub indirect_count: bool,
    /// GPU timestamps around passes.
    pub timestamps: bool,
    /// `first_instance` honoured in indirect draws. Without it the geometry passes issue one
    /// indirect draw per draw bucket with the bucket's start in a uniform
    /// (`passes::bucket_draws`).
    pub indirect_first_instance: bool,
    pub max_bindless_textures: u32,
    pub max_storage_binding_bytes: u64,
    /// BC formats can be sampled (`TEXTURE_COMPRESSION_BC`): used for material textures in the
    /// full tier.
    pub bc_textures: bool,
}

#[derive(Debug, thiserror::Error)]
pub enum DeviceError {
    #[error("no graphics adapter found (tried {0})")]
    NoAdapter(String),
    #[error("could not create a device on {adapter}: {source}")]
    RequestDevice { adapter: String, source: wgpu::RequestDeviceError },
    #[error("{adapter} cannot hold the G-buffer: it needs {needed}, the adapter allows {allowed}")]
    GBufferTooLarge { adapter: String, needed: String, allowed: String },
}

/// The wgpu objects every part of the renderer shares.
pub struct GpuContext {
    pub instance: wgpu::Instance,
    pub adapter: wgpu::Adapter,
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub caps: Capabilities,
    /// wgpu errors nobody caught with an error scope: logged, counted and kept here (bounded,
    /// repeats folded) for the editor's console and toasts; never a panic.
    pub uncaptured_errors: Arc<UncapturedErrors>,
}

const BINDLESS: wgpu::Features = wgpu::Features::TEXTURE_BINDING_ARRAY
    .union(wgpu::Features::SAMPLED_TEXTURE_AND_STORAGE_BUFFER_ARRAY_NON_UNIFORM_INDEXING);

/// Most textures a bindless material table addresses.
pub const MAX_BINDLESS_TEXTURES: u32 = 1024;

impl GpuContext {
    /// Creates a headless context (no surface); [`TIER_ENV`] may force the portable tier.
    pub fn new_headless(preference: AdapterPreference) -> Result<Self, DeviceError> {
        Self::new_headless_with_tier(preference, false)
    }

    /// Like [`Self::new_headless`], with the portable tier forced when `force_portable`.
    pub fn new_headless_with_tier(preference: AdapterPreference, force_portable: bool) -> Result<Self, DeviceError> {
        Self::new_headless_with_options(preference, DeviceOptions { force_portable, ..DeviceOptions::default() })
    }

    /// Like [`Self::new_headless`], leaving out what `options` force off.
    pub fn new_headless_with_options(
        preference: AdapterPreference,
        options: DeviceOptions,
    ) -> Result<Self, DeviceError> {
        // Native backends first; the GL backend only when they offer nothing (or GL is asked
        // for), which also keeps EGL's probing noise out of the log.
        let make = |backends| {
            wgpu::Instance::new(wgpu::InstanceDescriptor {
                backends,
                ..wgpu::InstanceDescriptor::new_without_display_handle()
            })
        };
        let mut tried = Vec::new();
        if preference != AdapterPreference::Gl {
            let instance = make(wgpu::Backends::VULKAN | wgpu::Backends::METAL | wgpu::Backends::DX12);
            match pick_adapter(&instance, preference) {
                Ok(adapter) => return Self::from_adapter_with_options(instance, adapter, options),
                Err(DeviceError::NoAdapter(names)) => tried.push(names),
                Err(e) => return Err(e),
            }
        }
        let instance = make(wgpu::Backends::GL);
        let adapter = pick_adapter(&instance, AdapterPreference::Gl).map_err(|e| match e {
            DeviceError::NoAdapter(names) => {
                tried.push(names);
                DeviceError::NoAdapter(tried.join("; "))
            }
            other => other,
        })?;
        Self::from_adapter_with_options(instance, adapter, options)
    }

    /// Creates the device on a chosen adapter, deciding the tier.
    pub fn from_adapter(
        instance: wgpu::Instance,
        adapter: wgpu::Adapter,
        force_portable: bool,
    ) -> Result<Self, DeviceError> {
        Self::from_adapter_with_options(instance, adapter, DeviceOptions { force_portable, ..DeviceOptions::default() })
    }

    /// Like [`Self::from_adapter`], leaving out what `options` force off.
    pub fn from_adapter_with_options(
        instance: wgpu::Instance,
        adapter: wgpu::Adapter,
        options: DeviceOptions,
    ) -> Result<Self, DeviceError> {
        let info = adapter.get_info();
        let available = adapter.features();
        let limits = adapter.limits();
        let options = options.with_env();
        let forced_portable = options.force_portable;

        // GL timestamps have come back with end before begin: treat them as unavailable.
        let timestamps_usable = info.backend != wgpu::Backend::Gl;
        let bindless =
            available.contains(BINDLESS) && limits.max_binding_array_elements_per_shader_stage >= MAX_BINDLESS_TEXTURES;
        let full = !forced_portable
            && bindless
            && available.contains(wgpu::Features::MULTI_DRAW_INDIRECT_COUNT)
            && timestamps_usable
            && available.contains(wgpu::Features::TIMESTAMP_QUERY);

        let mut features = wgpu::Features::empty();
        let optional = wgpu::Features::INDIRECT_FIRST_INSTANCE | wgpu::Features::TIMESTAMP_QUERY_INSIDE_ENCODERS;
        features |= available & optional;
        if options.force_no_first_instance {
            features.remove(wgpu::Features::INDIRECT_FIRST_INSTANCE);
        }
        if !options.force_no_bc {
            features |= available & wgpu::Features::TEXTURE_COMPRESSION_BC;
        }
        if !forced_portable && timestamps_usable && available.contains(wgpu::Features::TIMESTAMP_QUERY) {
            features |= wgpu::Features::TIMESTAMP_QUERY;
        }
        if full {
            features |= BINDLESS | wgpu::Features::MULTI_DRAW_INDIRECT_COUNT;
        }
        if forced_portable || !timestamps_usable {
            features.remove(wgpu::Features::TIMESTAMP_QUERY_INSIDE_ENCODERS);
        }

        let mut required_limits = wgpu::Limits::downlevel_defaults().using_resolution(limits.clone());
        required_limits.max_storage_buffer_binding_size = limits.max_storage_buffer_binding_size;
        required_limits.max_buffer_size = limits.max_buffer_size;
        required_limits.max_storage_buffers_per_shader_stage = limits.max_storage_buffers_per_shader_stage.min(8);
        required_limits.max_sampled_textures_per_shader_stage = limits.max_sampled_textures_per_shader_stage.min(16);
        required_limits.max_compute_workgroup_size_x = limits.max_compute_workgroup_size_x.min(256);
        required_limits.max_compute_invocations_per_workgroup = limits.max_compute_invocations_per_workgroup.min(256);
        required_limits.max_compute_workgroups_per_dimension = limits.max_compute_workgroups_per_dimension;
        required_limits.max_texture_array_layers = limits.max_texture_array_layers;
        required_limits.max_color_attachment_bytes_per_sample = limits.max_color_attachment_bytes_per_sample;
        required_limits.max_color_attachments = limits.max_color_attachments;
        let (targets, bytes) = crate::passes::gbuffer_footprint();
        if limits.max_color_attachments < targets || limits.max_color_attachment_bytes_per_sample < bytes {
            return Err(DeviceError::GBufferTooLarge {
                adapter: info.name.clone(),
                needed: format!("{targets} colour targets of {bytes} bytes a pixel"),
                allowed: format!(
                    "{} of {} bytes",
                    limits.max_color_attachments, limits.max_color_attachment_bytes_per_sample
                ),
            });
        }
        if full {
            required_limits.max_binding_array_elements_per_shader_stage = MAX_BINDLESS_TEXTURES;
        }

        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("renderer"),
            required_features: features,
            required_limits: required_limits.clone(),
            experimental_features: wgpu::ExperimentalFeatures::disabled(),
            memory_hints: wgpu::MemoryHints::Performance,
            trace: wgpu::Trace::Off,
        }))
        .map_err(|source| DeviceError::RequestDevice { adapter: info.name.clone(), source })?;

        let caps = Capabilities {
            tier: if full { Tier::Full } else { Tier::Portable },
            bindless_textures: full,
            indirect_count: full,
            timestamps: features.contains(wgpu::Features::TIMESTAMP_QUERY),
            indirect_first_instance: features.contains(wgpu::Features::INDIRECT_FIRST_INSTANCE),
            max_bindless_textures: if full { MAX_BINDLESS_TEXTURES } else { 0 },
            max_storage_binding_bytes: required_limits.max_storage_buffer_binding_size,
            bc_textures: features.contains(wgpu::Features::TEXTURE_COMPRESSION_BC),
        };
        log::info!(
            "renderer: {} ({:?}, {:?}), tier {}{}: bindless {}, indirect-count {}, timestamps {}, \
             indirect first-instance {}, BC textures {}",
            info.name,
            info.backend,
            info.device_type,
            caps.tier,
            if forced_portable { " (forced)" } else { "" },
            caps.bindless_textures,
            caps.indirect_count,
            caps.timestamps,
            caps.indirect_first_instance,
            caps.bc_textures,
        );
        if !caps.indirect_first_instance {
            let reason =
                if options.force_no_first_instance && available.contains(wgpu::Features::INDIRECT_FIRST_INSTANCE) {
                    "forced off (RENDERER_NO_FIRST_INSTANCE or DeviceOptions)"
                } else {
                    "the adapter lacks INDIRECT_FIRST_INSTANCE"
                };
            log::warn!(
                "renderer: indirect draws cannot start at an instance offset ({reason}): each draw bucket is drawn \
                 with its own indirect call and its start in the visible list passed in a uniform"
            );
        }
        let uncaptured_errors = Arc::new(UncapturedErrors::default());
        let sink = uncaptured_errors.clone();
        device.on_uncaptured_error(Arc::new(move |error: wgpu::Error| sink.record(&error.to_string())));
        Ok(Self { instance, adapter, device, queue, caps, uncaptured_errors })
    }

    /// Errors reported by wgpu outside error scopes since start-up.
    pub fn error_count(&self) -> usize {
        usize::try_from(self.uncaptured_errors.total()).unwrap_or(usize::MAX)
    }

    /// One line describing the adapter and tier, for logs and reports.
    pub fn describe(&self) -> String {
        let info = self.adapter.get_info();
        let first_instance = if self.caps.indirect_first_instance { "" } else { ", per-bucket indirect draws" };
        format!("{} ({:?}), tier {}{first_instance}", info.name, info.backend, self.caps.tier)
    }
}

fn rank(adapter: &wgpu::Adapter, preference: AdapterPreference) -> Option<u32> {
    let info = adapter.get_info();
    let is_gl = info.backend == wgpu::Backend::Gl;
    let is_cpu = info.device_type == wgpu::DeviceType::Cpu;
    match preference {
        AdapterPreference::Gl => is_gl.then_some(0),
        AdapterPreference::Cpu => Some(match (is_gl, is_cpu) {
            (false, true) => 0,
            (false, false) => 1,
            (true, _) => 2,
        }),
        AdapterPreference::HighPerformance => Some(match (is_gl, info.device_type) {
            (false, wgpu::DeviceType::DiscreteGpu) => 0,
            (false, wgpu::DeviceType::IntegratedGpu) => 1,
            (false, wgpu::DeviceType::VirtualGpu | wgpu::DeviceType::Other) => 2,
            (false, wgpu::DeviceType::Cpu) => 3,
            (true, _) => 4,
        }),
    }
}

fn pick_adapter(instance: &wgpu::Instance, preference: AdapterPreference) -> Result<wgpu::Adapter, DeviceError> {
    let adapters = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::all()));
    let names: Vec<String> = adapters
        .iter()
        .map(|a| {
            let i = a.get_info();
            format!("{} ({:?})", i.name, i.backend)
        })
        .collect();
    log::debug!("adapters: {}", names.join(", "));
    adapters
        .into_iter()
        .filter_map(|a| rank(&a, preference).map(|r| (r, a)))
        .min_by_key(|(r, _)| *r)
        .map(|(_, a)| a)
        .ok_or_else(|| DeviceError::NoAdapter(if names.is_empty() { "none found".into() } else { names.join(", ") }))
}
