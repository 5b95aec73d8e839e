//! The viewport camera: an orbit camera (target, yaw, pitch, distance) that also flies
//! (moving its target with the eye) and frames bounds. Produces a renderer [`Camera`].

use glam::{Quat, Vec3};
use renderer::Camera;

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
        Camera {
            position: self.eye(),
            target: self.target,
            up: Vec3::Y,
            fov_y_rad: self.fov_y_rad,
            near_m: (self.distance_m * 0.002).clamp(0.005, 0.5),
            far_m: None,
            ev100: self.ev100,
        }
    }

    pub fn orbit(&mut self, dx_rad: f32, dy_rad: f32) {
        self.yaw_rad -= dx_rad;
        self.pitch_rad = (self.pitch_rad + dy_rad).clamp(-1.55, 1.55);
    }

    /// Pans in the view plane by a fraction of the view height.
    pub fn pan(&mut self, dx: f32, dy: f32) {
        let scale = self.distance_m * (self.fov_y_rad * 0.5).tan() * 2.0;
        self.target += (-self.right() * dx + self.up() * dy) * scale;
    }

    /// Zooms by `factor` (< 1 moves closer) toward `focus` (a world point under the cursor).
    pub fn zoom_towards(&mut self, factor: f32, focus: Option<Vec3>) {
        let factor = factor.clamp(0.2, 5.0);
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
    }

    /// Frames an axis-aligned box so it fills most of the view.
    pub fn frame_bounds(&mut self, lo: Vec3, hi: Vec3) {
        let centre = (lo + hi) * 0.5;
        // Half the diagonal overestimates most shapes; 0.8 of it frames them snugly.
        let radius = ((hi - lo).length() * 0.4).max(0.05);
        self.target = centre;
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
}
