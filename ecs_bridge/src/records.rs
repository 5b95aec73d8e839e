//! Serialisable entity records: the form an entity takes in a scene file, in an undo
//! snapshot and on the clipboard. One record per entity; the hierarchy is by stable id.
//! Ids are `1..=MAX_ENTITY_ID`; files are checked against that range when they are read.

use glam::{Quat, Vec3};
use renderer::{LightKind, Movability};
use serde::{Deserialize, Serialize};

use crate::components::{AssetRef, CameraComponent, CameraProjection, Light, MaterialVariants, Transform};

/// The largest entity id: 2^53 - 1, so an id survives a round trip through an f64 (JSON,
/// scripts) and allocating after the largest id in a file can never overflow a `u64`.
pub const MAX_ENTITY_ID: u64 = (1 << 53) - 1;

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum MovabilityDef {
    Static,
    Stationary,
    #[default]
    Movable,
}

impl From<Movability> for MovabilityDef {
    fn from(m: Movability) -> Self {
        match m {
            Movability::Static => Self::Static,
            Movability::Stationary => Self::Stationary,
            Movability::Movable => Self::Movable,
        }
    }
}

impl From<MovabilityDef> for Movability {
    fn from(m: MovabilityDef) -> Self {
        match m {
            MovabilityDef::Static => Self::Static,
            MovabilityDef::Stationary => Self::Stationary,
            MovabilityDef::Movable => Self::Movable,
        }
    }
}

/// Light parameters in physical units.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum LightKindDef {
    Directional { illuminance_lux: f32 },
    Point { intensity_cd: f32, range_m: f32 },
    Spot { intensity_cd: f32, range_m: f32, inner_cone_deg: f32, outer_cone_deg: f32 },
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LightRecord {
    pub kind: LightKindDef,
    pub color: [f32; 3],
    #[serde(default)]
    pub casts_shadows: bool,
}

impl From<&Light> for LightRecord {
    fn from(l: &Light) -> Self {
        let kind = match l.kind {
            LightKind::Directional { illuminance_lux } => LightKindDef::Directional { illuminance_lux },
            LightKind::Point { intensity_cd, range_m } => LightKindDef::Point { intensity_cd, range_m },
            LightKind::Spot { intensity_cd, range_m, inner_cone_rad, outer_cone_rad } => LightKindDef::Spot {
                intensity_cd,
                range_m,
                inner_cone_deg: inner_cone_rad.to_degrees(),
                outer_cone_deg: outer_cone_rad.to_degrees(),
            },
        };
        Self { kind, color: l.color.into(), casts_shadows: l.casts_shadows }
    }
}

impl From<&LightRecord> for Light {
    fn from(r: &LightRecord) -> Self {
        let kind = match r.kind {
            LightKindDef::Directional { illuminance_lux } => LightKind::Directional { illuminance_lux },
            LightKindDef::Point { intensity_cd, range_m } => LightKind::Point { intensity_cd, range_m },
            LightKindDef::Spot { intensity_cd, range_m, inner_cone_deg, outer_cone_deg } => LightKind::Spot {
                intensity_cd,
                range_m,
                inner_cone_rad: inner_cone_deg.to_radians(),
                outer_cone_rad: outer_cone_deg.to_radians(),
            },
        };
        Self { kind, color: Vec3::from(r.color), casts_shadows: r.casts_shadows }
    }
}

/// A camera in a scene file. Files written before orthographic cameras hold only `yfov_deg`
/// and `znear_m` and still load: a perspective camera with an infinite far plane.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CameraRecord {
    /// Perspective: the vertical field of view. An orthographic camera writes 0.
    pub yfov_deg: f32,
    pub znear_m: f32,
    /// Perspective: the aspect ratio (width / height) it was made for; `None`: the viewport's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub aspect_ratio: Option<f32>,
    /// The far plane; `None`: infinite (an orthographic camera always writes one).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub zfar_m: Option<f32>,
    /// Set for an orthographic camera.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub orthographic: Option<OrthographicRecord>,
}

/// Half the width and height of an orthographic camera's view (glTF `xmag`, `ymag`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct OrthographicRecord {
    pub xmag_m: f32,
    pub ymag_m: f32,
}

