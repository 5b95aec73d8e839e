//! FBX materials and textures to the renderer's metallic-roughness materials.
//!
//! A material whose shading model is physically based (ufbx's `features.pbr`: Autodesk
//! Standard Surface, Arnold, 3ds Max Physical and PBR, glTF, OpenPBR...) is read from ufbx's
//! `pbr` maps: base colour x base factor, metalness, roughness (ufbx already inverts a
//! glossiness value), emission colour x emission factor, opacity, normal map and ambient
//! occlusion. A classic Lambert or Phong material is converted from ufbx's `fbx` maps:
//! - base colour = diffuse colour x diffuse factor, alpha = the `Opacity` property where
//!   the file has one, else 1 - transparency factor x the transparent colour's luminance;
//! - metallic = 0 (classic materials have no metal);
//! - roughness = sqrt(2 / (shininess exponent + 2)), the GGX width that matches a
//!   Blinn-Phong lobe of that exponent (as the OBJ importer does), and 1 where the specular
//!   colour x factor is black (Lambert);
//! - emissive = emission colour x emission factor; normal map = the `NormalMap` texture
//!   (a `Bump` height map is left out with a warning).
//!
//! A connected texture replaces its map's colour (as in Maya and Blender's FBX importer); the
//! factor still scales it. Separate metalness and roughness textures are packed into one
//! texture (roughness in green, metalness in blue) as the renderer reads them. Textures are
//! the file's embedded `Content` where it has one, else its relative file name, resolved
//! inside the model's folder like every other importer's (then the bare file name of an
//! absolute path, in the model's folder); missing or undecodable ones are left out with a
//! warning. UV set 1 is used where a texture names the meshes' second UV set; a texture's
//! UV scale and offset are kept, its rotation is not.

use std::collections::HashMap;

use glam::{Vec2, Vec3};
use renderer::{AlphaMode, ColorSpace, MaterialDesc, SamplerDesc, TextureData, UvTransform, WrapMode};

use super::images::{self, Decoded, Encoded, EncodedBytes};
use super::{Ctx, ImportError, ImportStats, ImportedMaterial, ImportedTextureRef, uri};

/// Roughness of a classic material with no specular highlight at all.
const LAMBERT_ROUGHNESS: f32 = 1.0;
/// Shininess exponent of a Phong material that gives none (FBX SDK's default).
const DEFAULT_SHININESS: f64 = 20.0;

#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Slot {
    BaseColor,
    Normal,
    Emissive,
    Occlusion,
    Metalness,
    Roughness,
}

impl Slot {
    fn color_space(self) -> ColorSpace {
        match self {
            Self::BaseColor | Self::Emissive => ColorSpace::Srgb,
            _ => ColorSpace::Linear,
        }
    }
}

/// A material's use of an FBX texture, before the images are decoded.
struct Use {
    material: usize,
    slot: Slot,
    /// Index into the encoded images.
    image: usize,
    reference: ImportedTextureRef,
    sampler: SamplerDesc,
}

pub(super) fn import_materials(
    ctx: &Ctx,
    scene: &ufbx::Scene,
    stats: &mut ImportStats,
) -> Result<(Vec<ImportedMaterial>, Vec<TextureData>), ImportError> {
    let mut materials = Vec::with_capacity(scene.materials.len());
    let mut encoded: Vec<Encoded> = Vec::new();
    let mut image_of: HashMap<u32, Option<usize>> = HashMap::new();
    let mut uses = Vec::new();
    for (index, material) in scene.materials.iter().enumerate() {
        ctx.check_time("reading FBX materials")?;
        let (desc, maps) = convert(ctx, material, index);
        materials.push(ImportedMaterial::from_desc(desc));
        for (slot, texture) in maps {
            let texture = file_texture(ctx, texture);
            let image = match image_of.get(&texture.element.typed_id) {
                Some(known) => *known,
                None => {
                    let image = load_texture(ctx, texture)?.map(|bytes| {
                        encoded.push(Encoded { label: texture_label(texture), bytes });
                        encoded.len() - 1
                    });
                    image_of.insert(texture.element.typed_id, image);
                    image
                }
            };
            let Some(image) = image else { continue };
            let reference =
                ImportedTextureRef { texture: 0, tex_coord: uv_set(scene, texture), transform: uv(ctx, texture) };
            uses.push(Use { material: index, slot, image, reference, sampler: sampler(texture) });
        }
    }
    let mut decoded = Vec::with_capacity(encoded.len());
    for result in images::decode_all(ctx, &encoded, stats)? {
        match result {
            Ok(pixels) => decoded.push(Some(pixels)),
            Err(e) if e.is_skippable_texture_error() => {
                ctx.warn(format!("{}; the material has no such texture", e.message()));
                decoded.push(None);
            }
            Err(e) => return Err(e),
        }
    }
    let textures = assign_textures(ctx, &mut materials, &uses, &encoded, &decoded)?;
    Ok((materials, textures))
}

