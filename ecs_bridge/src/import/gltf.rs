//! glTF 2.0 import (.gltf and .glb): container parsing, extensions, buffers and meshes.
//!
//! The `gltf` crate is used for its JSON types only; GLB chunks (glb.rs), buffers and images
//! are loaded by this importer with limits, and every index from the file is looked up with `get`.

use std::sync::Arc;
use std::time::Instant;

use glam::{Vec2, Vec3, Vec4};
use gltf::json;
use json::accessor::Type;
use json::mesh::{Mode, Semantic};
use json::validation::Checked;
use rayon::prelude::*;
use renderer::Topology;

use super::geometry::{self, RawPrimitive, Repairs};
use super::gltf_meshopt::{self, DecodedView};
use super::gltf_variants::{self, SectionMaterials};
use super::{Ctx, ImportError, ImportStats, ImportedScene, glb, gltf_draco, gltf_material, gltf_scene, uri};

/// Extensions this importer implements (or, for quantization, reads without special handling).
const SUPPORTED_EXTENSIONS: &[&str] = &[
    "KHR_lights_punctual",
    "KHR_materials_emissive_strength",
    gltf_material::UNLIT_EXTENSION,
    "KHR_texture_transform",
    "KHR_mesh_quantization",
    super::gltf_instancing::EXTENSION,
    super::gltf_specgloss::EXTENSION,
    gltf_variants::EXTENSION,
    gltf_meshopt::EXTENSION,
    gltf_material::WEBP_EXTENSION,
    super::gltf_material_layers::IOR,
    super::gltf_material_layers::SPECULAR,
    super::gltf_material_layers::CLEARCOAT,
    super::gltf_material_layers::SHEEN,
    gltf_material::BASISU_EXTENSION,
    gltf_draco::EXTENSION,
];

/// A parsed document with its buffers loaded and its compressed buffer views decoded.
pub(super) struct Doc<'a> {
    pub ctx: &'a Ctx<'a>,
    pub root: &'a json::Root,
    pub buffers: Vec<Buffer<'a>>,
    /// Per buffer view, its decoded bytes where it is EXT_meshopt_compression-compressed.
    pub decoded_views: Vec<Option<DecodedView>>,
}

/// One glTF buffer's bytes, cut to its declared `byteLength`.
pub(super) enum Buffer<'a> {
    /// Not read: no mesh or image uses it.
    Unused,
    /// The GLB's binary chunk.
    Blob(&'a [u8]),
    /// A file or `data:` URI; buffers naming the same file share one copy.
    Loaded(Arc<Vec<u8>>, usize),
}

impl Buffer<'_> {
    pub fn bytes(&self) -> &[u8] {
        match self {
            Self::Unused => &[],
            Self::Blob(bytes) => bytes,
            Self::Loaded(bytes, len) => bytes.get(..*len).unwrap_or(bytes),
        }
    }
}

pub(super) fn import(ctx: &Ctx, bytes: &[u8]) -> Result<ImportedScene, ImportError> {
    let (json_bytes, blob) = glb::split_container(ctx, bytes)?;
    let root = parse_json(ctx, json_bytes)?;
    check_version_and_extensions(ctx, &root)?;
    ctx.check_time("parsing")?;
    let mut stats = ImportStats::default();
    let started = Instant::now();
    let views = used_views(&root);
    let buffers = load_buffers(ctx, &root, &views, blob)?;
    ctx.check_time("loading buffers")?;
    let decoded_views = gltf_meshopt::decode_views(ctx, &root, &views, &buffers)?;
    stats.buffer_load_time = started.elapsed();
    let doc = Doc { ctx, root: &root, buffers, decoded_views };
    ctx.check_time("decoding compressed buffer views")?;

    let started = Instant::now();
    let (meshes, mesh_map) = import_meshes(&doc)?;
    stats.geometry_time = started.elapsed();
    ctx.check_time("reading meshes")?;
    let (mut materials, textures) = gltf_material::import_materials(&doc, &mut stats)?;
    ctx.check_time("decoding images")?;
    let mut mesh_map = mesh_map;
    default_material_for_unassigned(&mut materials, &mut mesh_map);
    let nodes = gltf_scene::import_nodes(&doc, &mesh_map)?;
    Ok(ImportedScene {
        source: ctx.path.to_owned(),
        meshes,
        textures,
        materials,
        nodes,
        variants: gltf_variants::names(&doc),
        warnings: Vec::new(),
        stats,
        files_read: Vec::new(),
    })
}

