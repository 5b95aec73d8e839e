//! Cascaded shadow maps on the CPU side: settings and quality presets, PSSM split distances,
//! and per-cascade light matrices fitted to bounding spheres and snapped to whole texels.
//!
//! Depth convention: shadow maps use *forward* Z (0 nearest the light, 1 farthest; cleared to
//! 1, compare `Less`), unlike the camera's reverse-Z. The projection is orthographic, so depth is
//! linear in distance and reverse-Z would buy no precision; forward Z keeps the bias signs plain.

use glam::{Mat4, Vec3, Vec4};

use crate::camera::{Camera, frustum_planes};
use crate::gpu_types::GpuShadow;

/// Number of shadow cascades of the directional light.
pub const CASCADES: usize = 4;

/// Shadow filtering preset.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum ShadowQuality {
    /// Hardware PCF, one bilinear comparison tap.
    Low,
    /// Hardware PCF, 3x3 bilinear comparison taps.
    Medium,
    /// PCSS: 16-sample blocker search, then 16-sample variable PCF on a Vogel disk.
    #[default]
    High,
    /// PCSS with 32 samples.
    Ultra,
}

impl ShadowQuality {
    pub const ALL: [Self; 4] = [Self::Low, Self::Medium, Self::High, Self::Ultra];

    fn shader_index(self) -> u32 {
        match self {
            Self::Low => 0,
            Self::Medium => 1,
            Self::High => 2,
            Self::Ultra => 3,
        }
    }
}

/// Directional-light shadow settings (part of `RenderSettings`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShadowSettings {
    pub enabled: bool,
    pub quality: ShadowQuality,
    /// PSSM blend: 0 uniform splits, 1 logarithmic.
    pub split_lambda: f32,
    /// View distance the last cascade ends at.
    pub max_distance_m: f32,
    /// Side of one cascade's square depth map.
    pub map_size_px: u32,
    /// Fraction of each cascade's depth range blended into the next.
    pub blend_fraction: f32,
    /// Receiver offset along its normal, in texels of its cascade.
    pub normal_bias_texels: f32,
    /// Constant receiver depth bias, in texels of its cascade (scaled by the receiver's slope).
    pub slope_bias_texels: f32,
    /// Apparent angular radius of the light for PCSS penumbrae (the sun is about 0.0047).
    pub light_angular_radius_rad: f32,
    /// How far towards the light casters outside a cascade's sphere are still drawn.
    pub caster_margin_m: f32,
    /// Snap cascade origins to whole texels (off only to demonstrate shimmering).
    pub texel_snapping: bool,
}

impl Default for ShadowSettings {
    fn default() -> Self {
        Self {
            enabled: true,
            quality: ShadowQuality::default(),
            split_lambda: 0.5,
            max_distance_m: 40.0,
            map_size_px: 1024,
            blend_fraction: 0.1,
            normal_bias_texels: 1.5,
            slope_bias_texels: 1.0,
            light_angular_radius_rad: 0.03,
            caster_margin_m: 60.0,
            texel_snapping: true,
        }
    }
}

/// PSSM far distances of each cascade: `lambda * log + (1 - lambda) * uniform`.
pub fn split_distances_m(near_m: f32, far_m: f32, lambda: f32) -> [f32; CASCADES] {
    let near = near_m.max(1e-3);
    let far = far_m.max(near * 1.01);
    let lambda = lambda.clamp(0.0, 1.0);
    std::array::from_fn(|i| {
        let t = (i + 1) as f32 / CASCADES as f32;
        let log = near * (far / near).powf(t);
        let uniform = near + (far - near) * t;
        lambda * log + (1.0 - lambda) * uniform
    })
}

/// One fitted cascade.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cascade {
    /// Orthographic clip (forward Z) from world.
    pub light_clip_from_world: Mat4,
    pub split_distance_m: f32,
    pub texel_size_m: f32,
    /// Metres covered by depth 0..1.
    pub depth_range_m: f32,
}

/// A light-space basis looking along `direction` (rotation only, no translation).
fn light_from_world_rotation(direction: Vec3) -> Mat4 {
    let dir = direction.normalize_or(Vec3::NEG_Y);
    let up = if dir.y.abs() > 0.99 { Vec3::Z } else { Vec3::Y };
    Mat4::look_to_rh(Vec3::ZERO, dir, up)
}

