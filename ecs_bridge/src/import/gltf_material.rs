//! glTF materials, textures, samplers and images (KHR_texture_transform,
//! KHR_materials_emissive_strength, KHR_materials_unlit, the layered extensions of
//! [`gltf_material_layers`], EXT_texture_webp and KHR_texture_basisu included); images are
//! decoded in parallel.
//!
//! A glTF texture used both as colour and as data becomes two textures (sRGB and linear).
//! An image that is missing or cannot be decoded is left out with a warning: the material
//! slots using it stay empty and the rest of the model imports.

use std::collections::HashMap;
use std::sync::Arc;

use glam::{Vec2, Vec3, Vec4};
use gltf::json;
use json::validation::Checked;
use renderer::block_texture::TextureRole;
use renderer::{AlphaMode, ColorSpace, MaterialDesc, SamplerDesc, TextureData, UvTransform, WrapMode};

use super::gltf::Doc;
use super::images::{self, Encoded, EncodedBytes};
use super::texture_compress::{self, Cache};
use super::{ImportError, ImportStats, ImportedMaterial, ImportedTextureRef, ktx2_image, uri};
use super::{gltf_material_layers, gltf_specgloss};

/// The extension that marks a material unlit (an empty object).
pub(super) const UNLIT_EXTENSION: &str = "KHR_materials_unlit";

/// The extension that gives a texture a WebP image.
pub(super) const WEBP_EXTENSION: &str = "EXT_texture_webp";

/// The extension that gives a texture a KTX2 image (Basis Universal; BC payloads are read too).
pub(super) const BASISU_EXTENSION: &str = "KHR_texture_basisu";

/// glTF textures in use, keyed by (texture index, colour space), in first-use order.
#[derive(Default)]
struct TextureUses {
    keys: Vec<(usize, ColorSpace)>,
    index_of: HashMap<(usize, ColorSpace), usize>,
}

pub(super) fn import_materials(
    doc: &Doc,
    stats: &mut ImportStats,
) -> Result<(Vec<ImportedMaterial>, Vec<TextureData>), ImportError> {
    let mut uses = TextureUses::default();
    let mut materials = Vec::with_capacity(doc.root.materials.len());
    let mut bakes = Vec::new();
    for (index, material) in doc.root.materials.iter().enumerate() {
        let (imported, bake) = import_material(doc, index, material, &mut uses)?;
        bakes.extend(bake.map(|b| (index, b)));
        materials.push(imported);
    }
    // Bake inputs keep their pixels: the bake reads texels.
    let bake_inputs: Vec<usize> =
        bakes.iter().flat_map(|(_, b)| [b.diffuse, b.spec_gloss]).flatten().map(|r| r.texture).collect();
    let roles = texture_compress::use_roles(&materials, uses.keys.len(), &bake_inputs);
    let (mut textures, texture_of_use) = load_textures(doc, &uses, &roles, stats)?;
    let resolve =
        |r: ImportedTextureRef| Some(ImportedTextureRef { texture: *texture_of_use.get(r.texture)?.as_ref()?, ..r });
    for material in &mut materials {
        for slot in material.texture_slots_mut() {
            *slot = slot.take().and_then(resolve);
        }
    }
    let mut baked = false;
    for (index, bake) in bakes {
        let (diffuse, spec_gloss) = (bake.diffuse.and_then(resolve), bake.spec_gloss.and_then(resolve));
        let Some(uv) = diffuse.or(spec_gloss) else { continue };
        let input = |r: Option<ImportedTextureRef>| r.and_then(|r| textures.get(r.texture));
        let (width, height) = [input(diffuse), input(spec_gloss)]
            .into_iter()
            .flatten()
            .fold((1u32, 1u32), |(w, h), t| (w.max(t.width), h.max(t.height)));
        doc.ctx.reserve(u64::from(width) * u64::from(height) * 8, || {
            format!("material {index}: baked specular-glossiness textures")
        })?;
        let Some(material) = materials.get_mut(index) else { continue };
        let (base, metal_rough) =
            gltf_specgloss::bake(&material.desc.label, &bake.factors, input(diffuse), input(spec_gloss));
        // The factors are in the texels now.
        (material.desc.base_color, material.desc.metallic, material.desc.roughness) = (Vec4::ONE, 1.0, 1.0);
        material.base_color_texture = Some(ImportedTextureRef { texture: textures.len(), ..uv });
        material.metallic_roughness_texture = Some(ImportedTextureRef { texture: textures.len() + 1, ..uv });
        textures.extend([base, metal_rough]);
        baked = true;
    }
    if baked {
        textures = drop_unreferenced(&mut materials, textures);
    }
    Ok((materials, textures))
}

