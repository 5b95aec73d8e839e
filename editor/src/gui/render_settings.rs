//! The Render Settings panel: presets (default, reference), then the scene's tonemapper,
//! output encoding, exposure, ambient and image-based light intensity, sky, shadows, flat
//! background, camera field of view and clip planes, anti-aliasing, the reference light, and the
//! quality preset and ambient occlusion switch of the command line (`--quality`, `--ao`).
//! Every edit is an undoable `SetRenderSettings` command saved with the scene; slider drags
//! merge into one undo step.

use ecs_bridge::RenderSettingsDef;
use ecs_bridge::render_settings::{EncodingDef, QualityDef, TonemapperDef};
use renderer::preset::Preset;

use crate::core::{Editor, EditorCommand};

const MERGE_KEY: &str = "render-settings";

/// An optional value: a checkbox and, when on, a drag value.
fn optional_value(
    ui: &mut egui::Ui,
    label: &str,
    value: &mut Option<f32>,
    default: f32,
    range: std::ops::RangeInclusive<f32>,
    speed: f64,
) -> bool {
    let mut on = value.is_some();
    let mut changed = ui.checkbox(&mut on, label).changed();
    if on != value.is_some() {
        *value = on.then_some(default);
    }
    if let Some(v) = value {
        changed |= ui.add(egui::DragValue::new(v).speed(speed).range(range)).accessible_name(label).changed();
    }
    ui.end_row();
    changed
}

fn tonemapper_label(t: TonemapperDef) -> &'static str {
    match t {
        TonemapperDef::None => "None",
        TonemapperDef::AcesFitted => "ACES fitted",
        TonemapperDef::KhronosPbrNeutral => "Khronos PBR Neutral",
        TonemapperDef::Agx => "AgX",
    }
}

/// A labelled checkbox row.
fn toggle(ui: &mut egui::Ui, label: &str, value: &mut bool, hover: &str) -> bool {
    ui.label(label);
    let r = ui.checkbox(value, "").accessible_name(label);
    let r = if hover.is_empty() { r } else { r.on_hover_text(hover) };
    ui.end_row();
    r.changed()
}

fn quality_label(quality: Option<QualityDef>) -> &'static str {
    quality.map_or("Renderer's", |q| q.preset().name())
}

/// The quality preset combo and the ambient occlusion switch; `ao_now` is whether the renderer
/// draws ambient occlusion (shown while the scene does not choose).
fn quality_rows_ui(ui: &mut egui::Ui, def: &mut RenderSettingsDef, ao_now: bool) -> bool {
    let mut changed = false;
    ui.label("Quality");
    let combo = egui::ComboBox::from_id_salt("quality").selected_text(quality_label(def.quality));
    let shown = combo.show_ui(ui, |ui| {
        for q in std::iter::once(None).chain(QualityDef::ALL.map(Some)) {
            changed |= ui.selectable_value(&mut def.quality, q, quality_label(q)).changed();
        }
    });
    let _ = shown
        .response
        .accessible_name("Quality")
        .on_hover_text("Shadow filtering and resolution, ambient occlusion resolution and samples (--quality)");
    if changed {
        // A new preset decides ambient occlusion again (the switch overrides it after).
        def.ambient_occlusion = None;
    }
    ui.end_row();
    let mut ao = def.ambient_occlusion.unwrap_or(ao_now);
    if toggle(ui, "Ambient occlusion", &mut ao, "Screen-space ambient occlusion, GTAO (--ao)") {
        def.ambient_occlusion = Some(ao);
        changed = true;
    }
    changed
}

