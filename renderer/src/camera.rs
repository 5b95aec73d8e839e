//! A perspective camera with reverse-Z and an infinite (or optional finite) far plane, plus
//! frustum planes for culling (world space, pointing inwards, normalised).

use glam::{Mat4, Vec3, Vec4};

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    pub position: Vec3,
    pub target: Vec3,
    pub up: Vec3,
    pub fov_y_rad: f32,
    pub near_m: f32,
    /// A finite far plane; `None` is an infinite one.
    pub far_m: Option<f32>,
    /// Exposure as EV100; the tonemapper scales by `1 / (1.2 * 2^ev100)`.
    pub ev100: f32,
}

impl Default for Camera {
    fn default() -> Self {
        Self {
            position: Vec3::new(0.0, 2.0, 8.0),
            target: Vec3::ZERO,
            up: Vec3::Y,
            fov_y_rad: 50f32.to_radians(),
            near_m: 0.05,
            far_m: None,
            ev100: 0.0,
        }
    }
}

impl Camera {
    pub fn look_at(position: Vec3, target: Vec3) -> Self {
        Self { position, target, ..Self::default() }
    }

    pub fn view_from_world(&self) -> Mat4 {
        let up = if (self.target - self.position).normalize_or_zero().cross(self.up).length_squared() < 1e-8 {
            Vec3::Z
        } else {
            self.up
        };
        Mat4::look_at_rh(self.position, self.target, up)
    }

    pub fn clip_from_view(&self, aspect: f32) -> Mat4 {
        let near = self.near_m.max(1e-5);
        match self.far_m.filter(|f| *f > near) {
            // Reverse-Z with a finite far plane: the near and far arguments swapped.
            Some(far) => Mat4::perspective_rh(self.fov_y_rad, aspect.max(1e-4), far, near),
            None => Mat4::perspective_infinite_reverse_rh(self.fov_y_rad, aspect.max(1e-4), near),
        }
    }

    pub fn clip_from_world(&self, aspect: f32) -> Mat4 {
        self.clip_from_view(aspect) * self.view_from_world()
    }

    /// Linear multiplier applied before tonemapping (the photographic exposure of EV100).
    pub fn exposure(&self) -> f32 {
        1.0 / (1.2 * 2f32.powf(self.ev100))
    }
}

/// Six planes `(n, d)` with `dot(n, p) + d >= 0` inside: left, right, bottom, top, near, far.
/// With an infinite far plane the last is a plane that rejects nothing.
pub fn frustum_planes(clip_from_world: Mat4) -> [Vec4; 6] {
    let m = clip_from_world.transpose();
    let (r0, r1, r2, r3) = (m.x_axis, m.y_axis, m.z_axis, m.w_axis);
    // Reverse-Z: 0 <= z_clip <= w_clip; near is z <= w, far is z >= 0.
    let raw = [r3 + r0, r3 - r0, r3 + r1, r3 - r1, r3 - r2, r2];
    raw.map(|p| {
        let len = p.truncate().length();
        if len < 1e-6 { Vec4::new(0.0, 0.0, 0.0, 1.0) } else { p / len }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frustum_contains_target_and_rejects_behind() {
        let cam = Camera::look_at(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO);
        let planes = frustum_planes(cam.clip_from_world(1.0));
        let inside = |p: Vec3| planes.iter().all(|pl| pl.truncate().dot(p) + pl.w >= 0.0);
        assert!(inside(Vec3::ZERO));
        assert!(inside(Vec3::new(0.0, 0.0, -1000.0)), "infinite far plane");
        assert!(!inside(Vec3::new(0.0, 0.0, 10.0)), "behind the camera");
        assert!(!inside(Vec3::new(100.0, 0.0, 0.0)), "far to the right");
        let finite = Camera { far_m: Some(100.0), ..cam };
        let planes = frustum_planes(finite.clip_from_world(1.0));
        let inside = |p: Vec3| planes.iter().all(|pl| pl.truncate().dot(p) + pl.w >= 0.0);
        assert!(inside(Vec3::new(0.0, 0.0, -90.0)));
        assert!(!inside(Vec3::new(0.0, 0.0, -200.0)), "beyond the far plane");
        let near = finite.clip_from_world(1.0).project_point3(Vec3::new(0.0, 0.0, 5.0 - finite.near_m));
        assert!((near.z - 1.0).abs() < 1e-3, "reverse-Z: the near plane is depth 1");
    }
}
