//! FBX import (binary and ASCII, 6.x and 7.x) through `ufbx`, a C library compiled with `cc`.
//!
//! ufbx parses the file from memory (it opens no file itself: external files are refused) and
//! converts it on the way: to metres (`target_unit_meters`), to +Y up, +Z front, right-handed
//! axes (glTF's), with the conversion baked into the geometry and the node transforms
//! (`SpaceConversion::ModifyGeometry`), FBX geometric transforms baked into the meshes and
//! non-inherited scale compensated where it can be; a left-handed file is mirrored along Z. Its allocations are capped by half of
//! what is left of the import's memory budget each (temporary and result memory), what it
//! used is then reserved from the budget, and its progress callback cancels the parse when
//! the time limit passes.
//!
//! Each FBX mesh becomes one mesh with one section per material it uses; polygons are split
//! with ufbx's triangulation, vertices are per face corner (normals, UV sets 0 and 1, colour
//! set 0). Nodes keep their local transforms (ufbx's root node is left out where it is the identity).
//! Materials are in `fbx_material.rs`. Lights, cameras, skinning, blend shapes, animation,
//! curves and NURBS are not imported; each is named in a warning when the file has some.

use std::time::Instant;

use glam::{Quat, Vec2, Vec3, Vec4};

use super::geometry::{self, Primitive, RawPrimitive, Repairs};
use super::{Ctx, ImportError, ImportStats, ImportedNode, ImportedScene, fbx_material};

/// How often (in bytes parsed) ufbx calls back, so the time limit can cancel it.
const PROGRESS_INTERVAL_BYTES: u64 = 64 << 10;
/// Deepest node hierarchy ufbx accepts.
const NODE_DEPTH_LIMIT: u32 = 1024;
/// Bytes per imported vertex before completion: position, normal, two UV sets, colour, and
/// the corner-to-vertex table entry.
const VERTEX_BYTES: u64 = 12 + 12 + 8 + 8 + 16 + 4;

pub(super) fn import(ctx: &Ctx, bytes: &[u8]) -> Result<ImportedScene, ImportError> {
    let root = load(ctx, bytes)?;
    let scene: &ufbx::Scene = &root;
    ctx.check_time("parsing FBX")?;
    warn_dropped(ctx, scene);
    let mut stats = ImportStats::default();
    let started = Instant::now();
    let (meshes, mesh_parts) = import_meshes(ctx, scene)?;
    stats.geometry_time = started.elapsed();
    ctx.check_time("building FBX meshes")?;
    let (materials, textures) = fbx_material::import_materials(ctx, scene, &mut stats)?;
    ctx.check_time("decoding FBX textures")?;
    let nodes = import_nodes(scene, &mesh_parts);
    Ok(ImportedScene {
        source: ctx.path.to_owned(),
        meshes,
        textures,
        materials,
        nodes,
        variants: Vec::new(),
        warnings: Vec::new(),
        stats,
        files_read: Vec::new(),
    })
}

