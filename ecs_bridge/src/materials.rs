//! Materials as the world stores and saves them: metallic-roughness parameters, the layered
//! extensions (ior, specular, clear coat, sheen) plus texture references by asset (not by
//! renderer handle), keyed by name in the world's material table.

use glam::{Vec2, Vec3, Vec4};
use renderer::{AlphaMode, MaterialDesc, MaterialLayers, TextureId, TextureRef, UvTransform};
use serde::{Deserialize, Serialize};

use crate::components::AssetRef;

/// A texture slot of a material.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TextureSlot {
    pub texture: AssetRef,
    #[serde(default)]
    pub tex_coord: u32,
    #[serde(default)]
    pub offset: [f32; 2],
    #[serde(default)]
    pub rotation_rad: f32,
    #[serde(default = "one2")]
    pub scale: [f32; 2],
}

fn one2() -> [f32; 2] {
    [1.0, 1.0]
}

impl TextureSlot {
    pub fn new(texture: AssetRef) -> Self {
        Self { texture, tex_coord: 0, offset: [0.0; 2], rotation_rad: 0.0, scale: [1.0; 2] }
    }

    fn to_ref(&self, id: TextureId) -> TextureRef {
        TextureRef {
            texture: id,
            tex_coord: self.tex_coord,
            transform: UvTransform {
                offset: Vec2::from(self.offset),
                rotation_rad: self.rotation_rad,
                scale: Vec2::from(self.scale),
            },
        }
    }
}

/// glTF alpha modes in file form.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub enum AlphaModeDef {
    #[default]
    Opaque,
    Mask(f32),
    Blend,
}

/// A material in the world's table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MaterialDef {
    #[serde(default)]
    pub label: String,
    pub base_color: [f32; 4],
    pub metallic: f32,
    pub roughness: f32,
    #[serde(default)]
    pub emissive: [f32; 3],
    #[serde(default = "one")]
    pub emissive_strength: f32,
    #[serde(default = "one")]
    pub normal_scale: f32,
    #[serde(default = "one")]
    pub occlusion_strength: f32,
    #[serde(default)]
    pub alpha_mode: AlphaModeDef,
    #[serde(default)]
    pub double_sided: bool,
    #[serde(default)]
    pub base_color_texture: Option<TextureSlot>,
    #[serde(default)]
    pub metallic_roughness_texture: Option<TextureSlot>,
    #[serde(default)]
    pub normal_texture: Option<TextureSlot>,
    #[serde(default)]
    pub occlusion_texture: Option<TextureSlot>,
    #[serde(default)]
    pub emissive_texture: Option<TextureSlot>,
    /// KHR_materials_unlit (see `renderer::MaterialDesc::unlit`).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub unlit: bool,
    /// KHR_materials_ior, _specular, _clearcoat and _sheen; written only when not plain.
    #[serde(default, skip_serializing_if = "LayersDef::is_plain")]
    pub layers: LayersDef,
}

/// The layered extensions in file form (see `renderer::MaterialLayers` for what each means).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct LayersDef {
    pub ior: f32,
    pub specular: f32,
    pub specular_color: [f32; 3],
    pub clearcoat: f32,
    pub clearcoat_roughness: f32,
    pub clearcoat_normal_scale: f32,
    pub sheen_color: [f32; 3],
    pub sheen_roughness: f32,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub specular_texture: Option<TextureSlot>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub specular_color_texture: Option<TextureSlot>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub clearcoat_texture: Option<TextureSlot>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub clearcoat_roughness_texture: Option<TextureSlot>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub clearcoat_normal_texture: Option<TextureSlot>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sheen_color_texture: Option<TextureSlot>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sheen_roughness_texture: Option<TextureSlot>,
}

impl Default for LayersDef {
    fn default() -> Self {
        Self::from_layers(&MaterialLayers::default())
    }
}

