//! Material parameters in the Inspector: base colour, metallic, roughness, emissive, alpha,
//! unlit, the layered extensions (ior, specular, clear coat, sheen) and the texture slots
//! (their UV set editable, the texture shown but not yet reassignable), plus the edit tracker the Inspector uses to merge one drag into one undo step
//! and the value widgets that write only what the user changed (showing a value never writes
//! it).

use ecs_bridge::MaterialDef;
use ecs_bridge::materials::{AlphaModeDef, LayersDef, TextureSlot};
use egui::{DragValue, Response, SliderClamping};

/// Whether the widgets of this frame changed a value and whether the interaction ended.
#[derive(Debug, Default)]
pub struct Tracker {
    pub changed: bool,
    pub finished: bool,
}

impl Tracker {
    pub fn track(&mut self, r: &egui::Response) {
        super::inspector::track_response(self, r);
    }
}

/// A colour button that writes `rgb` only when the user picked a colour. egui's picker
/// converts the value through HSV every frame, so writing its output back unconditionally
/// would change a value the user only looked at (0.35 becomes 0.35000014).
pub fn color_rgb_ui(ui: &mut egui::Ui, rgb: &mut [f32; 3]) -> Response {
    let mut shown = *rgb;
    let response = ui.color_edit_button_rgb(&mut shown);
    if response.changed() {
        *rgb = shown;
    }
    response
}

/// [`color_rgb_ui`] for unmultiplied linear RGBA.
pub fn color_rgba_ui(ui: &mut egui::Ui, rgba: &mut [f32; 4]) -> Response {
    let mut shown = *rgba;
    let response = ui.color_edit_button_rgba_unmultiplied(&mut shown);
    if response.changed() {
        *rgba = shown;
    }
    response
}

/// A number field: typed text commits on Enter or focus loss (one edit, not one per key),
/// and a stored value outside `range` is shown as it is, not clamped on display.
pub fn number(value: &mut f32, range: std::ops::RangeInclusive<f32>) -> DragValue<'_> {
    DragValue::new(value).range(range).update_while_editing(false).clamp_existing_to_range(false)
}

/// A 0..=1 slider whose text field commits on Enter or focus loss and that never clamps a
/// value it only shows.
fn unit_slider(value: &mut f32) -> egui::Slider<'_> {
    egui::Slider::new(value, 0.0..=1.0).update_while_editing(false).clamping(SliderClamping::Edits)
}

/// A texture slot: its texture (not yet reassignable; hover for its transform) and the UV set
/// it reads, 0 or 1 (a mesh with one set reads it for both).
fn slot_ui(ui: &mut egui::Ui, t: &mut Tracker, name: &str, slot: Option<&mut TextureSlot>) {
    ui.label(name);
    match slot {
        Some(s) => {
            ui.horizontal(|ui| {
                ui.monospace(format!("{}", s.texture)).on_hover_text(format!(
                    "offset {:?} scale {:?} rotation {} rad",
                    s.offset, s.scale, s.rotation_rad
                ));
                for set in [0, 1] {
                    let r = ui.selectable_value(&mut s.tex_coord, set, format!("UV {set}"));
                    t.track(&r.accessible_name(format!("{name} UV set {set}")));
                }
            });
        }
        None => {
            ui.weak("none");
        }
    }
    ui.end_row();
}

