//! The viewport camera: an orbit camera (target, yaw, pitch, distance) that also flies
//! (moving its target with the eye) and frames bounds, in perspective or orthographic
//! projection. Produces a renderer [`Camera`].
//!
//! Looking through a camera entity takes its projection and clip planes, and navigation keeps
//! them: an orthographic view stays orthographic (zooming scales its height), until the
//! viewport toolbar's projection button (or [`OrbitCamera::set_orthographic`]) changes it.

use glam::{Quat, Vec3};
use renderer::{Camera, Projection};

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrbitCamera {
    pub target: Vec3,
    /// Rotation about +Y, radians; 0 looks down -Z.
    pub yaw_rad: f32,
    /// Elevation, radians; positive looks down on the target.
    pub pitch_rad: f32,
    pub distance_m: f32,
    pub fov_y_rad: f32,
    pub ev100: f32,
    /// `Some(half height in metres)` while the view is orthographic.
    pub ortho_half_height_m: Option<f32>,
    /// A looked-through camera's near and far planes; `None`: automatic (near from the orbit
    /// distance; perspective: no far plane).
    pub clip_planes_m: Option<(f32, Option<f32>)>,
    /// Id of the camera entity this view was taken from, until the projection is changed by hand.
    pub through: Option<u64>,
}

impl Default for OrbitCamera {
    fn default() -> Self {
        Self {
            target: Vec3::new(0.0, 0.5, 0.0),
            yaw_rad: 0.0,
            pitch_rad: 0.35,
            distance_m: 9.0,
            fov_y_rad: 50f32.to_radians(),
            ev100: 0.0,
            ortho_half_height_m: None,
            clip_planes_m: None,
            through: None,
        }
    }
}

impl OrbitCamera {
    fn rotation(&self) -> Quat {
        Quat::from_rotation_y(self.yaw_rad) * Quat::from_rotation_x(-self.pitch_rad)
    }

    /// Unit vector from the eye towards the target.
    pub fn forward(&self) -> Vec3 {
        self.rotation() * Vec3::NEG_Z
    }

    pub fn right(&self) -> Vec3 {
        self.rotation() * Vec3::X
    }

    pub fn up(&self) -> Vec3 {
        self.rotation() * Vec3::Y
    }

    pub fn eye(&self) -> Vec3 {
        self.target - self.forward() * self.distance_m
    }

    pub fn camera(&self) -> Camera {
        let (near_m, far_m) = match (self.clip_planes_m, self.ortho_half_height_m) {
            (Some(planes), _) => planes,
            // Orthographic depth is linear: from the eye to well past the target.
            (None, Some(_)) => (0.0, Some(self.distance_m * 2.0 + renderer::ORTHOGRAPHIC_DEFAULT_DEPTH_M)),
            (None, None) => ((self.distance_m * 0.002).clamp(0.005, 0.5), None),
        };
        Camera {
            position: self.eye(),
            target: self.target,
            up: Vec3::Y,
            fov_y_rad: self.fov_y_rad,
            near_m,
            far_m,
            projection: self
                .ortho_half_height_m
                .map_or(Projection::Perspective, |half_height_m| Projection::Orthographic { half_height_m }),
            ev100: self.ev100,
        }
    }

    /// Half the height the view covers at the target (metres): what an orthographic view of
    /// the same framing shows.
    pub fn half_height_at_target_m(&self) -> f32 {
        self.ortho_half_height_m.unwrap_or_else(|| self.distance_m * (self.fov_y_rad * 0.5).tan())
    }

    /// Switches between perspective and orthographic, keeping the size of what is at the
    /// target; a looked-through camera's clip planes are dropped (the view is the editor's own).
    pub fn set_orthographic(&mut self, orthographic: bool) {
        if orthographic == self.ortho_half_height_m.is_some() && self.through.is_none() {
            return;
        }
        let half_height = self.half_height_at_target_m();
        if !orthographic {
            // The same framing in perspective: the distance at which the fov covers it.
            self.distance_m = (half_height / (self.fov_y_rad * 0.5).tan().max(1e-3)).clamp(0.02, 1.0e5);
        }
        self.ortho_half_height_m = orthographic.then_some(half_height.max(1e-3));
        self.clip_planes_m = None;
        self.through = None;
    }

    pub fn orbit(&mut self, dx_rad: f32, dy_rad: f32) {
        self.yaw_rad -= dx_rad;
        self.pitch_rad = (self.pitch_rad + dy_rad).clamp(-1.55, 1.55);
    }

    /// Pans in the view plane by a fraction of the view height.
    pub fn pan(&mut self, dx: f32, dy: f32) {
        let scale = self.half_height_at_target_m() * 2.0;
        self.target += (-self.right() * dx + self.up() * dy) * scale;
    }