/// Drops the textures no material refers to (the inputs of specular-glossiness bakes) and
/// renumbers the references, so the model holds each decoded image once.
fn drop_unreferenced(materials: &mut [ImportedMaterial], textures: Vec<TextureData>) -> Vec<TextureData> {
    let mut referenced = vec![false; textures.len()];
    for material in materials.iter_mut() {
        for slot in material.texture_slots_mut().flatten() {
            if let Some(r) = referenced.get_mut(slot.texture) {
                *r = true;
            }
        }
    }
    let mut new_index = Vec::with_capacity(textures.len());
    let mut kept = Vec::with_capacity(textures.len());
    for (texture, keep) in textures.into_iter().zip(&referenced) {
        new_index.push(keep.then_some(kept.len()));
        if *keep {
            kept.push(texture);
        }
    }
    for material in materials.iter_mut() {
        for slot in material.texture_slots_mut() {
            *slot = slot.take().and_then(|r| Some(ImportedTextureRef { texture: (*new_index.get(r.texture)?)?, ..r }));
        }
    }
    kept
}

/// Specular-glossiness textures of one material to bake once the images are decoded (their
/// `texture` fields are texture-use indices until then).
struct SpecGlossBake {
    factors: gltf_specgloss::SpecGloss,
    diffuse: Option<ImportedTextureRef>,
    spec_gloss: Option<ImportedTextureRef>,
}

