//! The one hot-reload mechanism for pass pipelines: a pass keeps its pipelines (and whatever
//! it creates with them) in a [`Reloadable`] and builds them through [`Reloadable::prepare`].
//! That notes which shaders the build loaded, builds again when one of them was reloaded, and
//! builds inside a wgpu validation error scope: a failed build keeps the last good pipelines.

use crate::graph::PrepareContext;

/// Pipelines of a pass that follow their shaders' reloads.
pub struct Reloadable<T> {
    value: Option<T>,
    /// Shaders the last build loaded.
    shaders: Vec<String>,
    /// Library serial of the last build attempt (`None`: never tried).
    attempted_at: Option<u64>,
    generation: u64,
}

impl<T> Default for Reloadable<T> {
    fn default() -> Self {
        Self { value: None, shaders: Vec::new(), attempted_at: None, generation: 0 }
    }
}

impl<T> Reloadable<T> {
    /// Builds with `create` on first use and again after one of its shaders was reloaded;
    /// [`Self::get`] then gives the current (last good) pipelines.
    pub fn prepare(&mut self, ctx: &PrepareContext<'_>, create: impl FnOnce(&PrepareContext<'_>) -> Option<T>) {
        let library = ctx.shaders;
        let due = self.attempted_at.is_none_or(|at| library.changed_since(&self.shaders, at));
        if !due {
            return;
        }
        let serial = library.serial();
        let start = std::time::Instant::now();
        library.begin_recording();
        let scope = ctx.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let built = create(ctx);
        let error = pollster::block_on(scope.pop());
        let used = library.end_recording();
        self.attempted_at = Some(serial);
        if !used.is_empty() {
            self.shaders = used;
        }
        match (built, error) {
            (Some(value), None) => {
                if self.value.is_some() {
                    let ms = start.elapsed().as_secs_f64() * 1e3;
                    log::info!("rebuilt pipelines of {} in {ms:.0} ms", self.shaders.join(", "));
                }
                self.value = Some(value);
                self.generation += 1;
            }
            (_, Some(error)) => library.pipeline_failed(&self.shaders, &error.to_string()),
            // A shader error, reported where the shader was loaded.
            (None, None) => {}
        }
    }

    /// The current pipelines, if any build succeeded.
    pub fn get(&self) -> Option<&T> {
        self.value.as_ref()
    }

    /// Counts successful builds: key bind groups or cached results on it so they follow a
    /// reload.
    pub fn generation(&self) -> u64 {
        self.generation
    }
}
