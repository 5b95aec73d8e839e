//! The Viewport panel: the renderer's output as an egui image, orbit / pan / zoom-to-cursor /
//! fly camera controls, click selection through the renderer's GPU picking pass (read back
//! asynchronously; lights by their bounds), the grid toggle (the renderer draws the grid,
//! depth-tested), axis gizmo, selection outlines, the transform gizmo, and file drops that
//! import under the cursor. The overlay (outlines, gizmo, axes) is painted by [`overlay_ui`]
//! once every panel has run, from the camera and transforms the frame is rendered with.

use std::path::PathBuf;

use egui::{Color32, Pos2, Rect, Sense, Stroke, pos2, vec2};
use glam::Vec3;

use super::gizmo::{GizmoMode, GizmoState};
use super::picking::{self, ViewProjection};
use crate::core::{Editor, EditorCommand, OrbitCamera, SelectMode};

/// State of the Viewport panel.
#[derive(Debug, Default)]
pub struct ViewportState {
    /// The egui texture showing the renderer's output (set by the window loop).
    pub texture: Option<egui::TextureId>,
    /// Pixel size the panel wants the renderer to draw at.
    pub pixel_size: (u32, u32),
    /// Screen rect of the image last frame.
    pub rect: Option<Rect>,
    pub gizmo: GizmoState,
    pub show_grid: bool,
    /// Files dropped on the viewport: (file, ground point under the cursor).
    pub dropped: Vec<(PathBuf, Option<[f32; 3]>)>,
    /// Camera as last rendered (the loop compares it to decide whether to render).
    pub rendered_camera: Option<OrbitCamera>,
    flying: bool,
    /// A click waiting for the GPU pick: how it selects and the ray through it (for lights).
    pending_pick: Option<PendingPick>,
    /// Where this frame's overlay goes: the image's layer and rect (set by [`viewport_ui`]).
    overlay_target: Option<(egui::LayerId, Rect)>,
}

#[derive(Debug, Clone, Copy)]
struct PendingPick {
    mode: SelectMode,
    ray: (Vec3, Vec3),
}

impl ViewportState {
    pub fn new() -> Self {
        Self { show_grid: true, ..Self::default() }
    }
}

/// Draws a world-space segment, clipped to the space in front of the camera.
fn line_3d(painter: &egui::Painter, vp: &ViewProjection, a: Vec3, b: Vec3, stroke: Stroke) {
    let near = 0.01;
    let za = (a - vp.eye).dot(vp.forward) - near;
    let zb = (b - vp.eye).dot(vp.forward) - near;
    if za < 0.0 && zb < 0.0 {
        return;
    }
    let (a, b) = if za < 0.0 {
        (a + (b - a) * (za / (za - zb)), b)
    } else if zb < 0.0 {
        (a, a + (b - a) * (za / (za - zb)))
    } else {
        (a, b)
    };
    if let (Some(pa), Some(pb)) = (vp.project(a), vp.project(b)) {
        painter.line_segment([pa, pb], stroke);
    }
}

fn axis_gizmo_ui(painter: &egui::Painter, vp: &ViewProjection) {
    let origin = vp.rect.left_bottom() + vec2(44.0, -44.0);
    painter.circle_filled(origin, 36.0, Color32::from_black_alpha(90));
    let mut axes = [
        (Vec3::X, "X", Color32::from_rgb(230, 70, 70)),
        (Vec3::Y, "Y", Color32::from_rgb(90, 200, 80)),
        (Vec3::Z, "Z", Color32::from_rgb(70, 120, 240)),
    ];
    // Draw the axis pointing away first.
    axes.sort_by(|a, b| b.0.dot(vp.forward).total_cmp(&a.0.dot(vp.forward)));
    for (axis, label, color) in axes {
        let tip = origin + vec2(axis.dot(vp.right), -axis.dot(vp.up)) * 28.0;
        painter.line_segment([origin, tip], Stroke::new(2.0, color));
        painter.text(tip, egui::Align2::CENTER_CENTER, label, egui::FontId::proportional(12.0), color);
    }
}

