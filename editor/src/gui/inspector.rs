//! The Inspector panel: every component of the selection (Name, Transform with Euler degrees,
//! Mesh and Materials, Light, Camera, Movability, Groups, Visible), edited with drags and text fields.
//! Edits go to all selected entities as one `Edit` command, merged per drag into one undo step;
//! a typed number is one command when it is committed (Enter or focus loss).

use ecs_bridge::{AssetRef, EntityRecord, LightKindDef, LightRecord, MovabilityDef, RenderLink};
use egui::Response;
use glam::{EulerRot, Quat};

use super::console::report;
use super::material_ui::{Tracker, color_rgb_ui, material_ui, number};
use crate::core::{DEFAULT_MATERIAL, Editor, EditorCommand};

/// State of the Inspector panel.
#[derive(Debug, Default)]
pub struct InspectorState {
    /// Euler angles shown for (entity, quaternion), so typed angles do not jump.
    euler: Option<(u64, [f32; 4], [f32; 3])>,
    /// Counts finished edits; the merge key of the edit in progress.
    pub seq: u64,
    /// The camera entity whose "Look through" was clicked this frame.
    look_through: Option<u64>,
}

impl Tracker {
    fn merge_key(&self, state: &InspectorState, what: &str) -> String {
        format!("inspector-{what}-{}", state.seq)
    }
}

/// A field's value as shown: a value that rounds to zero shows as `0`, never `-0` (display
/// only; the value itself is untouched).
pub fn display_number(value: f64, decimals: std::ops::RangeInclusive<usize>) -> String {
    let text = egui::emath::format_with_decimals_in_range(value, decimals);
    match text.strip_prefix('-') {
        Some(rest) if rest.chars().all(|c| c == '0' || c == '.') => rest.to_owned(),
        _ => text,
    }
}

fn drag3(ui: &mut egui::Ui, t: &mut Tracker, name: &str, v: &mut [f32; 3], speed: f64) {
    ui.label(name);
    ui.horizontal(|ui| {
        for (i, axis) in ["X", "Y", "Z"].into_iter().enumerate() {
            let field = number(&mut v[i], f32::NEG_INFINITY..=f32::INFINITY).custom_formatter(display_number);
            let r = ui.add(field.speed(speed).max_decimals(3).prefix(format!("{axis} ")));
            t.track(&r.accessible_name(format!("{name} {axis}")));
        }
    });
    ui.end_row();
}

/// A 64-bit group mask as 8 rows of 8 toggles; returns the new mask when one was clicked.
pub fn groups_editor_ui(ui: &mut egui::Ui, mask: u64) -> Option<u64> {
    let mut out = None;
    egui::Grid::new(ui.next_auto_id()).spacing([2.0, 2.0]).show(ui, |ui| {
        for row in 0..8 {
            for col in 0..8 {
                let bit = row * 8 + col;
                let on = mask & (1u64 << bit) != 0;
                let r = ui
                    .add(egui::Button::selectable(on, format!("{bit:>2}")).small())
                    .on_hover_text(format!("Group {bit}"));
                if r.clicked() {
                    out = Some(mask ^ (1u64 << bit));
                }
            }
            ui.end_row();
        }
    });
    out
}

/// Copies every field where `edited` differs from `original` onto `target`.
fn apply_diff(original: &EntityRecord, edited: &EntityRecord, target: &EntityRecord) -> EntityRecord {
    let mut out = target.clone();
    if edited.name != original.name {
        out.name.clone_from(&edited.name);
    }
    for i in 0..3 {
        if edited.translation[i] != original.translation[i] {
            out.translation[i] = edited.translation[i];
        }
        if edited.scale[i] != original.scale[i] {
            out.scale[i] = edited.scale[i];
        }
    }
    if edited.rotation != original.rotation {
        out.rotation = edited.rotation;
    }
    if edited.mesh != original.mesh {
        out.mesh.clone_from(&edited.mesh);
        out.materials.clone_from(&edited.materials);
    }
    if edited.materials != original.materials {
        out.materials.clone_from(&edited.materials);
    }
    if edited.light != original.light {
        out.light = edited.light;
    }
    if edited.camera != original.camera {
        out.camera = edited.camera;
    }
    if edited.movability != original.movability {
        out.movability = edited.movability;
    }
    if edited.groups != original.groups {
        out.groups = edited.groups;
    }
    if edited.visible != original.visible {
        out.visible = edited.visible;
    }
    out
}

