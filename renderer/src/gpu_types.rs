//! `#[repr(C)]` structs shared with WGSL (see `shaders/common/scene.inc.wgsl`); layouts
//! are asserted by size tests so the two sides cannot drift apart silently.

use bytemuck::{Pod, Zeroable};
use glam::{Mat3, Mat4, Vec3, Vec4};

/// Marks an unused instance slot (`GpuInstance::bucket`).
pub const INACTIVE_SECTION: u32 = u32::MAX;
/// Marks "no texture" in a material's texture table.
pub const NO_TEXTURE: u32 = u32::MAX;

/// One drawable (object section) in world space: exactly 128 bytes so 1M fit in 128 MiB.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct GpuInstance {
    /// Rows of the 3x4 affine `world_from_local`.
    pub world_from_local_rows: [[f32; 4]; 3],
    /// Rows of the inverse-transpose 3x3 (w unused).
    pub normal_rows: [[f32; 4]; 3],
    /// World-space bounding sphere: centre xyz, radius w.
    pub bounding_sphere: [f32; 4],
    /// Draw bucket: `section * 2 + double_sided`, or [`INACTIVE_SECTION`].
    pub bucket: u32,
    pub material: u32,
    pub groups_lo: u32,
    pub groups_hi: u32,
}

impl GpuInstance {
    pub fn inactive() -> Self {
        Self { bucket: INACTIVE_SECTION, ..Zeroable::zeroed() }
    }

    pub fn new(world_from_local: Mat4, local_sphere: (Vec3, f32), bucket: u32, material: u32, groups: u64) -> Self {
        let rows = world_from_local.transpose();
        let linear = Mat3::from_mat4(world_from_local);
        let (normal, winding) = normal_from_local(linear);
        let normal = Mat4::from_mat3(normal).transpose();
        let centre = world_from_local.transform_point3(local_sphere.0);
        let radius = local_sphere.1 * max_stretch(linear);
        // normal_rows[0].w: the winding sign (-1 where the transform mirrors).
        let mut normal_row0: [f32; 4] = normal.x_axis.into();
        normal_row0[3] = winding;
        Self {
            world_from_local_rows: [rows.x_axis.into(), rows.y_axis.into(), rows.z_axis.into()],
            normal_rows: [normal_row0, normal.y_axis.into(), normal.z_axis.into()],
            bounding_sphere: [centre.x, centre.y, centre.z, radius],
            bucket,
            material,
            groups_lo: groups as u32,
            groups_hi: (groups >> 32) as u32,
        }
    }
}

/// An upper bound of how far `linear` can stretch a vector (its largest singular value), for
/// any matrix: sheared, mirrored or singular. The squared singular values are the eigenvalues
/// of `MᵀM`, and no eigenvalue exceeds that matrix's largest absolute row sum (an induced norm).
/// Without shear (`M = R S`, what a TRS gives) `MᵀM` is diagonal and the bound is exact; the
/// longest column, which it replaces, falls short of the stretch of a sheared matrix.
pub fn max_stretch(linear: Mat3) -> f32 {
    let gram = linear.transpose() * linear;
    let row_sum = |i: usize| gram.row(i).abs().element_sum();
    row_sum(0).max(row_sum(1)).max(row_sum(2)).sqrt()
}

/// The matrix that takes local normals to world normals, up to a positive scale: the cofactor
/// matrix of `linear` (`det · M⁻ᵀ`), times the determinant's sign so mirrored normals keep
/// pointing out, divided by its largest entry to stay near unit size. It needs no division by
/// the determinant, so a singular transform (a scale of 0, valid in glTF) gives finite normals:
/// those of the flattened surface where one axis is 0, zero where the shape has no area (the
/// shaders fall back from a zero normal). It is never NaN or infinite.
///
/// Also returns the winding sign (-1 where `linear` mirrors), from the same determinant, so
/// the normals and the face winding never disagree, also where `det(linear)` itself would
/// underflow to 0 or overflow.
pub fn normal_from_local(linear: Mat3) -> (Mat3, f32) {
    let Some(unit) = unit_scaled(linear) else {
        return (Mat3::ZERO, 1.0);
    };
    let (a, b, c) = (unit.x_axis, unit.y_axis, unit.z_axis);
    let cofactor = Mat3::from_cols(b.cross(c), c.cross(a), a.cross(b));
    let sign = if unit.determinant() < 0.0 { -1.0 } else { 1.0 };
    let size = largest(cofactor);
    (if size > 0.0 { cofactor * (sign / size) } else { Mat3::ZERO }, sign)
}

fn largest(m: Mat3) -> f32 {
    m.to_cols_array().iter().fold(0.0_f32, |l, v| l.max(v.abs()))
}