/// World box of a group's or an imported model's subtree, from transforms computed now (so an
/// edit made earlier in this frame shows in this frame's overlay, as it does in the render).
fn subtree_box(editor: &Editor, root: hecs::Entity) -> Option<(Vec3, Vec3)> {
    let mut bounds: Option<(Vec3, Vec3)> = None;
    for e in editor.world.subtree(root) {
        let mesh = editor.world.get::<ecs_bridge::MeshRef>(e).and_then(|m| editor.assets.mesh_bounds(&m.0));
        let (centre, radius) = mesh.unwrap_or((Vec3::ZERO, 0.25));
        let m = editor.world.compute_world_transform(e);
        let r = radius * m.to_scale_rotation_translation().0.abs().max_element();
        let c = m.transform_point3(centre);
        let (lo, hi) = (c - Vec3::splat(r), c + Vec3::splat(r));
        bounds = Some(bounds.map_or((lo, hi), |(a, b)| (a.min(lo), b.max(hi))));
    }
    bounds
}

fn outline_ui(painter: &egui::Painter, vp: &ViewProjection, editor: &Editor) {
    for (i, id) in editor.selection.iter().enumerate() {
        let Some(e) = editor.world.entity(*id) else {
            continue;
        };
        let has_mesh = editor.world.get::<ecs_bridge::MeshRef>(e).is_some();
        let group_box = (!has_mesh && !editor.world.children(e).is_empty()).then(|| subtree_box(editor, e)).flatten();
        let c = match group_box {
            // A group or an imported model's root: the world box of what is under it.
            Some((lo, hi)) => picking::corners(lo, hi),
            None => {
                let (lo, hi) = picking::local_box(editor, e);
                let m = editor.world.compute_world_transform(e);
                picking::corners(lo, hi).map(|p| m.transform_point3(p))
            }
        };
        let color = if i == 0 { Color32::from_rgb(255, 160, 40) } else { Color32::from_rgb(230, 130, 60) };
        let stroke = Stroke::new(1.5, color);
        for (a, b) in [(0, 1), (2, 3), (4, 5), (6, 7), (0, 2), (1, 3), (4, 6), (5, 7), (0, 4), (1, 5), (2, 6), (3, 7)] {
            line_3d(painter, vp, c[a], c[b], stroke);
        }
    }
}

/// The point under the cursor: the nearest hit, else the ground plane.
fn focus_point(editor: &Editor, vp: &ViewProjection, pos: Pos2) -> Option<Vec3> {
    let (o, d) = vp.ray(pos);
    picking::pick(editor, o, d).map(|(_, t)| o + d * t).or_else(|| vp.ground_point(pos))
}

fn camera_input(
    ui: &egui::Ui,
    response: &egui::Response,
    editor: &mut Editor,
    vp: &ViewProjection,
    state: &mut ViewportState,
) {
    let (delta, modifiers, dt) = ui.input(|i| (i.pointer.delta(), i.modifiers, i.stable_dt.min(0.1)));
    let h = vp.rect.height().max(1.0);
    let middle = response.dragged_by(egui::PointerButton::Middle);
    let alt_left = modifiers.alt && response.dragged_by(egui::PointerButton::Primary);
    if middle && modifiers.shift {
        editor.camera.pan(delta.x / h, delta.y / h);
    } else if middle || alt_left {
        editor.camera.orbit(delta.x * 0.008, delta.y * 0.008);
    }
    if response.hovered() {
        let scroll = ui.input(|i| i.smooth_scroll_delta.y);
        if scroll.abs() > 0.0 {
            let focus = response.hover_pos().and_then(|p| focus_point(editor, vp, p));
            editor.camera.zoom_towards((-scroll * 0.0025).exp(), focus);
        }
    }
    state.flying = response.dragged_by(egui::PointerButton::Secondary);
    if state.flying {
        editor.camera.look(-delta.x * 0.005, delta.y * 0.005);
        let speed = editor.camera.distance_m.max(1.0) * 0.8 * if modifiers.shift { 3.0 } else { 1.0 };
        let key = |k| ui.input(|i| i.key_down(k));
        let axis = |pos, neg| f32::from(u8::from(key(pos))) - f32::from(u8::from(key(neg)));
        let forward = axis(egui::Key::W, egui::Key::S);
        let right = axis(egui::Key::D, egui::Key::A);
        let up = axis(egui::Key::E, egui::Key::Q);
        if forward != 0.0 || right != 0.0 || up != 0.0 {
            editor.camera.fly(forward * speed * dt, right * speed * dt, up * speed * dt);
        }
        ui.ctx().request_repaint();
    }
}