/// The material's constants and the textures its maps connect.
fn convert<'s>(ctx: &Ctx, m: &'s ufbx::Material, index: usize) -> (MaterialDesc, Vec<(Slot, &'s ufbx::Texture)>) {
    let name: &str = &m.element.name;
    let label = if name.is_empty() { format!("material {index}") } else { name.to_owned() };
    let mut maps = Vec::new();
    let mut texture = |slot: Slot, map: &'s ufbx::MaterialMap| {
        let texture = map.texture.as_ref().filter(|_| map.texture_enabled).map(AsRef::as_ref);
        if let Some(t) = texture {
            maps.push((slot, t));
        }
        texture.is_some()
    };
    let (base, alpha, metallic, roughness, emissive);
    if m.features.pbr.enabled {
        let p = &m.pbr;
        let textured = texture(Slot::BaseColor, &p.base_color);
        base = colour(&p.base_color, textured, Vec3::ONE) * real(&p.base_factor, 1.0);
        alpha = real(&p.opacity, 1.0);
        metallic = if texture(Slot::Metalness, &p.metalness) { 1.0 } else { real(&p.metalness, 0.0) };
        roughness = if texture(Slot::Roughness, &p.roughness) { 1.0 } else { real(&p.roughness, 0.5) };
        if p.roughness.texture.is_none() && p.glossiness.texture.is_some() {
            ctx.warn(format!("material '{label}' has a glossiness texture, which is not imported"));
        }
        let textured = texture(Slot::Emissive, &p.emission_color);
        emissive = colour(&p.emission_color, textured, Vec3::ZERO) * real(&p.emission_factor, 1.0);
        texture(Slot::Normal, &p.normal_map);
        texture(Slot::Occlusion, &p.ambient_occlusion);
        if p.opacity.texture.is_some() {
            ctx.warn(format!("material '{label}' has an opacity texture, which is not imported"));
        }
    } else {
        let f = &m.fbx;
        let textured = texture(Slot::BaseColor, &f.diffuse_color);
        base = colour(&f.diffuse_color, textured, Vec3::splat(0.8)) * real(&f.diffuse_factor, 1.0);
        alpha = classic_opacity(m);
        metallic = 0.0;
        let specular = colour(&f.specular_color, false, Vec3::splat(0.2)) * real(&f.specular_factor, 1.0);
        roughness = if specular.max_element() <= 1e-3 {
            LAMBERT_ROUGHNESS
        } else {
            roughness_from_shininess(real_f64(&f.specular_exponent, DEFAULT_SHININESS))
        };
        let textured = texture(Slot::Emissive, &f.emission_color);
        emissive = colour(&f.emission_color, textured, Vec3::ZERO) * real(&f.emission_factor, 1.0);
        texture(Slot::Normal, &f.normal_map);
        if f.bump.texture.is_some() && f.normal_map.texture.is_none() {
            ctx.warn(format!("material '{label}' has a bump (height) map, which is not imported"));
        }
    }
    let alpha = finite_or(alpha, 1.0).clamp(0.0, 1.0);
    let emissive = finite_vec3(emissive, Vec3::ZERO).max(Vec3::ZERO);
    // Emission brighter than 1 goes into the strength, as KHR_materials_emissive_strength does.
    let strength = emissive.max_element().max(1.0);
    let desc = MaterialDesc {
        label,
        base_color: finite_vec3(base, Vec3::ONE).clamp(Vec3::ZERO, Vec3::ONE).extend(alpha),
        metallic: finite_or(metallic, 0.0).clamp(0.0, 1.0),
        roughness: finite_or(roughness, 0.5).clamp(0.0, 1.0),
        emissive: emissive / strength,
        emissive_strength: strength,
        alpha_mode: if alpha < 1.0 { AlphaMode::Blend } else { AlphaMode::Opaque },
        double_sided: m.features.double_sided.enabled,
        ..MaterialDesc::default()
    };
    (desc, maps)
}

