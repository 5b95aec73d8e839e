//! USD import (`.usda` text, `.usdc` binary, `.usdz` archive) through `openusd`, pure Rust.
//!
//! The model file is read (size-checked, from the budget) by the import first; `openusd` then
//! composes the stage itself, through a resolver that refuses every layer outside the model's
//! folder. Its allocations are not counted by the budget: what we build from it is.
//!
//! The composed prim tree becomes the node tree: every prim is a node, with its local
//! `xformOp`s (translate, scale, rotateX/Y/Z, rotateXYZ.., orient, transform; `!invert!`) as
//! its transform. Instances (`instanceable` prims) are expanded: their prototype's prims are
//! walked as their children, bounded by [`MAX_NODES`]. A `Mesh` prim's polygons are
//! triangulated as fans, one vertex per face corner; `normals` / `primvars:normals` and
//! `primvars:st` are read with vertex, varying, faceVarying, uniform or constant
//! interpolation (indexed primvars too); `leftHanded` meshes get their winding flipped. Stage
//! `upAxis` Z and `metersPerUnit` go into one root node named after the file.
//! `UsdPreviewSurface` materials are in `usd_material.rs`. GeomSubsets, subdivision,
//! animation, skinning, lights and cameras are not imported.

use std::f32::consts::FRAC_PI_2;
use std::path::{Path, PathBuf};

use glam::{Mat4, Quat, Vec2, Vec3};
use openusd::sdf::{self, Value};
use openusd::usd::{Prim, Stage};

use super::geometry::{self, RawPrimitive, Repairs};
use super::{Ctx, ImportError, ImportStats, ImportedNode, ImportedScene, usd_material};

/// Most nodes one import builds (instances expanded); past it the rest is left out.
const MAX_NODES: usize = 100_000;
/// Deepest prim nesting walked.
const MAX_DEPTH: usize = 256;
/// Bytes per imported vertex before completion: position, normal, UV, index.
const VERTEX_BYTES: u64 = 12 + 12 + 8 + 4;

pub(super) fn import(ctx: &Ctx, _bytes: &[u8]) -> Result<ImportedScene, ImportError> {
    let stage = open(ctx)?;
    ctx.check_time("composing the USD stage")?;
    let mut walk = Walk { ctx, stage: &stage, nodes: Vec::new(), meshes: Vec::new(), repairs: Repairs::default() };
    let root = walk.root_node();
    walk.nodes.push(root);
    let mut materials = usd_material::Materials::new(ctx, &stage);
    let children = stage.prim(sdf::Path::abs_root()).children().map_err(|e| usd_error(ctx, &e))?;
    walk.walk(children, 0, 0, &mut materials)?;
    if walk.meshes.is_empty() {
        ctx.warn("the file contains no triangles");
    }
    if walk.repairs.flat_normals {
        ctx.warn("some meshes have no normals; flat normals were computed");
    }
    let mut stats = ImportStats::default();
    let (materials, textures) = materials.finish(&mut stats);
    Ok(ImportedScene {
        source: ctx.path.to_owned(),
        meshes: walk.meshes,
        textures,
        materials,
        nodes: walk.nodes,
        variants: Vec::new(),
        warnings: Vec::new(),
        stats,
        files_read: Vec::new(),
    })
}

/// Opens and composes the stage, every layer confined to the model's folder; a panic in the
/// reader becomes an error.
fn open(ctx: &Ctx) -> Result<Stage, ImportError> {
    let path = ctx.path.to_str().ok_or_else(|| ctx.malformed("the USD reader needs a UTF-8 file path"))?;
    let resolver = ConfinedResolver { inner: openusd::ar::DefaultResolver::new(), base_dir: ctx.base_dir.clone() };
    let opened =
        std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| Stage::builder().resolver(resolver).open(path)))
            .map_err(|_| ctx.malformed("the USD reader (openusd) failed on this file"))?;
    opened.map_err(|e| ctx.malformed(format!("invalid USD file: {e:#}")))
}

pub(super) fn usd_error(ctx: &Ctx, error: &anyhow::Error) -> ImportError {
    ctx.malformed(format!("invalid USD data: {error:#}"))
}

/// The default file resolver, refusing assets outside the model's folder.
struct ConfinedResolver {
    inner: openusd::ar::DefaultResolver,
    base_dir: PathBuf,
}

impl ConfinedResolver {
    fn inside(&self, resolved: &Path) -> bool {
        // A path into a package (`a.usdz[b.usda]`) is checked by its package file.
        let text = resolved.to_string_lossy();
        let file = text.split('[').next().unwrap_or_default();
        Path::new(file).canonicalize().is_ok_and(|p| p.starts_with(&self.base_dir))
    }
}