/// Primitives without a material get glTF's default material (base colour 1, metallic 1,
/// roughness 1), which is not the renderer's default.
fn default_material_for_unassigned(materials: &mut Vec<super::ImportedMaterial>, mesh_map: &mut MeshMap) {
    let sections = mesh_map.iter_mut().flatten().flat_map(|(_, m)| m.slots_mut());
    let mut unassigned = sections.filter(|m| m.is_none()).peekable();
    if unassigned.peek().is_none() {
        return;
    }
    let index = materials.len();
    unassigned.for_each(|m| *m = Some(index));
    materials.push(super::ImportedMaterial {
        desc: renderer::MaterialDesc {
            label: "glTF default".into(),
            metallic: 1.0,
            roughness: 1.0,
            ..renderer::MaterialDesc::default()
        },
        base_color_texture: None,
        metallic_roughness_texture: None,
        normal_texture: None,
        occlusion_texture: None,
        emissive_texture: None,
        layer_textures: [None; 7],
    });
}

fn parse_json(ctx: &Ctx, bytes: &[u8]) -> Result<json::Root, ImportError> {
    let bytes = match bytes.strip_prefix(b"\xEF\xBB\xBF") {
        Some(rest) => {
            ctx.warn("the JSON starts with a byte order mark, which glTF does not allow; it is skipped");
            rest
        }
        None => bytes,
    };
    let first_error = match json::Root::from_slice(bytes) {
        Ok(root) => return Ok(root),
        Err(e) => e,
    };
    // Animations and skins are not imported: if only they fail to parse, drop them and go on.
    let strict = |e: &json::Error| ctx.malformed(format!("invalid glTF JSON: {e}"));
    let Ok(json::Value::Object(mut object)) = json::deserialize::from_slice::<json::Value>(bytes) else {
        return Err(strict(&first_error));
    };
    let animations = object.remove("animations");
    let skins = object.remove("skins");
    match json::deserialize::from_value::<json::Root>(json::Value::Object(object)) {
        Ok(root) if animations.is_some() || skins.is_some() => {
            ctx.warn(format!("animations and skins could not be read and are ignored ({first_error})"));
            Ok(root)
        }
        _ => Err(strict(&first_error)),
    }
}

fn check_version_and_extensions(ctx: &Ctx, root: &json::Root) -> Result<(), ImportError> {
    let version = &root.asset.version;
    if !version.starts_with("2.") {
        return Err(ctx.malformed(format!("glTF version '{version}' is not supported (only 2.x)")));
    }
    if let Some(min) = root.asset.min_version.as_ref().filter(|m| !m.starts_with("2.")) {
        return Err(ctx.malformed(format!("glTF minVersion '{min}' is not supported")));
    }
    if let Some(extension) = root.extensions_required.iter().find(|e| !SUPPORTED_EXTENSIONS.contains(&e.as_str())) {
        return Err(ImportError::UnsupportedExtension { path: ctx.path.to_owned(), extension: extension.clone() });
    }
    for extension in &root.extensions_used {
        if !SUPPORTED_EXTENSIONS.contains(&extension.as_str()) {
            ctx.warn(format!("glTF extension {extension} is not supported; it is ignored"));
        }
    }
    Ok(())
}

/// The buffer views this importer reads: those of mesh accessors (sparse ones included) and
/// images. Others (animation, skin data) are never loaded or decoded.
fn used_views(root: &json::Root) -> Vec<usize> {
    let mut views = Vec::new();
    for prim in root.meshes.iter().flat_map(|m| &m.primitives) {
        views.extend(gltf_draco::buffer_view(prim));
        let accessors = prim.attributes.values().chain(&prim.indices);
        for accessor in accessors.filter_map(|a| root.accessors.get(a.value())) {
            views.extend(accessor.buffer_view.map(|v| v.value()));
            if let Some(sparse) = &accessor.sparse {
                views.extend([sparse.indices.buffer_view.value(), sparse.values.buffer_view.value()]);
            }
        }
    }
    let instancing =
        root.nodes.iter().flat_map(|n| super::gltf_instancing::attribute_accessors(n).filter_map(|(_, a)| a));
    for accessor in instancing.filter_map(|a| root.accessors.get(a)) {
        views.extend(accessor.buffer_view.map(|v| v.value()));
        if let Some(sparse) = &accessor.sparse {
            views.extend([sparse.indices.buffer_view.value(), sparse.values.buffer_view.value()]);
        }
    }
    views.extend(root.images.iter().filter_map(|i| i.buffer_view.map(|v| v.value())));
    views.sort_unstable();
    views.dedup();
    views
}

