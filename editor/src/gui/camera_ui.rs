//! The Inspector's camera section: the projection of an imported camera (perspective field of
//! view, aspect ratio and far plane, or orthographic half extents) and its clip planes, edited
//! like every other field (one undoable `Edit` per drag), plus "Look through".

use ecs_bridge::CameraRecord;

use super::material_ui::{Tracker, number};

/// Edits `camera` in place; returns true when "Look through" was clicked.
pub fn camera_ui(ui: &mut egui::Ui, t: &mut Tracker, camera: &mut CameraRecord) -> bool {
    egui::Grid::new("camera").num_columns(2).show(ui, |ui| {
        let mut num =
            |ui: &mut egui::Ui, label: &str, v: &mut f32, range: std::ops::RangeInclusive<f32>, suffix: &str| {
                ui.label(label);
                let r = ui.add(number(v, range).speed(0.01).suffix(suffix));
                // Not the grid label's text: a query by name finds the field alone.
                t.track(&r.accessible_name(format!("Camera {label}")));
                ui.end_row();
            };
        ui.label("Projection");
        ui.label(if camera.orthographic.is_some() { "Orthographic" } else { "Perspective" });
        ui.end_row();
        match &mut camera.orthographic {
            Some(o) => {
                num(ui, "Half width (xmag)", &mut o.xmag_m, 0.001..=1.0e5, " m");
                num(ui, "Half height (ymag)", &mut o.ymag_m, 0.001..=1.0e5, " m");
                num(ui, "Near", &mut camera.znear_m, 0.0..=1.0e5, " m");
                let far = camera.zfar_m.get_or_insert(camera.znear_m + renderer::ORTHOGRAPHIC_DEFAULT_DEPTH_M);
                num(ui, "Far", far, 0.001..=1.0e7, " m");
            }
            None => {
                num(ui, "Vertical FOV", &mut camera.yfov_deg, 1.0..=179.0, "°");
                num(ui, "Near", &mut camera.znear_m, 0.0001..=1.0e5, " m");
                ui.label("Far");
                ui.horizontal(|ui| {
                    let mut finite = camera.zfar_m.is_some();
                    let toggled = ui
                        .checkbox(&mut finite, "")
                        .on_hover_text("Off: an infinite far plane")
                        .accessible_name("Finite far plane");
                    t.track(&toggled);
                    if toggled.changed() {
                        camera.zfar_m = finite.then_some((camera.znear_m * 1000.0).max(100.0));
                    }
                    if let Some(far) = &mut camera.zfar_m {
                        let r = ui.add(number(far, 0.001..=1.0e7).speed(0.1).suffix(" m"));
                        t.track(&r.accessible_name("Camera Far"));
                    } else {
                        ui.weak("infinite");
                    }
                });
                ui.end_row();
                ui.label("Aspect ratio");
                match camera.aspect_ratio {
                    Some(a) => ui.label(format!("{a:.3} (authored; the viewport keeps the fov and its own)")),
                    None => ui.label("the viewport's"),
                };
                ui.end_row();
            }
        }
    });
    ui.button("Look through")
        .on_hover_text("Puts the viewport camera where this camera is, with its projection (again after an edit)")
        .clicked()
}
