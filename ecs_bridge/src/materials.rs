//! Materials as the world stores and saves them: metallic-roughness parameters plus texture
//! references by asset (not by renderer handle), keyed by name in the world's material table.

use glam::{Vec2, Vec3, Vec4};
use renderer::{AlphaMode, MaterialDesc, TextureId, TextureRef, UvTransform};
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
}