/// Parses the file with the unit and axis conversion, the budget's share and the time limit.
fn load(ctx: &Ctx, bytes: &[u8]) -> Result<ufbx::SceneRoot, ImportError> {
    let left = ctx.budget.limit_bytes().saturating_sub(ctx.budget.used_bytes());
    // ufbx treats a limit of 0 as none: it gets at least one byte.
    let share = usize::try_from(left / 2).unwrap_or(usize::MAX).max(1);
    let allocator = || ufbx::AllocatorOpts { memory_limit: share, ..Default::default() };
    let (start, time_limit) = (ctx.start, ctx.limits.time_limit);
    let mut progress = |_: &ufbx::Progress| {
        if start.elapsed() > time_limit { ufbx::ProgressResult::Cancel } else { ufbx::ProgressResult::Continue }
    };
    let refuse_files = |_: &str, _: &ufbx::OpenFileInfo| None;
    let opts = ufbx::LoadOpts {
        temp_allocator: allocator(),
        result_allocator: allocator(),
        ignore_animation: true,
        load_external_files: false,
        generate_missing_normals: true,
        node_depth_limit: NODE_DEPTH_LIMIT,
        progress_cb: ufbx::ProgressCb::Mut(&mut progress),
        progress_interval_hint: PROGRESS_INTERVAL_BYTES,
        open_file_cb: ufbx::OpenFileCb::Ref(&refuse_files),
        // An .fbx file is read as FBX whatever its content looks like (ufbx also reads OBJ).
        file_format: ufbx::FileFormat::Fbx,
        no_format_from_content: true,
        target_axes: ufbx::CoordinateAxes {
            right: ufbx::CoordinateAxis::PositiveX,
            up: ufbx::CoordinateAxis::PositiveY,
            front: ufbx::CoordinateAxis::PositiveZ,
        },
        target_unit_meters: 1.0,
        space_conversion: ufbx::SpaceConversion::ModifyGeometry,
        // A left-handed file is mirrored along its front axis (winding kept front-facing).
        handedness_conversion_axis: ufbx::MirrorAxis::Z,
        geometry_transform_handling: ufbx::GeometryTransformHandling::ModifyGeometry,
        inherit_mode_handling: ufbx::InheritModeHandling::Compensate,
        ..Default::default()
    };
    // Last line of defence: a panic in the bindings is a clear error, not a crash.
    let loaded = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        ufbx::load_memory(bytes, opts).map_err(|error| load_error(ctx, &error, share))
    }))
    .map_err(|_| ctx.malformed("the FBX reader (ufbx) failed on this file"))?;
    let root = loaded?;
    let used = root.metadata.result_memory_used as u64 + root.metadata.temp_memory_used as u64;
    ctx.reserve(used, || "the parsed FBX scene (ufbx)".to_owned())?;
    Ok(root)
}

/// The import error for a failed ufbx load, with ufbx's description of the problem.
fn load_error(ctx: &Ctx, error: &ufbx::Error, share: usize) -> ImportError {
    match error.type_ {
        ufbx::ErrorType::Cancelled => ImportError::TimedOut {
            path: ctx.path.to_owned(),
            limit: ctx.limits.time_limit,
            step: "parsing FBX".to_owned(),
        },
        ufbx::ErrorType::MemoryLimit | ufbx::ErrorType::OutOfMemory => ImportError::BudgetExceeded {
            path: ctx.path.to_owned(),
            what: "parsing the FBX file (ufbx, capped at half the budget left)".to_owned(),
            requested_bytes: (share as u64).saturating_add(1),
            used_bytes: ctx.budget.used_bytes(),
            budget_bytes: ctx.budget.limit_bytes(),
        },
        _ => {
            let description: &str = &error.description;
            let description = if description.is_empty() { "unknown error" } else { description };
            ctx.malformed(format!("invalid FBX file: {description} ({:?})", error.type_))
        }
    }
}

/// Warns once for each kind of content the importer leaves out, and passes ufbx's own
/// warnings (repaired indices, bad UTF-8...) on.
fn warn_dropped(ctx: &Ctx, scene: &ufbx::Scene) {
    let dropped = [
        (scene.lights.len(), "lights (FBX light units are not physical)"),
        (scene.cameras.len(), "cameras"),
        (scene.skin_deformers.len(), "skins (meshes are kept in their bind pose)"),
        (scene.blend_deformers.len(), "blend shapes"),
        (scene.anim_stacks.len(), "animations"),
        (scene.line_curves.len() + scene.nurbs_curves.len(), "curves"),
        (scene.nurbs_surfaces.len(), "NURBS surfaces"),
    ];
    for (count, what) in dropped {
        if count > 0 {
            ctx.warn(format!("the file has {count} {what}, which are not imported"));
        }
    }
    for warning in scene.metadata.warnings.iter() {
        let description: &str = &warning.description;
        ctx.warn(format!("FBX reader: {description}"));
    }
}

/// Per FBX mesh (`scene.meshes` order): its index in the imported meshes and, per section,
/// the material slot of the node (ufbx material part) the section draws.
type MeshParts = Vec<Option<(usize, Vec<usize>)>>;