/// `linear` divided by its largest entry, so neither huge nor tiny scales overflow or
/// underflow in a determinant; `None` for a zero or non-finite matrix.
fn unit_scaled(linear: Mat3) -> Option<Mat3> {
    let scale = largest(linear);
    (scale > 0.0 && scale.is_finite()).then(|| linear * scale.recip())
}

/// Whether `world_from_local` mirrors (its winding is reversed), by the same unit-scaled
/// determinant as [`normal_from_local`]'s sign, so the draw bucket (which faces are culled)
/// and the shader's winding always agree, even at scales whose raw determinant underflows.
pub fn is_mirrored(world_from_local: &Mat4) -> bool {
    unit_scaled(Mat3::from_mat4(*world_from_local)).is_some_and(|unit| unit.determinant() < 0.0)
}

impl GpuInstance {
    /// This instance moved to `world_from_local`. When only the translation changed (the
    /// common edit) the normal matrix and radius are kept and nothing is inverted; the result
    /// equals [`GpuInstance::new`] either way.
    pub fn moved(&self, old_world_from_local: &Mat4, world_from_local: Mat4, local_sphere: (Vec3, f32)) -> Self {
        let same_basis = old_world_from_local.x_axis == world_from_local.x_axis
            && old_world_from_local.y_axis == world_from_local.y_axis
            && old_world_from_local.z_axis == world_from_local.z_axis;
        if !same_basis {
            return Self::new(world_from_local, local_sphere, self.bucket, self.material, self.groups());
        }
        let mut moved = *self;
        let t = world_from_local.w_axis;
        for (row, value) in moved.world_from_local_rows.iter_mut().zip([t.x, t.y, t.z]) {
            row[3] = value;
        }
        let centre = world_from_local.transform_point3(local_sphere.0);
        moved.bounding_sphere[..3].copy_from_slice(&centre.to_array());
        moved
    }

    /// The 64-bit group mask.
    pub fn groups(&self) -> u64 {
        u64::from(self.groups_lo) | (u64::from(self.groups_hi) << 32)
    }
}

/// One mesh section: its index range and where its visible instances are listed.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuSection {
    pub index_count: u32,
    pub first_index: u32,
    pub base_vertex: i32,
    /// `Topology::gpu_code`: 0 triangles, 1 lines, 2 points (picks the draw list).
    pub topology: u32,
}

/// Packed vertex in the shared pool: 40 bytes.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable, PartialEq)]
pub struct PackedVertex {
    pub position: [f32; 3],
    /// snorm8x4 xyz normal.
    pub normal: [i8; 4],
    /// snorm8x4 xyz tangent, w handedness.
    pub tangent: [i8; 4],
    pub uv: [f32; 2],
    /// unorm8x4 linear colour.
    pub color: [u8; 4],
    /// The second UV set (a copy of `uv` where the mesh has one set).
    pub uv1: [f32; 2],
}

fn snorm8(v: f32) -> i8 {
    (v.clamp(-1.0, 1.0) * 127.0).round() as i8
}

impl PackedVertex {
    pub fn pack(position: Vec3, normal: Vec3, tangent: Vec4, uv: [glam::Vec2; 2], color: Vec4) -> Self {
        // A zero (or non-finite) normal stays zero: "no normal", which the shaders answer with
        // a camera-facing stand-in, and which draws lines and points unlit.
        let n = normal.normalize_or_zero();
        let t = tangent.truncate().normalize_or(Vec3::X);
        let c = (color.clamp(Vec4::ZERO, Vec4::ONE) * 255.0).round();
        Self {
            position: position.into(),
            normal: [snorm8(n.x), snorm8(n.y), snorm8(n.z), 0],
            tangent: [snorm8(t.x), snorm8(t.y), snorm8(t.z), if tangent.w < 0.0 { -127 } else { 127 }],
            uv: uv[0].into(),
            color: [c.x as u8, c.y as u8, c.z as u8, c.w as u8],
            uv1: uv[1].into(),
        }
    }

    /// In field order (offsets follow it), as `common/geometry.inc.wgsl` names them.
    pub const ATTRIBUTES: [wgpu::VertexAttribute; 6] = wgpu::vertex_attr_array![
        0 => Float32x3, 1 => Snorm8x4, 2 => Snorm8x4, 3 => Float32x2, 4 => Unorm8x4, 5 => Float32x2
    ];

    pub fn layout() -> wgpu::VertexBufferLayout<'static> {
        wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<Self>() as u64,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &Self::ATTRIBUTES,
        }
    }
}