/// One material's parameters.
pub fn material_ui(ui: &mut egui::Ui, t: &mut Tracker, key: &str, def: &mut MaterialDef) {
    ui.strong(format!("Material: {key}"));
    egui::Grid::new(("material", key)).num_columns(2).show(ui, |ui| {
        ui.label("Base colour");
        t.track(&color_rgba_ui(ui, &mut def.base_color).accessible_name("Base colour"));
        ui.end_row();
        ui.label("Metallic");
        t.track(&ui.add(unit_slider(&mut def.metallic)).accessible_name("Metallic"));
        ui.end_row();
        ui.label("Roughness");
        t.track(&ui.add(unit_slider(&mut def.roughness)).accessible_name("Roughness"));
        ui.end_row();
        ui.label("Emissive");
        ui.horizontal(|ui| {
            t.track(&color_rgb_ui(ui, &mut def.emissive).accessible_name("Emissive colour"));
            let strength = number(&mut def.emissive_strength, 0.0..=1000.0).speed(0.05).prefix("× ");
            t.track(&ui.add(strength).accessible_name("Emissive strength"));
        });
        ui.end_row();
        ui.label("Alpha");
        ui.horizontal(|ui| {
            let mut mode = match def.alpha_mode {
                AlphaModeDef::Opaque => 0,
                AlphaModeDef::Mask(_) => 1,
                AlphaModeDef::Blend => 2,
            };
            let before = mode;
            for (i, l) in ["Opaque", "Mask", "Blend"].into_iter().enumerate() {
                t.track(&ui.selectable_value(&mut mode, i, l));
            }
            if mode != before {
                def.alpha_mode = match mode {
                    0 => AlphaModeDef::Opaque,
                    1 => AlphaModeDef::Mask(0.5),
                    _ => AlphaModeDef::Blend,
                };
            }
            if let AlphaModeDef::Mask(cutoff) = &mut def.alpha_mode {
                t.track(
                    &ui.add(number(cutoff, 0.0..=1.0).speed(0.01).prefix("cutoff ")).accessible_name("Alpha cutoff"),
                );
            }
        });
        ui.end_row();
        ui.label("Double sided");
        t.track(&ui.checkbox(&mut def.double_sided, "").accessible_name("Double sided"));
        ui.end_row();
        ui.label("Unlit");
        t.track(
            &ui.checkbox(&mut def.unlit, "")
                .on_hover_text("Shows the base colour as it is, without lights or shadows (KHR_materials_unlit)")
                .accessible_name("Unlit"),
        );
        ui.end_row();
        slot_ui(ui, t, "Base colour tex", def.base_color_texture.as_mut());
        slot_ui(ui, t, "Metal/rough tex", def.metallic_roughness_texture.as_mut());
        slot_ui(ui, t, "Normal tex", def.normal_texture.as_mut());
        slot_ui(ui, t, "Occlusion tex", def.occlusion_texture.as_mut());
        slot_ui(ui, t, "Emissive tex", def.emissive_texture.as_mut());
    });
    layers_ui(ui, t, key, &mut def.layers);
}

/// The layered extensions: index of refraction and specular (the dielectric's reflection),
/// clear coat and sheen, each with its texture slots.
fn layers_ui(ui: &mut egui::Ui, t: &mut Tracker, key: &str, l: &mut LayersDef) {
    let header = if l.is_plain() { "Layers" } else { "Layers (in use)" };
    egui::CollapsingHeader::new(header).id_salt(("layers", key)).show(ui, |ui| {
        egui::Grid::new(("material layers", key)).num_columns(2).show(ui, |ui| {
            ui.label("IOR");
            let ior = number(&mut l.ior, 1.0..=4.0).speed(0.01);
            t.track(
                &ui.add(ior)
                    .on_hover_text("Index of refraction (KHR_materials_ior); 1.5 is glass")
                    .accessible_name("Index of refraction"),
            );
            ui.end_row();
            ui.label("Specular");
            ui.horizontal(|ui| {
                t.track(&ui.add(unit_slider(&mut l.specular)).accessible_name("Specular"));
                t.track(&color_rgb_ui(ui, &mut l.specular_color).accessible_name("Specular colour"));
            });
            ui.end_row();
            ui.label("Clear coat");
            t.track(&ui.add(unit_slider(&mut l.clearcoat)).accessible_name("Clear coat"));
            ui.end_row();
            ui.label("Coat roughness");
            t.track(&ui.add(unit_slider(&mut l.clearcoat_roughness)).accessible_name("Clear coat roughness"));
            ui.end_row();
            ui.label("Sheen");
            t.track(&color_rgb_ui(ui, &mut l.sheen_color).accessible_name("Sheen colour"));
            ui.end_row();
            ui.label("Sheen roughness");
            t.track(&ui.add(unit_slider(&mut l.sheen_roughness)).accessible_name("Sheen roughness"));
            ui.end_row();
            let names = [
                "Specular tex",
                "Specular colour tex",
                "Clear coat tex",
                "Coat roughness tex",
                "Coat normal tex",
                "Sheen colour tex",
                "Sheen roughness tex",
            ];
            for (name, slot) in names.into_iter().zip(l.texture_slots_mut()) {
                if slot.is_some() {
                    slot_ui(ui, t, name, slot.as_mut());
                }
            }
        });
    });
}
