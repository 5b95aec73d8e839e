//! The editor's renderer, made on first need. An editor from [`Editor::new_headless`] edits,
//! imports and saves without a GPU; the first step that renders, reads back or picks creates
//! the renderer, which then syncs the whole world (nothing was synced before it existed).

use anyhow::{Context, Result, anyhow};
use ecs_bridge::SyncSystem;
use renderer::{AdapterPreference, GpuContext, Renderer};

use super::{Editor, render_settings};

/// Makes the renderer of an editor that started without one.
pub type RendererFactory = Box<dyn FnMut() -> Result<Renderer>>;

/// A renderer on the best adapter (`RENDERER_ADAPTER` may say otherwise).
pub fn headless_renderer() -> Result<Renderer> {
    let gpu = GpuContext::new_headless(AdapterPreference::from_env_or(AdapterPreference::HighPerformance))?;
    log::info!("rendering on {}", gpu.describe());
    Ok(Renderer::new(gpu)?)
}

impl Editor {
    /// An editor without a renderer yet: commands, imports and saves need no GPU; the first
    /// frame, screenshot or pick creates one with [`headless_renderer`] (scripts, the CLI).
    pub fn new_headless() -> Self {
        Self::new_lazy(Box::new(headless_renderer))
    }

    /// An editor whose renderer `make` creates on first need.
    pub fn new_lazy(make: RendererFactory) -> Self {
        Self::with_renderer(None, Some(make))
    }

    /// The renderer, once there is one.
    pub fn renderer(&self) -> Option<&Renderer> {
        self.renderer.as_ref()
    }

    /// The renderer, once there is one (settings, passes, shaders).
    pub fn renderer_mut(&mut self) -> Option<&mut Renderer> {
        self.renderer.as_mut()
    }

    /// The renderer, created now (and the whole world synced into it) when there is none yet.
    /// Fails, saying so, where no adapter can be found.
    pub fn ensure_renderer(&mut self) -> Result<&mut Renderer> {
        if self.renderer.is_none() {
            let make = self.make_renderer.as_mut().ok_or_else(|| anyhow!("this editor has no renderer"))?;
            let renderer = make().context("this step renders, and no GPU adapter is available to render with")?;
            self.renderer = Some(renderer);
            self.sync = SyncSystem::new();
            self.default_light = None;
            self.applied_render = render_settings::AppliedRenderSettings::default();
            // Whatever the journal holds, the fresh renderer gets everything.
            self.world.journal_everything();
            self.sync_now();
        }
        self.renderer.as_mut().ok_or_else(|| anyhow!("this editor has no renderer"))
    }
}
