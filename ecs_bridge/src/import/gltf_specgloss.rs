//! `KHR_materials_pbrSpecularGlossiness`, converted to metallic-roughness on import (the
//! renderer has one shading model). Factors convert directly; textures are baked texel by
//! texel into a base-colour (sRGB) and a metallic-roughness (linear) texture at the larger of
//! the two inputs' sizes, with the factors folded in. The conversion is the one Khronos' and
//! Babylon.js' tools use: metallic solved from the perceived brightness of diffuse and
//! specular against a 0.04 dielectric, base colour blended from the diffuse and specular
//! estimates by metallic squared, roughness = 1 - glossiness.
//!
//! A converted base colour may exceed 1, up to [`MAX_BASE_COLOR`]: a white dielectric
//! (diffuse 1, specular 0) needs 1/0.96 to keep its diffuse after the 0.04 specular's share.
//! A factor keeps that; a baked 8-bit texel cannot and stops at 1 (and so does an opaque
//! surface's base colour times vertex colour in the renderer's 8-bit G-buffer albedo).

use glam::{Vec3, Vec4};
use gltf::json;
use renderer::{ColorSpace, TextureData};

pub(super) const EXTENSION: &str = "KHR_materials_pbrSpecularGlossiness";

const DIELECTRIC_SPECULAR: f32 = 0.04;
const EPSILON: f32 = 1e-6;
/// The largest converted base colour: a white dielectric's, 1 / (1 - 0.04).
const MAX_BASE_COLOR: f32 = 1.0 / (1.0 - DIELECTRIC_SPECULAR);

/// A texture reference in the extension: glTF texture index, UV set and its raw
/// `KHR_texture_transform`, if any.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct TextureInfo {
    pub index: usize,
    pub tex_coord: u32,
    pub transform: Option<json::Value>,
}

/// The extension's values (defaults as the extension specifies).
#[derive(Clone, Debug, PartialEq)]
pub(super) struct SpecGloss {
    pub diffuse: Vec4,
    pub specular: Vec3,
    pub glossiness: f32,
    pub diffuse_texture: Option<TextureInfo>,
    pub specular_glossiness_texture: Option<TextureInfo>,
}

/// Reads the extension from a material, or `None` when it has none.
pub(super) fn read(material: &json::Material) -> Option<SpecGloss> {
    let ext = material.extensions.as_ref()?.others.get(EXTENSION)?.as_object()?;
    let floats = |key: &str, n: usize| -> Option<Vec<f32>> {
        let values: Vec<f32> = ext.get(key)?.as_array()?.iter().filter_map(|v| v.as_f64().map(|f| f as f32)).collect();
        (values.len() == n && values.iter().all(|v| v.is_finite())).then_some(values)
    };
    let texture = |key: &str| {
        let info = ext.get(key)?.as_object()?;
        let index = usize::try_from(info.get("index")?.as_u64()?).ok()?;
        let tex_coord =
            info.get("texCoord").and_then(json::Value::as_u64).and_then(|t| u32::try_from(t).ok()).unwrap_or(0);
        let transform = info.get("extensions").and_then(|e| e.get("KHR_texture_transform")).cloned();
        Some(TextureInfo { index, tex_coord, transform })
    };
    Some(SpecGloss {
        diffuse: floats("diffuseFactor", 4).map_or(Vec4::ONE, |v| Vec4::from_slice(&v)).clamp(Vec4::ZERO, Vec4::ONE),
        specular: floats("specularFactor", 3).map_or(Vec3::ONE, |v| Vec3::from_slice(&v)).clamp(Vec3::ZERO, Vec3::ONE),
        glossiness: ext
            .get("glossinessFactor")
            .and_then(json::Value::as_f64)
            .map(|g| g as f32)
            .filter(|g| g.is_finite())
            .map_or(1.0, |g| g.clamp(0.0, 1.0)),
        diffuse_texture: texture("diffuseTexture"),
        specular_glossiness_texture: texture("specularGlossinessTexture"),
    })
}

/// Metallic-roughness values of one spec-gloss sample (linear colours).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct MetalRough {
    pub base_color: Vec4,
    pub metallic: f32,
    pub roughness: f32,
}

fn perceived_brightness(c: Vec3) -> f32 {
    (0.299 * c.x * c.x + 0.587 * c.y * c.y + 0.114 * c.z * c.z).sqrt()
}

fn solve_metallic(diffuse: f32, specular: f32, one_minus_specular_strength: f32) -> f32 {
    if specular < DIELECTRIC_SPECULAR {
        return 0.0;
    }
    let a = DIELECTRIC_SPECULAR;
    let b = diffuse * one_minus_specular_strength / (1.0 - a) + specular - 2.0 * a;
    let c = a - specular;
    let discriminant = (b * b - 4.0 * a * c).max(0.0);
    ((-b + discriminant.sqrt()) / (2.0 * a)).clamp(0.0, 1.0)
}