impl openusd::ar::Resolver for ConfinedResolver {
    fn create_identifier(&self, asset_path: &str, anchor: Option<&openusd::ar::ResolvedPath>) -> String {
        self.inner.create_identifier(asset_path, anchor)
    }

    fn resolve(&self, asset_path: &str) -> Option<openusd::ar::ResolvedPath> {
        self.inner.resolve(asset_path).filter(|r| self.inside(r))
    }

    fn resolve_for_new_asset(&self, _asset_path: &str) -> Option<openusd::ar::ResolvedPath> {
        None
    }

    fn open_asset(&self, resolved: &openusd::ar::ResolvedPath) -> std::io::Result<Box<dyn openusd::ar::Asset>> {
        if !self.inside(resolved) {
            return Err(std::io::Error::new(std::io::ErrorKind::PermissionDenied, "outside the model's folder"));
        }
        self.inner.open_asset(resolved)
    }
}

/// The walk over the composed prims.
struct Walk<'a> {
    ctx: &'a Ctx<'a>,
    stage: &'a Stage,
    nodes: Vec<ImportedNode>,
    meshes: Vec<renderer::MeshData>,
    repairs: Repairs,
}

impl Walk<'_> {
    /// The stage root: Z-up turned to Y-up, stage units to metres.
    fn root_node(&self) -> ImportedNode {
        let name = self.ctx.path.file_stem().map_or_else(|| "USD stage".to_owned(), |s| s.to_string_lossy().into());
        let mut root = ImportedNode::named(name);
        let up = self.stage.stage_metadata("upAxis").ok().flatten().and_then(|v| text(&v));
        if up.as_deref() == Some("Z") {
            root.rotation = Quat::from_rotation_x(-FRAC_PI_2);
        }
        let meters = self.stage.stage_metadata("metersPerUnit").ok().flatten().and_then(|v| float(&v));
        if let Some(m) = meters.filter(|m| m.is_finite() && *m > 0.0) {
            root.scale = Vec3::splat(m as f32);
        }
        root
    }

    /// Adds `prims` (and their subtrees) under node `parent`, depth first.
    fn walk(
        &mut self,
        prims: Vec<Prim>,
        depth: usize,
        parent: usize,
        materials: &mut usd_material::Materials,
    ) -> Result<(), ImportError> {
        // Own stack of (prim, parent node, depth) rather than recursion.
        let mut stack: Vec<(Prim, usize, usize)> = prims.into_iter().rev().map(|p| (p, parent, depth)).collect();
        while let Some((prim, parent, depth)) = stack.pop() {
            self.ctx.check_time("walking the USD stage")?;
            if self.nodes.len() >= MAX_NODES || depth >= MAX_DEPTH {
                self.ctx.warn(format!("the stage has more than {MAX_NODES} prims or is nested deeper than {MAX_DEPTH}; the rest is left out"));
                continue;
            }
            let ty = prim.type_name().map_err(|e| usd_error(self.ctx, &e))?;
            let ty = ty.as_ref().map(|t| t.as_str().to_owned()).unwrap_or_default();
            if matches!(ty.as_str(), "Material" | "Shader" | "NodeGraph" | "GeomSubset" | "Scope")
                && !prim_has_children_of_interest(&prim)
            {
                continue;
            }
            if !prim.is_active().unwrap_or(true) {
                continue;
            }
            let name = prim.path().name().unwrap_or("prim").to_owned();
            let mut node = ImportedNode::named(name);
            node.parent = Some(parent);
            (node.translation, node.rotation, node.scale) = local_transform(self.ctx, &prim)?;
            if ty == "Mesh"
                && let Some(mesh) = self.mesh(&prim)?
            {
                node.mesh = Some(self.meshes.len());
                self.meshes.push(mesh);
                node.materials = vec![materials.bound(&prim)?];
            } else if !ty.is_empty() && !matches!(ty.as_str(), "Xform" | "Scope" | "Mesh") {
                self.ctx.warn(format!("prims of type {ty} are not imported (kept as empty nodes)"));
            }
            let index = self.nodes.len();
            self.nodes.push(node);
            let mut children = prim.children().map_err(|e| usd_error(self.ctx, &e))?;
            if children.is_empty()
                && prim.is_instance().unwrap_or(false)
                && let Ok(Some(prototype)) = prim.prototype()
            {
                children = self.stage.prim(prototype).children().map_err(|e| usd_error(self.ctx, &e))?;
            }
            for child in children.into_iter().rev() {
                stack.push((child, index, depth + 1));
            }
        }
        Ok(())
    }

    /// The prim's polygons as a one-section mesh; `None` without triangles.
    fn mesh(&mut self, prim: &Prim) -> Result<Option<renderer::MeshData>, ImportError> {
        let ctx = self.ctx;
        let label = prim.path().as_str().to_owned();
        let bad = |what: String| ctx.malformed(format!("mesh {label}: {what}"));
        let points = vec3s(prim, "points").map_err(|e| usd_error(ctx, &e))?.unwrap_or_default();
        let counts = ints(prim, "faceVertexCounts").map_err(|e| usd_error(ctx, &e))?.unwrap_or_default();
        let indices = ints(prim, "faceVertexIndices").map_err(|e| usd_error(ctx, &e))?.unwrap_or_default();
        let corners = indices.len();
        if corners as u64 > ctx.limits.max_total_vertices {
            return Err(ctx.limit(format!(
                "mesh {label} has {corners} face corners (vertices), the limit is {}",
                ctx.limits.max_total_vertices
            )));
        }
        ctx.reserve((corners as u64).saturating_mul(VERTEX_BYTES * 2), || format!("mesh {label}: vertices"))?;
        let normals = primvar3(prim, "normals").map_err(|e| usd_error(ctx, &e))?;
        let normals = match normals {
            Some(n) => Some(n),
            None => primvar3(prim, "primvars:normals").map_err(|e| usd_error(ctx, &e))?,
        };
        let st = primvar2(prim, "primvars:st").map_err(|e| usd_error(ctx, &e))?;
        let left_handed = prim
            .attribute("orientation")
            .get::<Value>()
            .ok()
            .flatten()
            .and_then(|v| text(&v))
            .is_some_and(|o| o == "leftHanded");
        let mut raw = RawPrimitive {
            positions: Vec::with_capacity(corners),
            normals: normals.as_ref().map(|_| Vec::with_capacity(corners)),
            tangents: None,
            uv0: st.as_ref().map(|_| Vec::with_capacity(corners)),
            uv1: None,
            colors: None,
            indices: Vec::with_capacity(corners.saturating_mul(3)),
            tangent_uv_set: 0,
            topology: renderer::Topology::Triangles,
        };
        let mut corner = 0usize;
        for (face, &count) in counts.iter().enumerate() {
            let count = usize::try_from(count).map_err(|_| bad(format!("face {face} has a negative corner count")))?;
            let end = corner.checked_add(count).filter(|&e| e <= corners);
            let Some(end) = end else {
                return Err(bad(format!(
                    "faceVertexCounts name {} corners or more, faceVertexIndices has {corners}",
                    corner + count
                )));
            };
            if count >= 3 {
                let first = u32::try_from(raw.positions.len()).map_err(|_| bad("too many corners".into()))?;
                for (c, &authored) in indices.iter().enumerate().take(end).skip(corner) {
                    let point_index = usize::try_from(authored).unwrap_or(usize::MAX);
                    let point = points
                        .get(point_index)
                        .copied()
                        .ok_or_else(|| bad(format!("face corner {c} names point {authored} of {}", points.len())))?;
                    raw.positions.push(point);
                    if let (Some(out), Some(n)) = (&mut raw.normals, &normals) {
                        out.push(n.at(point_index, face, c).unwrap_or(Vec3::Z));
                    }
                    if let (Some(out), Some(uv)) = (&mut raw.uv0, &st) {
                        // USD's v runs up the image, the renderer's down.
                        let uv = uv.at(point_index, face, c).unwrap_or(Vec2::ZERO);
                        out.push(Vec2::new(uv.x, 1.0 - uv.y));
                    }
                }
                for k in 1..(count as u32 - 1) {
                    let (b, c) = (first + k, first + k + 1);
                    if left_handed { raw.indices.extend([first, c, b]) } else { raw.indices.extend([first, b, c]) }
                }
            }
            corner = end;
        }
        if raw.indices.is_empty() {
            return Ok(None);
        }
        ctx.reserve(geometry::completion_bytes(geometry::Shape::of(&raw)), || {
            format!("mesh {label}: normals and tangents")
        })?;
        let prim = geometry::complete(raw, &mut self.repairs).map_err(bad)?;
        ctx.reserve(geometry::merge_bytes(std::slice::from_ref(&prim)), || format!("mesh {label}: merging"))?;
        geometry::merge(label, vec![prim]).map_err(|e| ctx.malformed(e))
    }
}