fn import_meshes(ctx: &Ctx, scene: &ufbx::Scene) -> Result<(Vec<renderer::MeshData>, MeshParts), ImportError> {
    let corners: u64 = scene.meshes.iter().map(|m| m.num_indices as u64).sum();
    if corners > ctx.limits.max_total_vertices {
        return Err(ctx.limit(format!(
            "the file has {corners} polygon corners (vertices), the limit is {}",
            ctx.limits.max_total_vertices
        )));
    }
    let mut meshes = Vec::new();
    let mut parts = Vec::with_capacity(scene.meshes.len());
    let mut repairs = Repairs::default();
    for (index, mesh) in scene.meshes.iter().enumerate() {
        ctx.check_time("building FBX meshes")?;
        let name: &str = &mesh.element.name;
        let name = if name.is_empty() { format!("mesh {index}") } else { name.to_owned() };
        if mesh.generated_normals {
            ctx.warn(format!("mesh '{name}' has no normals; smooth normals were computed"));
        }
        let (prims, slots) = mesh_primitives(ctx, mesh, &name, &mut repairs)?;
        ctx.reserve(geometry::merge_bytes(&prims), || format!("mesh '{name}': merging its materials"))?;
        match geometry::merge(name, prims).map_err(|e| ctx.malformed(e))? {
            Some(data) => {
                parts.push(Some((meshes.len(), slots)));
                meshes.push(data);
            }
            None => parts.push(None),
        }
    }
    if meshes.is_empty() {
        ctx.warn("the file contains no triangles");
    }
    if repairs.flat_normals {
        ctx.warn("some meshes have no normals; flat normals were computed");
    }
    Ok((meshes, parts))
}

/// One completed primitive per material part with triangles, and the part's material slot.
fn mesh_primitives(
    ctx: &Ctx,
    mesh: &ufbx::Mesh,
    name: &str,
    repairs: &mut Repairs,
) -> Result<(Vec<Primitive>, Vec<usize>), ImportError> {
    let corners = mesh.num_indices;
    let triangle_buffer = mesh.max_face_triangles.saturating_mul(3);
    ctx.reserve_array::<u32>(corners.saturating_add(triangle_buffer), || format!("mesh '{name}': triangulation"))?;
    // Corner (face-vertex index) -> vertex of the part being built.
    let mut vertex_of = vec![u32::MAX; corners];
    let mut triangle = vec![0u32; triangle_buffer];
    let mut prims = Vec::new();
    let mut slots = Vec::new();
    // ufbx defines the parts even for a mesh without materials (one part then).
    for (slot, part) in mesh.material_parts.iter().enumerate().filter(|(_, p)| p.num_triangles > 0) {
        ctx.check_time("triangulating FBX meshes")?;
        // ufbx counted the part's triangles: its vertices are at most their corners.
        let indices = part.num_triangles.saturating_mul(3);
        let vertices = indices.min(corners);
        ctx.reserve(
            (vertices as u64).saturating_mul(VERTEX_BYTES).saturating_add((indices as u64).saturating_mul(4)),
            || format!("mesh '{name}': vertices"),
        )?;
        let mut builder = PartBuilder::new(mesh, vertices, indices);
        for face in part.face_indices.iter().filter_map(|&f| mesh.faces.get(f as usize).copied()) {
            let needed = (face.num_indices as usize).saturating_sub(2).saturating_mul(3);
            if face.num_indices < 3 || needed > triangle.len() {
                continue;
            }
            let count = ufbx::triangulate_face(&mut triangle, mesh, face) as usize;
            for &corner in triangle.iter().take(count.saturating_mul(3).min(needed)) {
                builder.corner(corner, &mut vertex_of);
            }
        }
        for corner in builder.corners.iter() {
            if let Some(v) = vertex_of.get_mut(*corner as usize) {
                *v = u32::MAX;
            }
        }
        let Some(raw) = builder.finish() else { continue };
        ctx.reserve(geometry::completion_bytes(geometry::Shape::of(&raw)), || {
            format!("mesh '{name}': normals and tangents")
        })?;
        let prim = geometry::complete(raw, repairs).map_err(|e| ctx.malformed(format!("mesh '{name}': {e}")))?;
        prims.push(prim);
        slots.push(slot);
    }
    Ok((prims, slots))
}

