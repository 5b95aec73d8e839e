//! glTF's layered material extensions, read from a material's raw extension JSON:
//! KHR_materials_ior, KHR_materials_specular, KHR_materials_clearcoat and KHR_materials_sheen
//! (defaults as each extension specifies). Values out of their range are clamped or replaced by
//! the default with a warning; the textures come back as references for the material importer
//! to resolve like any other slot.

use glam::Vec3;
use gltf::json;
use renderer::{MaterialLayers, UvTransform};

use super::gltf_material::transform_from_value;

pub(super) const IOR: &str = "KHR_materials_ior";
pub(super) const SPECULAR: &str = "KHR_materials_specular";
pub(super) const CLEARCOAT: &str = "KHR_materials_clearcoat";
pub(super) const SHEEN: &str = "KHR_materials_sheen";

/// A texture of a layer: glTF texture index, UV set, its `KHR_texture_transform` (with its
/// `texCoord` override) and whether it holds colour (sRGB).
#[derive(Clone, Debug, PartialEq)]
pub(super) struct LayerTexture {
    pub index: usize,
    pub tex_coord: u32,
    pub transform: Option<(UvTransform, Option<u32>)>,
    pub srgb: bool,
}

/// The layers' factors (textures left empty) and their textures, in
/// `MaterialLayers::texture_slots` order.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Layers {
    pub factors: MaterialLayers,
    pub textures: [Option<LayerTexture>; 7],
}