/// Whether a Material/Shader/Scope prim may hold geometry below it (Scopes may).
fn prim_has_children_of_interest(prim: &Prim) -> bool {
    prim.type_name().ok().flatten().is_some_and(|t| t.as_str() == "Scope")
}

/// How a primvar's values map onto the mesh.
#[derive(Clone, Copy, PartialEq)]
enum Interpolation {
    Constant,
    Uniform,
    Vertex,
    FaceVarying,
}

/// A primvar's values with their interpolation and optional indices.
pub(super) struct Primvar<T> {
    values: Vec<T>,
    indices: Option<Vec<i32>>,
    interpolation: Interpolation,
}

impl<T: Copy> Primvar<T> {
    /// The value at corner `corner` of face `face`, whose point is `point`.
    fn at(&self, point: usize, face: usize, corner: usize) -> Option<T> {
        let element = match self.interpolation {
            Interpolation::Constant => 0,
            Interpolation::Uniform => face,
            Interpolation::Vertex => point,
            Interpolation::FaceVarying => corner,
        };
        let element = match &self.indices {
            Some(indices) => usize::try_from(*indices.get(element)?).ok()?,
            None => element,
        };
        self.values.get(element).copied()
    }
}

fn interpolation(prim: &Prim, name: &str, default: Interpolation) -> Interpolation {
    let token = prim.attribute(name).get_metadata::<Value>("interpolation").ok().flatten().and_then(|v| text(&v));
    match token.as_deref() {
        Some("constant") => Interpolation::Constant,
        Some("uniform") => Interpolation::Uniform,
        Some("vertex" | "varying") => Interpolation::Vertex,
        Some("faceVarying") => Interpolation::FaceVarying,
        _ => default,
    }
}