/// Which buffers hold the data of `views`. A view compressed with EXT_meshopt_compression
/// reads the extension's buffer; its own `buffer` is a fallback that need not exist.
fn used_buffers(root: &json::Root, views: &[usize]) -> Vec<bool> {
    let mut used = vec![false; root.buffers.len()];
    for view in views.iter().filter_map(|&v| root.buffer_views.get(v)) {
        let buffer = gltf_meshopt::source_buffer(view).unwrap_or(Some(view.buffer.value()));
        if let Some(slot) = buffer.and_then(|b| used.get_mut(b)) {
            *slot = true;
        }
    }
    used
}

fn load_buffers<'a>(
    ctx: &Ctx,
    root: &json::Root,
    views: &[usize],
    blob: Option<&'a [u8]>,
) -> Result<Vec<Buffer<'a>>, ImportError> {
    let used = used_buffers(root, views);
    let mut buffers = Vec::with_capacity(root.buffers.len());
    for (index, buffer) in root.buffers.iter().enumerate() {
        if !used.get(index).copied().unwrap_or(false) {
            buffers.push(Buffer::Unused);
            continue;
        }
        let declared = buffer.byte_length.0;
        let (available, data) = match &buffer.uri {
            Some(uri) => {
                let bytes = uri::load_gltf_uri(ctx, uri, &format!("buffer {index}"))?;
                let declared = usize::try_from(declared).unwrap_or(usize::MAX);
                (bytes.len(), Buffer::Loaded(Arc::clone(&bytes), declared))
            }
            None if index == 0 => {
                let blob =
                    blob.ok_or_else(|| ctx.malformed("buffer 0 has no uri and the file has no GLB binary chunk"))?;
                let declared = usize::try_from(declared).unwrap_or(usize::MAX);
                (blob.len(), Buffer::Blob(blob.get(..declared).unwrap_or(blob)))
            }
            None => {
                return Err(ctx.malformed(format!("buffer {index} has no uri (only buffer 0 may use the GLB chunk)")));
            }
        };
        if (available as u64) < declared {
            return Err(
                ctx.malformed(format!("buffer {index} declares {declared} bytes but its data holds {available}"))
            );
        }
        buffers.push(data);
        ctx.check_time("loading buffers")?;
    }
    Ok(buffers)
}

/// Imported meshes, plus for each glTF mesh its index among them and its section materials.
pub(super) type MeshMap = Vec<Option<(usize, SectionMaterials)>>;

fn import_meshes(doc: &Doc) -> Result<(Vec<renderer::MeshData>, MeshMap), ImportError> {
    let ctx = doc.ctx;
    // Reject oversized files before reading any vertex data.
    let mut total_vertices: u64 = 0;
    for mesh in &doc.root.meshes {
        for prim in &mesh.primitives {
            if let Some(position) = prim.attributes.get(&Checked::Valid(Semantic::Positions)) {
                total_vertices = total_vertices.saturating_add(doc.accessor_count(position.value())?);
            }
        }
    }
    if total_vertices > ctx.limits.max_total_vertices {
        return Err(ctx.limit(format!(
            "the meshes declare {total_vertices} vertices, the limit is {}",
            ctx.limits.max_total_vertices
        )));
    }
    // What reading every primitive will reserve (below, piece by piece) must fit the budget
    // as a whole: a file that declares too much fails here, before any of it is allocated.
    let planned = doc.root.meshes.iter().flat_map(|m| &m.primitives).map(|p| planned_bytes(doc, p));
    let planned = planned.fold(0_u64, u64::saturating_add);
    ctx.check_fits(planned, || match doc.root.meshes.len() {
        1 => "the vertex and index data of the mesh".to_owned(),
        n => format!("the vertex and index data of {n} meshes"),
    })?;
    let results: Vec<_> =
        doc.root.meshes.par_iter().enumerate().map(|(index, mesh)| import_mesh(doc, index, mesh)).collect();
    let mut meshes = Vec::new();
    let mut map = Vec::with_capacity(results.len());
    for result in results {
        match result? {
            Some((mesh, materials)) => {
                map.push(Some((meshes.len(), materials)));
                meshes.push(mesh);
            }
            None => map.push(None),
        }
    }
    Ok((meshes, map))
}

