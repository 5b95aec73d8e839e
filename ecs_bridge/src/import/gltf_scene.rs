//! glTF node hierarchy: scene choice, TRS (matrices decomposed), KHR_lights_punctual lights,
//! cameras and EXT_mesh_gpu_instancing instances (one child node each). Nodes come out breadth-first, so parents precede children; cycles and nodes
//! with two parents are cut with a warning instead of looping.

use std::collections::VecDeque;

use glam::{Mat4, Quat, Vec3};
use gltf::json;
use json::camera::Type as CameraType;
use json::extensions::scene::khr_lights_punctual::{Light, Type as LightType};
use json::validation::Checked;
use renderer::LightKind;

use super::gltf::{Doc, MeshMap};
use super::gltf_instancing;
use super::{ImportError, ImportedCamera, ImportedLight, ImportedNode};
use crate::components::CameraProjection;

/// Illuminance (lux) below which a light without a range no longer matters: a point or spot
/// light of intensity I candela gets range sqrt(I / MIN_ILLUMINANCE_LUX), so 1 cd reaches 10 m.
const MIN_ILLUMINANCE_LUX: f32 = 0.01;
/// Bounds of that computed range, in metres.
const COMPUTED_RANGE_M: (f32, f32) = (0.1, 100_000.0);

pub(super) fn import_nodes(doc: &Doc, mesh_map: &MeshMap) -> Result<Vec<ImportedNode>, ImportError> {
    let ctx = doc.ctx;
    let nodes = &doc.root.nodes;
    let mut parent_of: Vec<Option<usize>> = vec![None; nodes.len()];
    for (index, node) in nodes.iter().enumerate() {
        for child in node.children.iter().flatten() {
            let child = child.value();
            if child >= nodes.len() {
                return Err(ctx.malformed(format!("node {index} has child {child}, which does not exist")));
            }
            match parent_of.get_mut(child) {
                Some(slot @ None) if child != index => *slot = Some(index),
                _ => ctx.warn(format!(
                    "node {child} has more than one parent or is its own child; extra links are ignored"
                )),
            }
        }
    }
    let roots = scene_roots(doc, &parent_of)?;
    if !doc.root.animations.is_empty() {
        ctx.warn("animations are not supported; the rest pose is imported");
    }

    // Breadth-first from the roots; `imported[i]` is glTF node i's output index.
    let mut imported: Vec<Option<usize>> = vec![None; nodes.len()];
    let mut queue: VecDeque<(usize, Option<usize>)> = roots.into_iter().map(|r| (r, None)).collect();
    let mut out = Vec::new();
    while let Some((index, parent)) = queue.pop_front() {
        let (Some(node), Some(slot)) = (nodes.get(index), imported.get_mut(index)) else {
            continue;
        };
        if slot.is_some() {
            ctx.warn(format!("node {index} is reachable more than once; only its first place is kept"));
            continue;
        }
        let out_index = out.len();
        *slot = Some(out_index);
        let mut imported_node = import_node(doc, index, node, mesh_map)?;
        imported_node.parent = parent;
        let instances = match gltf_instancing::read_instances(doc, index, node)? {
            Some(instances) => gltf_instancing::instance_nodes(&mut imported_node, out_index, &instances),
            None => Vec::new(),
        };
        out.push(imported_node);
        out.extend(instances);
        for child in node.children.iter().flatten() {
            if parent_of.get(child.value()).copied().flatten() == Some(index) {
                queue.push_back((child.value(), Some(out_index)));
            }
        }
    }
    Ok(out)
}

/// The root nodes of the default scene (or the first scene, or every parentless node).
fn scene_roots(doc: &Doc, parent_of: &[Option<usize>]) -> Result<Vec<usize>, ImportError> {
    let ctx = doc.ctx;
    let scenes = &doc.root.scenes;
    let chosen = match doc.root.scene {
        Some(s) => Some(
            scenes
                .get(s.value())
                .ok_or_else(|| ctx.malformed(format!("the default scene {} does not exist", s.value())))?,
        ),
        None => scenes.first(),
    };
    if scenes.len() > 1 {
        ctx.warn(format!("the file has {} scenes; only the default one is imported", scenes.len()));
    }
    match chosen {
        Some(scene) => {
            let mut roots = Vec::with_capacity(scene.nodes.len());
            for node in &scene.nodes {
                let index = node.value();
                match parent_of.get(index) {
                    None => {
                        return Err(ctx.malformed(format!("the scene refers to node {index}, which does not exist")));
                    }
                    Some(Some(_)) => {
                        ctx.warn(format!("scene root node {index} is also a child; it is imported once, as a child"));
                    }
                    Some(None) => roots.push(index),
                }
            }
            Ok(roots)
        }
        None => Ok(parent_of.iter().enumerate().filter(|(_, p)| p.is_none()).map(|(i, _)| i).collect()),
    }
}

