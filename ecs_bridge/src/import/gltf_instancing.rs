//! `EXT_mesh_gpu_instancing`: a node whose mesh is drawn once per instance, each with its own
//! translation, rotation and scale (applied before the node's own transform). Each instance
//! becomes a child node holding the mesh, so it is an entity and a GPU-scene object like any
//! other (culled, picked, edited one by one); the node itself keeps its transform and children.

use glam::{Quat, Vec3};
use gltf::json;
use json::accessor::Type;

use super::gltf::Doc;
use super::{ImportError, ImportedNode};

pub(super) const EXTENSION: &str = "EXT_mesh_gpu_instancing";

/// Most instances one node may expand to (each becomes an entity and a GPU-scene object).
pub(super) const MAX_INSTANCES_PER_NODE: u64 = 4 << 20;

/// The accessor of each instancing attribute a node names (TRANSLATION, ROTATION, SCALE),
/// or nothing when it has no such extension.
pub(super) fn attribute_accessors(node: &json::Node) -> impl Iterator<Item = (&str, Option<usize>)> {
    let attributes = node
        .extensions
        .as_ref()
        .and_then(|e| e.others.get(EXTENSION))
        .and_then(|ext| ext.get("attributes"))
        .and_then(json::Value::as_object);
    attributes
        .into_iter()
        .flatten()
        .map(|(name, value)| (name.as_str(), value.as_u64().and_then(|v| usize::try_from(v).ok())))
}

/// One instance's transform, relative to its node.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct InstanceTransform {
    pub translation: Vec3,
    pub rotation: Quat,
    pub scale: Vec3,
}

/// The instances of glTF node `index`, or `None` when it has no `EXT_mesh_gpu_instancing`.
/// Attributes it leaves out default to identity; all it has must agree on the count.
pub(super) fn read_instances(
    doc: &Doc,
    index: usize,
    node: &json::Node,
) -> Result<Option<Vec<InstanceTransform>>, ImportError> {
    let ctx = doc.ctx;
    let mut translations = None;
    let mut rotations = None;
    let mut scales = None;
    let mut count: Option<u64> = None;
    if node.mesh.is_none() && attribute_accessors(node).next().is_some() {
        ctx.warn(format!("node {index} has {EXTENSION} but no mesh; the instances are ignored"));
        return Ok(None);
    }
    for (name, accessor) in attribute_accessors(node) {
        let what = format!("node {index} {EXTENSION} {name}");
        let Some(accessor) = accessor else {
            return Err(ctx.malformed(format!("{what} is not an accessor index")));
        };
        // Every attribute, custom ones included, gives the instance count; they must agree.
        let n = doc.accessor_count(accessor)?;
        if count.is_some_and(|c| c != n) {
            return Err(
                ctx.malformed(format!("node {index} {EXTENSION}: its attributes disagree on the instance count"))
            );
        }
        if n > MAX_INSTANCES_PER_NODE {
            return Err(ctx.limit(format!("{what}: {n} instances, the limit is {MAX_INSTANCES_PER_NODE}")));
        }
        count = Some(n);
    }
    let Some(count) = count else {
        return Ok(None);
    };
    let count = usize::try_from(count).map_err(|_| ctx.limit(format!("node {index}: too many instances")))?;
    // Each instance becomes a node (its name and material list included) before any is made.
    let per_instance = std::mem::size_of::<ImportedNode>() + 32 + node_materials(doc, node) * 16;
    ctx.reserve((count as u64).saturating_mul(per_instance as u64), || format!("node {index}: {count} instances"))?;
    for (name, accessor) in attribute_accessors(node) {
        let what = format!("node {index} {EXTENSION} {name}");
        let Some(accessor) = accessor else { continue };
        match name {
            "TRANSLATION" => translations = Some(doc.read_floats(accessor, &what, &[Type::Vec3])?.1),
            "ROTATION" => rotations = Some(doc.read_floats(accessor, &what, &[Type::Vec4])?.1),
            "SCALE" => scales = Some(doc.read_floats(accessor, &what, &[Type::Vec3])?.1),
            // Custom per-instance attributes (`_ID`, `_COLOR`...) have no meaning here.
            _ => ctx.warn(format!("{what}: custom instance attributes are ignored")),
        }
    }
    let vec3 = |values: &Option<Vec<f32>>, i: usize, default: Vec3| {
        values.as_ref().map_or(default, |v| Vec3::new(v[i * 3], v[i * 3 + 1], v[i * 3 + 2]))
    };
    let mut instances = Vec::with_capacity(count);
    let mut bad = 0usize;
    for i in 0..count {
        let translation = vec3(&translations, i, Vec3::ZERO);
        let scale = vec3(&scales, i, Vec3::ONE);
        let rotation = rotations
            .as_ref()
            .map_or(Quat::IDENTITY, |r| Quat::from_xyzw(r[i * 4], r[i * 4 + 1], r[i * 4 + 2], r[i * 4 + 3]));
        let rotation_ok = rotation.is_finite() && rotation.length_squared() > 1e-12;
        if translation.is_finite() && scale.is_finite() && rotation_ok {
            instances.push(InstanceTransform { translation, rotation: rotation.normalize(), scale });
        } else {
            bad += 1;
            instances.push(InstanceTransform { translation: Vec3::ZERO, rotation: Quat::IDENTITY, scale: Vec3::ONE });
        }
    }
    if bad > 0 {
        ctx.warn(format!("node {index} {EXTENSION}: {bad} instances have non-finite transforms; identity is used"));
    }
    Ok(Some(instances))
}

/// Sections of the node's mesh (each instance keeps one material per section).
fn node_materials(doc: &Doc, node: &json::Node) -> usize {
    node.mesh.and_then(|m| doc.root.meshes.get(m.value())).map_or(0, |m| m.primitives.len())
}

/// The child nodes that carry `parent`'s mesh, one per instance (`parent` is the output index
/// of the instanced node, whose mesh moves to them).
pub(super) fn instance_nodes(
    parent_node: &mut ImportedNode,
    parent: usize,
    instances: &[InstanceTransform],
) -> Vec<ImportedNode> {
    let Some(mesh) = parent_node.mesh.take() else {
        return Vec::new();
    };
    let materials = std::mem::take(&mut parent_node.materials);
    let material_variants = std::mem::take(&mut parent_node.material_variants);
    let width = instances.len().to_string().len();
    instances
        .iter()
        .enumerate()
        .map(|(i, t)| ImportedNode {
            parent: Some(parent),
            translation: t.translation,
            rotation: t.rotation,
            scale: t.scale,
            mesh: Some(mesh),
            materials: materials.clone(),
            material_variants: material_variants.clone(),
            ..ImportedNode::named(format!("{} #{i:0width$}", parent_node.name))
        })
        .collect()
}