fn primvar3(prim: &Prim, name: &str) -> anyhow::Result<Option<Primvar<Vec3>>> {
    let Some(values) = vec3s(prim, name)? else { return Ok(None) };
    let indices = ints(prim, &format!("{name}:indices"))?;
    // `normals` (not a primvar) defaults to vertex interpolation.
    Ok(Some(Primvar { values, indices, interpolation: interpolation(prim, name, Interpolation::Vertex) }))
}

fn primvar2(prim: &Prim, name: &str) -> anyhow::Result<Option<Primvar<Vec2>>> {
    let value = prim.attribute(name).get::<Value>()?;
    let values: Vec<Vec2> = match value {
        Some(Value::Vec2fVec(v)) => v.iter().map(|v| Vec2::new(v.x, v.y)).collect(),
        Some(Value::Vec2dVec(v)) => v.iter().map(|v| Vec2::new(v.x as f32, v.y as f32)).collect(),
        Some(Value::Vec2hVec(v)) => v.iter().map(|v| Vec2::new(v.x.to_f32(), v.y.to_f32())).collect(),
        _ => return Ok(None),
    };
    let indices = ints(prim, &format!("{name}:indices"))?;
    Ok(Some(Primvar { values, indices, interpolation: interpolation(prim, name, Interpolation::Vertex) }))
}

/// A float3 array attribute (float, double or half), non-finite values as zero.
fn vec3s(prim: &Prim, name: &str) -> anyhow::Result<Option<Vec<Vec3>>> {
    let finite = |v: Vec3| if v.is_finite() { v } else { Vec3::ZERO };
    Ok(match prim.attribute(name).get::<Value>()? {
        Some(Value::Vec3fVec(v)) => Some(v.iter().map(|v| finite(Vec3::new(v.x, v.y, v.z))).collect()),
        Some(Value::Vec3dVec(v)) => {
            Some(v.iter().map(|v| finite(Vec3::new(v.x as f32, v.y as f32, v.z as f32))).collect())
        }
        Some(Value::Vec3hVec(v)) => {
            Some(v.iter().map(|v| finite(Vec3::new(v.x.to_f32(), v.y.to_f32(), v.z.to_f32()))).collect())
        }
        _ => None,
    })
}

fn ints(prim: &Prim, name: &str) -> anyhow::Result<Option<Vec<i32>>> {
    Ok(match prim.attribute(name).get::<Value>()? {
        Some(Value::IntVec(v)) => Some(v),
        _ => None,
    })
}

/// A token or string value's text.
pub(super) fn text(value: &Value) -> Option<String> {
    match value {
        Value::Token(t) => Some(t.as_str().to_owned()),
        Value::String(s) => Some(s.clone()),
        _ => None,
    }
}

/// A scalar number.
pub(super) fn float(value: &Value) -> Option<f64> {
    match value {
        Value::Float(f) => Some(f64::from(*f)),
        Value::Double(d) => Some(*d),
        Value::Half(h) => Some(f64::from(h.to_f32())),
        Value::Int(i) => Some(f64::from(*i)),
        _ => None,
    }
}