fn transform_ui(ui: &mut egui::Ui, t: &mut Tracker, state: &mut InspectorState, r: &mut EntityRecord) {
    let mut euler = match state.euler {
        Some((id, q, e)) if id == r.id && q == r.rotation => e,
        _ => {
            let (x, y, z) = Quat::from_array(r.rotation).normalize().to_euler(EulerRot::XYZ);
            [x.to_degrees(), y.to_degrees(), z.to_degrees()]
        }
    };
    egui::Grid::new("transform").num_columns(2).show(ui, |ui| {
        drag3(ui, t, "Position", &mut r.translation, 0.01);
        let before = euler;
        drag3(ui, t, "Rotation", &mut euler, 0.5);
        if euler != before {
            let [x, y, z] = euler.map(f32::to_radians);
            r.rotation = Quat::from_euler(EulerRot::XYZ, x, y, z).to_array();
        }
        drag3(ui, t, "Scale", &mut r.scale, 0.01);
    });
    state.euler = Some((r.id, r.rotation, euler));
}

/// How the renderer chooses the sun, shown where a directional light says whether it is it.
pub const SUN_RULE: &str = "The sun (the sky's sun and the one light with shadows) is the shadow-casting \
    directional light with the highest illuminance; on a tie, the one created first (lowest entity id).";

/// The light's fields; `is_sun` (whether the renderer chose this light as the sun) is shown
/// for shadow-casting directional lights.
fn light_ui(ui: &mut egui::Ui, t: &mut Tracker, light: &mut LightRecord, is_sun: bool) {
    let kinds = ["Directional", "Point", "Spot"];
    let current = match light.kind {
        LightKindDef::Directional { .. } => 0,
        LightKindDef::Point { .. } => 1,
        LightKindDef::Spot { .. } => 2,
    };
    egui::Grid::new("light").num_columns(2).show(ui, |ui| {
        ui.label("Kind");
        let mut chosen = current;
        let shown = egui::ComboBox::from_id_salt("light-kind").selected_text(kinds[current]).show_ui(ui, |ui| {
            for (i, k) in kinds.iter().enumerate() {
                t.track(&ui.selectable_value(&mut chosen, i, *k));
            }
        });
        let _ = shown.response.accessible_name("Light kind");
        if chosen != current {
            light.kind = match chosen {
                0 => LightKindDef::Directional { illuminance_lux: 5.0 },
                1 => LightKindDef::Point { intensity_cd: 20.0, range_m: 10.0 },
                _ => LightKindDef::Spot {
                    intensity_cd: 100.0,
                    range_m: 15.0,
                    inner_cone_deg: 15.0,
                    outer_cone_deg: 30.0,
                },
            };
            t.changed = true;
            t.finished = true;
        }
        ui.end_row();
        ui.label("Colour");
        t.track(&color_rgb_ui(ui, &mut light.color).accessible_name("Light colour"));
        ui.end_row();
        let mut num = |ui: &mut egui::Ui, label: &str, v: &mut f32, suffix: &str, max: f32| {
            ui.label(label);
            let r = ui.add(number(v, 0.0..=max).speed(0.1).suffix(suffix));
            t.track(&r.accessible_name(label));
            ui.end_row();
        };
        match &mut light.kind {
            LightKindDef::Directional { illuminance_lux } => num(ui, "Illuminance", illuminance_lux, " lux", 200_000.0),
            LightKindDef::Point { intensity_cd, range_m } => {
                num(ui, "Intensity", intensity_cd, " cd", 1.0e7);
                num(ui, "Range", range_m, " m", 1.0e4);
            }
            LightKindDef::Spot { intensity_cd, range_m, inner_cone_deg, outer_cone_deg } => {
                num(ui, "Intensity", intensity_cd, " cd", 1.0e7);
                num(ui, "Range", range_m, " m", 1.0e4);
                let cones = (*inner_cone_deg, *outer_cone_deg);
                num(ui, "Inner cone", inner_cone_deg, "°", 89.0);
                num(ui, "Outer cone", outer_cone_deg, "°", 89.0);
                // Only an edit of the cones keeps the inner one inside the outer one.
                if cones != (*inner_cone_deg, *outer_cone_deg) {
                    *inner_cone_deg = inner_cone_deg.min(*outer_cone_deg);
                }
            }
        }
        ui.label("Shadows");
        t.track(&ui.checkbox(&mut light.casts_shadows, "").accessible_name("Shadows"));
        ui.end_row();
        if matches!(light.kind, LightKindDef::Directional { .. }) && light.casts_shadows {
            ui.label("Sun");
            let status = if is_sun { "☀ casts the sun's shadows" } else { "not the sun" };
            ui.label(status).on_hover_text(SUN_RULE);
            ui.end_row();
        }
    });
}