    /// Zooms by `factor` (< 1 moves closer) toward `focus` (a world point under the cursor).
    pub fn zoom_towards(&mut self, factor: f32, focus: Option<Vec3>) {
        let factor = factor.clamp(0.2, 5.0);
        if let Some(half_height) = self.ortho_half_height_m {
            // Orthographic: zooming scales the view; `p` keeps its place in the view plane.
            if let Some(p) = focus {
                let offset = self.target - p;
                let along = self.forward() * offset.dot(self.forward());
                self.target = p + along + (offset - along) * factor;
            }
            self.ortho_half_height_m = Some((half_height * factor).clamp(1e-3, 1.0e5));
            return;
        }
        let new_distance = (self.distance_m * factor).clamp(0.02, 1.0e5);
        if let Some(p) = focus {
            // Keep `p` at the same place on screen: move the target along eye->p.
            self.target = p + (self.target - p) * (new_distance / self.distance_m);
        }
        self.distance_m = new_distance;
    }

    /// Fly: moves eye and target together, in metres along the view axes.
    pub fn fly(&mut self, forward_m: f32, right_m: f32, up_m: f32) {
        self.target += self.forward() * forward_m + self.right() * right_m + Vec3::Y * up_m;
    }

    /// Fly look: rotates about the eye instead of the target.
    pub fn look(&mut self, dx_rad: f32, dy_rad: f32) {
        let eye = self.eye();
        self.orbit(dx_rad, -dy_rad);
        self.target = eye + self.forward() * self.distance_m;
    }

    /// The view to save with a scene.
    pub fn viewpoint(&self) -> ecs_bridge::Viewpoint {
        ecs_bridge::Viewpoint {
            eye: self.eye().into(),
            target: self.target.into(),
            fov_y_deg: self.fov_y_rad.to_degrees(),
            ortho_half_height_m: self.ortho_half_height_m,
        }
    }

    /// Looks from `v.eye` at `v.target`.
    pub fn set_viewpoint(&mut self, v: &ecs_bridge::Viewpoint) {
        let (eye, target) = (Vec3::from(v.eye), Vec3::from(v.target));
        let offset = target - eye;
        self.distance_m = offset.length().max(0.01);
        let forward = offset / self.distance_m;
        self.target = target;
        self.yaw_rad = (-forward.x).atan2(-forward.z);
        self.pitch_rad = (-forward.y).clamp(-1.0, 1.0).asin();
        self.fov_y_rad = v.fov_y_deg.clamp(5.0, 150.0).to_radians();
        self.ortho_half_height_m = v.ortho_half_height_m.filter(|h| h.is_finite() && *h > 0.0);
        self.clip_planes_m = None;
        self.through = None;
    }

    /// Frames an axis-aligned box so it fills most of the view.
    pub fn frame_bounds(&mut self, lo: Vec3, hi: Vec3) {
        let centre = (lo + hi) * 0.5;
        // Half the diagonal overestimates most shapes; 0.8 of it frames them snugly.
        let radius = ((hi - lo).length() * 0.4).max(0.05);
        self.target = centre;
        if self.ortho_half_height_m.is_some() {
            self.ortho_half_height_m = Some(radius * 1.1);
            // Far enough back that the near plane clears the box, with the far plane beyond it.
            let near = self.clip_planes_m.map_or(0.0, |(near, _)| near);
            self.distance_m = self.distance_m.max(radius * 1.5 + near);
            if let Some((near, Some(far))) = self.clip_planes_m {
                self.clip_planes_m = Some((near, Some(far.max(self.distance_m + radius * 1.5))));
            }
            return;
        }
        self.distance_m = radius / (self.fov_y_rad * 0.5).sin() * 1.1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn orbit_keeps_distance_and_zoom_keeps_the_focus_point() {
        let mut c = OrbitCamera::default();
        c.orbit(0.7, 0.2);
        assert!((c.eye().distance(c.target) - c.distance_m).abs() < 1e-4);
        let focus = c.target + c.right() * 1.0;
        let before = (focus - c.eye()).normalize();
        c.zoom_towards(0.5, Some(focus));
        let after = (focus - c.eye()).normalize();
        assert!(before.dot(after) > 0.9999, "focus stays under the cursor");
        c.frame_bounds(Vec3::splat(-1.0), Vec3::splat(1.0));
        assert_eq!(c.target, Vec3::ZERO);
        let saved = c.viewpoint();
        let mut d = OrbitCamera::default();
        d.set_viewpoint(&saved);
        assert!(d.eye().distance(c.eye()) < 1e-3, "a saved viewpoint restores the eye");
    }

    #[test]
    fn orthographic_keeps_the_framing_and_zoom_scales_the_height() {
        let mut c = OrbitCamera::default();
        let before = c.half_height_at_target_m();
        c.set_orthographic(true);
        assert!((c.half_height_at_target_m() - before).abs() < 1e-5, "the target keeps its size");
        let cam = c.camera();
        assert!(matches!(cam.projection, Projection::Orthographic { .. }) && cam.far_m.is_some());
        let distance = c.distance_m;
        c.zoom_towards(0.5, None);
        assert!((c.half_height_at_target_m() - before * 0.5).abs() < 1e-5 && c.distance_m == distance);
        let saved = c.viewpoint();
        let mut d = OrbitCamera::default();
        d.set_viewpoint(&saved);
        assert_eq!(d.ortho_half_height_m, c.ortho_half_height_m, "a saved viewpoint keeps the projection");
        c.set_orthographic(false);
        assert!(c.ortho_half_height_m.is_none());
        assert!((c.half_height_at_target_m() - before * 0.5).abs() < 1e-4, "back to perspective, same framing");
    }
}
