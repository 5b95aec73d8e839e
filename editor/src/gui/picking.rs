//! Viewport geometry on the CPU: projecting world points to the viewport rect, rays through
//! the cursor, and ray picking against each entity's world bounds (nearest hit wins). Click
//! selection of meshes goes through the renderer's GPU picking pass
//! ([`Editor::pick_object_at`]); the bounds picking here serves lights (which draw nothing),
//! zoom-to-cursor and drop points.

use std::collections::HashMap;
use std::sync::OnceLock;

use ecs_bridge::{AssetRef, MeshRef};
use egui::{Pos2, Rect, pos2};
use glam::{Mat4, Vec3};

use crate::core::{Editor, OrbitCamera};

/// The viewport camera seen through a rect of the UI.
#[derive(Clone, Copy, Debug)]
pub struct ViewProjection {
    pub rect: Rect,
    pub eye: Vec3,
    pub forward: Vec3,
    pub right: Vec3,
    pub up: Vec3,
    pub tan_half_fov_y: f32,
    pub aspect: f32,
    /// Half the view height in metres for an orthographic view (rays are parallel).
    pub ortho_half_height_m: Option<f32>,
}

impl ViewProjection {
    pub fn new(camera: &OrbitCamera, rect: Rect) -> Self {
        let forward = camera.forward();
        let right = forward.cross(Vec3::Y).normalize_or(Vec3::X);
        let up = right.cross(forward).normalize_or(Vec3::Y);
        Self {
            rect,
            eye: camera.eye(),
            forward,
            right,
            up,
            tan_half_fov_y: (camera.fov_y_rad * 0.5).tan(),
            aspect: (rect.width() / rect.height().max(1.0)).max(1e-3),
            ortho_half_height_m: camera.ortho_half_height_m,
        }
    }

    /// Half the view height (metres) at `z` metres along the view axis.
    fn half_height_at(&self, z: f32) -> f32 {
        self.ortho_half_height_m.unwrap_or(z * self.tan_half_fov_y)
    }

    /// Screen position of a world point; `None` behind the camera.
    pub fn project(&self, p: Vec3) -> Option<Pos2> {
        let d = p - self.eye;
        let z = d.dot(self.forward);
        if z <= 1e-4 {
            return None;
        }
        let half_height = self.half_height_at(z);
        let x = d.dot(self.right) / (half_height * self.aspect);
        let y = d.dot(self.up) / half_height;
        let c = self.rect.center();
        Some(pos2(c.x + x * self.rect.width() * 0.5, c.y - y * self.rect.height() * 0.5))
    }

    /// World-space ray (origin, unit direction) through a screen position.
    pub fn ray(&self, pos: Pos2) -> (Vec3, Vec3) {
        let c = self.rect.center();
        let nx = (pos.x - c.x) / (self.rect.width() * 0.5);
        let ny = -(pos.y - c.y) / (self.rect.height() * 0.5);
        if let Some(h) = self.ortho_half_height_m {
            // Parallel rays from the eye's plane.
            return (self.eye + self.right * nx * h * self.aspect + self.up * ny * h, self.forward);
        }
        let dir =
            self.forward + self.right * nx * self.tan_half_fov_y * self.aspect + self.up * ny * self.tan_half_fov_y;
        (self.eye, dir.normalize_or(self.forward))
    }

    /// Where the ray through `pos` meets the ground plane y = 0.
    pub fn ground_point(&self, pos: Pos2) -> Option<Vec3> {
        let (o, d) = self.ray(pos);
        if d.y.abs() < 1e-5 {
            return None;
        }
        let t = -o.y / d.y;
        (t > 0.0 && t < 1.0e5).then(|| o + d * t)
    }

    /// World length of one screen pixel at the depth of `p`.
    pub fn pixel_size_at(&self, p: Vec3) -> f32 {
        let z = (p - self.eye).dot(self.forward).max(1e-3);
        2.0 * self.half_height_at(z) / self.rect.height().max(1.0)
    }
}

/// Local axis-aligned box of a built-in primitive (computed once from its mesh data).
fn builtin_box(name: &str) -> Option<(Vec3, Vec3)> {
    static BOXES: OnceLock<HashMap<String, (Vec3, Vec3)>> = OnceLock::new();
    let boxes = BOXES.get_or_init(|| {
        ["cube", "sphere", "plane"]
            .into_iter()
            .filter_map(|n| {
                let mesh = ecs_bridge::assets::builtin_mesh(n)?;
                let lo = mesh.positions.iter().copied().fold(Vec3::MAX, Vec3::min);
                let hi = mesh.positions.iter().copied().fold(Vec3::MIN, Vec3::max);
                // Give flat meshes a little thickness so rays hit them.
                Some((n.to_owned(), (lo - Vec3::splat(0.01), hi + Vec3::splat(0.01))))
            })
            .collect()
    });
    boxes.get(name).copied()
}

/// Local bounds of an entity's mesh as a box: exact for primitives, the bounding sphere's
/// cube otherwise; lights and empties get a small box so they can be clicked.
pub fn local_box(editor: &Editor, e: hecs::Entity) -> (Vec3, Vec3) {
    let mesh = editor.world.get::<MeshRef>(e).map(|m| m.0);
    match mesh {
        Some(asset) => mesh_box(editor, &asset),
        None => (Vec3::splat(-0.15), Vec3::splat(0.15)),
    }
}

fn mesh_box(editor: &Editor, asset: &AssetRef) -> (Vec3, Vec3) {
    if asset.is_builtin()
        && let Some(b) = builtin_box(&asset.sub)
    {
        return b;
    }
    match editor.assets.mesh_bounds(asset) {
        Some((c, r)) => (c - Vec3::splat(r), c + Vec3::splat(r)),
        None => (Vec3::splat(-0.5), Vec3::splat(0.5)),
    }
}