/// Whether the entity's renderer light is the one the renderer chose as the sun.
fn is_sun(editor: &Editor, id: u64) -> bool {
    let light = editor.world.entity(id).and_then(|e| editor.world.get::<RenderLink>(e)).and_then(|l| l.light);
    light.is_some() && light == editor.renderer().and_then(|r| r.scene.sun_light_id())
}

/// A component's title with a remove button; true when removal was asked for.
fn header(ui: &mut egui::Ui, title: &str) -> bool {
    ui.horizontal(|ui| {
        ui.strong(title);
        ui.small_button("×").on_hover_text(format!("Remove {title}")).clicked()
    })
    .inner
}

fn components_ui(
    ui: &mut egui::Ui,
    editor: &Editor,
    t: &mut Tracker,
    state: &mut InspectorState,
    r: &mut EntityRecord,
) {
    ui.horizontal(|ui| {
        ui.label("Name");
        let resp = ui.add(egui::TextEdit::singleline(&mut r.name).desired_width(ui.available_width() - 80.0));
        t.track(&resp.accessible_name("Name"));
        t.track(&ui.checkbox(&mut r.visible, "Visible"));
    });
    ui.separator();
    ui.strong("Transform");
    transform_ui(ui, t, state, r);
    ui.separator();
    if r.mesh.is_some() {
        let remove = header(ui, "Mesh");
        if let Some(mesh) = &r.mesh {
            ui.label(format!("{mesh}"));
        }
        if remove {
            r.mesh = None;
            r.materials.clear();
            t.changed = true;
            t.finished = true;
        }
        ui.separator();
    }
    if let Some(light) = &mut r.light {
        let remove = header(ui, "Light");
        light_ui(ui, t, light, is_sun(editor, r.id));
        if remove {
            r.light = None;
            t.changed = true;
            t.finished = true;
        }
        ui.separator();
    }
    if let Some(camera) = &mut r.camera {
        ui.strong("Camera");
        if super::camera_ui::camera_ui(ui, t, camera) {
            state.look_through = Some(r.id);
        }
        ui.separator();
    }
    ui.horizontal(|ui| {
        ui.label("Movability");
        for (m, label) in [
            (MovabilityDef::Static, "Static"),
            (MovabilityDef::Stationary, "Stationary"),
            (MovabilityDef::Movable, "Movable"),
        ] {
            t.track(&ui.selectable_value(&mut r.movability, m, label));
        }
    });
    ui.collapsing(format!("Groups ({:#x})", r.groups), |ui| {
        if let Some(g) = groups_editor_ui(ui, r.groups) {
            r.groups = g;
            t.changed = true;
            t.finished = true;
        }
    });
    ui.separator();
    ui.menu_button("Add component", |ui| {
        if r.mesh.is_none() {
            for shape in ["cube", "sphere", "plane"] {
                if ui.button(format!("Mesh: {shape}")).clicked() {
                    r.mesh = Some(AssetRef::builtin(shape));
                    r.materials = vec![DEFAULT_MATERIAL.to_owned()];
                    t.changed = true;
                    t.finished = true;
                }
            }
        }
        if r.light.is_none() && ui.button("Light").clicked() {
            r.light = Some(LightRecord {
                kind: LightKindDef::Point { intensity_cd: 20.0, range_m: 10.0 },
                color: [1.0; 3],
                casts_shadows: true,
            });
            t.changed = true;
            t.finished = true;
        }
        if !editor.world.materials().is_empty() && r.mesh.is_some() {
            ui.label("(materials below)");
        }
    });
}

