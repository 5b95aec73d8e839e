//! Framing the whole scene: the box around every object's world bounding sphere, leaving out
//! objects much larger than the typical one (a ground plane, a sky dome) unless they are all
//! there is, so "Frame all" shows the content rather than a speck on a huge floor.

use ecs_bridge::{AssetLibrary, MeshRef, TrackedWorld};
use glam::Vec3;

/// A mesh whose bounding radius is more than this many times the median mesh radius is left
/// out of "Frame all".
pub const OUTLIER_FACTOR: f32 = 10.0;

/// World box of `entities` for framing: every mesh's bounding sphere except the outliers (see
/// [`OUTLIER_FACTOR`]), plus a sphere of `meshless_radius_m` for each entity without a mesh
/// (lights, empties). `None` when nothing counts.
pub fn framing_bounds(
    world: &TrackedWorld,
    assets: &AssetLibrary,
    entities: impl IntoIterator<Item = hecs::Entity>,
    meshless_radius_m: f32,
) -> Option<(Vec3, Vec3)> {
    let mut meshes = Vec::new();
    let mut meshless = Vec::new();
    for e in entities {
        let m = world.global_transform(e);
        match world.get::<MeshRef>(e).and_then(|mesh| assets.mesh_bounds(&mesh.0)) {
            Some((centre, radius)) => {
                let scale = m.to_scale_rotation_translation().0.abs().max_element();
                meshes.push((m.transform_point3(centre), radius * scale));
            }
            None => meshless.push((m.transform_point3(Vec3::ZERO), meshless_radius_m)),
        }
    }
    let limit = median_radius(&meshes).map_or(f32::INFINITY, |median| median * OUTLIER_FACTOR);
    let kept = meshes.into_iter().filter(|(_, r)| *r <= limit).chain(meshless);
    let mut bounds: Option<(Vec3, Vec3)> = None;
    for (centre, radius) in kept {
        let (lo, hi) = (centre - Vec3::splat(radius), centre + Vec3::splat(radius));
        bounds = Some(bounds.map_or((lo, hi), |(a, b)| (a.min(lo), b.max(hi))));
    }
    bounds
}

fn median_radius(spheres: &[(Vec3, f32)]) -> Option<f32> {
    let mut radii: Vec<f32> = spheres.iter().map(|(_, r)| *r).filter(|r| r.is_finite()).collect();
    radii.sort_by(f32::total_cmp);
    radii.get(radii.len() / 2).copied()
}