/// The vertices of one material part, one per distinct polygon corner.
struct PartBuilder<'a> {
    mesh: &'a ufbx::Mesh,
    uv1: Option<&'a ufbx::VertexVec2>,
    corners: Vec<u32>,
    raw: RawPrimitive,
}

impl<'a> PartBuilder<'a> {
    /// A builder with room for `vertices` vertices and `indices` indices (reserved by the caller).
    fn new(mesh: &'a ufbx::Mesh, vertices: usize, indices: usize) -> Self {
        let uv1 = mesh.uv_sets.get(1).map(|set| &set.vertex_uv).filter(|uv| uv.exists);
        let raw = RawPrimitive {
            positions: Vec::with_capacity(vertices),
            normals: room(mesh.vertex_normal.exists, vertices),
            tangents: None,
            uv0: room(mesh.vertex_uv.exists, vertices),
            uv1: room(uv1.is_some(), vertices),
            colors: room(mesh.vertex_color.exists, vertices),
            indices: Vec::with_capacity(indices),
            tangent_uv_set: 0,
            topology: renderer::Topology::Triangles,
        };
        Self { mesh, uv1, corners: Vec::with_capacity(vertices), raw }
    }

    /// Adds the triangle corner `corner`, reusing its vertex when the part already has it.
    fn corner(&mut self, corner: u32, vertex_of: &mut [u32]) {
        let Some(slot) = vertex_of.get_mut(corner as usize) else { return };
        if *slot == u32::MAX {
            let Some(position) = vec3_at(&self.mesh.vertex_position, corner) else { return };
            *slot = u32::try_from(self.raw.positions.len()).unwrap_or(u32::MAX);
            self.corners.push(corner);
            self.raw.positions.push(position);
            if let Some(normals) = &mut self.raw.normals {
                normals.push(vec3_at(&self.mesh.vertex_normal, corner).unwrap_or(Vec3::Z));
            }
            // FBX's v runs up the image, glTF's (and the renderer's) down.
            let flip = |uv: Vec2| Vec2::new(uv.x, 1.0 - uv.y);
            if let Some(uv0) = &mut self.raw.uv0 {
                uv0.push(vec2_at(&self.mesh.vertex_uv, corner).map_or(Vec2::ZERO, flip));
            }
            if let (Some(uv1), Some(attr)) = (&mut self.raw.uv1, self.uv1) {
                uv1.push(vec2_at(attr, corner).map_or(Vec2::ZERO, flip));
            }
            if let Some(colors) = &mut self.raw.colors {
                colors.push(vec4_at(&self.mesh.vertex_color, corner).unwrap_or(Vec4::ONE));
            }
        }
        self.raw.indices.push(*slot);
    }

    fn finish(mut self) -> Option<RawPrimitive> {
        let whole = self.raw.indices.len() - self.raw.indices.len() % 3;
        self.raw.indices.truncate(whole);
        (!self.raw.indices.is_empty()).then_some(self.raw)
    }
}

/// An empty attribute array with room for `n` values where the mesh has the attribute.
fn room<T>(exists: bool, n: usize) -> Option<Vec<T>> {
    exists.then(|| Vec::with_capacity(n))
}

/// An attribute's value at a polygon corner (`None` where ufbx has none or it is not finite).
fn value_index(indices: &ufbx::List<u32>, corner: u32) -> Option<usize> {
    indices.get(corner as usize).map(|&i| i as usize)
}

#[allow(clippy::cast_possible_truncation, reason = "FBX reals are f64; the renderer stores f32")]
fn vec2_at(attr: &ufbx::VertexVec2, corner: u32) -> Option<Vec2> {
    let v = attr.values.get(value_index(&attr.indices, corner)?)?;
    Some(Vec2::new(v.x as f32, v.y as f32)).filter(|v| v.is_finite())
}

