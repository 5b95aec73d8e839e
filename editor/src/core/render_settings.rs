//! Applies the scene's render settings (`TrackedWorld::render_settings`) to the renderer when
//! they change, and keeps the reference preset's light in the renderer's scene while they ask
//! for it (a renderer light, never an entity, like the default viewport light).

use renderer::Movability;
use renderer::preset::Preset;

use super::Editor;

/// What was last applied.
#[derive(Default)]
pub(super) struct AppliedRenderSettings {
    settings: Option<ecs_bridge::RenderSettingsDef>,
    lights: Vec<renderer::LightId>,
    /// The renderer's shadow and ambient occlusion settings from before the scene chose a
    /// quality or the ambient occlusion switch, put back when it no longer does (an undo).
    quality_baseline: Option<(renderer::shadow::ShadowSettings, renderer::ao::AoSettings)>,
}

/// Whether the settings choose a quality preset or ambient occlusion.
fn chooses_quality(def: Option<&ecs_bridge::RenderSettingsDef>) -> bool {
    def.is_some_and(|d| d.quality.is_some() || d.ambient_occlusion.is_some())
}

impl Editor {
    /// Whether the scene's render settings changed since the renderer last got them (an undo).
    pub fn render_settings_pending(&self) -> bool {
        self.world.render_settings != self.applied_render.settings
    }

    /// Called by every sync: cheap when nothing changed (one comparison).
    pub(super) fn apply_render_settings(&mut self) {
        let wanted = self.world.render_settings.clone();
        let Some(renderer) = self.renderer.as_mut() else {
            return;
        };
        if wanted == self.applied_render.settings {
            return;
        }
        let settings = &mut renderer.settings;
        match (chooses_quality(wanted.as_ref()), self.applied_render.quality_baseline) {
            (true, None) => self.applied_render.quality_baseline = Some((settings.shadows, settings.ao)),
            (false, Some((shadows, ao))) => {
                (settings.shadows, settings.ao) = (shadows, ao);
                self.applied_render.quality_baseline = None;
            }
            // Another choice: from the baseline again, so a cleared switch leaves no trace.
            (true, Some((shadows, ao))) => (settings.shadows, settings.ao) = (shadows, ao),
            (false, None) => {}
        }
        match &wanted {
            Some(def) => def.apply(&mut renderer.settings),
            // Cleared: back to the defaults for the covered fields.
            None if self.applied_render.settings.is_some() => {
                ecs_bridge::RenderSettingsDef::default().apply(&mut renderer.settings);
            }
            None => {}
        }
        let want_light = wanted.as_ref().is_some_and(|d| d.reference_light);
        if want_light && self.applied_render.lights.is_empty() {
            for light in Preset::Reference.lights() {
                self.applied_render.lights.push(renderer.scene.insert_light(light, Movability::Static));
            }
        } else if !want_light {
            for id in self.applied_render.lights.drain(..) {
                let _ = renderer.scene.remove_light(id);
            }
        }
        self.applied_render.settings = wanted;
    }

    /// Sets the scene's render settings to a named preset (undoable, saved with the scene).
    pub fn apply_preset(&mut self, name: &str) -> anyhow::Result<()> {
        let preset = Preset::from_name(name).ok_or_else(|| {
            let names: Vec<&str> = Preset::ALL.iter().map(|p| p.name()).collect();
            anyhow::anyhow!("no render preset '{name}' (presets: {})", names.join(", "))
        })?;
        let def = ecs_bridge::RenderSettingsDef::preset(preset);
        self.execute(super::EditorCommand::SetRenderSettings { settings: Some(Box::new(def)), merge: None })
    }
}