/// Converts one sample: `diffuse` (linear RGBA), `specular` (linear RGB), `glossiness`. The
/// base colour is in 0..=[`MAX_BASE_COLOR`].
pub(super) fn convert(diffuse: Vec4, specular: Vec3, glossiness: f32) -> MetalRough {
    let one_minus = 1.0 - specular.max_element();
    let metallic = solve_metallic(perceived_brightness(diffuse.truncate()), perceived_brightness(specular), one_minus);
    let from_diffuse = diffuse.truncate() * (one_minus / (1.0 - DIELECTRIC_SPECULAR) / (1.0 - metallic).max(EPSILON));
    let from_specular = (specular - Vec3::splat(DIELECTRIC_SPECULAR * (1.0 - metallic))) / metallic.max(EPSILON);
    let base = from_diffuse.lerp(from_specular, metallic * metallic).clamp(Vec3::ZERO, Vec3::splat(MAX_BASE_COLOR));
    MetalRough { base_color: base.extend(diffuse.w), metallic, roughness: (1.0 - glossiness).clamp(0.0, 1.0) }
}

fn srgb_to_linear(c: u8) -> f32 {
    let c = f32::from(c) / 255.0;
    if c <= 0.04045 { c / 12.92 } else { ((c + 0.055) / 1.055).powf(2.4) }
}

fn linear_to_srgb(c: f32) -> u8 {
    let c = c.clamp(0.0, 1.0);
    let s = if c <= 0.003_130_8 { c * 12.92 } else { 1.055 * c.powf(1.0 / 2.4) - 0.055 };
    (s * 255.0 + 0.5) as u8
}

/// The RGBA8 texel of `texture` nearest to (u, v) in [0, 1), top row first.
fn texel(texture: &TextureData, u: f32, v: f32) -> [u8; 4] {
    let x = ((u * texture.width as f32) as u32).min(texture.width - 1);
    let y = ((v * texture.height as f32) as u32).min(texture.height - 1);
    let i = (y as usize * texture.width as usize + x as usize) * 4;
    texture.rgba8.get(i..i + 4).and_then(|t| t.try_into().ok()).unwrap_or([255; 4])
}