fn import_material(
    doc: &Doc,
    index: usize,
    m: &json::Material,
    uses: &mut TextureUses,
) -> Result<(ImportedMaterial, Option<SpecGlossBake>), ImportError> {
    let ctx = doc.ctx;
    let pbr = &m.pbr_metallic_roughness;
    let alpha_mode = match m.alpha_mode {
        Checked::Valid(json::material::AlphaMode::Opaque) => AlphaMode::Opaque,
        Checked::Valid(json::material::AlphaMode::Mask) => {
            AlphaMode::Mask { cutoff: finite_or(m.alpha_cutoff.map_or(0.5, |c| c.0), 0.5) }
        }
        Checked::Valid(json::material::AlphaMode::Blend) => AlphaMode::Blend,
        Checked::Invalid => {
            ctx.warn("a material has an invalid alphaMode; OPAQUE is used");
            AlphaMode::Opaque
        }
    };
    let emissive_strength = m
        .extensions
        .as_ref()
        .and_then(|e| e.emissive_strength.as_ref())
        .map_or(1.0, |s| finite_or(s.emissive_strength.0, 1.0).max(0.0));
    let desc = MaterialDesc {
        label: m.name.clone().unwrap_or_else(|| format!("material {index}")),
        base_color: finite_vec4(Vec4::from_array(pbr.base_color_factor.0), Vec4::ONE),
        metallic: finite_or(pbr.metallic_factor.0, 1.0).clamp(0.0, 1.0),
        roughness: finite_or(pbr.roughness_factor.0, 1.0).clamp(0.0, 1.0),
        normal_scale: m.normal_texture.as_ref().map_or(1.0, |t| finite_or(t.scale, 1.0)),
        occlusion_strength: m.occlusion_texture.as_ref().map_or(1.0, |t| finite_or(t.strength.0, 1.0)),
        emissive: finite_vec3(Vec3::from_array(m.emissive_factor.0), Vec3::ZERO),
        emissive_strength,
        alpha_mode,
        double_sided: m.double_sided,
        unlit: m.extensions.as_ref().is_some_and(|e| e.others.contains_key(UNLIT_EXTENSION)),
        ..MaterialDesc::default()
    };
    let layers = gltf_material_layers::read(m, index, |w| ctx.warn(w));
    let desc = MaterialDesc { layers: layers.factors, ..desc };
    let spec_gloss = gltf_specgloss::read(m);
    let desc = match &spec_gloss {
        Some(sg) => {
            let converted = gltf_specgloss::convert(sg.diffuse, sg.specular, sg.glossiness);
            MaterialDesc {
                base_color: converted.base_color,
                metallic: converted.metallic,
                roughness: converted.roughness,
                ..desc
            }
        }
        None => desc,
    };
    let mut out = ImportedMaterial::from_desc(desc);
    let info = |info: &json::texture::Info, space, uses: &mut TextureUses| {
        let transform = info.extensions.as_ref().and_then(|e| e.texture_transform.as_ref()).map(|t| {
            (
                UvTransform {
                    offset: Vec2::from_array(t.offset.0),
                    rotation_rad: t.rotation.0,
                    scale: Vec2::from_array(t.scale.0),
                },
                t.tex_coord,
            )
        });
        texture_ref(doc, uses, info.index.value(), info.tex_coord, transform, space)
    };
    let mut bake = None;
    if let Some(sg) = spec_gloss {
        // The extension replaces pbrMetallicRoughness (there only as a fallback).
        let sg_texture = |t: &Option<gltf_specgloss::TextureInfo>, uses: &mut TextureUses| match t {
            Some(t) => {
                let transform = transform_from_value(t.transform.as_ref());
                texture_ref(doc, uses, t.index, t.tex_coord, transform, ColorSpace::Srgb)
            }
            None => Ok(None),
        };
        let diffuse = sg_texture(&sg.diffuse_texture, uses)?;
        let mut spec_gloss = sg_texture(&sg.specular_glossiness_texture, uses)?;
        // One baked texture is read with one UV set and transform.
        if let (Some(d), Some(s)) = (&diffuse, &spec_gloss)
            && (d.tex_coord, d.transform) != (s.tex_coord, s.transform)
        {
            ctx.warn(format!(
                "material {index}: its diffuse and specular-glossiness textures use different UV sets or \
                 transforms; the specular-glossiness texture is left out (its factors are used)"
            ));
            spec_gloss = None;
        }
        bake = Some(SpecGlossBake { factors: sg, diffuse, spec_gloss });
    } else {
        if let Some(t) = &pbr.base_color_texture {
            out.base_color_texture = info(t, ColorSpace::Srgb, uses)?;
        }
        if let Some(t) = &pbr.metallic_roughness_texture {
            out.metallic_roughness_texture = info(t, ColorSpace::Linear, uses)?;
        }
    }
    if let Some(t) = &m.emissive_texture {
        out.emissive_texture = info(t, ColorSpace::Srgb, uses)?;
    }
    if let Some(t) = &m.normal_texture {
        let transform = normal_transform(t);
        out.normal_texture = texture_ref(doc, uses, t.index.value(), t.tex_coord, transform, ColorSpace::Linear)?;
    }
    if let Some(t) = &m.occlusion_texture {
        let transform = t.extensions.as_ref().and_then(|e| transform_from_value(e.others.get("KHR_texture_transform")));
        out.occlusion_texture = texture_ref(doc, uses, t.index.value(), t.tex_coord, transform, ColorSpace::Linear)?;
    }
    for (slot, t) in out.layer_textures.iter_mut().zip(layers.textures) {
        if let Some(t) = t {
            let space = if t.srgb { ColorSpace::Srgb } else { ColorSpace::Linear };
            *slot = texture_ref(doc, uses, t.index, t.tex_coord, t.transform, space)?;
        }
    }
    Ok((out, bake))
}

/// The KHR_texture_transform of a normal texture, with its `texCoord` override if any.
pub(super) fn normal_transform(t: &json::material::NormalTexture) -> Option<(UvTransform, Option<u32>)> {
    t.extensions.as_ref().and_then(|e| transform_from_value(e.others.get("KHR_texture_transform")))
}

