//! CPU-side asset descriptions the scene API accepts: meshes, textures, materials, lights.
//!
//! These are plain data with no GPU state, so importers and tests can build them without a
//! device. The renderer validates them on insertion and packs them for the GPU.

use std::sync::Arc;

use glam::{Vec2, Vec3, Vec4};

use crate::block_texture::BlockTexture;
use crate::handles::TextureId;

/// What a section's indices draw: triangle lists (three indices a triangle), line lists (two an
/// edge) or point lists (one a point, drawn 1 px wide: WebGPU has no point size).
///
/// The topology belongs to the section, not the mesh, because one glTF mesh may mix triangle
/// and line primitives and each primitive becomes a section; a section is also what one
/// indirect draw command draws, so the topology picks the command's draw list and pipeline
/// (`renderer::frame::draw_list`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Topology {
    #[default]
    Triangles,
    Lines,
    Points,
}

impl Topology {
    /// Indices per primitive (triangle, line or point).
    pub fn indices_per_primitive(self) -> u32 {
        match self {
            Self::Triangles => 3,
            Self::Lines => 2,
            Self::Points => 1,
        }
    }

    /// The value the GPU section record and the shaders use (0, 1, 2).
    pub fn gpu_code(self) -> u32 {
        match self {
            Self::Triangles => 0,
            Self::Lines => 1,
            Self::Points => 2,
        }
    }

    pub fn from_gpu_code(code: u32) -> Self {
        match code {
            1 => Self::Lines,
            2 => Self::Points,
            _ => Self::Triangles,
        }
    }
}

/// A contiguous run of a mesh's index buffer drawn with one material and one topology.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MeshSection {
    pub first_index: u32,
    pub index_count: u32,
    pub topology: Topology,
}

/// Geometry in the mesh's local space: triangle, line or point lists, one topology a section.
///
/// `normals`, `tangents` (xyz direction, w handedness), `uv0` and `colors` have one entry per
/// position; `uv1` has one per position or none. `sections` split `indices` into runs, one material each; a mesh has at least one.
/// Lines and points may have zero normals: they are then drawn unlit (`has_no_normal` in
/// `shaders/common/geometry.inc.wgsl`), as the glTF Sample Viewer draws them.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MeshData {
    pub label: String,
    pub positions: Vec<Vec3>,
    pub normals: Vec<Vec3>,
    pub tangents: Vec<Vec4>,
    pub uv0: Vec<Vec2>,
    /// The second UV set (glTF `TEXCOORD_1`); empty when the mesh has one set, and textures
    /// that name set 1 then read set 0.
    pub uv1: Vec<Vec2>,
    /// Linear RGBA vertex colours; empty means white.
    pub colors: Vec<Vec4>,
    pub indices: Vec<u32>,
    pub sections: Vec<MeshSection>,
}

impl MeshData {
    /// Checks the invariants the GPU packer relies on; the error says what is wrong.
    pub fn validate(&self) -> Result<(), String> {
        let n = self.positions.len();
        if n == 0 || self.indices.is_empty() {
            return Err(format!("mesh '{}' has no geometry", self.label));
        }
        if self.normals.len() != n || self.tangents.len() != n || self.uv0.len() != n {
            return Err(format!(
                "mesh '{}': {} positions but {} normals, {} tangents, {} uvs",
                self.label,
                n,
                self.normals.len(),
                self.tangents.len(),
                self.uv0.len()
            ));
        }
        if !self.uv1.is_empty() && self.uv1.len() != n {
            return Err(format!("mesh '{}': {} positions but {} second-set uvs", self.label, n, self.uv1.len()));
        }
        if !self.colors.is_empty() && self.colors.len() != n {
            return Err(format!("mesh '{}': colour count differs from positions", self.label));
        }
        if let Some(bad) = self.indices.iter().find(|&&i| i as usize >= n) {
            return Err(format!("mesh '{}': index {bad} out of range ({n} vertices)", self.label));
        }
        if self.sections.is_empty() {
            return Err(format!("mesh '{}' has no sections", self.label));
        }
        for s in &self.sections {
            let end = u64::from(s.first_index) + u64::from(s.index_count);
            if end > self.indices.len() as u64 || s.index_count == 0 {
                return Err(format!("mesh '{}': section out of range", self.label));
            }
            let per = s.topology.indices_per_primitive();
            if !s.index_count.is_multiple_of(per) {
                return Err(format!(
                    "mesh '{}': a {:?} section has {} indices, not a multiple of {per}",
                    self.label, s.topology, s.index_count
                ));
            }
        }
        if self.positions.iter().any(|p| !p.is_finite()) {
            return Err(format!("mesh '{}': non-finite position", self.label));
        }
        Ok(())
    }