fn shortcuts(ui: &egui::Ui, editor: &mut Editor, state: &mut ViewportState) {
    if state.flying || ui.ctx().text_edit_focused() {
        return;
    }
    ui.input(|i| {
        if i.modifiers.command || i.modifiers.alt {
            return;
        }
        if i.key_pressed(egui::Key::W) {
            state.gizmo.mode = GizmoMode::Translate;
        }
        if i.key_pressed(egui::Key::E) {
            state.gizmo.mode = GizmoMode::Rotate;
        }
        if i.key_pressed(egui::Key::R) {
            state.gizmo.mode = GizmoMode::Scale;
        }
        if i.key_pressed(egui::Key::F) {
            editor.frame_selection();
        }
    });
}

/// A quality preset from the toolbar: an undoable edit of the scene's render settings when it
/// has its own (as in the Render Settings panel), else the renderer's setting for the session.
fn choose_quality(editor: &mut Editor, preset: renderer::QualityPreset) {
    let Some(mut def) = editor.world.render_settings.clone() else {
        if let Some(renderer) = editor.renderer_mut() {
            preset.apply(&mut renderer.settings);
        }
        return;
    };
    def.quality = Some(ecs_bridge::render_settings::QualityDef::of(preset));
    def.ambient_occlusion = None;
    if let Err(e) = editor.execute(EditorCommand::SetRenderSettings { settings: Some(Box::new(def)), merge: None }) {
        log::error!("render quality: {e:#}");
    }
}

/// The render quality preset combo; "Custom" when the settings match none.
fn quality_ui(ui: &mut egui::Ui, editor: &mut Editor, state: &mut ViewportState) {
    let Some(renderer) = editor.renderer() else {
        return;
    };
    let current = renderer::QualityPreset::detect(&renderer.settings);
    egui::ComboBox::from_id_salt("render quality")
        .selected_text(current.map_or("Custom", renderer::QualityPreset::name))
        .show_ui(ui, |ui| {
            for preset in renderer::QualityPreset::ALL {
                if ui.selectable_label(current == Some(preset), preset.name()).clicked() {
                    choose_quality(editor, preset);
                    state.rendered_camera = None;
                }
            }
        })
        .response
        .on_hover_text("Render quality: shadow filtering and resolution, ambient occlusion");
}

/// The view's projection: "Perspective" or "Orthographic", and the camera it was taken from
/// while looking through one. Clicking switches projection (keeping the framing at the target)
/// and leaves the looked-through camera's clip planes.
fn projection_ui(ui: &mut egui::Ui, editor: &mut Editor) {
    let orthographic = editor.camera.ortho_half_height_m.is_some();
    let label = if orthographic { "Orthographic" } else { "Perspective" };
    let hover = if orthographic {
        "Orthographic view: zooming scales it. Click for perspective"
    } else {
        "Perspective view. Click for orthographic"
    };
    if ui.button(label).on_hover_text(hover).clicked() {
        editor.camera.set_orthographic(!orthographic);
    }
    let through = editor.camera.through.and_then(|id| editor.world.entity(id));
    if let Some(e) = through {
        ui.weak(format!("through '{}'", editor.world.name(e)));
    }
}

fn toolbar_ui(ui: &mut egui::Ui, editor: &mut Editor, state: &mut ViewportState) {
    ui.horizontal(|ui| {
        ui.selectable_value(&mut state.gizmo.mode, GizmoMode::Translate, "Move (W)");
        ui.selectable_value(&mut state.gizmo.mode, GizmoMode::Rotate, "Rotate (E)");
        ui.selectable_value(&mut state.gizmo.mode, GizmoMode::Scale, "Scale (R)");
        ui.separator();
        let space = if state.gizmo.local { "Local" } else { "World" };
        if ui.button(space).on_hover_text("Gizmo space").clicked() {
            state.gizmo.local = !state.gizmo.local;
        }
        ui.checkbox(&mut state.show_grid, "Grid");
        ui.separator();
        projection_ui(ui, editor);
        ui.separator();
        quality_ui(ui, editor, state);
        ui.separator();
        let stats = editor.renderer().map(renderer::Renderer::stats).unwrap_or_default();
        ui.weak(format!(
            "{} objects · {} visible · {} draws",
            stats.instances, stats.visible_instances, stats.draw_calls
        ));
    });
}