/// KHR_texture_transform read from raw JSON (normal, occlusion and layer texture infos).
pub(super) fn transform_from_value(value: Option<&json::Value>) -> Option<(UvTransform, Option<u32>)> {
    let object = value?.as_object()?;
    let pair = |key: &str, default: Vec2| {
        object
            .get(key)
            .and_then(|v| v.as_array())
            .and_then(|a| Some(Vec2::new(a.first()?.as_f64()? as f32, a.get(1)?.as_f64()? as f32)))
            .unwrap_or(default)
    };
    let transform = UvTransform {
        offset: pair("offset", Vec2::ZERO),
        rotation_rad: object.get("rotation").and_then(json::Value::as_f64).map_or(0.0, |r| r as f32),
        scale: pair("scale", Vec2::ONE),
    };
    let tex_coord = object.get("texCoord").and_then(json::Value::as_u64).and_then(|t| u32::try_from(t).ok());
    Some((transform, tex_coord))
}

fn texture_ref(
    doc: &Doc,
    uses: &mut TextureUses,
    texture: usize,
    tex_coord: u32,
    transform: Option<(UvTransform, Option<u32>)>,
    space: ColorSpace,
) -> Result<Option<ImportedTextureRef>, ImportError> {
    let ctx = doc.ctx;
    let json_texture = doc
        .root
        .textures
        .get(texture)
        .ok_or_else(|| ctx.malformed(format!("a material uses texture {texture}, which does not exist")))?;
    let Some(image) = texture_source(json_texture) else {
        // `source` may be absent when an extension this importer lacks (KTX2...) provides the image.
        ctx.warn(format!("texture {texture} has no PNG, JPEG, WebP or KTX2 source; materials do without it"));
        return Ok(None);
    };
    if image >= doc.root.images.len() {
        return Err(ctx.malformed(format!("texture {texture} uses image {image}, which does not exist")));
    }
    if let Some(sampler) = json_texture.sampler.filter(|s| s.value() >= doc.root.samplers.len()) {
        return Err(ctx.malformed(format!("texture {texture} uses sampler {}, which does not exist", sampler.value())));
    }
    let (transform, tex_coord_override) = transform.unwrap_or_default();
    let mut tex_coord = tex_coord_override.unwrap_or(tex_coord);
    if tex_coord > 1 {
        ctx.warn(format!(
            "texture {texture} reads TEXCOORD_{tex_coord}; meshes keep sets 0 and 1, so it reads TEXCOORD_0"
        ));
        tex_coord = 0;
    }
    let sane = |v: Vec2, d: Vec2| if v.is_finite() { v } else { d };
    let transform = UvTransform {
        offset: sane(transform.offset, Vec2::ZERO),
        rotation_rad: finite_or(transform.rotation_rad, 0.0),
        scale: sane(transform.scale, Vec2::ONE),
    };
    let key = (texture, space);
    let next = uses.keys.len();
    let index = *uses.index_of.entry(key).or_insert(next);
    if index == next {
        uses.keys.push(key);
    }
    Ok(Some(ImportedTextureRef { texture: index, tex_coord, transform }))
}

/// The image a texture reads: its KHR_texture_basisu (KTX2) or EXT_texture_webp source where it
/// has one (both decode here, and the plain `source` is then the fallback for viewers that
/// cannot), else `source`.
fn texture_source(texture: &json::Texture) -> Option<usize> {
    let extension_source = |name: &str| {
        let extension = texture.extensions.as_ref().and_then(|e| e.others.get(name))?;
        extension.get("source").and_then(json::Value::as_u64).and_then(|s| usize::try_from(s).ok())
    };
    let source = texture.source.value();
    extension_source(BASISU_EXTENSION)
        .or_else(|| extension_source(WEBP_EXTENSION))
        .or((source != u32::MAX as usize).then_some(source))
}

