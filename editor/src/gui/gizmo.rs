//! The translate / rotate / scale gizmo (W / E / R), drawn with the egui painter in world or
//! local space, snapping while ctrl is held, moving every selected entity. A drag is one undo
//! step: `Edit` with one merge key per drag every frame, `undo.seal()` on release.

use ecs_bridge::{EntityRecord, Transform};
use egui::{Color32, Pos2, Stroke};
use glam::{Mat4, Quat, Vec3};

use super::picking::ViewProjection;
use crate::core::{Editor, EditorCommand};

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum GizmoMode {
    #[default]
    Translate,
    Rotate,
    Scale,
}

/// One entity as it was when the drag began.
#[derive(Clone, Debug)]
struct Start {
    record: EntityRecord,
    world: Mat4,
    parent_world: Mat4,
}

#[derive(Clone, Debug)]
struct Drag {
    axis_index: usize,
    axis: Vec3,
    pivot: Vec3,
    start_param: f32,
    handle_len: f32,
    starts: Vec<Start>,
    key: String,
}

/// Gizmo settings and the drag in progress.
#[derive(Debug, Default)]
pub struct GizmoState {
    pub mode: GizmoMode,
    pub local: bool,
    drag: Option<Drag>,
    drags: u64,
    /// The axis under the pointer (or being dragged) this frame, for painting.
    hovered: Option<usize>,
}

const AXIS_COLORS: [Color32; 3] =
    [Color32::from_rgb(230, 70, 70), Color32::from_rgb(90, 200, 80), Color32::from_rgb(70, 120, 240)];
const HANDLE_PX: f32 = 90.0;

/// Selected ids without a selected ancestor (so a child does not move twice).
pub fn top_level_selection(editor: &Editor) -> Vec<u64> {
    let sel = &editor.selection;
    sel.iter()
        .copied()
        .filter(|id| {
            let mut cursor = editor.world.entity(*id).and_then(|e| editor.world.parent(e));
            while let Some(p) = cursor {
                if editor.world.id_of(p).is_some_and(|pid| sel.contains(&pid)) {
                    return false;
                }
                cursor = editor.world.parent(p);
            }
            true
        })
        .collect()
}

fn pivot_and_axes(editor: &Editor, local: bool) -> Option<(Vec3, [Vec3; 3])> {
    let ids = top_level_selection(editor);
    // Computed now, not the sync's cache: an edit earlier in this frame is where it will render.
    let mats: Vec<Mat4> =
        ids.iter().filter_map(|id| editor.world.entity(*id)).map(|e| editor.world.compute_world_transform(e)).collect();
    let first = mats.first()?;
    let pivot = mats.iter().map(|m| m.w_axis.truncate()).sum::<Vec3>() / mats.len() as f32;
    let rotation = if local { first.to_scale_rotation_translation().1 } else { Quat::IDENTITY };
    Some((pivot, [rotation * Vec3::X, rotation * Vec3::Y, rotation * Vec3::Z]))
}

/// Parameter along the line `pivot + s * axis` closest to the ray.
fn axis_param(pivot: Vec3, axis: Vec3, origin: Vec3, dir: Vec3) -> f32 {
    let w = pivot - origin;
    let b = axis.dot(dir);
    let denom = 1.0 - b * b;
    if denom.abs() < 1e-6 {
        return 0.0;
    }
    (b * dir.dot(w) - axis.dot(w)) / denom
}

fn ring_points(vp: &ViewProjection, pivot: Vec3, axis: Vec3, radius: f32) -> Vec<Pos2> {
    let u = axis.any_orthonormal_vector();
    let v = axis.cross(u);
    (0..=64)
        .filter_map(|i| {
            let a = i as f32 / 64.0 * std::f32::consts::TAU;
            vp.project(pivot + (u * a.cos() + v * a.sin()) * radius)
        })
        .collect()
}

fn segment_distance(p: Pos2, a: Pos2, b: Pos2) -> f32 {
    let ab = b - a;
    let t = ((p - a).dot(ab) / ab.length_sq().max(1e-6)).clamp(0.0, 1.0);
    (a + ab * t).distance(p)
}

fn polyline_distance(p: Pos2, points: &[Pos2]) -> f32 {
    points.windows(2).map(|w| segment_distance(p, w[0], w[1])).fold(f32::MAX, f32::min)
}

impl GizmoState {
    /// True while a gizmo drag is in progress.
    pub fn dragging(&self) -> bool {
        self.drag.is_some()
    }