impl LayersDef {
    /// Parameters of renderer layers; texture slots are left empty.
    pub fn from_layers(l: &MaterialLayers) -> Self {
        Self {
            ior: l.ior,
            specular: l.specular,
            specular_color: l.specular_color.into(),
            clearcoat: l.clearcoat,
            clearcoat_roughness: l.clearcoat_roughness,
            clearcoat_normal_scale: l.clearcoat_normal_scale,
            sheen_color: l.sheen_color.into(),
            sheen_roughness: l.sheen_roughness,
            specular_texture: None,
            specular_color_texture: None,
            clearcoat_texture: None,
            clearcoat_roughness_texture: None,
            clearcoat_normal_texture: None,
            sheen_color_texture: None,
            sheen_roughness_texture: None,
        }
    }

    /// Whether this is a plain metallic-roughness surface (nothing to save).
    pub fn is_plain(&self) -> bool {
        *self == Self::default()
    }

    /// The texture slots in `renderer::MaterialLayers::texture_slots` order.
    pub fn texture_slots(&self) -> [&Option<TextureSlot>; 7] {
        [
            &self.specular_texture,
            &self.specular_color_texture,
            &self.clearcoat_texture,
            &self.clearcoat_roughness_texture,
            &self.clearcoat_normal_texture,
            &self.sheen_color_texture,
            &self.sheen_roughness_texture,
        ]
    }

    /// [`Self::texture_slots`], writable.
    pub fn texture_slots_mut(&mut self) -> [&mut Option<TextureSlot>; 7] {
        [
            &mut self.specular_texture,
            &mut self.specular_color_texture,
            &mut self.clearcoat_texture,
            &mut self.clearcoat_roughness_texture,
            &mut self.clearcoat_normal_texture,
            &mut self.sheen_color_texture,
            &mut self.sheen_roughness_texture,
        ]
    }

    fn to_layers(&self, slot: &mut impl FnMut(&Option<TextureSlot>) -> Option<TextureRef>) -> MaterialLayers {
        MaterialLayers {
            ior: self.ior,
            specular: self.specular,
            specular_texture: slot(&self.specular_texture),
            specular_color: Vec3::from(self.specular_color),
            specular_color_texture: slot(&self.specular_color_texture),
            clearcoat: self.clearcoat,
            clearcoat_texture: slot(&self.clearcoat_texture),
            clearcoat_roughness: self.clearcoat_roughness,
            clearcoat_roughness_texture: slot(&self.clearcoat_roughness_texture),
            clearcoat_normal_texture: slot(&self.clearcoat_normal_texture),
            clearcoat_normal_scale: self.clearcoat_normal_scale,
            sheen_color: Vec3::from(self.sheen_color),
            sheen_color_texture: slot(&self.sheen_color_texture),
            sheen_roughness: self.sheen_roughness,
            sheen_roughness_texture: slot(&self.sheen_roughness_texture),
        }
    }
}

fn one() -> f32 {
    1.0
}

impl Default for MaterialDef {
    fn default() -> Self {
        Self::from_desc(&MaterialDesc::default())
    }
}

impl MaterialDef {
    /// Parameters of a renderer material; texture slots are left empty.
    pub fn from_desc(d: &MaterialDesc) -> Self {
        Self {
            label: d.label.clone(),
            base_color: d.base_color.into(),
            metallic: d.metallic,
            roughness: d.roughness,
            emissive: d.emissive.into(),
            emissive_strength: d.emissive_strength,
            normal_scale: d.normal_scale,
            occlusion_strength: d.occlusion_strength,
            alpha_mode: match d.alpha_mode {
                AlphaMode::Opaque => AlphaModeDef::Opaque,
                AlphaMode::Mask { cutoff } => AlphaModeDef::Mask(cutoff),
                AlphaMode::Blend => AlphaModeDef::Blend,
            },
            double_sided: d.double_sided,
            unlit: d.unlit,
            layers: LayersDef::from_layers(&d.layers),
            base_color_texture: None,
            metallic_roughness_texture: None,
            normal_texture: None,
            occlusion_texture: None,
            emissive_texture: None,
        }
    }