/// Reads, decodes and makes the textures of `uses`. Returns them and, for each use, its
/// index among them: `None` where the image is missing or cannot be decoded (a warning).
/// With compression on, uses with a role are read from the project's cache (their images
/// are not decoded when every use of them hits) or encoded and cached
/// ([`texture_compress`]).
fn load_textures(
    doc: &Doc,
    uses: &TextureUses,
    roles: &[Option<TextureRole>],
    stats: &mut ImportStats,
) -> Result<(Vec<TextureData>, Vec<Option<usize>>), ImportError> {
    let ctx = doc.ctx;
    // Each image is read and decoded once, however many textures use it.
    let mut image_slot: HashMap<usize, Option<usize>> = HashMap::new();
    let mut encoded = Vec::new();
    // Per use, its image's index in `encoded`; `None` when it could not be read.
    let mut use_image: Vec<Option<usize>> = Vec::with_capacity(uses.keys.len());
    for &(texture, _) in &uses.keys {
        let image_index = doc.root.textures.get(texture).and_then(texture_source).unwrap_or(0);
        if let Some(&slot) = image_slot.get(&image_index) {
            use_image.push(slot);
            continue;
        }
        let image = doc
            .root
            .images
            .get(image_index)
            .ok_or_else(|| ctx.malformed(format!("image {image_index} does not exist")))?;
        let what = format!("image {image_index}");
        let label = image
            .name
            .clone()
            .or_else(|| image.uri.as_deref().filter(|u| !u.starts_with("data:")).map(uri::shorten))
            .unwrap_or_else(|| what.clone());
        let loaded = match (&image.uri, image.buffer_view) {
            (Some(uri), _) => uri::load_gltf_uri(ctx, uri, &what).map(EncodedBytes::File),
            (None, Some(view)) => doc.view_bytes(view.value()).map(|(bytes, _)| EncodedBytes::Borrowed(bytes)),
            (None, None) => Err(ctx.malformed(format!("{what} has neither a uri nor a bufferView"))),
        };
        let slot = match loaded {
            Ok(bytes) => {
                encoded.push(Encoded { label, bytes });
                Some(encoded.len() - 1)
            }
            Err(e) if e.is_skippable_texture_error() => {
                warn_skipped(doc, &label, &e);
                None
            }
            Err(e) => return Err(e),
        };
        image_slot.insert(image_index, slot);
        use_image.push(slot);
        ctx.check_time("reading images")?;
    }
    let json_sampler = |texture: usize| {
        doc.root
            .textures
            .get(texture)
            .and_then(|t| t.sampler)
            .and_then(|s| doc.root.samplers.get(s.value()))
            .map(sampler_desc)
            .unwrap_or_default()
    };
    // Cache lookups before decoding: an image every use of which hits is not decoded.
    let cache = Cache::new(ctx);
    let lookups: Vec<_> = uses
        .keys
        .iter()
        .zip(&use_image)
        .zip(roles.iter().copied().chain(std::iter::repeat(None)))
        .map(|((&(texture, space), slot), role)| {
            let (cache, role, image) = (cache.as_ref()?, role?, encoded.get((*slot)?)?);
            cache.lookup(image.bytes.as_ref(), role, space, json_sampler(texture).mipmaps, &image.label)
        })
        .collect();
    let mut needed = vec![false; encoded.len()];
    for (slot, lookup) in use_image.iter().zip(&lookups) {
        if let Some(n) = slot.and_then(|s| needed.get_mut(s))
            && lookup.as_ref().is_none_or(|l| l.hit.is_none())
        {
            *n = true;
        }
    }
    let wanted: Vec<_> = encoded.iter().zip(&needed).filter(|(_, n)| **n).map(|(e, _)| e.clone()).collect();
    let mut results = images::decode_all_keeping_blocks(ctx, &wanted, stats)?.into_iter();
    let mut decoded = Vec::with_capacity(encoded.len());
    for (image, &need) in encoded.iter().zip(&needed) {
        // `results` holds the wanted images only.
        match if need { results.next() } else { None } {
            Some(Ok(pixels)) => decoded.push(Some(pixels)),
            Some(Err(e)) if e.is_skippable_texture_error() => {
                warn_skipped(doc, &image.label, &e);
                decoded.push(None);
            }
            Some(Err(e)) => return Err(e),
            None => decoded.push(None),
        }
    }
    // The last texture using an image's pixels takes them; earlier ones copy them.
    let mut uses_left = vec![0_usize; decoded.len()];
    for (&slot, lookup) in use_image.iter().zip(&lookups) {
        if let Some(n) = slot.and_then(|s| uses_left.get_mut(s))
            && lookup.as_ref().is_none_or(|l| l.hit.is_none())
        {
            *n += 1;
        }
    }
    let mut textures = Vec::with_capacity(uses.keys.len());
    let mut texture_of_use = Vec::with_capacity(uses.keys.len());
    let mut encode_jobs = Vec::new();
    for ((&(texture, color_space), &slot), lookup) in uses.keys.iter().zip(&use_image).zip(lookups) {
        let json_texture = doc.root.textures.get(texture);
        let label = || {
            json_texture
                .and_then(|t| t.name.clone())
                .or_else(|| slot.and_then(|s| encoded.get(s)).map(|e| e.label.clone()))
                .unwrap_or_else(|| format!("texture {texture}"))
        };
        let template = |width, height, rgba8| TextureData {
            label: label(),
            width,
            height,
            rgba8,
            color_space,
            sampler: json_sampler(texture),
            compressed: None,
        };
        if let (Some(cache), Some(blocks)) = (&cache, lookup.as_ref().and_then(|l| l.hit.clone())) {
            texture_of_use.push(Some(textures.len()));
            textures.push(cache.hit_texture(blocks, template(0, 0, Vec::new()))?);
            stats.texture_cache_hits += 1;
            continue;
        }
        let (Some(slot), Some(left)) = (slot, slot.and_then(|s| uses_left.get_mut(s))) else {
            texture_of_use.push(None);
            continue;
        };
        *left = left.saturating_sub(1);
        let last_use = *left == 0;
        let image = match decoded.get_mut(slot) {
            Some(entry) if last_use => entry.take(),
            Some(Some(image)) => {
                ctx.reserve(image.byte_len(), || format!("a second copy of image {}", texture))?;
                Some(image.clone())
            }
            _ => None,
        };
        let Some(image) = image else {
            texture_of_use.push(None);
            continue;
        };
        if let Some(l) = lookup {
            encode_jobs.push((textures.len(), l.key, l.format));
        }
        texture_of_use.push(Some(textures.len()));
        // A KTX2 image's blocks are used as they are (no cache lookup was made for them).
        let blocks = image.blocks.map(|b| Arc::new(ktx2_image::in_color_space(b, color_space)));
        textures.push(TextureData { compressed: blocks, ..template(image.width, image.height, image.rgba8) });
    }
    if let Some(cache) = &cache {
        cache.encode_all(&mut textures, encode_jobs, stats)?;
    }
    Ok((textures, texture_of_use))
}

