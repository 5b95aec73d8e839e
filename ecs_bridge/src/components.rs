//! The components an entity can carry. Plain data: every write goes through
//! [`crate::TrackedWorld`], which records it in the change journal.

use glam::{Mat4, Quat, Vec3};
use renderer::{LightId, LightKind, Movability, ObjectId};
use serde::{Deserialize, Serialize};

/// Stable identity of an entity across saves, loads and undo (hecs ids are not stable).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct EntityId(pub u64);

#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Name(pub String);

/// Local transform relative to the parent (or the world for roots).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    pub translation: Vec3,
    pub rotation: Quat,
    pub scale: Vec3,
}

impl Default for Transform {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Transform {
    pub const IDENTITY: Self = Self { translation: Vec3::ZERO, rotation: Quat::IDENTITY, scale: Vec3::ONE };

    pub fn from_translation(translation: Vec3) -> Self {
        Self { translation, ..Self::IDENTITY }
    }

    pub fn matrix(&self) -> Mat4 {
        Mat4::from_scale_rotation_translation(self.scale, self.rotation, self.translation)
    }

    /// Decomposes an affine matrix (shear is lost).
    pub fn from_matrix(m: Mat4) -> Self {
        let (scale, rotation, translation) = m.to_scale_rotation_translation();
        Self { translation, rotation: rotation.normalize(), scale }
    }
}

/// World-space transform, computed by the sync system; read-only for everyone else.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GlobalTransform(pub Mat4);

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Parent(pub hecs::Entity);

/// Children in order; maintained together with [`Parent`].
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Children(pub Vec<hecs::Entity>);

/// Where an asset lives: a project-relative path and a sub-asset id (`mesh/0`,
/// `texture/2`), or the path `builtin:` for the editor's primitives (`cube`, `sphere`, `plane`).
#[derive(Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct AssetRef {
    pub path: String,
    pub sub: String,
}

impl AssetRef {
    pub const BUILTIN: &'static str = "builtin:";

    pub fn new(path: impl Into<String>, sub: impl Into<String>) -> Self {
        Self { path: path.into(), sub: sub.into() }
    }

    pub fn builtin(name: &str) -> Self {
        Self::new(Self::BUILTIN, name)
    }

    pub fn is_builtin(&self) -> bool {
        self.path == Self::BUILTIN
    }
}

impl std::fmt::Display for AssetRef {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}#{}", self.path, self.sub)
    }
}

#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MeshRef(pub AssetRef);

/// One material key (into the world's material table) per mesh section.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct MaterialRef(pub Vec<String>);

/// A light; position and direction come from the entity's world transform (it shines along
/// its local -Z).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Light {
    pub kind: LightKind,
    /// Linear RGB.
    pub color: Vec3,
    pub casts_shadows: bool,
}

/// KHR_materials_variants of a mesh entity: its own material keys (`default`) and each named
/// variant's, one key per mesh section. The entity's [`MaterialRef`] is the set in use;
/// switching a variant is an edit of it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MaterialVariants {
    pub default: Vec<String>,
    pub variants: Vec<(String, Vec<String>)>,
}

impl MaterialVariants {
    /// The material keys of the variant named `name`, or the default set for `None`.
    pub fn keys(&self, name: Option<&str>) -> Option<&[String]> {
        match name {
            None => Some(&self.default),
            Some(name) => self.variants.iter().find(|(n, _)| n == name).map(|(_, k)| k.as_slice()),
        }
    }
}

/// A camera kept from an import (the viewport can look through it). It looks along the
/// entity's -Z.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraComponent {
    pub projection: CameraProjection,
    pub znear_m: f32,
}

/// A camera's projection as glTF describes it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum CameraProjection {
    Perspective {
        yfov_rad: f32,
        /// Width over height the camera was made for; `None`: the viewport's. The viewport
        /// keeps `yfov_rad` and takes its own aspect ratio either way (see
        /// [`CameraComponent::renderer_camera`]).
        aspect_ratio: Option<f32>,
        /// `None`: an infinite far plane.
        zfar_m: Option<f32>,
    },
    /// Half the view's width and height in metres (glTF `xmag`, `ymag`).
    Orthographic { xmag_m: f32, ymag_m: f32, zfar_m: f32 },
}

impl CameraComponent {
    /// A perspective camera with an infinite far plane.
    pub fn perspective(yfov_rad: f32, znear_m: f32) -> Self {
        Self { projection: CameraProjection::Perspective { yfov_rad, aspect_ratio: None, zfar_m: None }, znear_m }
    }

    /// The renderer camera seen from `position` towards `target`. The viewport's aspect ratio
    /// replaces the camera's own (glTF: `aspectRatio` undefined means the viewport's; where it
    /// is defined and differs we keep `yfov`/`ymag` and widen or narrow the view instead of
    /// letterboxing).
    pub fn renderer_camera(&self, position: Vec3, target: Vec3, up: Vec3) -> renderer::Camera {
        let base = renderer::Camera { position, target, up, near_m: self.znear_m, ..renderer::Camera::default() };
        match self.projection {
            CameraProjection::Perspective { yfov_rad, zfar_m, .. } => {
                let fov_y_rad = yfov_rad.clamp(1e-3, std::f32::consts::PI - 1e-3);
                renderer::Camera { fov_y_rad, far_m: zfar_m, ..base }
            }
            CameraProjection::Orthographic { ymag_m, zfar_m, .. } => renderer::Camera {
                far_m: Some(zfar_m),
                projection: renderer::Projection::Orthographic { half_height_m: ymag_m },
                ..base
            },
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MovabilityComponent(pub Movability);

/// Visibility group mask; the entity is hidden when it intersects the hidden mask. New
/// entities and imports are in no group (0) until the user assigns one.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Groups(pub u64);

/// Per-entity visibility toggle (the outliner's eye).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Visible(pub bool);

/// The renderer handles of an entity, owned by the sync system.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RenderLink {
    pub object: Option<ObjectId>,
    pub light: Option<LightId>,
}