/// Applies the GPU pick of the last click once it has been read back: the mesh drawn under
/// the cursor, else a light whose bounds the ray hits; locked groups are never selected.
fn finish_pick(ui: &egui::Ui, editor: &mut Editor, state: &mut ViewportState) {
    let Some(pending) = state.pending_pick else { return };
    let Some(result) = editor.renderer_mut().and_then(renderer::Renderer::poll_pick) else {
        // The window loop renders while a pick is pending; keep polling.
        ui.ctx().request_repaint();
        return;
    };
    state.pending_pick = None;
    let (o, d) = pending.ray;
    let gpu_hit = result.object.and_then(|object| editor.entity_of_object(object));
    let hit = picking::resolve_click(editor, gpu_hit, o, d);
    let ids = hit.into_iter().collect::<Vec<_>>();
    if !(ids.is_empty() && pending.mode == SelectMode::Toggle) {
        let _ = editor.execute(EditorCommand::Select { ids, mode: pending.mode });
    }
}

/// The Viewport panel.
pub fn viewport_ui(ui: &mut egui::Ui, editor: &mut Editor, state: &mut ViewportState) {
    toolbar_ui(ui, editor, state);
    let avail = ui.available_size().max(vec2(16.0, 16.0));
    let (rect, response) = ui.allocate_exact_size(avail, Sense::click_and_drag());
    let ppp = ui.ctx().pixels_per_point();
    state.pixel_size = ((rect.width() * ppp).round().max(1.0) as u32, (rect.height() * ppp).round().max(1.0) as u32);
    state.rect = Some(rect);
    let painter = ui.painter_at(rect);
    match state.texture {
        Some(tex) => {
            painter.image(tex, rect, Rect::from_min_max(pos2(0.0, 0.0), pos2(1.0, 1.0)), Color32::WHITE);
        }
        None => {
            painter.rect_filled(rect, 0.0, Color32::from_gray(30));
        }
    }
    // Input is hit-tested against what is on screen: the camera the last frame was drawn with.
    let vp = ViewProjection::new(&editor.camera, rect);
    let gizmo_owns = state.gizmo.gizmo_ui(ui, &response, editor, &vp);
    if !gizmo_owns {
        camera_input(ui, &response, editor, &vp, state);
    }
    // Painted after every panel has run (see `overlay_ui`), on top of the image.
    state.overlay_target = Some((ui.layer_id(), rect));
    if response.hovered() {
        shortcuts(ui, editor, state);
    }
    if response.clicked()
        && !gizmo_owns
        && let Some(p) = response.interact_pointer_pos()
    {
        let modifiers = ui.input(|i| i.modifiers);
        let mode = if modifiers.shift || modifiers.command || modifiers.ctrl {
            SelectMode::Toggle
        } else {
            SelectMode::Replace
        };
        let ppp = ui.ctx().pixels_per_point();
        let local = (p - rect.min) * ppp;
        if let Some(renderer) = editor.renderer_mut() {
            renderer.request_pick([local.x.max(0.0) as u32, local.y.max(0.0) as u32]);
        }
        state.pending_pick = Some(PendingPick { mode, ray: vp.ray(p) });
    }
    finish_pick(ui, editor, state);
    // Files dropped on the window import under the cursor's ground point.
    let dropped: Vec<PathBuf> = ui.input(|i| i.raw.dropped_files.iter().map(|f| f.path().to_path_buf()).collect());
    if !dropped.is_empty() {
        let at = ui.input(|i| i.pointer.latest_pos()).filter(|p| rect.contains(*p)).and_then(|p| vp.ground_point(p));
        for file in dropped {
            state.dropped.push((file, at.map(Into::into)));
        }
    }
    if ui.input(|i| !i.raw.hovered_files.is_empty()) {
        painter.rect_stroke(
            rect.shrink(2.0),
            4.0,
            Stroke::new(3.0, Color32::from_rgb(90, 160, 250)),
            egui::StrokeKind::Inside,
        );
    }
}

/// Paints the viewport overlay (selection boxes, transform gizmo, axis gizmo) from the camera
/// and world the renderer draws this frame: the shell calls it after every panel has run, so
/// camera moves, gizmo drags and inspector edits of this frame are in both the image and the
/// overlay (none of them a frame behind). Does nothing when the viewport was not shown.
pub fn overlay_ui(ctx: &egui::Context, editor: &Editor, state: &mut ViewportState) {
    let Some((layer, rect)) = state.overlay_target.take() else { return };
    let painter = egui::Painter::new(ctx.clone(), layer, rect);
    let vp = ViewProjection::new(&editor.camera, rect);
    outline_ui(&painter, &vp, editor);
    state.gizmo.paint_ui(&painter, &vp, editor);
    axis_gizmo_ui(&painter, &vp);
}