/// Draws the controls for `def`; true when something changed.
fn settings_grid_ui(ui: &mut egui::Ui, def: &mut RenderSettingsDef, ao_now: bool) -> bool {
    let mut changed = false;
    egui::Grid::new("render settings").num_columns(2).striped(true).show(ui, |ui| {
        changed |= quality_rows_ui(ui, def, ao_now);
        ui.label("Tonemapper");
        let all =
            [TonemapperDef::None, TonemapperDef::AcesFitted, TonemapperDef::KhronosPbrNeutral, TonemapperDef::Agx];
        let combo = egui::ComboBox::from_id_salt("tonemapper").selected_text(tonemapper_label(def.tonemapper));
        let shown = combo.show_ui(ui, |ui| {
            for t in all {
                changed |= ui.selectable_value(&mut def.tonemapper, t, tonemapper_label(t)).changed();
            }
        });
        let _ = shown.response.accessible_name("Tonemapper");
        ui.end_row();
        ui.label("Output encoding");
        ui.horizontal(|ui| {
            changed |= ui.selectable_value(&mut def.encoding, EncodingDef::Srgb, "sRGB").changed();
            changed |= ui.selectable_value(&mut def.encoding, EncodingDef::Gamma22, "Gamma 2.2").changed();
        });
        ui.end_row();
        changed |= optional_value(ui, "Exposure (EV100)", &mut def.exposure_ev100, 0.0, -10.0..=20.0, 0.05);
        ui.label("Ambient / IBL intensity");
        let slider = ui.add(egui::Slider::new(&mut def.ambient_intensity, 0.0..=4.0));
        changed |= slider.accessible_name("Ambient / IBL intensity").changed();
        ui.end_row();
        changed |= toggle(ui, "Sky", &mut def.sky, "");
        changed |= toggle(ui, "Shadows", &mut def.shadows, "");
        let mut flat = def.background.is_some();
        changed |= ui.checkbox(&mut flat, "Flat background").changed();
        if flat != def.background.is_some() {
            def.background = flat.then_some([51, 51, 51]);
        }
        if let Some(rgb) = &mut def.background {
            changed |= ui.color_edit_button_srgb(rgb).accessible_name("Background colour").changed();
        }
        ui.end_row();
        changed |= optional_value(ui, "Field of view (°)", &mut def.fov_y_deg, 45.0, 1.0..=170.0, 0.2);
        changed |= optional_value(ui, "Near plane (m)", &mut def.near_m, 0.01, 0.0001..=100.0, 0.001);
        changed |= optional_value(ui, "Far plane (m)", &mut def.far_m, 100.0, 0.01..=1.0e6, 1.0);
        changed |= toggle(ui, "Anti-aliasing", &mut def.antialiasing, "2x2 supersampling of renders and screenshots");
        changed |= toggle(ui, "Reference light", &mut def.reference_light, "3 lux along -(1,1,1)");
    });
    changed
}

/// The panel; true when the viewport must render again.
pub fn render_settings_ui(ui: &mut egui::Ui, editor: &mut Editor) -> bool {
    let mut command = None;
    ui.horizontal(|ui| {
        ui.label("Preset:");
        for preset in Preset::ALL {
            if ui.button(preset.name()).clicked() {
                let def = RenderSettingsDef::preset(preset);
                command = Some(EditorCommand::SetRenderSettings { settings: Some(Box::new(def)), merge: None });
            }
        }
    });
    let current = editor.world.render_settings.clone();
    let mut own = current.is_some();
    if ui.checkbox(&mut own, "Scene has its own render settings").changed() {
        let settings = own.then(|| Box::new(RenderSettingsDef::default()));
        command = Some(EditorCommand::SetRenderSettings { settings, merge: None });
    }
    if let Some(mut def) = current {
        ui.separator();
        if settings_grid_ui(ui, &mut def, editor.renderer().is_some_and(|r| r.settings.ao.enabled)) {
            command = Some(EditorCommand::SetRenderSettings {
                settings: Some(Box::new(def)),
                merge: Some(MERGE_KEY.to_owned()),
            });
        }
    } else {
        ui.weak("The renderer's defaults are in use.");
    }
    let Some(command) = command else { return false };
    if let Err(e) = editor.execute(command) {
        log::error!("render settings: {e:#}");
    }
    true
}