    /// Texture assets this material uses, in slot order.
    pub fn textures(&self) -> impl Iterator<Item = &AssetRef> {
        [
            &self.base_color_texture,
            &self.metallic_roughness_texture,
            &self.normal_texture,
            &self.occlusion_texture,
            &self.emissive_texture,
        ]
        .into_iter()
        .chain(self.layers.texture_slots())
        .flatten()
        .map(|s| &s.texture)
    }

    /// The renderer material; `texture` resolves an asset to a handle (None drops the slot).
    pub fn to_desc(&self, mut texture: impl FnMut(&AssetRef) -> Option<TextureId>) -> MaterialDesc {
        let mut slot = |s: &Option<TextureSlot>| s.as_ref().and_then(|s| texture(&s.texture).map(|id| s.to_ref(id)));
        MaterialDesc {
            label: self.label.clone(),
            base_color: Vec4::from(self.base_color),
            base_color_texture: slot(&self.base_color_texture),
            metallic: self.metallic,
            roughness: self.roughness,
            metallic_roughness_texture: slot(&self.metallic_roughness_texture),
            normal_texture: slot(&self.normal_texture),
            normal_scale: self.normal_scale,
            occlusion_texture: slot(&self.occlusion_texture),
            occlusion_strength: self.occlusion_strength,
            emissive: Vec3::from(self.emissive),
            emissive_strength: self.emissive_strength,
            emissive_texture: slot(&self.emissive_texture),
            alpha_mode: match self.alpha_mode {
                AlphaModeDef::Opaque => AlphaMode::Opaque,
                AlphaModeDef::Mask(cutoff) => AlphaMode::Mask { cutoff },
                AlphaModeDef::Blend => AlphaMode::Blend,
            },
            double_sided: self.double_sided,
            unlit: self.unlit,
            layers: self.layers.to_layers(&mut slot),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unlit_round_trips_through_scene_text_and_older_files_read_lit() {
        let def = MaterialDef { unlit: true, ..MaterialDef::default() };
        let text = ron::to_string(&def).expect("serialise");
        assert!(text.contains("unlit:true"), "{text}");
        assert_eq!(ron::from_str::<MaterialDef>(&text).expect("parse"), def);
        assert!(def.to_desc(|_| None).unlit, "the renderer gets it");
        let lit = ron::to_string(&MaterialDef::default()).expect("serialise");
        assert!(!lit.contains("unlit"), "lit materials write nothing new: {lit}");
        assert!(!ron::from_str::<MaterialDef>(&lit).expect("parse").unlit);
    }

    #[test]
    fn layers_round_trip_through_scene_text_and_plain_materials_write_none() {
        let mut def = MaterialDef::default();
        def.layers.ior = 1.33;
        def.layers.clearcoat = 0.8;
        def.layers.sheen_color = [0.5, 0.2, 0.1];
        def.layers.clearcoat_texture = Some(TextureSlot::new(AssetRef::new("assets/car.glb", "texture/0")));
        let text = ron::to_string(&def).expect("serialise");
        assert!(text.contains("clearcoat:0.8"), "{text}");
        assert!(!text.contains("sheen_roughness_texture"), "empty slots are not written: {text}");
        assert_eq!(ron::from_str::<MaterialDef>(&text).expect("parse"), def);
        let desc = def.to_desc(|_| Some(TextureId::from_raw(0, 0)));
        assert_eq!(desc.layers.ior, 1.33);
        assert_eq!(desc.layers.sheen_color, Vec3::new(0.5, 0.2, 0.1));
        assert!(desc.layers.clearcoat_texture.is_some(), "the coat's texture reaches the renderer");
        assert_eq!(def.textures().count(), 1);
        let plain = ron::to_string(&MaterialDef::default()).expect("serialise");
        assert!(!plain.contains("layers"), "plain materials write nothing new: {plain}");
    }
}