/// The Inspector panel.
pub fn inspector_ui(ui: &mut egui::Ui, editor: &mut Editor, state: &mut InspectorState) {
    let records: Vec<EntityRecord> = editor
        .selection
        .iter()
        .filter_map(|id| editor.world.entity(*id))
        .filter_map(|e| editor.world.record_of(e))
        .collect();
    let Some(original) = records.first().cloned() else {
        ui.weak("Nothing selected. Click an object in the viewport or a row in the outliner.");
        return;
    };
    if records.len() > 1 {
        ui.label(format!("{} entities selected; edits apply to all.", records.len()));
    }
    egui::ScrollArea::vertical().auto_shrink(false).show(ui, |ui| {
        let mut edited = original.clone();
        let mut t = Tracker::default();
        components_ui(ui, editor, &mut t, state, &mut edited);
        if let Some(e) = state.look_through.take().and_then(|id| editor.world.entity(id)) {
            editor.look_through_entity(e);
        }
        if t.changed && edited != original {
            let updated: Vec<EntityRecord> = records.iter().map(|r| apply_diff(&original, &edited, r)).collect();
            let key = t.merge_key(state, "record");
            let label = if records.len() == 1 {
                format!("Edit {}", original.name)
            } else {
                format!("Edit {} entities", records.len())
            };
            if let Err(e) = editor.execute(EditorCommand::Edit { records: updated, label, merge: Some(key) }) {
                report(log::Level::Error, &format!("edit failed: {e:#}"));
            }
        }
        if let Some(primary) = editor.world.entity(original.id) {
            super::variants_ui::variants_ui(ui, editor, primary);
        }
        // Materials of the primary selection, edited in the world's material table.
        let mut mt = Tracker::default();
        for key in &edited.materials {
            let Some(def) = editor.world.material(key).cloned() else {
                continue;
            };
            let mut def2 = def.clone();
            ui.separator();
            let changed_before = mt.changed;
            mt.changed = false;
            material_ui(ui, &mut mt, key, &mut def2);
            let changed = mt.changed;
            mt.changed |= changed_before;
            if changed && def2 != def {
                let merge = Some(mt.merge_key(state, key));
                if let Err(e) =
                    editor.execute(EditorCommand::SetMaterial { key: key.clone(), def: Box::new(def2), merge })
                {
                    report(log::Level::Error, &format!("material edit failed: {e:#}"));
                }
            }
        }
        // A release of the pointer ends any drag in progress (a colour picker's, too).
        if t.finished || mt.finished || ui.input(|i| i.pointer.any_released()) {
            editor.undo.seal();
            state.seq += 1;
        }
    });
}

/// Marks the interaction as changed / finished from a widget's response.
pub fn track_response(t: &mut Tracker, r: &Response) {
    t.changed |= r.changed();
    // A change while the pointer is held is part of a drag (the widget's own, or one in a
    // colour picker's popup): it merges until the release.
    let held = r.ctx.input(|i| i.pointer.any_down());
    t.finished |= r.drag_stopped() || r.lost_focus() || (r.changed() && !r.dragged() && !r.has_focus() && !held);
}