    /// Local-space bounding sphere (centre of the AABB, radius to the farthest vertex).
    pub fn bounding_sphere(&self) -> (Vec3, f32) {
        let (min, max) = self
            .positions
            .iter()
            .fold((Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)), |(lo, hi), p| (lo.min(*p), hi.max(*p)));
        let centre = (min + max) * 0.5;
        let radius = self.positions.iter().map(|p| p.distance_squared(centre)).fold(0.0_f32, f32::max).sqrt();
        (centre, radius)
    }
}

/// Whether a texture's texels are sRGB-encoded colour or linear data.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ColorSpace {
    Srgb,
    Linear,
}

/// How a texture coordinate outside [0, 1] is resolved.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum WrapMode {
    #[default]
    Repeat,
    MirroredRepeat,
    ClampToEdge,
}

/// Texture filtering in the glTF sense.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct SamplerDesc {
    pub wrap_u: WrapMode,
    pub wrap_v: WrapMode,
    pub mag_linear: bool,
    pub min_linear: bool,
    pub mipmaps: bool,
    /// Blend between mip levels (`*_MIPMAP_LINEAR`) rather than take the nearest one.
    pub mipmap_linear: bool,
}

impl Default for SamplerDesc {
    fn default() -> Self {
        Self {
            wrap_u: WrapMode::Repeat,
            wrap_v: WrapMode::Repeat,
            mag_linear: true,
            min_linear: true,
            mipmaps: true,
            mipmap_linear: true,
        }
    }
}

/// An 8-bit RGBA image, or its block-compressed mip chain; mipmaps of RGBA8 images are
/// generated by the renderer.
#[derive(Clone, Debug, PartialEq)]
pub struct TextureData {
    pub label: String,
    pub width: u32,
    pub height: u32,
    /// Tightly packed RGBA8 rows, top row first; empty when the texture is only `compressed`.
    pub rgba8: Vec<u8>,
    pub color_space: ColorSpace,
    pub sampler: SamplerDesc,
    /// The texture's BC blocks with their mips (same size as the texture). Drawn as they are
    /// where the device samples BC formats in the full tier, else decoded to RGBA8.
    pub compressed: Option<Arc<BlockTexture>>,
}

impl TextureData {
    pub fn validate(&self) -> Result<(), String> {
        if self.width == 0 || self.height == 0 {
            return Err(format!("texture '{}' is empty", self.label));
        }
        if let Some(blocks) = &self.compressed {
            blocks.validate().map_err(|e| format!("texture '{}': blocks: {e}", self.label))?;
            if (blocks.width, blocks.height) != (self.width, self.height) {
                return Err(format!("texture '{}': blocks are not {}x{}", self.label, self.width, self.height));
            }
            if self.rgba8.is_empty() {
                return Ok(());
            }
        }
        let expected = u64::from(self.width) * u64::from(self.height) * 4;
        if self.rgba8.len() as u64 != expected {
            return Err(format!(
                "texture '{}': {} bytes for {}x{} RGBA8",
                self.label,
                self.rgba8.len(),
                self.width,
                self.height
            ));
        }
        Ok(())
    }