/// Ray against a box in the local space of `world_from_local`; distance along the world ray.
pub fn ray_box(origin: Vec3, dir: Vec3, world_from_local: Mat4, lo: Vec3, hi: Vec3) -> Option<f32> {
    let local_from_world = world_from_local.inverse();
    if !local_from_world.is_finite() {
        return None;
    }
    let o = local_from_world.transform_point3(origin);
    let d = local_from_world.transform_vector3(dir);
    let inv = d.recip();
    let t0 = (lo - o) * inv;
    let t1 = (hi - o) * inv;
    let t_near = t0.min(t1).max_element();
    let t_far = t0.max(t1).min_element();
    if t_far < t_near.max(0.0) || !t_near.is_finite() && !t_far.is_finite() {
        return None;
    }
    let t_local = if t_near > 0.0 { t_near } else { t_far };
    let hit = world_from_local.transform_point3(o + d * t_local);
    Some((hit - origin).length())
}

/// The nearest entity under a ray and the distance to it; hidden entities are skipped.
pub fn pick(editor: &Editor, origin: Vec3, dir: Vec3) -> Option<(u64, f32)> {
    pick_skipping(editor, origin, dir, 0, false)
}

/// What a click selects, given the entity the GPU pick found under the cursor: that entity
/// unless it is in a locked group, else the nearest selectable light whose bounds the ray
/// `(origin, dir)` through the click hits (lights draw nothing the GPU pick could see).
pub fn resolve_click(editor: &Editor, gpu_hit: Option<u64>, origin: Vec3, dir: Vec3) -> Option<u64> {
    let locked = super::groups::locked_mask(editor);
    let selectable = |id: &u64| {
        editor
            .world
            .entity(*id)
            .is_some_and(|e| editor.world.get::<ecs_bridge::Groups>(e).map_or(0, |g| g.0) & locked == 0)
    };
    gpu_hit.filter(selectable).or_else(|| pick_skipping(editor, origin, dir, locked, true).map(|(id, _)| id))
}

/// The nearest visible entity under a ray whose groups do not intersect `skip_groups`.
fn pick_skipping(editor: &Editor, origin: Vec3, dir: Vec3, skip_groups: u64, lights_only: bool) -> Option<(u64, f32)> {
    let mut best: Option<(u64, f32)> = None;
    for e in editor.world.hierarchy_order() {
        let visible = editor.world.get::<ecs_bridge::Visible>(e).is_none_or(|v| v.0);
        let groups = editor.world.get::<ecs_bridge::Groups>(e).map_or(0, |g| g.0);
        if !visible || !editor.world.groups_shown(groups) || groups & skip_groups != 0 {
            continue;
        }
        let has_mesh = editor.world.get::<MeshRef>(e).is_some();
        let has_light = editor.world.get::<ecs_bridge::Light>(e).is_some();
        if (!has_mesh || lights_only) && !has_light {
            continue;
        }
        let (lo, hi) = local_box(editor, e);
        let m = editor.world.global_transform(e);
        if let Some(t) = ray_box(origin, dir, m, lo, hi)
            && best.is_none_or(|(_, b)| t < b)
            && let Some(id) = editor.world.id_of(e)
        {
            best = Some((id, t));
        }
    }
    best
}

/// The eight corners of a box.
pub fn corners(lo: Vec3, hi: Vec3) -> [Vec3; 8] {
    std::array::from_fn(|i| {
        Vec3::new(
            if i & 1 == 0 { lo.x } else { hi.x },
            if i & 2 == 0 { lo.y } else { hi.y },
            if i & 4 == 0 { lo.z } else { hi.z },
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn project_and_ray_agree() {
        let cam = OrbitCamera::default();
        let vp = ViewProjection::new(&cam, Rect::from_min_size(pos2(10.0, 20.0), [800.0, 600.0].into()));
        let p = Vec3::new(0.7, 0.2, -0.3);
        let s = vp.project(p).expect("in front");
        let (o, d) = vp.ray(s);
        let closest = o + d * (p - o).dot(d);
        assert!(closest.distance(p) < 1e-3);
        let t = ray_box(o, d, Mat4::from_translation(p), Vec3::splat(-0.1), Vec3::splat(0.1));
        assert!(t.is_some_and(|t| (t - (p - o).length()).abs() < 0.2));
    }

    #[test]
    fn orthographic_rays_are_parallel_and_match_the_renderer() {
        let mut cam = OrbitCamera::default();
        cam.set_orthographic(true);
        let rect = Rect::from_min_size(pos2(0.0, 0.0), [800.0, 600.0].into());
        let vp = ViewProjection::new(&cam, rect);
        let near = Vec3::new(0.7, 0.2, -0.3);
        let far = near + cam.forward() * 5.0;
        let (a, b) = (vp.project(near).expect("in front"), vp.project(far).expect("in front"));
        assert!(a.distance(b) < 1e-3, "same place on screen at any depth");
        let (o, d) = vp.ray(a);
        assert!((d - cam.forward()).length() < 1e-6 && (o + d * (near - o).dot(d)).distance(near) < 1e-3);
        // The renderer's projection puts the point at the same pixel.
        let ndc = cam.camera().clip_from_world(800.0 / 600.0).project_point3(near);
        let px = pos2((ndc.x * 0.5 + 0.5) * 800.0, (0.5 - ndc.y * 0.5) * 600.0);
        assert!(px.distance(a) < 0.05, "{px:?} vs {a:?}");
        assert!((vp.pixel_size_at(near) - vp.pixel_size_at(far)).abs() < 1e-6);
    }
}