/// The bytes reading `prim` reserves, from its accessors' declared counts (read twice:
/// decoded, then copied into vectors), its indices and the normals and tangents made for it.
fn planned_bytes(doc: &Doc, prim: &json::mesh::Primitive) -> u64 {
    let attribute = |semantic: Semantic| prim.attributes.get(&Checked::Valid(semantic)).map(json::Index::value);
    let Some(position) = attribute(Semantic::Positions) else { return 0 };
    let declared = |accessor: usize| -> (u64, u64) {
        let Some(a) = doc.root.accessors.get(accessor) else { return (0, 0) };
        let components = match a.type_ {
            Checked::Valid(ty) => ty.multiplicity() as u64,
            Checked::Invalid => 0,
        };
        (a.count.0, a.count.0.saturating_mul(components).saturating_mul(4))
    };
    let (vertices, _) = declared(position);
    let read = [
        Semantic::Positions,
        Semantic::Normals,
        Semantic::Tangents,
        Semantic::TexCoords(0),
        Semantic::TexCoords(1),
        Semantic::Colors(0),
    ];
    let attributes =
        read.into_iter().filter_map(attribute).map(|a| declared(a).1.saturating_mul(2)).fold(0, u64::saturating_add);
    let read_indices = prim.indices.map_or(vertices, |a| declared(a.value()).0);
    // Strips and fans become lists of up to three indices per index read, line strips and
    // loops lists of up to two.
    let expansion = match prim.mode {
        Checked::Valid(Mode::TriangleStrip | Mode::TriangleFan) => 3,
        Checked::Valid(Mode::LineStrip | Mode::LineLoop) => 2,
        _ => 1,
    };
    let strip = expansion > 1;
    let indices = read_indices.saturating_mul(expansion);
    let index_bytes = read_indices.saturating_add(if strip { indices } else { 0 }).saturating_mul(4);
    let shape = geometry::Shape {
        vertices,
        indices,
        normals: attribute(Semantic::Normals).is_some(),
        tangents: attribute(Semantic::Tangents).is_some(),
        uv: attribute(Semantic::TexCoords(0)).is_some(),
        uv1: attribute(Semantic::TexCoords(1)).is_some(),
        colors: attribute(Semantic::Colors(0)).is_some(),
        topology: topology_of(prim.mode),
    };
    attributes.saturating_add(index_bytes).saturating_add(geometry::completion_bytes(shape))
}

/// A mesh and the materials of its sections.
type MeshWithMaterials = (renderer::MeshData, SectionMaterials);

fn import_mesh(doc: &Doc, index: usize, mesh: &json::Mesh) -> Result<Option<MeshWithMaterials>, ImportError> {
    let ctx = doc.ctx;
    let label = mesh.name.clone().unwrap_or_else(|| format!("mesh {index}"));
    let mut prims = Vec::new();
    let mut materials = Vec::new();
    let mut variant_materials = Vec::new();
    let variant_count = gltf_variants::names(doc).len();
    let mut repairs = Repairs::default();
    for (p, prim) in mesh.primitives.iter().enumerate() {
        ctx.check_time("reading meshes")?;
        let what = format!("mesh {index} primitive {p}");
        let tangent_uv_set = prim.material.map_or(0, |m| normal_map_uv_set(doc, m.value()));
        let Some(raw) = read_primitive(doc, prim, &what, tangent_uv_set)? else {
            continue;
        };
        let material = match prim.material {
            Some(m) if m.value() < doc.root.materials.len() => Some(m.value()),
            Some(m) => {
                return Err(ctx.malformed(format!("{what} uses material {} which does not exist", m.value())));
            }
            None => None,
        };
        ctx.reserve(geometry::completion_bytes(geometry::Shape::of(&raw)), || format!("{what}: normals and tangents"))?;
        let done = geometry::complete(raw, &mut repairs).map_err(|e| ctx.malformed(format!("{what}: {e}")))?;
        prims.push(done);
        variant_materials.push(gltf_variants::primitive_materials(doc, prim, material, variant_count, &what)?);
        materials.push(material);
    }
    if repairs.flat_normals {
        ctx.warn("some primitives have no normals; flat normals were computed");
    }
    if repairs.tangents_without_uvs {
        ctx.warn("some primitives have neither tangents nor texture coordinates; tangents were made up");
    }
    if mesh.primitives.iter().any(|p| p.targets.as_ref().is_some_and(|t| !t.is_empty())) {
        ctx.warn("morph targets are not supported; the base shape is imported");
    }
    ctx.reserve(geometry::merge_bytes(&prims), || format!("merging the primitives of mesh {index}"))?;
    let merged = geometry::merge(label, prims).map_err(|e| ctx.malformed(e))?;
    let variants = gltf_variants::by_variant(&materials, &variant_materials, variant_count);
    Ok(merged.map(|m| (m, SectionMaterials { base: materials, variants })))
}