    fn hovered_axis(
        &self,
        vp: &ViewProjection,
        pivot: Vec3,
        axes: &[Vec3; 3],
        len: f32,
        pointer: Pos2,
    ) -> Option<usize> {
        let centre = vp.project(pivot)?;
        let mut best: Option<(usize, f32)> = None;
        for (i, axis) in axes.iter().enumerate() {
            let d = match self.mode {
                GizmoMode::Rotate => polyline_distance(pointer, &ring_points(vp, pivot, *axis, len * 0.8)),
                _ => match vp.project(pivot + *axis * len) {
                    Some(tip) => segment_distance(pointer, centre, tip),
                    None => f32::MAX,
                },
            };
            if d < 9.0 && best.is_none_or(|(_, b)| d < b) {
                best = Some((i, d));
            }
        }
        best.map(|(i, _)| i)
    }

    /// Runs the gizmo's hover and drag (hit-tested with `vp`, the camera on screen); returns
    /// true when it owns the pointer this frame. [`Self::paint_ui`] draws it afterwards.
    pub fn gizmo_ui(
        &mut self,
        ui: &egui::Ui,
        response: &egui::Response,
        editor: &mut Editor,
        vp: &ViewProjection,
    ) -> bool {
        let Some((pivot, axes)) = pivot_and_axes(editor, self.local) else {
            self.drag = None;
            self.hovered = None;
            return false;
        };
        let len = vp.pixel_size_at(pivot) * HANDLE_PX;
        let pointer = response.hover_pos().or_else(|| ui.input(|i| i.pointer.latest_pos()));
        let hovered = match (&self.drag, pointer) {
            (Some(d), _) => Some(d.axis_index),
            (None, Some(p)) if response.hovered() => self.hovered_axis(vp, pivot, &axes, len, p),
            _ => None,
        };
        self.hovered = hovered;

        if self.drag.is_none()
            && response.drag_started_by(egui::PointerButton::Primary)
            && !ui.input(|i| i.modifiers.alt)
            && let Some(i) = hovered
            && let Some(p) = response.interact_pointer_pos()
        {
            self.begin(editor, vp, pivot, axes[i], i, len, p);
        }
        if self.drag.is_some() {
            if response.dragged_by(egui::PointerButton::Primary)
                && let Some(p) = ui.input(|i| i.pointer.latest_pos())
            {
                let snap = ui.input(|i| i.modifiers.command || i.modifiers.ctrl);
                self.update(editor, vp, p, snap);
            }
            if !ui.input(|i| i.pointer.primary_down()) {
                self.drag = None;
                editor.undo.seal();
            }
            return true;
        }
        hovered.is_some()
    }

    fn param(&self, vp: &ViewProjection, pivot: Vec3, axis: Vec3, p: Pos2) -> f32 {
        match self.mode {
            GizmoMode::Rotate => match vp.project(pivot) {
                Some(c) => (p.y - c.y).atan2(p.x - c.x),
                None => 0.0,
            },
            _ => {
                let (o, d) = vp.ray(p);
                axis_param(pivot, axis, o, d)
            }
        }
    }

    #[allow(clippy::too_many_arguments, reason = "one call site; the drag's whole start")]
    fn begin(
        &mut self,
        editor: &Editor,
        vp: &ViewProjection,
        pivot: Vec3,
        axis: Vec3,
        axis_index: usize,
        len: f32,
        p: Pos2,
    ) {
        let starts = top_level_selection(editor)
            .into_iter()
            .filter_map(|id| {
                let e = editor.world.entity(id)?;
                let parent_world =
                    editor.world.parent(e).map_or(Mat4::IDENTITY, |p| editor.world.compute_world_transform(p));
                Some(Start {
                    record: editor.world.record_of(e)?,
                    world: editor.world.compute_world_transform(e),
                    parent_world,
                })
            })
            .collect();
        self.drags += 1;
        self.drag = Some(Drag {
            axis_index,
            axis,
            pivot,
            start_param: self.param(vp, pivot, axis, p),
            handle_len: len,
            starts,
            key: format!("gizmo-drag-{}", self.drags),
        });
    }