/// The warning for an image left out of the import: it names the image and says why.
fn warn_skipped(doc: &Doc, label: &str, error: &ImportError) {
    doc.ctx
        .warn(format!("texture image '{label}' is left out ({}); the materials using it do without", error.message()));
}

fn sampler_desc(sampler: &json::texture::Sampler) -> SamplerDesc {
    use json::texture::{MagFilter, MinFilter, WrappingMode};
    let wrap = |mode: Checked<WrappingMode>| match mode {
        Checked::Valid(WrappingMode::ClampToEdge) => WrapMode::ClampToEdge,
        Checked::Valid(WrappingMode::MirroredRepeat) => WrapMode::MirroredRepeat,
        _ => WrapMode::Repeat,
    };
    let (min_linear, mipmaps, mipmap_linear) = match sampler.min_filter {
        Some(Checked::Valid(MinFilter::Nearest)) => (false, false, false),
        Some(Checked::Valid(MinFilter::Linear)) => (true, false, false),
        Some(Checked::Valid(MinFilter::NearestMipmapNearest)) => (false, true, false),
        Some(Checked::Valid(MinFilter::NearestMipmapLinear)) => (false, true, true),
        Some(Checked::Valid(MinFilter::LinearMipmapNearest)) => (true, true, false),
        _ => (true, true, true),
    };
    SamplerDesc {
        wrap_u: wrap(sampler.wrap_s),
        wrap_v: wrap(sampler.wrap_t),
        mag_linear: !matches!(sampler.mag_filter, Some(Checked::Valid(MagFilter::Nearest))),
        min_linear,
        mipmaps,
        mipmap_linear,
    }
}

fn finite_or(v: f32, default: f32) -> f32 {
    if v.is_finite() { v } else { default }
}

fn finite_vec3(v: Vec3, default: Vec3) -> Vec3 {
    if v.is_finite() { v } else { default }
}

fn finite_vec4(v: Vec4, default: Vec4) -> Vec4 {
    if v.is_finite() { v } else { default }
}