/// Fits the cascades of `camera` (at `aspect`) for a light travelling along `direction`.
/// Splits are view-space depths for either projection; an orthographic camera's slices are
/// boxes instead of frustum pieces.
///
/// Each slice of the view frustum is enclosed by a sphere computed in view space, so its radius
/// does not depend on the camera's position or rotation; the sphere's centre is then snapped to
/// whole texels in light space, so a moving camera moves the shadow map in texel steps only.
pub fn fit_cascades(camera: &Camera, aspect: f32, direction: Vec3, settings: &ShadowSettings) -> [Cascade; CASCADES] {
    let splits = split_distances_m(camera.near_m, settings.max_distance_m, settings.split_lambda);
    let world_from_view = camera.view_from_world().inverse();
    let light_from_world = light_from_world_rotation(direction);
    let tan_y = (camera.fov_y_rad * 0.5).tan();
    let tan_x = tan_y * aspect.max(1e-4);
    let size_px = settings.map_size_px.max(16) as f32;
    let mut near = camera.near_m.max(1e-3);
    std::array::from_fn(|i| {
        let far = splits[i];
        // Overlap the previous slice by the blend band so blending has both cascades.
        let band = (far - near) * settings.blend_fraction.clamp(0.0, 0.5);
        let slice_near = (near - band).max(camera.near_m);
        near = far;
        // Sphere through the slice in view space (-z forward): centre on the axis at distance
        // `c` minimises the larger of the near- and far-corner distances.
        let (n, f) = (slice_near, far);
        let (c, radius) = match camera.orthographic_half_height_m() {
            // An orthographic slice is a box: the sphere through its corners, centred in it.
            Some(half_height) => {
                let half_width = half_height * aspect.max(1e-4);
                let half_depth = (f - n) * 0.5;
                ((f + n) * 0.5, (half_depth * half_depth + half_width * half_width + half_height * half_height).sqrt())
            }
            None => {
                let k2 = tan_x * tan_x + tan_y * tan_y;
                let c = ((f + n) * 0.5 * (1.0 + k2)).min(f);
                let radius_sq = |d: f32| (d - c) * (d - c) + d * d * k2;
                (c, radius_sq(n).max(radius_sq(f)).sqrt())
            }
        };
        // Quantise so float noise cannot change the cascade size from frame to frame.
        let radius = (radius * 16.0).ceil() / 16.0;
        let centre_world = world_from_view.transform_point3(Vec3::new(0.0, 0.0, -c));
        let texel = 2.0 * radius / size_px;
        let mut centre_light = light_from_world.transform_point3(centre_world);
        if settings.texel_snapping {
            centre_light.x = (centre_light.x / texel).floor() * texel;
            centre_light.y = (centre_light.y / texel).floor() * texel;
        }
        // Light space looks down -z: near plane towards the light, with room for casters.
        let z_near = -centre_light.z - radius - settings.caster_margin_m.max(0.0);
        let z_far = -centre_light.z + radius;
        let clip_from_light = Mat4::orthographic_rh(
            centre_light.x - radius,
            centre_light.x + radius,
            centre_light.y - radius,
            centre_light.y + radius,
            z_near,
            z_far,
        );
        Cascade {
            light_clip_from_world: clip_from_light * light_from_world,
            split_distance_m: far,
            texel_size_m: texel,
            depth_range_m: z_far - z_near,
        }
    })
}

/// Frustum planes of a cascade for the culling pass.
pub fn cascade_planes(cascade: &Cascade) -> [Vec4; 6] {
    frustum_planes(cascade.light_clip_from_world)
}