#[allow(clippy::cast_possible_truncation, reason = "FBX reals are f64; the renderer stores f32")]
fn vec3_at(attr: &ufbx::VertexVec3, corner: u32) -> Option<Vec3> {
    let v = attr.values.get(value_index(&attr.indices, corner)?)?;
    Some(Vec3::new(v.x as f32, v.y as f32, v.z as f32)).filter(|v| v.is_finite())
}

#[allow(clippy::cast_possible_truncation, reason = "FBX reals are f64; the renderer stores f32")]
fn vec4_at(attr: &ufbx::VertexVec4, corner: u32) -> Option<Vec4> {
    let v = attr.values.get(value_index(&attr.indices, corner)?)?;
    Some(Vec4::new(v.x as f32, v.y as f32, v.z as f32, v.w as f32)).filter(|v| v.is_finite())
}

/// The node tree under ufbx's root, parents before children. The root itself (ufbx's, not
/// the file's) is left out unless it moves or draws something: the importing side puts the
/// nodes under a root of its own, named after the file.
fn import_nodes(scene: &ufbx::Scene, mesh_parts: &MeshParts) -> Vec<ImportedNode> {
    let mut nodes = Vec::with_capacity(scene.nodes.len());
    let root: &ufbx::Node = &scene.root_node;
    let keep_root = root.mesh.is_some() || trs(&root.local_transform) != (Vec3::ZERO, Quat::IDENTITY, Vec3::ONE);
    let mut stack: Vec<(&ufbx::Node, Option<usize>)> = if keep_root {
        vec![(root, None)]
    } else {
        root.children.as_ref().iter().rev().map(|c| (&**c, None)).collect()
    };
    // ufbx's nodes form a tree; the bound only guards against a broken one.
    while let Some((node, parent)) = stack.pop().filter(|_| nodes.len() <= scene.nodes.len()) {
        let name: &str = &node.element.name;
        let name = if name.is_empty() { format!("node {}", node.element.typed_id) } else { name.to_owned() };
        let mut out = ImportedNode::named(name);
        out.parent = parent;
        (out.translation, out.rotation, out.scale) = trs(&node.local_transform);
        if let Some(mesh) = &node.mesh
            && let Some(Some((index, slots))) = mesh_parts.get(mesh.element.typed_id as usize)
        {
            out.mesh = Some(*index);
            // A node's materials are its own (one per slot), the mesh's where it lists none.
            let list = if node.materials.is_empty() { &mesh.materials } else { &node.materials };
            out.materials = slots
                .iter()
                .map(|&slot| list.as_ref().get(slot).map(|m| m.element.typed_id as usize))
                .map(|m| m.filter(|&m| m < scene.materials.len()))
                .collect();
        }
        let index = nodes.len();
        nodes.push(out);
        for child in node.children.as_ref().iter().rev() {
            stack.push((child, Some(index)));
        }
    }
    nodes
}

/// A ufbx transform as finite f32 TRS (identity parts where the file's are not finite).
#[allow(clippy::cast_possible_truncation, reason = "FBX reals are f64; the renderer stores f32")]
fn trs(t: &ufbx::Transform) -> (Vec3, Quat, Vec3) {
    let translation = Vec3::new(t.translation.x as f32, t.translation.y as f32, t.translation.z as f32);
    let rotation = Quat::from_xyzw(t.rotation.x as f32, t.rotation.y as f32, t.rotation.z as f32, t.rotation.w as f32);
    let scale = Vec3::new(t.scale.x as f32, t.scale.y as f32, t.scale.z as f32);
    let rotation =
        if rotation.is_finite() && rotation.length_squared() > 1e-12 { rotation.normalize() } else { Quat::IDENTITY };
    (
        if translation.is_finite() { translation } else { Vec3::ZERO },
        rotation,
        if scale.is_finite() { scale } else { Vec3::ONE },
    )
}