    /// A 1x1 texture of one colour, handy for tests and defaults.
    pub fn solid(label: &str, rgba: [u8; 4], color_space: ColorSpace) -> Self {
        Self {
            label: label.to_owned(),
            width: 1,
            height: 1,
            rgba8: rgba.to_vec(),
            color_space,
            sampler: SamplerDesc::default(),
            compressed: None,
        }
    }
}

/// KHR_texture_transform: uv' = offset + rotate(rotation) * (scale * uv).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UvTransform {
    pub offset: Vec2,
    pub rotation_rad: f32,
    pub scale: Vec2,
}

impl Default for UvTransform {
    fn default() -> Self {
        Self { offset: Vec2::ZERO, rotation_rad: 0.0, scale: Vec2::ONE }
    }
}

/// A material's use of a texture.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TextureRef {
    pub texture: TextureId,
    /// Which UV set to read: 0 or 1 (a mesh without a second set, and any larger set, read
    /// set 0).
    pub tex_coord: u32,
    pub transform: UvTransform,
}

impl TextureRef {
    pub fn new(texture: TextureId) -> Self {
        Self { texture, tex_coord: 0, transform: UvTransform::default() }
    }
}

/// glTF alpha modes.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum AlphaMode {
    #[default]
    Opaque,
    Mask {
        cutoff: f32,
    },
    /// Drawn as masked at 0.5 until the transparency pass exists.
    Blend,
}

/// Metallic-roughness PBR material, glTF conventions, colours linear.
#[derive(Clone, Debug, PartialEq)]
pub struct MaterialDesc {
    pub label: String,
    pub base_color: Vec4,
    pub base_color_texture: Option<TextureRef>,
    pub metallic: f32,
    pub roughness: f32,
    /// Blue = metallic, green = roughness, as glTF packs it.
    pub metallic_roughness_texture: Option<TextureRef>,
    pub normal_texture: Option<TextureRef>,
    pub normal_scale: f32,
    pub occlusion_texture: Option<TextureRef>,
    pub occlusion_strength: f32,
    /// Linear emissive colour; multiplied by `emissive_strength` (nits-ish scale).
    pub emissive: Vec3,
    pub emissive_strength: f32,
    pub emissive_texture: Option<TextureRef>,
    pub alpha_mode: AlphaMode,
    pub double_sided: bool,
    /// KHR_materials_unlit: the surface shows its base colour (times the vertex colour, with
    /// its alpha) as it is, unlit and unshadowed, whatever the exposure; every other parameter
    /// is ignored.
    pub unlit: bool,
    /// The layered extensions: index of refraction, specular, clear coat and sheen.
    pub layers: MaterialLayers,
}

/// glTF's layered material extensions on top of metallic-roughness: KHR_materials_ior and
/// KHR_materials_specular (the dielectric's reflectance), KHR_materials_clearcoat (a
/// smooth dielectric coat) and KHR_materials_sheen (a fabric-like retro-reflective layer).
/// Factors and textures as the extensions define them (which channel each texture's factor
/// reads is named on the field); the default is a plain metallic-roughness surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MaterialLayers {
    /// Index of refraction of the dielectric; its F0 is ((ior - 1) / (ior + 1))^2.
    pub ior: f32,
    /// Strength of the dielectric's specular reflection (times the texture's alpha).
    pub specular: f32,
    pub specular_texture: Option<TextureRef>,
    /// Linear tint of the dielectric's F0 (times the sRGB texture's colour).
    pub specular_color: Vec3,
    pub specular_color_texture: Option<TextureRef>,
    /// Coat strength (times the texture's red).
    pub clearcoat: f32,
    pub clearcoat_texture: Option<TextureRef>,
    /// Coat perceptual roughness (times the texture's green).
    pub clearcoat_roughness: f32,
    pub clearcoat_roughness_texture: Option<TextureRef>,
    /// The coat's own normal map; without one the coat follows the surface's normal.
    pub clearcoat_normal_texture: Option<TextureRef>,
    pub clearcoat_normal_scale: f32,
    /// Linear sheen colour (times the sRGB texture's colour); black is no sheen.
    pub sheen_color: Vec3,
    pub sheen_color_texture: Option<TextureRef>,
    /// Sheen perceptual roughness (times the texture's alpha).
    pub sheen_roughness: f32,
    pub sheen_roughness_texture: Option<TextureRef>,
}