/// The UV set a material's normal map reads (its `KHR_texture_transform` override included):
/// generated tangents follow it. Set 0 for a material without a normal map.
fn normal_map_uv_set(doc: &Doc, material: usize) -> u32 {
    let Some(t) = doc.root.materials.get(material).and_then(|m| m.normal_texture.as_ref()) else { return 0 };
    gltf_material::normal_transform(t).and_then(|(_, set)| set).unwrap_or(t.tex_coord)
}

fn read_primitive(
    doc: &Doc,
    prim: &json::mesh::Primitive,
    what: &str,
    tangent_uv_set: u32,
) -> Result<Option<RawPrimitive>, ImportError> {
    let ctx = doc.ctx;
    let mode = match prim.mode {
        Checked::Valid(mode) => mode,
        Checked::Invalid => return Err(ctx.malformed(format!("{what} has an invalid mode"))),
    };
    let attribute = |semantic: Semantic| prim.attributes.get(&Checked::Valid(semantic)).map(json::Index::value);
    let Some(position) = attribute(Semantic::Positions) else {
        ctx.warn("primitives without POSITION are skipped");
        return Ok(None);
    };
    if prim.attributes.keys().any(|k| matches!(k, Checked::Valid(Semantic::Joints(_) | Semantic::Weights(_)))) {
        ctx.warn("skinning is not supported; skinned meshes are imported in their bind pose");
    }
    // Every attribute read must match POSITION's count: checked before any data is read.
    let vertex_count = doc.accessor_count(position)?;
    let semantics =
        [Semantic::Normals, Semantic::Tangents, Semantic::TexCoords(0), Semantic::TexCoords(1), Semantic::Colors(0)];
    for (semantic, accessor) in semantics.into_iter().filter_map(|s| Some((s.clone(), attribute(s)?))) {
        let count = doc.accessor_count(accessor)?;
        if count != vertex_count {
            return Err(ctx.malformed(format!(
                "{what}: {semantic:?} accessor {accessor} has {count} elements for {vertex_count} positions"
            )));
        }
    }
    // A KHR_draco_mesh_compression primitive's attributes and indices come from its stream.
    let draco = gltf_draco::decode(doc, prim, what)?;
    // Each attribute's values are copied once more into vectors: reserved with them.
    let floats = |accessor: usize, name: &str, types: &[Type]| -> Result<(usize, Vec<f32>), ImportError> {
        let what = format!("{what} {name}");
        let (components, flat) = match draco.as_ref().and_then(|d| d.floats(accessor)) {
            Some((components, flat)) => {
                let count = usize::try_from(vertex_count).unwrap_or(usize::MAX);
                if !types.iter().any(|t| t.multiplicity() == components) || flat.len() != count * components {
                    return Err(ctx.malformed(format!(
                        "{what}: the Draco stream holds {} values of {components} components for {count} vertices",
                        flat.len() / components.max(1)
                    )));
                }
                (components, flat)
            }
            None => doc.read_floats(accessor, &what, types)?,
        };
        ctx.reserve_array::<f32>(flat.len(), || what.clone())?;
        Ok((components, flat))
    };
    let positions = vec3s(floats(position, "POSITION", &[Type::Vec3])?.1);
    let normals = match attribute(Semantic::Normals) {
        Some(a) => Some(vec3s(floats(a, "NORMAL", &[Type::Vec3])?.1)),
        None => None,
    };
    let tangents = match attribute(Semantic::Tangents) {
        Some(a) => Some(vec4s(floats(a, "TANGENT", &[Type::Vec4])?.1)),
        None => None,
    };
    let uv_set = |set: u32| match attribute(Semantic::TexCoords(set)) {
        Some(a) => Ok(Some(vec2s(floats(a, &format!("TEXCOORD_{set}"), &[Type::Vec2])?.1))),
        None => Ok::<_, ImportError>(None),
    };
    let (uv0, uv1) = (uv_set(0)?, uv_set(1)?);
    let colors = match attribute(Semantic::Colors(0)) {
        Some(a) => match floats(a, "COLOR_0", &[Type::Vec3, Type::Vec4])? {
            (3, v) => {
                ctx.reserve_array::<f32>(v.len() / 3, || format!("{what} COLOR_0"))?;
                Some(vec3s(v).into_iter().map(|c| c.extend(1.0)).collect())
            }
            (_, v) => Some(vec4s(v)),
        },
        None => None,
    };
    let indices = match prim.indices {
        _ if draco.is_some() => draco.map(|d| d.indices).unwrap_or_default(),
        Some(a) => doc.read_indices(a.value(), &format!("{what} indices"))?,
        None => {
            let n = u32::try_from(positions.len()).map_err(|_| ctx.limit(format!("{what} has too many vertices")))?;
            ctx.reserve_array::<u32>(positions.len(), || format!("{what} indices"))?;
            (0..n).collect()
        }
    };
    if matches!(mode, Mode::TriangleStrip | Mode::TriangleFan) {
        ctx.reserve_array::<u32>(indices.len().saturating_mul(3), || format!("{what} triangulated indices"))?;
    }
    if matches!(mode, Mode::LineStrip | Mode::LineLoop) {
        ctx.reserve_array::<u32>(indices.len().saturating_mul(2), || format!("{what} line list indices"))?;
    }
    let mut indices = match mode {
        Mode::TriangleStrip => geometry::strip_to_list(&indices),
        Mode::TriangleFan => geometry::fan_to_list(&indices),
        Mode::LineStrip => geometry::line_strip_to_list(&indices),
        Mode::LineLoop => geometry::line_loop_to_list(&indices),
        _ => indices,
    };
    let topology = topology_of(prim.mode);
    let per = topology.indices_per_primitive() as usize;
    if !indices.len().is_multiple_of(per) {
        ctx.warn(match topology {
            Topology::Lines => "some line lists have an odd index count; the last index is dropped",
            _ => "some triangle lists have an index count that is not a multiple of 3; the rest is dropped",
        });
        indices.truncate(indices.len() - indices.len() % per);
    }
    if indices.is_empty() || positions.is_empty() {
        ctx.warn(match topology {
            Topology::Triangles => "primitives without triangles are skipped",
            Topology::Lines => "line primitives without a whole line are skipped",
            Topology::Points => "point primitives without points are skipped",
        });
        return Ok(None);
    }
    Ok(Some(RawPrimitive { positions, normals, tangents, uv0, uv1, colors, indices, tangent_uv_set, topology }))
}

/// The renderer topology a glTF mode draws as (strips, loops and fans become lists).
fn topology_of(mode: Checked<Mode>) -> Topology {
    match mode {
        Checked::Valid(Mode::Points) => Topology::Points,
        Checked::Valid(Mode::Lines | Mode::LineLoop | Mode::LineStrip) => Topology::Lines,
        _ => Topology::Triangles,
    }
}

fn vec2s(flat: Vec<f32>) -> Vec<Vec2> {
    flat.chunks_exact(2).map(Vec2::from_slice).collect()
}

fn vec3s(flat: Vec<f32>) -> Vec<Vec3> {
    flat.chunks_exact(3).map(Vec3::from_slice).collect()
}

fn vec4s(flat: Vec<f32>) -> Vec<Vec4> {
    flat.chunks_exact(4).map(Vec4::from_slice).collect()
}