/// A 3-vector value (float, double, half).
pub(super) fn vec3(value: &Value) -> Option<Vec3> {
    match value {
        Value::Vec3f(v) => Some(Vec3::new(v.x, v.y, v.z)),
        Value::Vec3d(v) => Some(Vec3::new(v.x as f32, v.y as f32, v.z as f32)),
        Value::Vec3h(v) => Some(Vec3::new(v.x.to_f32(), v.y.to_f32(), v.z.to_f32())),
        _ => None,
    }
}

/// The prim's local transform from its `xformOpOrder`, as finite TRS.
fn local_transform(ctx: &Ctx, prim: &Prim) -> Result<(Vec3, Quat, Vec3), ImportError> {
    let order = match prim.attribute("xformOpOrder").get::<Value>().map_err(|e| usd_error(ctx, &e))? {
        Some(Value::TokenVec(t)) => t.iter().map(|t| t.as_str().to_owned()).collect(),
        _ => Vec::new(),
    };
    let mut matrix = Mat4::IDENTITY;
    for op in order {
        if op == "!resetXformStack!" {
            ctx.warn("!resetXformStack! is not supported; the parent transform still applies");
            continue;
        }
        let (name, invert) = match op.strip_prefix("!invert!") {
            Some(name) => (name.to_owned(), true),
            None => (op, false),
        };
        let value = prim.attribute(name.as_str()).get::<Value>().map_err(|e| usd_error(ctx, &e))?;
        let Some(value) = value else { continue };
        let kind = name.strip_prefix("xformOp:").unwrap_or_default().split(':').next().unwrap_or_default();
        let m = op_matrix(kind, &value).unwrap_or_else(|| {
            ctx.warn(format!("xformOp {name} of prim {} is not understood; left out", prim.path().as_str()));
            Mat4::IDENTITY
        });
        matrix *= if invert { m.inverse() } else { m };
    }
    let (scale, rotation, translation) = matrix.to_scale_rotation_translation();
    let rotation =
        if rotation.is_finite() && rotation.length_squared() > 1e-12 { rotation.normalize() } else { Quat::IDENTITY };
    Ok((
        if translation.is_finite() { translation } else { Vec3::ZERO },
        rotation,
        if scale.is_finite() { scale } else { Vec3::ONE },
    ))
}

/// One xformOp as a column-vector matrix; rotations are in degrees.
fn op_matrix(kind: &str, value: &Value) -> Option<Mat4> {
    let angle = |v: &Value| float(v).map(|d| (d as f32).to_radians());
    let euler = |order: &str, v: Vec3| {
        let r = |axis: char| match axis {
            'X' => Quat::from_rotation_x(v.x.to_radians()),
            'Y' => Quat::from_rotation_y(v.y.to_radians()),
            _ => Quat::from_rotation_z(v.z.to_radians()),
        };
        // rotateXYZ applies X first: the matrix is Z * Y * X.
        let mut q = Quat::IDENTITY;
        for axis in order.chars() {
            q = r(axis) * q;
        }
        Mat4::from_quat(q)
    };
    Some(match kind {
        "translate" => Mat4::from_translation(vec3(value)?),
        "scale" => Mat4::from_scale(vec3(value).or_else(|| float(value).map(|s| Vec3::splat(s as f32)))?),
        "rotateX" => Mat4::from_rotation_x(angle(value)?),
        "rotateY" => Mat4::from_rotation_y(angle(value)?),
        "rotateZ" => Mat4::from_rotation_z(angle(value)?),
        "rotateXYZ" | "rotateXZY" | "rotateYXZ" | "rotateYZX" | "rotateZXY" | "rotateZYX" => {
            euler(kind.strip_prefix("rotate")?, vec3(value)?)
        }
        "orient" => {
            let q = match value {
                Value::Quatf(q) => Quat::from_xyzw(q.x, q.y, q.z, q.w),
                Value::Quatd(q) => Quat::from_xyzw(q.x as f32, q.y as f32, q.z as f32, q.w as f32),
                Value::Quath(q) => Quat::from_xyzw(q.x.to_f32(), q.y.to_f32(), q.z.to_f32(), q.w.to_f32()),
                _ => return None,
            };
            Mat4::from_quat(q.normalize())
        }
        "transform" => match value {
            // USD matrices are row-major for row vectors: read as columns, that is the same matrix.
            Value::Matrix4d(m) => Mat4::from_cols_array(&m.0.map(|x| x as f32)),
            _ => return None,
        },
        _ => return None,
    })
}