impl Default for MaterialLayers {
    fn default() -> Self {
        Self {
            ior: 1.5,
            specular: 1.0,
            specular_texture: None,
            specular_color: Vec3::ONE,
            specular_color_texture: None,
            clearcoat: 0.0,
            clearcoat_texture: None,
            clearcoat_roughness: 0.0,
            clearcoat_roughness_texture: None,
            clearcoat_normal_texture: None,
            clearcoat_normal_scale: 1.0,
            sheen_color: Vec3::ZERO,
            sheen_color_texture: None,
            sheen_roughness: 0.0,
            sheen_roughness_texture: None,
        }
    }
}

impl MaterialLayers {
    /// The texture slots in GPU slot order (slots 5 to 11 of a material, after the five
    /// metallic-roughness ones).
    pub fn texture_slots(&self) -> [Option<TextureRef>; 7] {
        [
            self.specular_texture,
            self.specular_color_texture,
            self.clearcoat_texture,
            self.clearcoat_roughness_texture,
            self.clearcoat_normal_texture,
            self.sheen_color_texture,
            self.sheen_roughness_texture,
        ]
    }

    /// The dielectric's F0 before textures: ((ior - 1) / (ior + 1))^2 times the specular
    /// colour factor, not yet clamped (KHR_materials_specular clamps to 1 after the colour
    /// texture's multiply, which the shader does). An ior of 0 (allowed: a full mirror, F0 1)
    /// or at least 1 is used as it is; any other value is taken as 1.5.
    pub fn dielectric_f0(&self) -> Vec3 {
        let ior = if self.ior.is_finite() && (self.ior >= 1.0 || self.ior == 0.0) { self.ior } else { 1.5 };
        let r = (ior - 1.0) / (ior + 1.0);
        let f0 = self.specular_color * r * r;
        if f0.is_finite() { f0.max(Vec3::ZERO) } else { Vec3::splat(0.04) }
    }
}

impl Default for MaterialDesc {
    fn default() -> Self {
        Self {
            label: String::new(),
            base_color: Vec4::ONE,
            base_color_texture: None,
            metallic: 0.0,
            roughness: 0.5,
            metallic_roughness_texture: None,
            normal_texture: None,
            normal_scale: 1.0,
            occlusion_texture: None,
            occlusion_strength: 1.0,
            emissive: Vec3::ZERO,
            emissive_strength: 1.0,
            emissive_texture: None,
            alpha_mode: AlphaMode::Opaque,
            double_sided: false,
            unlit: false,
            layers: MaterialLayers::default(),
        }
    }
}

impl MaterialDesc {
    /// Every texture slot in GPU slot order ([`MATERIAL_TEXTURE_SLOTS`] of them).
    pub fn texture_slots(&self) -> [Option<TextureRef>; MATERIAL_TEXTURE_SLOTS] {
        let l = self.layers.texture_slots();
        [
            self.base_color_texture,
            self.metallic_roughness_texture,
            self.normal_texture,
            self.occlusion_texture,
            self.emissive_texture,
            l[0],
            l[1],
            l[2],
            l[3],
            l[4],
            l[5],
            l[6],
        ]
    }

    pub fn textures(&self) -> impl Iterator<Item = TextureId> + '_ {
        self.texture_slots().into_iter().flatten().map(|t| t.texture)
    }
}

/// Texture slots of a material on the GPU: the five metallic-roughness ones, then the
/// layers' seven (see [`MaterialLayers::texture_slots`]).
pub const MATERIAL_TEXTURE_SLOTS: usize = 12;