/// Blinn-Phong exponent to GGX roughness: alpha = sqrt(2 / (n + 2)) is the width of the
/// matching lobe, and roughness = sqrt(alpha) as the renderer squares it.
#[allow(clippy::cast_possible_truncation, reason = "a roughness in 0..1")]
fn roughness_from_shininess(exponent: f64) -> f32 {
    let exponent = if exponent.is_finite() { exponent.max(0.0) } else { DEFAULT_SHININESS };
    (2.0 / (exponent + 2.0)).sqrt().sqrt() as f32
}

/// A classic material's opacity: its `Opacity` property (Blender and 3ds Max write it), else
/// 1 - TransparencyFactor x luminance(TransparentColor).
#[allow(clippy::cast_possible_truncation, reason = "an opacity in 0..1")]
fn classic_opacity(m: &ufbx::Material) -> f32 {
    if let Some(opacity) = ufbx::find_prop(&m.element.props, "Opacity") {
        return opacity.value_vec4.x as f32;
    }
    let f = &m.fbx;
    if !f.transparency_factor.has_value {
        return 1.0;
    }
    let colour = colour(&f.transparency_color, false, Vec3::ONE);
    1.0 - real(&f.transparency_factor, 0.0) * colour.dot(Vec3::new(0.2126, 0.7152, 0.0722))
}

#[allow(clippy::cast_possible_truncation, reason = "FBX reals are f64; materials store f32")]
fn colour(map: &ufbx::MaterialMap, textured: bool, default: Vec3) -> Vec3 {
    if textured {
        return Vec3::ONE;
    }
    let v = &map.value_vec4;
    if map.has_value { Vec3::new(v.x as f32, v.y as f32, v.z as f32) } else { default }
}

#[allow(clippy::cast_possible_truncation, reason = "FBX reals are f64; materials store f32")]
fn real(map: &ufbx::MaterialMap, default: f32) -> f32 {
    if map.has_value { map.value_vec4.x as f32 } else { default }
}

fn real_f64(map: &ufbx::MaterialMap, default: f64) -> f64 {
    if map.has_value { map.value_vec4.x } else { default }
}

fn finite_or(v: f32, default: f32) -> f32 {
    if v.is_finite() { v } else { default }
}

fn finite_vec3(v: Vec3, default: Vec3) -> Vec3 {
    if v.is_finite() { v } else { default }
}

/// A layered texture's first file texture (the rest of the layers are left out).
fn file_texture<'s>(ctx: &Ctx, texture: &'s ufbx::Texture) -> &'s ufbx::Texture {
    if texture.type_ == ufbx::TextureType::File {
        return texture;
    }
    match texture.file_textures.as_ref().first() {
        Some(first) => {
            if texture.file_textures.len() > 1 {
                ctx.warn(format!("texture '{}' has layers; only its first is imported", texture_label(texture)));
            }
            first
        }
        None => texture,
    }
}

fn texture_label(texture: &ufbx::Texture) -> String {
    let name: &str = &texture.element.name;
    let relative: &str = &texture.relative_filename;
    let file: &str = &texture.filename;
    [relative, file, name].into_iter().find(|s| !s.is_empty()).map_or_else(|| "texture".to_owned(), uri::shorten)
}

/// The texture's bytes: its embedded content, else its file inside the model's folder.
/// `None` (with a warning) when it has neither or the file cannot be read.
fn load_texture<'s>(ctx: &Ctx, texture: &'s ufbx::Texture) -> Result<Option<EncodedBytes<'s>>, ImportError> {
    let content: &'s [u8] = &texture.content;
    if !content.is_empty() {
        return Ok(Some(EncodedBytes::Borrowed(content)));
    }
    let label = texture_label(texture);
    let relative: &str = &texture.relative_filename;
    let absolute: &str = &texture.absolute_filename;
    // The bare file name of the absolute path, looked for in the model's folder.
    let bare = absolute.rsplit(['/', '\\']).next().filter(|n| !n.is_empty() && *n != relative);
    let mut first_error = None;
    for candidate in [Some(relative).filter(|r| !r.is_empty()), bare].into_iter().flatten() {
        let read = uri::resolve_local(ctx, candidate)
            .and_then(|path| ctx.read_file(&path, &format!("texture '{}'", uri::shorten(candidate))));
        match read {
            Ok(bytes) => {
                if candidate != relative {
                    ctx.warn(format!("texture '{label}' was found by its file name in the model's folder"));
                }
                return Ok(Some(EncodedBytes::File(bytes)));
            }
            Err(e) if e.is_skippable_texture_error() => {
                first_error.get_or_insert(e);
            }
            Err(e) => return Err(e),
        }
    }
    match first_error {
        Some(e) => ctx.warn(format!("{}; the material has no such texture", e.message())),
        None => ctx.warn(format!("texture '{label}' has no file name and no embedded image; it is left out")),
    }
    Ok(None)
}