/// The uniform the lighting pass reads. `light_index` is the packed index of the shadowed
/// light, `None` when no shadow is drawn this frame.
pub fn shadow_uniform(
    cascades: &[Cascade; CASCADES],
    camera: &Camera,
    settings: &ShadowSettings,
    light_index: Option<u32>,
) -> GpuShadow {
    let forward = (camera.target - camera.position).normalize_or(Vec3::NEG_Z);
    GpuShadow {
        light_clip_from_world: cascades.map(|c| c.light_clip_from_world.to_cols_array_2d()),
        split_distance_m: cascades.map(|c| c.split_distance_m),
        texel_size_m: cascades.map(|c| c.texel_size_m),
        depth_range_m: cascades.map(|c| c.depth_range_m),
        camera_forward: forward.extend(settings.blend_fraction.clamp(0.0, 0.5)).into(),
        params: [
            settings.normal_bias_texels,
            settings.slope_bias_texels,
            settings.light_angular_radius_rad.clamp(0.0, 0.5).tan(),
            0.0,
        ],
        config: [
            u32::from(light_index.is_some()),
            light_index.unwrap_or(u32::MAX),
            settings.quality.shader_index(),
            settings.map_size_px.max(16),
        ],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splits_blend_uniform_and_logarithmic() {
        let s = split_distances_m(0.1, 100.0, 0.5);
        assert!((s[3] - 100.0).abs() < 1e-3, "last split is the far distance");
        assert!(s.windows(2).all(|w| w[0] < w[1]), "increasing: {s:?}");
        let uniform = split_distances_m(0.1, 100.0, 0.0);
        let log = split_distances_m(0.1, 100.0, 1.0);
        assert!((s[0] - 0.5 * (uniform[0] + log[0])).abs() < 1e-3);
    }

    #[test]
    fn cascades_contain_their_slice_and_snap_to_texels() {
        let settings = ShadowSettings::default();
        let camera = Camera::look_at(Vec3::new(0.0, 3.0, 8.0), Vec3::ZERO);
        let dir = Vec3::new(-0.4, -1.0, -0.5);
        let cascades = fit_cascades(&camera, 1.0, dir, &settings);
        // The point the camera looks at is inside the cascade that covers its distance.
        let distance = camera.position.distance(camera.target);
        let index = cascades.iter().position(|c| c.split_distance_m > distance).expect("inside the shadow distance");
        let p = cascades[index].light_clip_from_world.project_point3(camera.target);
        assert!(p.x.abs() < 1.0 && p.y.abs() < 1.0 && (0.0..1.0).contains(&p.z), "{p}");
        // Moving the camera a fraction of a texel keeps every cascade's matrix or moves it by
        // a whole texel: world points land on the same texel grid.
        let mut moved = camera;
        moved.position.x += cascades[0].texel_size_m * 0.3;
        moved.target.x += cascades[0].texel_size_m * 0.3;
        let after = fit_cascades(&moved, 1.0, dir, &settings);
        for (a, b) in cascades.iter().zip(&after) {
            assert_eq!(a.texel_size_m, b.texel_size_m);
            let pa = a.light_clip_from_world.project_point3(Vec3::ZERO);
            let pb = b.light_clip_from_world.project_point3(Vec3::ZERO);
            let texels = (pa - pb).truncate() * 0.5 * settings.map_size_px as f32;
            assert!(
                (texels.x - texels.x.round()).abs() < 1e-2 && (texels.y - texels.y.round()).abs() < 1e-2,
                "moved by {texels} texels"
            );
        }
    }

    #[test]
    fn orthographic_cascades_contain_the_corners_of_their_box_slice() {
        let settings = ShadowSettings::default();
        let camera = Camera {
            near_m: 0.5,
            far_m: Some(200.0),
            projection: crate::Projection::Orthographic { half_height_m: 4.0 },
            ..Camera::look_at(Vec3::new(0.0, 3.0, 8.0), Vec3::ZERO)
        };
        let aspect = 1.5;
        let cascades = fit_cascades(&camera, aspect, Vec3::new(-0.4, -1.0, -0.5), &settings);
        let world_from_view = camera.view_from_world().inverse();
        let mut near = camera.near_m;
        for c in &cascades {
            // Every corner of the slice's box (the full half extents at both depths) is inside.
            for (sx, sy, depth) in
                [(-1.0, -1.0, near), (1.0, 1.0, near), (-1.0, 1.0, c.split_distance_m), (1.0, -1.0, c.split_distance_m)]
            {
                let corner = world_from_view.transform_point3(Vec3::new(sx * 4.0 * aspect, sy * 4.0, -depth));
                let p = c.light_clip_from_world.project_point3(corner);
                assert!(p.x.abs() <= 1.0 && p.y.abs() <= 1.0 && (0.0..=1.0).contains(&p.z), "{p}");
            }
            near = c.split_distance_m;
        }
    }
}