/// Texture slot of a material: texture reference plus its uv transform as a 2x3 matrix.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct GpuTextureSlot {
    /// Row 0 of the uv transform (a, b, tx), w = texture reference (bits as u32).
    pub row0: [f32; 4],
    /// Row 1 (c, d, ty), w = wrap flags, filters and UV set (bits as u32, see
    /// `Scene::insert_texture` and `Scene::pack_material_static`).
    pub row1: [f32; 4],
}

/// Material parameters: 512 bytes (`common/scene.inc.wgsl`'s `Material`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct GpuMaterial {
    pub base_color: [f32; 4],
    /// Linear emissive times strength; w unused.
    pub emissive: [f32; 4],
    /// metallic, roughness, normal scale, occlusion strength.
    pub params: [f32; 4],
    /// alpha cutoff, double sided (1/0), blended (1/0), alpha-tested (1/0).
    pub alpha: [f32; 4],
    /// base colour, metallic-roughness, normal, occlusion, emissive, then the layers':
    /// specular, specular colour, clear coat, clear coat roughness, clear coat normal, sheen
    /// colour, sheen roughness (`crate::MaterialDesc::texture_slots`).
    pub textures: [GpuTextureSlot; crate::MATERIAL_TEXTURE_SLOTS],
    /// Shading model (0 lit, 1 unlit), unused x3.
    pub shading: [u32; 4],
    /// Dielectric F0 colour (ior and specular colour), specular strength.
    pub specular: [f32; 4],
    /// Clear coat strength, clear coat roughness, clear coat normal scale, unused.
    pub clearcoat: [f32; 4],
    /// Sheen colour, sheen roughness.
    pub sheen: [f32; 4],
}

/// Light record: 64 bytes.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct GpuLight {
    /// xyz position, w range in metres.
    pub position_range: [f32; 4],
    /// xyz direction the light travels, w kind (0 dir, 1 point, 2 spot).
    pub direction_kind: [f32; 4],
    /// Linear colour times intensity (lux or candela).
    pub color_intensity: [f32; 4],
    /// cos(outer), 1 / (cos(inner) - cos(outer)), groups lo/hi as bits.
    pub cone_groups: [f32; 4],
}

/// Per-view uniforms shared by every pass.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct GpuFrame {
    pub clip_from_world: [[f32; 4]; 4],
    pub world_from_clip: [[f32; 4]; 4],
    /// xyz camera position, w exposure multiplier.
    pub camera_position: [f32; 4],
    pub frustum_planes: [[f32; 4]; 6],
    /// width, height, 1/width, 1/height in pixels.
    pub viewport: [f32; 4],
    /// Hidden group mask lo/hi, instance slot count, light count.
    pub counts: [u32; 4],
    /// Hemisphere sky radiance, w ambient intensity.
    pub ambient_sky: [f32; 4],
    pub ambient_ground: [f32; 4],
    /// Debug view index, tier (1 full), section capacity, projection (1 orthographic).
    pub debug: [u32; 4],
    /// Soloed group mask lo/hi, 1 when any group is soloed (then it overrides the hidden mask), unused.
    pub solo: [u32; 4],
}

/// Cascaded-shadow uniform of the lighting pass (mirrors `shaders/common/shadow.inc.wgsl`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct GpuShadow {
    /// Orthographic clip (forward Z) from world, per cascade.
    pub light_clip_from_world: [[[f32; 4]; 4]; 4],
    /// Far view distance of each cascade.
    pub split_distance_m: [f32; 4],
    /// World size of one shadow texel per cascade.
    pub texel_size_m: [f32; 4],
    /// Metres covered by shadow depth 0..1 per cascade.
    pub depth_range_m: [f32; 4],
    /// xyz camera forward (for the view distance), w blend fraction.
    pub camera_forward: [f32; 4],
    /// Normal bias texels, slope bias texels, tan(light angular radius), unused.
    pub params: [f32; 4],
    /// Enabled (1/0), shadowed light index, filter (0 PCF1, 1 PCF3x3, 2 PCSS16, 3 PCSS32),
    /// map size in pixels.
    pub config: [u32; 4],
}