    fn update(&mut self, editor: &mut Editor, vp: &ViewProjection, p: Pos2, snap: bool) {
        let Some(drag) = &self.drag else { return };
        let now = self.param(vp, drag.pivot, drag.axis, p);
        let mut delta = now - drag.start_param;
        let (label, records): (&str, Vec<EntityRecord>) = match self.mode {
            GizmoMode::Translate => {
                if snap {
                    delta = (delta / 0.5).round() * 0.5;
                }
                let m = Mat4::from_translation(drag.axis * delta);
                ("Move", drag.starts.iter().map(|s| apply(s, m * s.world)).collect())
            }
            GizmoMode::Rotate => {
                if delta > std::f32::consts::PI {
                    delta -= std::f32::consts::TAU;
                } else if delta < -std::f32::consts::PI {
                    delta += std::f32::consts::TAU;
                }
                let mut angle = if drag.axis.dot(vp.forward) < 0.0 { -delta } else { delta };
                if snap {
                    let step = 15f32.to_radians();
                    angle = (angle / step).round() * step;
                }
                let m = Mat4::from_translation(drag.pivot)
                    * Mat4::from_axis_angle(drag.axis, angle)
                    * Mat4::from_translation(-drag.pivot);
                ("Rotate", drag.starts.iter().map(|s| apply(s, m * s.world)).collect())
            }
            GizmoMode::Scale => {
                let mut factor = (1.0 + delta / drag.handle_len.max(1e-4)).max(0.01);
                if snap {
                    factor = ((factor / 0.1).round() * 0.1).max(0.1);
                }
                let records = drag
                    .starts
                    .iter()
                    .map(|s| {
                        let pos = s.world.w_axis.truncate();
                        let along = (pos - drag.pivot).dot(drag.axis);
                        let moved = pos + drag.axis * along * (factor - 1.0);
                        let mut world = s.world;
                        world.w_axis = moved.extend(1.0);
                        let mut r = apply(s, world);
                        r.scale[drag.axis_index] = s.record.scale[drag.axis_index] * factor;
                        r
                    })
                    .collect();
                ("Scale", records)
            }
        };
        let key = drag.key.clone();
        if let Err(e) = editor.execute(EditorCommand::Edit { records, label: label.to_owned(), merge: Some(key) }) {
            super::console::report(log::Level::Error, &format!("{label} failed: {e:#}"));
            self.drag = None;
        }
    }

    /// Draws the gizmo at the selection as it is now, seen through `vp`.
    pub fn paint_ui(&self, painter: &egui::Painter, vp: &ViewProjection, editor: &Editor) {
        let Some((pivot, axes)) = pivot_and_axes(editor, self.local) else {
            return;
        };
        let len = vp.pixel_size_at(pivot) * HANDLE_PX;
        let hovered = self.hovered;
        let Some(centre) = vp.project(pivot) else {
            return;
        };
        for (i, axis) in axes.iter().enumerate() {
            let color = if hovered == Some(i) { Color32::YELLOW } else { AXIS_COLORS[i] };
            let stroke = Stroke::new(if hovered == Some(i) { 3.5 } else { 2.5 }, color);
            match self.mode {
                GizmoMode::Rotate => {
                    painter.add(egui::Shape::line(ring_points(vp, pivot, *axis, len * 0.8), stroke));
                }
                GizmoMode::Translate | GizmoMode::Scale => {
                    let Some(tip) = vp.project(pivot + *axis * len) else {
                        continue;
                    };
                    painter.line_segment([centre, tip], stroke);
                    if self.mode == GizmoMode::Translate {
                        let dir = (tip - centre).normalized();
                        let side = dir.rot90() * 5.0;
                        painter.add(egui::Shape::convex_polygon(
                            vec![tip + dir * 12.0, tip + side, tip - side],
                            color,
                            Stroke::NONE,
                        ));
                    } else {
                        painter.rect_filled(egui::Rect::from_center_size(tip, [9.0, 9.0].into()), 1.0, color);
                    }
                }
            }
        }
        painter.circle_filled(centre, 3.5, Color32::WHITE);
    }
}

/// The record of `start` moved so its world transform becomes `world`.
fn apply(start: &Start, world: Mat4) -> EntityRecord {
    let local = start.parent_world.inverse() * world;
    let mut r = start.record.clone();
    let mut t = Transform::from_matrix(local);
    if !t.translation.is_finite() || !t.rotation.is_finite() || !t.scale.is_finite() {
        t = start.record.transform();
    }
    r.set_transform(&t);
    // Keep the exact scale the drag did not touch (decomposition is not bit-exact).
    if start.record.scale.iter().zip(t.scale.to_array()).all(|(a, b)| (a - b).abs() < 1e-4) {
        r.scale = start.record.scale;
    }
    r
}