fn import_node(doc: &Doc, index: usize, node: &json::Node, mesh_map: &MeshMap) -> Result<ImportedNode, ImportError> {
    let ctx = doc.ctx;
    let mut out = ImportedNode::named(node.name.clone().unwrap_or_else(|| format!("node {index}")));
    let (scale, rotation, translation) = match node.matrix {
        Some(m) => Mat4::from_cols_array(&m).to_scale_rotation_translation(),
        None => (
            node.scale.map_or(Vec3::ONE, Vec3::from_array),
            node.rotation.map_or(Quat::IDENTITY, |r| Quat::from_array(r.0)),
            node.translation.map_or(Vec3::ZERO, Vec3::from_array),
        ),
    };
    let rotation = if rotation.is_finite() && rotation.length_squared() > 1e-12 {
        rotation.normalize()
    } else {
        ctx.warn(format!("node {index} has an invalid rotation; identity is used"));
        Quat::IDENTITY
    };
    if translation.is_finite() && scale.is_finite() {
        (out.translation, out.rotation, out.scale) = (translation, rotation, scale);
    } else {
        ctx.warn(format!("node {index} has a non-finite transform; identity is used"));
    }
    if let Some(mesh) = node.mesh {
        let mesh = mesh.value();
        if mesh >= doc.root.meshes.len() {
            return Err(ctx.malformed(format!("node {index} uses mesh {mesh}, which does not exist")));
        }
        if let Some(Some((imported, materials))) = mesh_map.get(mesh) {
            out.mesh = Some(*imported);
            out.materials.clone_from(&materials.base);
            out.material_variants.clone_from(&materials.variants);
        }
    }
    if node.skin.is_some() {
        ctx.warn("skins are not supported; skinned meshes are imported in their bind pose");
    }
    if let Some(camera) = node.camera {
        let camera_index = camera.value();
        let camera =
            doc.root.cameras.get(camera_index).ok_or_else(|| {
                ctx.malformed(format!("node {index} uses camera {camera_index}, which does not exist"))
            })?;
        out.camera = import_camera(doc, camera_index, camera);
    }
    let light = node.extensions.as_ref().and_then(|e| e.khr_lights_punctual.as_ref()).map(|l| l.light.value());
    if let Some(light) = light {
        let lights = doc.root.extensions.as_ref().and_then(|e| e.khr_lights_punctual.as_ref());
        let light = lights
            .and_then(|l| l.lights.get(light))
            .ok_or_else(|| ctx.malformed(format!("node {index} uses light {light}, which does not exist")))?;
        out.light = import_light(doc, light);
    }
    Ok(out)
}