impl CameraRecord {
    /// A perspective camera with an infinite far plane and the viewport's aspect ratio.
    pub fn perspective(yfov_deg: f32, znear_m: f32) -> Self {
        Self { yfov_deg, znear_m, aspect_ratio: None, zfar_m: None, orthographic: None }
    }
}

impl From<&CameraComponent> for CameraRecord {
    fn from(c: &CameraComponent) -> Self {
        match c.projection {
            CameraProjection::Perspective { yfov_rad, aspect_ratio, zfar_m } => {
                Self { yfov_deg: yfov_rad.to_degrees(), znear_m: c.znear_m, aspect_ratio, zfar_m, orthographic: None }
            }
            CameraProjection::Orthographic { xmag_m, ymag_m, zfar_m } => Self {
                yfov_deg: 0.0,
                znear_m: c.znear_m,
                aspect_ratio: None,
                zfar_m: Some(zfar_m),
                orthographic: Some(OrthographicRecord { xmag_m, ymag_m }),
            },
        }
    }
}

impl From<&CameraRecord> for CameraComponent {
    fn from(c: &CameraRecord) -> Self {
        let projection = match c.orthographic {
            None => CameraProjection::Perspective {
                yfov_rad: c.yfov_deg.to_radians(),
                aspect_ratio: c.aspect_ratio,
                zfar_m: c.zfar_m,
            },
            Some(o) => CameraProjection::Orthographic {
                xmag_m: o.xmag_m,
                ymag_m: o.ymag_m,
                zfar_m: c.zfar_m.unwrap_or(c.znear_m + renderer::ORTHOGRAPHIC_DEFAULT_DEPTH_M),
            },
        };
        Self { projection, znear_m: c.znear_m }
    }
}

fn default_true() -> bool {
    true
}

/// A record written without a `groups` field (older, hand-written files) keeps the mask those
/// files always meant: group 0. New records are in no group (see [`EntityRecord::named`]).
fn default_groups() -> u64 {
    1
}

fn default_scale() -> [f32; 3] {
    [1.0; 3]
}

fn default_rotation() -> [f32; 4] {
    [0.0, 0.0, 0.0, 1.0]
}

/// One entity with all its components.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EntityRecord {
    /// Stable id, `1..=MAX_ENTITY_ID`.
    pub id: u64,
    pub name: String,
    #[serde(default)]
    pub parent: Option<u64>,
    #[serde(default)]
    pub translation: [f32; 3],
    /// Quaternion x, y, z, w.
    #[serde(default = "default_rotation")]
    pub rotation: [f32; 4],
    #[serde(default = "default_scale")]
    pub scale: [f32; 3],
    #[serde(default)]
    pub mesh: Option<AssetRef>,
    /// Material keys, one per mesh section.
    #[serde(default)]
    pub materials: Vec<String>,
    #[serde(default)]
    pub light: Option<LightRecord>,
    #[serde(default)]
    pub camera: Option<CameraRecord>,
    /// KHR_materials_variants: the material sets `materials` can switch between.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub material_variants: Option<MaterialVariants>,
    #[serde(default)]
    pub movability: MovabilityDef,
    #[serde(default = "default_groups")]
    pub groups: u64,
    #[serde(default = "default_true")]
    pub visible: bool,
}

impl EntityRecord {
    /// An empty entity named `name` at the origin.
    pub fn named(id: u64, name: &str) -> Self {
        Self {
            id,
            name: name.to_owned(),
            parent: None,
            translation: [0.0; 3],
            rotation: default_rotation(),
            scale: default_scale(),
            mesh: None,
            materials: Vec::new(),
            light: None,
            camera: None,
            material_variants: None,
            movability: MovabilityDef::Movable,
            // New entities and imports are in no visibility group until the user picks one.
            groups: 0,
            visible: true,
        }
    }

    pub fn transform(&self) -> Transform {
        Transform {
            translation: Vec3::from(self.translation),
            rotation: Quat::from_array(self.rotation).normalize(),
            scale: Vec3::from(self.scale),
        }
    }

    pub fn set_transform(&mut self, t: &Transform) {
        self.translation = t.translation.into();
        self.rotation = t.rotation.to_array();
        self.scale = t.scale.into();
    }
}