/// Atmosphere uniform of the sky LUTs and the lighting (mirrors
/// `shaders/common/atmosphere.inc.wgsl`); distances in kilometres, coefficients per km.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct GpuAtmosphere {
    /// Planet radius, atmosphere top radius, observer radius, Mie anisotropy g.
    pub radii: [f32; 4],
    /// Rayleigh scattering rgb, w scale height.
    pub rayleigh_scattering: [f32; 4],
    /// Mie scattering, Mie extinction, scale height, unused.
    pub mie: [f32; 4],
    /// Ozone absorption rgb, w altitude of the ozone layer's peak.
    pub ozone_absorption: [f32; 4],
    /// Ground albedo rgb, w half width of the ozone layer.
    pub ground_albedo: [f32; 4],
    /// xyz direction toward the sun, w cos(sun disk angular radius).
    pub sun_direction: [f32; 4],
    /// Sun colour times illuminance in lux (above the atmosphere), w sun disk drawn (1/0).
    pub sun_illuminance: [f32; 4],
    /// Sky enabled (1/0), sun light index (u32::MAX: none), image-based ambient (1/0), unused.
    pub config: [u32; 4],
}

/// Culling statistics written by the GPU.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuCullStats {
    /// Non-empty single-sided draw commands.
    pub single_sided_draws: u32,
    /// Non-empty double-sided draw commands.
    pub double_sided_draws: u32,
    pub visible_instances: u32,
    /// Frustum-visible instances that occlusion culling rejected (phase 1 minus phase 2).
    pub occlusion_culled: u32,
    /// Non-empty line-list draw commands.
    pub line_draws: u32,
    /// Non-empty point-list draw commands.
    pub point_draws: u32,
    pub unused: [u32; 2],
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layouts_match_wgsl() {
        assert_eq!(std::mem::size_of::<GpuInstance>(), 128);
        assert_eq!(std::mem::size_of::<PackedVertex>(), 40);
        assert_eq!(std::mem::size_of::<GpuMaterial>(), 512);
        assert_eq!(std::mem::size_of::<GpuLight>(), 64);
        assert_eq!(std::mem::size_of::<GpuSection>(), 16);
        assert_eq!(std::mem::size_of::<GpuFrame>() % 16, 0);
        assert_eq!(std::mem::size_of::<GpuShadow>(), 256 + 6 * 16);
        assert_eq!(std::mem::size_of::<GpuAtmosphere>(), 8 * 16);
    }

    #[test]
    fn instance_sphere_follows_scale() {
        let m = Mat4::from_scale_rotation_translation(Vec3::splat(2.0), glam::Quat::IDENTITY, Vec3::X);
        let inst = GpuInstance::new(m, (Vec3::ZERO, 1.0), 0, 0, 1);
        assert_eq!(inst.bounding_sphere, [1.0, 0.0, 0.0, 2.0]);
    }

    /// Points on a local sphere's surface, spread by a Fibonacci spiral.
    fn sphere_points(centre: Vec3, radius: f32) -> impl Iterator<Item = Vec3> {
        let count = 512;
        (0..count).map(move |i| {
            let y = 1.0 - 2.0 * (i as f32 + 0.5) / count as f32;
            let ring = (1.0 - y * y).sqrt();
            let angle = i as f32 * 2.399_963;
            centre + radius * Vec3::new(ring * angle.cos(), y, ring * angle.sin())
        })
    }

    #[test]
    fn the_world_sphere_holds_a_sheared_object() {
        // A non-uniform parent scale over a rotated child: the world matrix shears.
        let parent = Mat4::from_scale_rotation_translation(Vec3::new(1.0, 4.0, 1.0), glam::Quat::IDENTITY, Vec3::X);
        let child = Mat4::from_rotation_translation(glam::Quat::from_rotation_z(std::f32::consts::FRAC_PI_4), Vec3::Y);
        let mirrored_shear = Mat4::from_scale(Vec3::new(-0.5, 1.0, 3.0)) * Mat4::from_rotation_y(0.6) * child;
        let local_sphere = (Vec3::new(0.25, -0.5, 0.1), 0.75);
        for world_from_local in [parent * child, mirrored_shear] {
            let inst = GpuInstance::new(world_from_local, local_sphere, 0, 0, 1);
            let [x, y, z, radius] = inst.bounding_sphere;
            let centre = Vec3::new(x, y, z);
            let farthest = sphere_points(local_sphere.0, local_sphere.1)
                .map(|p| world_from_local.transform_point3(p).distance(centre))
                .fold(0.0_f32, f32::max);
            assert!(farthest <= radius * (1.0 + 1e-5), "a point at {farthest} lies outside the radius {radius}");
            // The longest column, the bound this replaces, is too small here.
            let longest_column = [world_from_local.x_axis, world_from_local.y_axis, world_from_local.z_axis]
                .map(|c| c.truncate().length())
                .into_iter()
                .fold(0.0_f32, f32::max);
            assert!(local_sphere.1 * longest_column < farthest * 0.95, "the case must need the stronger bound");
        }
    }

    #[test]
    fn the_stretch_bound_is_exact_without_shear() {
        let m = Mat4::from_scale_rotation_translation(
            Vec3::new(2.0, -3.0, 0.5),
            glam::Quat::from_euler(glam::EulerRot::XYZ, 0.3, 1.1, -0.4),
            Vec3::ONE,
        );
        assert!((max_stretch(Mat3::from_mat4(m)) - 3.0).abs() < 1e-4);
        assert_eq!(max_stretch(Mat3::IDENTITY), 1.0);
        assert_eq!(max_stretch(Mat3::ZERO), 0.0);
    }

    #[test]
    fn normals_follow_the_inverse_transpose_and_stay_finite_when_singular() {
        let regular = [
            Mat3::from_quat(glam::Quat::from_rotation_x(0.8)),
            Mat3::from_diagonal(Vec3::new(2.0, 0.5, 1.0)) * Mat3::from_rotation_z(0.4),
            Mat3::from_diagonal(Vec3::new(-1.0, 1.0, 1.0)),
            Mat3::from_diagonal(Vec3::splat(1e-12)),
            Mat3::from_diagonal(Vec3::splat(1e12)),
        ];
        let local = Vec3::new(0.3, -0.8, 0.52).normalize();
        for m in regular {
            let expected = (m.inverse().transpose() * local).normalize();
            let got = (normal_from_local(m).0 * local).normalize();
            assert!(got.abs_diff_eq(expected, 1e-5), "{m:?}: {got} != {expected}");
        }
        // A scale of 0 on x flattens the shape onto the yz plane: its faces point along x.
        let flat = normal_from_local(Mat3::from_diagonal(Vec3::new(0.0, 2.0, 1.0))).0;
        assert!(flat.is_finite());
        assert_eq!((flat * Vec3::new(0.6, 0.8, 0.0)).normalize(), Vec3::X);
        assert_eq!((flat * Vec3::NEG_X).normalize(), Vec3::NEG_X);
        for singular in [Mat3::ZERO, Mat3::from_diagonal(Vec3::new(0.0, 0.0, 1.0))] {
            assert_eq!(normal_from_local(singular).0, Mat3::ZERO, "no area: no normal");
        }
        let inst = GpuInstance::new(Mat4::from_scale(Vec3::new(1.0, 0.0, 1.0)), (Vec3::ZERO, 1.0), 0, 0, 1);
        let floats = inst.world_from_local_rows.iter().chain(&inst.normal_rows).chain([&inst.bounding_sphere]);
        assert!(floats.flatten().all(|v| v.is_finite()), "{inst:?}");
    }

    /// A mirroring scale so small that `det` underflows to -0: the winding and the normals
    /// both still see the mirror (the normal of +x then points to -x, and the winding is -1).
    #[test]
    fn winding_and_normals_agree_on_tiny_mirrored_scales() {
        for scale in [1.0, 1e-16, 1e-30] {
            let m = Mat4::from_scale(Vec3::new(-scale, scale, scale));
            let inst = GpuInstance::new(m, (Vec3::ZERO, 1.0), 0, 0, 1);
            let normal_of_x = Vec3::new(inst.normal_rows[0][0], inst.normal_rows[1][0], inst.normal_rows[2][0]);
            assert!(normal_of_x.x < 0.0, "{scale}: {normal_of_x}");
            assert_eq!(inst.normal_rows[0][3], -1.0, "{scale}: the winding sees the mirror too");
        }
    }

    #[test]
    fn a_moved_instance_equals_a_new_one() {
        let sphere = (Vec3::new(0.5, 0.0, -0.25), 1.5);
        let rotated = Mat4::from_scale_rotation_translation(
            Vec3::new(2.0, 1.0, 0.5),
            glam::Quat::from_rotation_y(0.7),
            Vec3::new(1.0, 2.0, 3.0),
        );
        let before = GpuInstance::new(rotated, sphere, 6, 3, 0x1_0000_0005);
        let bits = |i: &GpuInstance| bytemuck::bytes_of(i).to_vec();
        // Translation only: the fast path.
        let translated = Mat4::from_translation(Vec3::new(-4.0, 0.5, 9.0)) * rotated;
        let expected = GpuInstance::new(translated, sphere, 6, 3, 0x1_0000_0005);
        assert_eq!(bits(&before.moved(&rotated, translated, sphere)), bits(&expected));
        // A new rotation and scale: recomputed in full.
        let turned = Mat4::from_scale_rotation_translation(Vec3::ONE, glam::Quat::from_rotation_x(1.2), Vec3::Y);
        let expected = GpuInstance::new(turned, sphere, 6, 3, 0x1_0000_0005);
        assert_eq!(bits(&before.moved(&rotated, turned, sphere)), bits(&expected));
    }
}