/// Bakes the spec-gloss textures (either may be absent) with `factors` folded in into a
/// base-colour texture (sRGB) and a metallic-roughness texture (linear, G roughness, B
/// metallic), labelled after `label`. Both inputs are read as the extension stores them:
/// diffuse and specular sRGB, alpha (diffuse opacity, glossiness) linear.
pub(super) fn bake(
    label: &str,
    factors: &SpecGloss,
    diffuse: Option<&TextureData>,
    specular_glossiness: Option<&TextureData>,
) -> (TextureData, TextureData) {
    // A KTX2 input may be blocks without pixels: its level 0 is decoded to be read.
    let pixels_of = |t: Option<&TextureData>| {
        let t = t.filter(|t| t.rgba8.is_empty())?;
        let rgba8 = renderer::block_texture::cpu::decode_level(t.compressed.as_deref()?, 0).into_raw();
        Some(TextureData { rgba8, compressed: None, ..t.clone() })
    };
    let (diffuse_pixels, specular_glossiness_pixels) = (pixels_of(diffuse), pixels_of(specular_glossiness));
    let diffuse = diffuse_pixels.as_ref().or(diffuse);
    let specular_glossiness = specular_glossiness_pixels.as_ref().or(specular_glossiness);
    let size = |t: Option<&TextureData>| t.map_or((1, 1), |t| (t.width, t.height));
    let ((dw, dh), (sw, sh)) = (size(diffuse), size(specular_glossiness));
    let (width, height) = (dw.max(sw), dh.max(sh));
    let sampler = diffuse.or(specular_glossiness).map(|t| t.sampler).unwrap_or_default();
    let texels = width as usize * height as usize;
    let (mut base, mut metal_rough) = (Vec::with_capacity(texels * 4), Vec::with_capacity(texels * 4));
    for y in 0..height {
        for x in 0..width {
            let (u, v) = ((x as f32 + 0.5) / width as f32, (y as f32 + 0.5) / height as f32);
            let d = diffuse.map_or([255; 4], |t| texel(t, u, v));
            let s = specular_glossiness.map_or([255; 4], |t| texel(t, u, v));
            let diffuse =
                Vec4::new(srgb_to_linear(d[0]), srgb_to_linear(d[1]), srgb_to_linear(d[2]), f32::from(d[3]) / 255.0)
                    * factors.diffuse;
            let specular =
                Vec3::new(srgb_to_linear(s[0]), srgb_to_linear(s[1]), srgb_to_linear(s[2])) * factors.specular;
            let glossiness = f32::from(s[3]) / 255.0 * factors.glossiness;
            let m = convert(diffuse, specular, glossiness);
            base.extend([
                linear_to_srgb(m.base_color.x),
                linear_to_srgb(m.base_color.y),
                linear_to_srgb(m.base_color.z),
                (m.base_color.w.clamp(0.0, 1.0) * 255.0 + 0.5) as u8,
            ]);
            metal_rough.extend([0, (m.roughness * 255.0 + 0.5) as u8, (m.metallic * 255.0 + 0.5) as u8, 255]);
        }
    }
    let texture = |suffix: &str, rgba8, color_space| TextureData {
        label: format!("{label} ({suffix}, from specular-glossiness)"),
        width,
        height,
        rgba8,
        color_space,
        sampler,
        compressed: None,
    };
    (texture("base colour", base, ColorSpace::Srgb), texture("metallic-roughness", metal_rough, ColorSpace::Linear))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_black_specular_is_a_dielectric_with_the_diffuse_colour() {
        let m = convert(Vec4::new(0.5, 0.2, 0.1, 0.8), Vec3::ZERO, 0.3);
        assert_eq!(m.metallic, 0.0);
        assert!((m.roughness - 0.7).abs() < 1e-6);
        assert!((m.base_color.w - 0.8).abs() < 1e-6, "alpha is the diffuse alpha");
        // No specular strength taken from the diffuse: base = diffuse / (1 - 0.04).
        assert!(m.base_color.truncate().abs_diff_eq(Vec3::new(0.5, 0.2, 0.1) / 0.96, 1e-5), "{:?}", m.base_color);
    }

    #[test]
    fn a_white_dielectric_keeps_a_base_colour_over_one_where_a_texel_stops_at_one() {
        // Diffuse 1 with specular 0: base 1/0.96 keeps the diffuse after the 0.04 specular.
        let m = convert(Vec4::ONE, Vec3::ZERO, 1.0);
        assert_eq!(m.metallic, 0.0);
        assert!(m.base_color.truncate().abs_diff_eq(Vec3::splat(1.0 / 0.96), 1e-5), "{:?}", m.base_color);
        // Odd mixes that the conversion overshoots stay bounded.
        let blue_on_grey = convert(Vec4::new(0.0, 0.0, 1.0, 1.0), Vec3::splat(0.4), 1.0);
        assert!(blue_on_grey.base_color.max_element() <= MAX_BASE_COLOR, "{:?}", blue_on_grey.base_color);
        let white = TextureData::solid("white", [255; 4], ColorSpace::Srgb);
        let factors = SpecGloss {
            diffuse: Vec4::ONE,
            specular: Vec3::ZERO,
            glossiness: 1.0,
            diffuse_texture: None,
            specular_glossiness_texture: None,
        };
        let (base, _) = bake("m", &factors, Some(&white), None);
        assert_eq!(&base.rgba8[..4], &[255; 4], "an 8-bit texel stops at 1");
    }

    #[test]
    fn a_white_specular_with_black_diffuse_is_a_white_metal() {
        let m = convert(Vec4::new(0.0, 0.0, 0.0, 1.0), Vec3::ONE, 1.0);
        assert!((m.metallic - 1.0).abs() < 1e-4, "metallic {}", m.metallic);
        assert!(m.base_color.truncate().abs_diff_eq(Vec3::ONE, 1e-3), "{:?}", m.base_color);
        assert_eq!(m.roughness, 0.0);
    }

    #[test]
    fn the_plastic_specular_level_stays_dielectric() {
        let m = convert(Vec4::new(0.8, 0.8, 0.8, 1.0), Vec3::splat(0.04), 0.5);
        assert!(m.metallic < 0.01, "metallic {}", m.metallic);
        assert!(m.base_color.x > 0.75, "{:?}", m.base_color);
    }

    #[test]
    fn baking_folds_factors_into_texels_at_the_larger_size() {
        let texture = |w: u32, h: u32, texel: [u8; 4], color_space| TextureData {
            label: "t".into(),
            width: w,
            height: h,
            rgba8: texel.repeat((w * h) as usize),
            color_space,
            sampler: renderer::SamplerDesc::default(),
            compressed: None,
        };
        let diffuse = texture(2, 2, [255, 255, 255, 255], ColorSpace::Srgb);
        let spec_gloss = texture(4, 1, [0, 0, 0, 128], ColorSpace::Srgb);
        let factors = SpecGloss {
            diffuse: Vec4::new(0.5, 0.5, 0.5, 1.0),
            specular: Vec3::ONE,
            glossiness: 1.0,
            diffuse_texture: None,
            specular_glossiness_texture: None,
        };
        let (base, metal_rough) = bake("m", &factors, Some(&diffuse), Some(&spec_gloss));
        assert_eq!((base.width, base.height, metal_rough.width, metal_rough.height), (4, 2, 4, 2));
        assert!(base.validate().is_ok() && metal_rough.validate().is_ok());
        assert_eq!((base.color_space, metal_rough.color_space), (ColorSpace::Srgb, ColorSpace::Linear));
        // Diffuse 0.5 linear over 0.96 is 0.52, sRGB 191; glossiness 128/255 gives roughness 0.5.
        assert_eq!(&base.rgba8[..4], &[191, 191, 191, 255]);
        assert_eq!(&metal_rough.rgba8[..4], &[0, 127, 0, 255]);
    }
}