/// Reads the four extensions of material `index`; `warn` receives what was out of range.
pub(super) fn read(m: &json::Material, index: usize, mut warn: impl FnMut(String)) -> Layers {
    let mut factors = MaterialLayers::default();
    let mut textures: [Option<LayerTexture>; 7] = Default::default();
    let Some(others) = m.extensions.as_ref().map(|e| &e.others) else { return Layers { factors, textures } };
    let mut number = |ext: &json::Value, name: &str, key: &str, default: f32, range: (f32, f32)| {
        let Some(value) = ext.get(key) else { return default };
        match value.as_f64().map(|v| v as f32).filter(|v| v.is_finite()) {
            Some(v) if v >= range.0 && v <= range.1 => v,
            Some(v) => {
                warn(format!("material {index}: {name} {key} {v} is outside {}..{}; clamped", range.0, range.1));
                v.clamp(range.0, range.1)
            }
            None => {
                warn(format!("material {index}: {name} {key} is not a number; {default} is used"));
                default
            }
        }
    };
    // 0 (a mirror) or at least 1; anything between is replaced below.
    let ior = others.get(IOR).filter(|v| v.is_object()).map(|ext| number(ext, IOR, "ior", 1.5, (f32::MIN, f32::MAX)));
    let color = |ext: &json::Value, key: &str, default: Vec3| {
        ext.get(key)
            .and_then(json::Value::as_array)
            .filter(|a| a.len() == 3)
            .and_then(|a| Some(Vec3::new(a[0].as_f64()? as f32, a[1].as_f64()? as f32, a[2].as_f64()? as f32)))
            .filter(|c| c.is_finite() && c.min_element() >= 0.0)
            .unwrap_or(default)
    };
    let texture = |ext: &json::Value, key: &str, srgb: bool| {
        let info = ext.get(key)?.as_object()?;
        let index = usize::try_from(info.get("index")?.as_u64()?).ok()?;
        let tex_coord = info.get("texCoord").and_then(json::Value::as_u64).map_or(0, |t| u32::try_from(t).unwrap_or(0));
        let transform = transform_from_value(info.get("extensions").and_then(|e| e.get("KHR_texture_transform")));
        Some(LayerTexture { index, tex_coord, transform, srgb })
    };
    if let Some(ext) = others.get(SPECULAR).filter(|v| v.is_object()) {
        factors.specular = number(ext, SPECULAR, "specularFactor", 1.0, (0.0, 1.0));
        // The colour factor may exceed 1 (F0 times it is clamped to 1 in the renderer).
        factors.specular_color = color(ext, "specularColorFactor", Vec3::ONE);
        textures[0] = texture(ext, "specularTexture", false);
        textures[1] = texture(ext, "specularColorTexture", true);
    }
    if let Some(ext) = others.get(CLEARCOAT).filter(|v| v.is_object()) {
        factors.clearcoat = number(ext, CLEARCOAT, "clearcoatFactor", 0.0, (0.0, 1.0));
        factors.clearcoat_roughness = number(ext, CLEARCOAT, "clearcoatRoughnessFactor", 0.0, (0.0, 1.0));
        textures[2] = texture(ext, "clearcoatTexture", false);
        textures[3] = texture(ext, "clearcoatRoughnessTexture", false);
        textures[4] = texture(ext, "clearcoatNormalTexture", false);
        if let Some(scale) = ext.get("clearcoatNormalTexture").and_then(|t| t.get("scale")) {
            factors.clearcoat_normal_scale = scale.as_f64().map(|s| s as f32).filter(|s| s.is_finite()).unwrap_or(1.0);
        }
    }
    if let Some(ext) = others.get(SHEEN).filter(|v| v.is_object()) {
        factors.sheen_color = color(ext, "sheenColorFactor", Vec3::ZERO).min(Vec3::ONE);
        factors.sheen_roughness = number(ext, SHEEN, "sheenRoughnessFactor", 0.0, (0.0, 1.0));
        textures[5] = texture(ext, "sheenColorTexture", true);
        textures[6] = texture(ext, "sheenRoughnessTexture", false);
    }
    if let Some(ior) = ior {
        factors.ior = if ior == 0.0 || ior >= 1.0 {
            ior
        } else {
            warn(format!("material {index}: {IOR} ior {ior} is neither 0 nor at least 1; 1.5 is used"));
            1.5
        };
    }
    Layers { factors, textures }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn material(json: &str) -> json::Material {
        json::deserialize::from_str(json).expect("material JSON")
    }

    #[test]
    fn reads_every_factor_and_texture_with_its_colour_space() {
        let m = material(
            r#"{"extensions": {
                "KHR_materials_ior": {"ior": 1.33},
                "KHR_materials_specular": {"specularFactor": 0.5, "specularColorFactor": [1.5, 0.0, 0.5],
                    "specularTexture": {"index": 0}, "specularColorTexture": {"index": 1, "texCoord": 1}},
                "KHR_materials_clearcoat": {"clearcoatFactor": 0.75, "clearcoatRoughnessFactor": 0.25,
                    "clearcoatNormalTexture": {"index": 2, "scale": 1.5}},
                "KHR_materials_sheen": {"sheenColorFactor": [0.5, 0.0, 1.0], "sheenRoughnessFactor": 0.4,
                    "sheenColorTexture": {"index": 3}}
            }}"#,
        );
        let mut warnings = Vec::new();
        let layers = read(&m, 0, |w| warnings.push(w));
        assert!(warnings.is_empty(), "{warnings:?}");
        let f = layers.factors;
        assert_eq!((f.ior, f.specular, f.specular_color), (1.33, 0.5, Vec3::new(1.5, 0.0, 0.5)));
        assert_eq!((f.clearcoat, f.clearcoat_roughness, f.clearcoat_normal_scale), (0.75, 0.25, 1.5));
        assert_eq!((f.sheen_color, f.sheen_roughness), (Vec3::new(0.5, 0.0, 1.0), 0.4));
        let t = &layers.textures;
        assert_eq!(t[0].as_ref().map(|t| (t.index, t.srgb)), Some((0, false)));
        assert_eq!(t[1].as_ref().map(|t| (t.index, t.tex_coord, t.srgb)), Some((1, 1, true)));
        assert!(t[2].is_none() && t[3].is_none());
        assert_eq!(t[4].as_ref().map(|t| t.index), Some(2));
        assert_eq!(t[5].as_ref().map(|t| (t.index, t.srgb)), Some((3, true)));
        assert!(t[6].is_none());
    }

    #[test]
    fn defaults_apply_and_out_of_range_values_warn() {
        let plain = read(&material("{}"), 0, |w| panic!("{w}"));
        assert_eq!(plain.factors, MaterialLayers::default());
        let empty = read(&material(r#"{"extensions": {"KHR_materials_specular": {}}}"#), 0, |w| panic!("{w}"));
        assert_eq!(empty.factors, MaterialLayers::default(), "an empty extension is its defaults");
        let mut warnings = Vec::new();
        let m = material(
            r#"{"extensions": {"KHR_materials_ior": {"ior": 0.5},
                "KHR_materials_clearcoat": {"clearcoatFactor": 2.0, "clearcoatRoughnessFactor": "rough"}}}"#,
        );
        let layers = read(&m, 3, |w| warnings.push(w));
        assert_eq!(layers.factors.ior, 1.5);
        assert_eq!(layers.factors.clearcoat, 1.0);
        assert_eq!(layers.factors.clearcoat_roughness, 0.0);
        assert_eq!(warnings.len(), 3, "{warnings:?}");
        assert!(warnings.iter().all(|w| w.starts_with("material 3: KHR_materials_")), "{warnings:?}");
        let mirror = read(&material(r#"{"extensions": {"KHR_materials_ior": {"ior": 0}}}"#), 0, |w| panic!("{w}"));
        assert_eq!(mirror.factors.ior, 0.0, "ior 0 is valid (F0 1)");
        assert_eq!(mirror.factors.dielectric_f0(), Vec3::ONE);
    }
}
