//! The view camera: perspective (reverse-Z, infinite or finite far plane) or orthographic
//! (reverse-Z, always a finite far plane), plus frustum planes for culling (world space,
//! pointing inwards, normalised).

use glam::{Mat4, Vec3, Vec4};

/// How a [`Camera`] projects onto the viewport. Both keep the vertical extent and take the
/// horizontal one from the viewport's aspect ratio (the glTF rule for a camera whose
/// `aspectRatio` differs from the viewport's: keep `yfov`, and the same for `ymag`).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum Projection {
    /// Vertical field of view [`Camera::fov_y_rad`].
    #[default]
    Perspective,
    /// Parallel rays along the view axis; the view spans `2 * half_height_m` metres vertically
    /// (glTF's `ymag` is this half height).
    Orthographic { half_height_m: f32 },
}

/// Depth range of an orthographic camera without a far plane (metres past the near plane).
pub const ORTHOGRAPHIC_DEFAULT_DEPTH_M: f32 = 1000.0;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    pub position: Vec3,
    pub target: Vec3,
    pub up: Vec3,
    /// Vertical field of view of [`Projection::Perspective`] (unused by an orthographic one).
    pub fov_y_rad: f32,
    pub near_m: f32,
    /// A finite far plane; `None` is an infinite one (orthographic: near plus
    /// [`ORTHOGRAPHIC_DEFAULT_DEPTH_M`]).
    pub far_m: Option<f32>,
    pub projection: Projection,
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
            projection: Projection::Perspective,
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

    /// Half the vertical extent of an orthographic camera (metres), `None` for perspective.
    pub fn orthographic_half_height_m(&self) -> Option<f32> {
        match self.projection {
            Projection::Orthographic { half_height_m } => Some(half_height_m.abs().max(1e-6)),
            Projection::Perspective => None,
        }
    }

    /// Unit vector from the eye towards the target (the view axis).
    pub fn forward(&self) -> Vec3 {
        (self.target - self.position).normalize_or(Vec3::NEG_Z)
    }

    /// World size of one pixel at `depth_m` along the view axis, for a viewport
    /// `height_px` pixels high: constant for an orthographic camera.
    pub fn pixel_size_m(&self, depth_m: f32, height_px: u32) -> f32 {
        let half_height = match self.orthographic_half_height_m() {
            Some(h) => h,
            None => depth_m.max(0.0) * (self.fov_y_rad * 0.5).tan(),
        };
        2.0 * half_height / height_px.max(1) as f32
    }

    pub fn clip_from_view(&self, aspect: f32) -> Mat4 {
        let near = self.near_m.max(1e-5);
        if let Some(half_height) = self.orthographic_half_height_m() {
            // glTF allows znear = 0 for orthographic cameras; reverse-Z by swapping the planes.
            let near = self.near_m.max(0.0);
            let far = self.far_m.filter(|f| *f > near).unwrap_or(near + ORTHOGRAPHIC_DEFAULT_DEPTH_M);
            let half_width = half_height * aspect.max(1e-4);
            return Mat4::orthographic_rh(-half_width, half_width, -half_height, half_height, far, near);
        }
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

    #[test]
    fn orthographic_is_reverse_z_with_parallel_rays_and_finite_far() {
        let cam = Camera {
            near_m: 0.5,
            far_m: Some(50.0),
            projection: Projection::Orthographic { half_height_m: 2.0 },
            ..Camera::look_at(Vec3::new(0.0, 0.0, 10.0), Vec3::ZERO)
        };
        let m = cam.clip_from_world(2.0);
        assert!((m.project_point3(Vec3::new(0.0, 0.0, 9.5)).z - 1.0).abs() < 1e-5, "near is depth 1");
        assert!(m.project_point3(Vec3::new(0.0, 0.0, -40.0)).z.abs() < 1e-5, "far is depth 0");
        // The same offset lands on the same screen position at every depth.
        let a = m.project_point3(Vec3::new(1.0, 1.0, 5.0));
        let b = m.project_point3(Vec3::new(1.0, 1.0, -30.0));
        assert!((a.truncate() - b.truncate()).length() < 1e-5 && (a.y - 0.5).abs() < 1e-5 && (a.x - 0.25).abs() < 1e-5);
        let planes = frustum_planes(m);
        let inside = |p: Vec3| planes.iter().all(|pl| pl.truncate().dot(p) + pl.w >= 0.0);
        assert!(inside(Vec3::new(3.9, 1.9, 0.0)) && !inside(Vec3::new(4.1, 0.0, 0.0)), "x extent is ymag * aspect");
        assert!(!inside(Vec3::new(0.0, 0.0, -45.0)) && !inside(Vec3::new(0.0, 0.0, 9.9)), "far and near planes");
        assert!((cam.pixel_size_m(1.0, 100) - cam.pixel_size_m(30.0, 100)).abs() < 1e-9);
        let unbounded = Camera { far_m: None, ..cam };
        let far =
            unbounded.clip_from_world(1.0).project_point3(Vec3::new(0.0, 0.0, 9.5 - ORTHOGRAPHIC_DEFAULT_DEPTH_M));
        assert!(far.z.abs() < 1e-4, "no far plane: a finite default depth range");
    }
}