/// 1 where the texture names a mesh's second UV set, else 0.
fn uv_set(scene: &ufbx::Scene, texture: &ufbx::Texture) -> u32 {
    let wanted: &str = &texture.uv_set;
    let second = |mesh: &ufbx::Mesh| mesh.uv_sets.get(1).is_some_and(|set| &*set.name == wanted);
    u32::from(!wanted.is_empty() && scene.meshes.iter().any(|m| second(m)))
}

/// The texture's UV scale and offset in the renderer's flipped-v convention.
#[allow(clippy::cast_possible_truncation, reason = "FBX reals are f64; transforms store f32")]
fn uv(ctx: &Ctx, texture: &ufbx::Texture) -> UvTransform {
    if !texture.has_uv_transform {
        return UvTransform::default();
    }
    let m = &texture.uv_to_texture;
    if m.m01.abs() > 1e-6 || m.m10.abs() > 1e-6 {
        ctx.warn(format!("texture '{}' has a UV rotation, which is not imported", texture_label(texture)));
    }
    let scale = Vec2::new(m.m00 as f32, m.m11 as f32);
    let offset = Vec2::new(m.m03 as f32, m.m13 as f32);
    // FBX's v runs up: u' = s u + t becomes v' = s v + (1 - s - t) with v flipped.
    let transform = UvTransform { offset: Vec2::new(offset.x, 1.0 - scale.y - offset.y), rotation_rad: 0.0, scale };
    if transform.offset.is_finite() && transform.scale.is_finite() { transform } else { UvTransform::default() }
}

fn sampler(texture: &ufbx::Texture) -> SamplerDesc {
    let wrap = |mode: ufbx::WrapMode| match mode {
        ufbx::WrapMode::Clamp => WrapMode::ClampToEdge,
        ufbx::WrapMode::Repeat => WrapMode::Repeat,
    };
    SamplerDesc { wrap_u: wrap(texture.wrap_u), wrap_v: wrap(texture.wrap_v), ..SamplerDesc::default() }
}

/// Turns the decoded images into the scene's textures and points the materials' slots at
/// them: one texture per image and colour space, one packed texture per pair of
/// metalness and roughness images.
fn assign_textures(
    ctx: &Ctx,
    materials: &mut [ImportedMaterial],
    uses: &[Use],
    encoded: &[Encoded],
    decoded: &[Option<Decoded>],
) -> Result<Vec<TextureData>, ImportError> {
    let mut textures: Vec<TextureData> = Vec::new();
    let mut plain: HashMap<(usize, bool), usize> = HashMap::new();
    let mut packed: HashMap<(Option<usize>, Option<usize>), usize> = HashMap::new();
    for (index, material) in materials.iter_mut().enumerate() {
        let mine =
            || uses.iter().filter(move |u| u.material == index && decoded.get(u.image).is_some_and(Option::is_some));
        for u in mine().filter(|u| !matches!(u.slot, Slot::Metalness | Slot::Roughness)) {
            let Some(Some(image)) = decoded.get(u.image) else { continue };
            let space = u.slot.color_space();
            let key = (u.image, space == ColorSpace::Srgb);
            let texture = match plain.get(&key) {
                Some(&t) => t,
                None => {
                    ctx.reserve(image.rgba8.len() as u64, || format!("texture {}", encoded[u.image].label))?;
                    textures.push(texture_data(&encoded[u.image].label, image.clone(), space, u.sampler));
                    plain.insert(key, textures.len() - 1);
                    textures.len() - 1
                }
            };
            let reference = Some(ImportedTextureRef { texture, ..u.reference });
            match u.slot {
                Slot::BaseColor => material.base_color_texture = reference,
                Slot::Normal => material.normal_texture = reference,
                Slot::Emissive => material.emissive_texture = reference,
                Slot::Occlusion => material.occlusion_texture = reference,
                Slot::Metalness | Slot::Roughness => {}
            }
        }
        let metal = mine().find(|u| u.slot == Slot::Metalness);
        let rough = mine().find(|u| u.slot == Slot::Roughness);
        let Some(first) = rough.or(metal) else { continue };
        let key = (metal.map(|u| u.image), rough.map(|u| u.image));
        let texture = match packed.get(&key) {
            Some(&t) => t,
            None => {
                let pick = |u: Option<&Use>| u.and_then(|u| decoded.get(u.image)).and_then(Option::as_ref);
                let Some(image) = pack_metal_rough(ctx, pick(metal), pick(rough))? else { continue };
                let label = format!("{} (metal-rough)", encoded[first.image].label);
                textures.push(texture_data(&label, image, ColorSpace::Linear, first.sampler));
                packed.insert(key, textures.len() - 1);
                textures.len() - 1
            }
        };
        material.metallic_roughness_texture = Some(ImportedTextureRef { texture, ..first.reference });
    }
    Ok(textures)
}