/// Light types with physical units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LightKind {
    /// Illuminance in lux on a surface facing the light.
    Directional { illuminance_lux: f32 },
    /// Luminous intensity in candela; `range_m` is where the windowed falloff reaches zero.
    Point { intensity_cd: f32, range_m: f32 },
    /// Cone angles from the axis, inner <= outer.
    Spot { intensity_cd: f32, range_m: f32, inner_cone_rad: f32, outer_cone_rad: f32 },
}

/// A light in world space. Directional and spot lights shine along `direction`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightDesc {
    pub kind: LightKind,
    /// Linear RGB colour, usually with max component 1.
    pub color: Vec3,
    pub position: Vec3,
    pub direction: Vec3,
    pub casts_shadows: bool,
    pub groups: u64,
    /// The caller's stable identity for the light (the bridge passes the entity's id; 0 when
    /// there is none). Where one light must be chosen among equals (the sun) the lower key
    /// wins, so the choice never depends on slot order.
    pub stable_key: u64,
}

impl LightDesc {
    pub fn directional(direction: Vec3, color: Vec3, illuminance_lux: f32) -> Self {
        Self {
            kind: LightKind::Directional { illuminance_lux },
            color,
            position: Vec3::ZERO,
            direction: direction.normalize_or(Vec3::NEG_Y),
            casts_shadows: true,
            groups: 1,
            stable_key: 0,
        }
    }

    pub fn point(position: Vec3, color: Vec3, intensity_cd: f32, range_m: f32) -> Self {
        Self {
            kind: LightKind::Point { intensity_cd, range_m },
            color,
            position,
            direction: Vec3::NEG_Y,
            casts_shadows: false,
            groups: 1,
            stable_key: 0,
        }
    }

    pub fn spot(
        position: Vec3,
        direction: Vec3,
        color: Vec3,
        intensity_cd: f32,
        range_m: f32,
        cones_rad: (f32, f32),
    ) -> Self {
        Self {
            kind: LightKind::Spot { intensity_cd, range_m, inner_cone_rad: cones_rad.0, outer_cone_rad: cones_rad.1 },
            color,
            position,
            direction: direction.normalize_or(Vec3::NEG_Y),
            casts_shadows: false,
            groups: 1,
            stable_key: 0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mesh_of(indices: Vec<u32>, topology: Topology) -> MeshData {
        let n = 4;
        MeshData {
            label: "m".into(),
            positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::ONE],
            normals: vec![Vec3::ZERO; n],
            tangents: vec![Vec4::X; n],
            uv0: vec![Vec2::ZERO; n],
            sections: vec![MeshSection { first_index: 0, index_count: indices.len() as u32, topology }],
            indices,
            ..MeshData::default()
        }
    }

    #[test]
    fn index_counts_are_checked_per_topology() {
        assert_eq!(mesh_of(vec![0, 1, 2], Topology::Triangles).validate(), Ok(()));
        assert_eq!(mesh_of(vec![0, 1, 2, 3], Topology::Lines).validate(), Ok(()));
        assert_eq!(mesh_of(vec![0, 1, 3], Topology::Points).validate(), Ok(()));
        for (indices, topology) in [(vec![0, 1], Topology::Triangles), (vec![0, 1, 2], Topology::Lines)] {
            let error = mesh_of(indices, topology).validate().expect_err("not whole primitives");
            assert!(error.contains("not a multiple of"), "{topology:?}: {error}");
        }
        // A line section inside a triangle mesh is checked on its own count.
        let mut mixed = mesh_of(vec![0, 1, 2, 2, 3], Topology::Triangles);
        mixed.sections = vec![
            MeshSection { first_index: 0, index_count: 3, topology: Topology::Triangles },
            MeshSection { first_index: 3, index_count: 2, topology: Topology::Lines },
        ];
        assert_eq!(mixed.validate(), Ok(()));
        assert_eq!(Topology::from_gpu_code(Topology::Points.gpu_code()), Topology::Points);
    }
}
