//! Material parameters in the Inspector: base colour, metallic, roughness, emissive, alpha
//! and the texture slots (shown, not yet reassignable), plus the edit tracker the Inspector
//! uses to merge one drag into one undo step.

use ecs_bridge::MaterialDef;
use ecs_bridge::materials::{AlphaModeDef, TextureSlot};
use egui::DragValue;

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

fn slot_ui(ui: &mut egui::Ui, name: &str, slot: Option<&TextureSlot>) {
    ui.label(name);
    match slot {
        Some(s) => ui
            .monospace(format!("{}", s.texture))
            .on_hover_text(format!("uv{} offset {:?} scale {:?}", s.tex_coord, s.offset, s.scale)),
        None => ui.weak("none"),
    };
    ui.end_row();
}

/// One material's parameters.
pub fn material_ui(ui: &mut egui::Ui, t: &mut Tracker, key: &str, def: &mut MaterialDef) {
    ui.strong(format!("Material: {key}"));
    egui::Grid::new(("material", key)).num_columns(2).show(ui, |ui| {
        ui.label("Base colour");
        t.track(&ui.color_edit_button_rgba_unmultiplied(&mut def.base_color));
        ui.end_row();
        ui.label("Metallic");
        t.track(&ui.add(egui::Slider::new(&mut def.metallic, 0.0..=1.0)).accessible_name("Metallic"));
        ui.end_row();
        ui.label("Roughness");
        t.track(&ui.add(egui::Slider::new(&mut def.roughness, 0.0..=1.0)).accessible_name("Roughness"));
        ui.end_row();
        ui.label("Emissive");
        ui.horizontal(|ui| {
            t.track(&ui.color_edit_button_rgb(&mut def.emissive));
            t.track(&ui.add(DragValue::new(&mut def.emissive_strength).speed(0.05).range(0.0..=1000.0).prefix("× ")));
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
                t.track(&ui.add(DragValue::new(cutoff).speed(0.01).range(0.0..=1.0).prefix("cutoff ")));
            }
        });
        ui.end_row();
        ui.label("Double sided");
        t.track(&ui.checkbox(&mut def.double_sided, "").accessible_name("Double sided"));
        ui.end_row();
        slot_ui(ui, "Base colour tex", def.base_color_texture.as_ref());
        slot_ui(ui, "Metal/rough tex", def.metallic_roughness_texture.as_ref());
        slot_ui(ui, "Normal tex", def.normal_texture.as_ref());
        slot_ui(ui, "Occlusion tex", def.occlusion_texture.as_ref());
        slot_ui(ui, "Emissive tex", def.emissive_texture.as_ref());
    });
}