fn texture_data(label: &str, image: Decoded, color_space: ColorSpace, sampler: SamplerDesc) -> TextureData {
    TextureData {
        label: label.to_owned(),
        width: image.width,
        height: image.height,
        rgba8: image.rgba8,
        color_space,
        sampler,
        // FBX textures are not block-compressed yet (see import::texture_compress).
        compressed: None,
    }
}

/// Roughness (red channel of its image) into green, metalness (red) into blue, at the
/// roughness image's size (the metalness image is sampled nearest where sizes differ); a
/// missing one is 255, so the material's factor alone decides it.
fn pack_metal_rough(
    ctx: &Ctx,
    metal: Option<&Decoded>,
    rough: Option<&Decoded>,
) -> Result<Option<Decoded>, ImportError> {
    let Some(size) = rough.or(metal) else { return Ok(None) };
    let (width, height) = (size.width, size.height);
    let pixels = u64::from(width) * u64::from(height);
    ctx.reserve(pixels.saturating_mul(4), || format!("packing a metal-rough texture ({width}x{height})"))?;
    let red = |image: Option<&Decoded>, x: u32, y: u32| {
        image.map_or(255, |i| {
            let sx = u64::from(x) * u64::from(i.width) / u64::from(width.max(1));
            let sy = u64::from(y) * u64::from(i.height) / u64::from(height.max(1));
            let at = (sy * u64::from(i.width) + sx) * 4;
            usize::try_from(at).ok().and_then(|at| i.rgba8.get(at)).copied().unwrap_or(255)
        })
    };
    let mut rgba8 = Vec::with_capacity(usize::try_from(pixels.saturating_mul(4)).unwrap_or(0));
    for y in 0..height {
        for x in 0..width {
            rgba8.extend([255, red(rough, x, y), red(metal, x, y), 255]);
        }
    }
    Ok(Some(Decoded { width, height, rgba8, blocks: None }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shininess_maps_to_roughness() {
        assert!((roughness_from_shininess(0.0) - 1.0).abs() < 1e-6);
        assert!(roughness_from_shininess(20.0) > roughness_from_shininess(200.0));
        assert!((roughness_from_shininess(f64::NAN) - roughness_from_shininess(DEFAULT_SHININESS)).abs() < 1e-6);
    }

    #[test]
    fn metal_and_roughness_pack_into_blue_and_green() {
        let metal = Decoded { width: 1, height: 1, rgba8: vec![10, 0, 0, 255], blocks: None };
        let rough = Decoded { width: 2, height: 1, rgba8: vec![20, 0, 0, 255, 30, 0, 0, 255], blocks: None };
        let limits = super::super::ImportLimits::default();
        let ctx = Ctx::new(std::path::Path::new("x.fbx"), &limits).expect("context");
        let packed = pack_metal_rough(&ctx, Some(&metal), Some(&rough)).expect("fits").expect("an image");
        assert_eq!((packed.width, packed.height), (2, 1));
        assert_eq!(packed.rgba8, vec![255, 20, 10, 255, 255, 30, 10, 255]);
        let alone = pack_metal_rough(&ctx, None, Some(&rough)).expect("fits").expect("an image");
        assert_eq!(alone.rgba8[2], 255, "no metalness image: the factor decides");
    }
}