/// A camera's projection, with every value glTF forbids replaced by a default and named in a
/// warning (a camera without its `perspective` or `orthographic` object is dropped).
fn import_camera(doc: &Doc, index: usize, camera: &json::Camera) -> Option<ImportedCamera> {
    let label = match &camera.name {
        Some(name) => format!("camera {index} ('{name}')"),
        None => format!("camera {index}"),
    };
    let warn = |what: &str, fallback: &str| doc.ctx.warn(format!("{label} has {what}; {fallback}"));
    let finite_positive = |v: f32| v.is_finite() && v > 0.0;
    match (&camera.type_, &camera.perspective, &camera.orthographic) {
        (Checked::Valid(CameraType::Perspective), Some(p), _) => {
            let yfov_rad = if finite_positive(p.yfov) && p.yfov < std::f32::consts::PI {
                p.yfov
            } else {
                warn(&format!("an invalid yfov ({})", p.yfov), "45 degrees is used");
                std::f32::consts::FRAC_PI_4
            };
            let znear_m = if finite_positive(p.znear) {
                p.znear
            } else {
                warn(&format!("an invalid znear ({})", p.znear), "0.01 m is used");
                0.01
            };
            let zfar_m = p.zfar.and_then(|far| {
                let valid = far.is_finite() && far > znear_m;
                if !valid {
                    warn(&format!("a zfar ({far}) not beyond znear ({znear_m})"), "an infinite far plane is used");
                }
                valid.then_some(far)
            });
            let aspect_ratio = p.aspect_ratio.and_then(|a| {
                if !finite_positive(a) {
                    warn(&format!("an invalid aspectRatio ({a})"), "the viewport's is used");
                }
                finite_positive(a).then_some(a)
            });
            Some(ImportedCamera {
                projection: CameraProjection::Perspective { yfov_rad, aspect_ratio, zfar_m },
                znear_m,
            })
        }
        (Checked::Valid(CameraType::Orthographic), _, Some(o)) => {
            // glTF: xmag and ymag MUST NOT be zero and SHOULD NOT be negative (a negative one
            // would mirror the view; its magnitude is kept).
            let magnitude = |name: &str, v: f32| {
                if v.is_finite() && v != 0.0 {
                    if v < 0.0 {
                        warn(&format!("a negative {name} ({v})"), "its magnitude is used");
                    }
                    v.abs()
                } else {
                    warn(&format!("an invalid {name} ({v})"), "1 m is used");
                    1.0
                }
            };
            let xmag_m = magnitude("xmag", o.xmag);
            let ymag_m = magnitude("ymag", o.ymag);
            let znear_m = if o.znear.is_finite() && o.znear >= 0.0 {
                o.znear
            } else {
                warn(&format!("an invalid znear ({})", o.znear), "0 m is used");
                0.0
            };
            let zfar_m = if o.zfar.is_finite() && o.zfar > znear_m {
                o.zfar
            } else {
                let fallback = znear_m + renderer::ORTHOGRAPHIC_DEFAULT_DEPTH_M;
                warn(&format!("a zfar ({}) not beyond znear ({znear_m})", o.zfar), &format!("{fallback} m is used"));
                fallback
            };
            Some(ImportedCamera { projection: CameraProjection::Orthographic { xmag_m, ymag_m, zfar_m }, znear_m })
        }
        _ => {
            warn("no valid type with its projection", "its node is kept without a camera");
            None
        }
    }
}

fn import_light(doc: &Doc, light: &Light) -> Option<ImportedLight> {
    let color = Vec3::from_array(light.color);
    let color = if color.is_finite() { color.max(Vec3::ZERO) } else { Vec3::ONE };
    let intensity = if light.intensity.is_finite() { light.intensity.max(0.0) } else { 1.0 };
    let range_m = match light.range {
        Some(r) if r.is_finite() && r > 0.0 => r,
        _ => {
            (intensity * color.max_element() / MIN_ILLUMINANCE_LUX).sqrt().clamp(COMPUTED_RANGE_M.0, COMPUTED_RANGE_M.1)
        }
    };
    let kind = match light.type_ {
        Checked::Valid(LightType::Directional) => LightKind::Directional { illuminance_lux: intensity },
        Checked::Valid(LightType::Point) => LightKind::Point { intensity_cd: intensity, range_m },
        Checked::Valid(LightType::Spot) => {
            let quarter = std::f32::consts::FRAC_PI_4;
            let (inner, outer) =
                light.spot.as_ref().map_or((0.0, quarter), |s| (s.inner_cone_angle, s.outer_cone_angle));
            let outer = if outer.is_finite() { outer.clamp(0.0, std::f32::consts::FRAC_PI_2) } else { quarter };
            let inner = if inner.is_finite() { inner.clamp(0.0, outer) } else { 0.0 };
            LightKind::Spot { intensity_cd: intensity, range_m, inner_cone_rad: inner, outer_cone_rad: outer }
        }
        Checked::Invalid => {
            doc.ctx.warn("a light has an unknown type; its node is kept without a light");
            return None;
        }
    };
    let casts_shadows = matches!(kind, LightKind::Directional { .. });
    Some(ImportedLight { kind, color, casts_shadows })
}
