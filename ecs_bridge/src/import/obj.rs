//! Wavefront OBJ + MTL import through `tobj`: triangulated, single-indexed, one mesh and one
//! node per object/group/material run under a root node named after the file.
//!
//! Material libraries and textures are read only from inside the model's folder.

use std::borrow::Cow;
use std::cell::RefCell;
use std::io::Cursor;
use std::path::Path;

use glam::{Vec2, Vec3, Vec4};
use renderer::{AlphaMode, ColorSpace, MaterialDesc, SamplerDesc, TextureData, UvTransform};

use super::geometry::{self, RawPrimitive, Repairs};
use super::images::{self, Encoded, EncodedBytes};
use super::{Ctx, ImportError, ImportStats, ImportedMaterial, ImportedNode, ImportedScene, ImportedTextureRef, uri};

/// Most bytes tobj allocates per byte of OBJ text (see [`import`]).
const OBJ_EXPANSION: u64 = 12;

pub(super) fn import(ctx: &Ctx, bytes: &[u8]) -> Result<ImportedScene, ImportError> {
    let options = tobj::LoadOptions { triangulate: true, single_index: true, ignore_points: true, ignore_lines: true };
    // An error that must end the import (time, memory budget) met inside tobj's callback.
    let fatal = RefCell::new(None);
    // tobj builds its arrays before anything here sees them; what it builds is bounded by the
    // text (an n-gon's extra vertex, two bytes, becomes a triangle: 12 bytes of indices and at
    // most 12 of vertex), so that bound is reserved first.
    ctx.reserve((bytes.len() as u64).saturating_mul(OBJ_EXPANSION), || "parsing the OBJ text".to_owned())?;
    // Last line of defence: a panic inside tobj is a clear error, not a crash.
    let loaded = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        tobj::load_obj_buf(&mut Cursor::new(bytes), &options, |p| load_mtl(ctx, p, &fatal))
    }))
    .map_err(|_| ctx.malformed("the OBJ reader (tobj) failed on this file"))?;
    if let Some(e) = fatal.into_inner() {
        return Err(e);
    }
    let (models, materials) = loaded.map_err(|e| ctx.malformed(format!("invalid OBJ: {e}")))?;
    ctx.check_time("parsing OBJ")?;
    // A failed library was already reported by `load_mtl`.
    let materials = materials.unwrap_or_default();

    let total_vertices: u64 = models.iter().map(|m| m.mesh.positions.len() as u64 / 3).sum();
    if total_vertices > ctx.limits.max_total_vertices {
        return Err(ctx
            .limit(format!("the file has {total_vertices} vertices, the limit is {}", ctx.limits.max_total_vertices)));
    }

    let stem = ctx.path.file_stem().map_or_else(|| "obj".to_owned(), |s| s.to_string_lossy().into_owned());
    let mut nodes = vec![ImportedNode::named(stem)];
    let mut meshes = Vec::new();
    let mut repairs = Repairs::default();
    for (index, model) in models.iter().enumerate() {
        ctx.check_time("building OBJ meshes")?;
        let name = if model.name.is_empty() { format!("object {index}") } else { model.name.clone() };
        ctx.reserve(copy_bytes(&model.mesh), || format!("object '{name}'"))?;
        let Some(raw) = raw_primitive(&model.mesh) else {
            continue;
        };
        ctx.reserve(geometry::completion_bytes(geometry::Shape::of(&raw)), || {
            format!("object '{name}': normals and tangents")
        })?;
        let prim = geometry::complete(raw, &mut repairs).map_err(|e| ctx.malformed(format!("object '{name}': {e}")))?;
        let Some(mesh) = geometry::merge(name.clone(), vec![prim]).map_err(|e| ctx.malformed(e))? else {
            continue;
        };
        let material = model.mesh.material_id.filter(|&m| m < materials.len());
        let mut node = ImportedNode::named(name);
        node.parent = Some(0);
        node.mesh = Some(meshes.len());
        node.materials = vec![material];
        nodes.push(node);
        meshes.push(mesh);
    }
    if meshes.is_empty() {
        ctx.warn("the file contains no triangles");
    }
    if repairs.flat_normals {
        ctx.warn("some objects have no normals; flat normals were computed");
    }
    let mut stats = ImportStats::default();
    let (materials, textures) = import_materials(ctx, &materials, &mut stats)?;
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

/// Loads a material library named by `mtllib`; names with spaces may also list several files.
/// A library that cannot be read is a warning; an error that ends the import goes to `fatal`.
fn load_mtl(ctx: &Ctx, reference: &Path, fatal: &RefCell<Option<ImportError>>) -> tobj::MTLLoadResult {
    let reference = reference.to_string_lossy();
    let whole = uri::resolve_local(ctx, &reference);
    let files: Vec<String> = match whole {
        Ok(_) => vec![reference.into_owned()],
        Err(_) => reference.split_whitespace().map(str::to_owned).collect(),
    };
    let mut materials = Vec::new();
    let mut names = std::collections::HashMap::new();
    for file in files {
        let loaded =
            uri::resolve_local(ctx, &file).and_then(|path| ctx.read_file(&path, &format!("material library '{file}'")));
        let bytes = match loaded {
            Ok(bytes) => bytes,
            Err(e) if e.is_skippable_texture_error() => {
                ctx.warn(e.message());
                continue;
            }
            Err(e) => {
                fatal.borrow_mut().get_or_insert(e);
                return Err(tobj::LoadError::OpenFileFailed);
            }
        };
        match tobj::load_mtl_buf(&mut Cursor::new(complete_colour_lines(&bytes))) {
            Ok((list, _)) => {
                for material in list {
                    names.insert(material.name.clone(), materials.len());
                    materials.push(material);
                }
            }
            Err(e) => ctx.warn(format!("material library '{file}' is invalid ({e}); it is ignored")),
        }
    }
    if materials.is_empty() {
        Err(tobj::LoadError::OpenFileFailed)
    } else {
        Ok((materials, names.into_iter().collect()))
    }
}

/// tobj 4.0.5 panics on a `Ka`, `Kd`, `Ks` or `Ke` line with fewer than three numbers. MTL
/// says a lone r stands for r r r, so such lines are completed with their last number (and
/// dropped when they have none) before tobj reads them.
fn complete_colour_lines(mtl: &[u8]) -> Cow<'_, [u8]> {
    fn words(line: &[u8]) -> Vec<&[u8]> {
        line.split(u8::is_ascii_whitespace).filter(|w| !w.is_empty()).collect()
    }
    let short = |line: &[u8]| {
        let words = words(line);
        matches!(words.first(), Some(&(b"Ka" | b"Kd" | b"Ks" | b"Ke"))) && words.len() < 4
    };
    if !mtl.split(|&b| b == b'\n').any(short) {
        return Cow::Borrowed(mtl);
    }
    let mut out = Vec::with_capacity(mtl.len() + 64);
    for line in mtl.split(|&b| b == b'\n') {
        if !short(line) {
            out.extend_from_slice(line);
        } else if let [key, values @ .., last] = words(line).as_slice() {
            out.extend_from_slice(key);
            for value in values.iter().chain(std::iter::repeat_n(last, 4 - values.len() - 1)) {
                out.push(b' ');
                out.extend_from_slice(value);
            }
        }
        out.push(b'\n');
    }
    Cow::Owned(out)
}

/// The bytes [`raw_primitive`] copies out of `mesh`.
fn copy_bytes(mesh: &tobj::Mesh) -> u64 {
    let floats = mesh.positions.len() + mesh.normals.len() + mesh.texcoords.len() + mesh.vertex_color.len() * 4 / 3;
    (floats as u64 + mesh.indices.len() as u64).saturating_mul(4)
}

fn raw_primitive(mesh: &tobj::Mesh) -> Option<RawPrimitive> {
    let n = mesh.positions.len() / 3;
    let positions: Vec<Vec3> = mesh.positions.chunks_exact(3).map(Vec3::from_slice).collect();
    if positions.is_empty() || mesh.indices.len() < 3 {
        return None;
    }
    let normals = (mesh.normals.len() == n * 3).then(|| mesh.normals.chunks_exact(3).map(Vec3::from_slice).collect());
    let uv0 = (mesh.texcoords.len() == n * 2)
        .then(|| mesh.texcoords.chunks_exact(2).map(|t| Vec2::new(t[0], 1.0 - t[1])).collect());
    let colors = (mesh.vertex_color.len() == n * 3)
        .then(|| mesh.vertex_color.chunks_exact(3).map(|c| Vec3::from_slice(c).extend(1.0)).collect::<Vec<Vec4>>());
    let mut indices = mesh.indices.clone();
    indices.truncate(indices.len() - indices.len() % 3);
    Some(RawPrimitive {
        positions,
        normals,
        tangents: None,
        uv0,
        uv1: None,
        colors,
        indices,
        tangent_uv_set: 0,
        topology: renderer::Topology::Triangles,
    })
}

fn import_materials(
    ctx: &Ctx,
    materials: &[tobj::Material],
    stats: &mut ImportStats,
) -> Result<(Vec<ImportedMaterial>, Vec<TextureData>), ImportError> {
    let mut encoded = Vec::new();
    let mut pending = Vec::new(); // (material, slot, color space, transform)
    let mut out = Vec::with_capacity(materials.len());
    for (index, m) in materials.iter().enumerate() {
        let param = |key: &str| m.unknown_param.get(key).and_then(|v| v.split_whitespace().next()?.parse::<f32>().ok());
        let diffuse = m.diffuse.map_or(Vec3::splat(0.8), Vec3::from_array);
        let alpha = m.dissolve.or_else(|| param("Tr").map(|tr| 1.0 - tr)).unwrap_or(1.0);
        let alpha = if alpha.is_finite() { alpha.clamp(0.0, 1.0) } else { 1.0 };
        let roughness = param("Pr").unwrap_or_else(|| m.shininess.map_or(0.5, |ns| (2.0 / (ns.max(0.0) + 2.0)).sqrt()));
        let emissive = m.emissive.map_or(Vec3::ZERO, Vec3::from_array);
        let desc = MaterialDesc {
            label: if m.name.is_empty() { format!("material {index}") } else { m.name.clone() },
            base_color: if diffuse.is_finite() { diffuse.extend(alpha) } else { Vec4::ONE },
            metallic: param("Pm").filter(|v| v.is_finite()).unwrap_or(0.0).clamp(0.0, 1.0),
            roughness: if roughness.is_finite() { roughness.clamp(0.0, 1.0) } else { 0.5 },
            emissive: if emissive.is_finite() { emissive.max(Vec3::ZERO) } else { Vec3::ZERO },
            alpha_mode: if alpha < 1.0 { AlphaMode::Blend } else { AlphaMode::Opaque },
            ..MaterialDesc::default()
        };
        out.push(ImportedMaterial::from_desc(desc));
        let maps = [
            (m.diffuse_texture.as_deref(), ColorSpace::Srgb, Slot::BaseColor),
            (m.unknown_param.get("map_Ke").map(String::as_str), ColorSpace::Srgb, Slot::Emissive),
            (m.unknown_param.get("norm").map(String::as_str), ColorSpace::Linear, Slot::Normal),
        ];
        for (map, space, slot) in maps {
            let Some((file, transform)) = map.and_then(parse_map) else {
                continue;
            };
            match uri::resolve_local(ctx, &file).and_then(|p| ctx.read_file(&p, &format!("texture '{file}'"))) {
                Ok(bytes) => {
                    pending.push((index, slot, space, transform, encoded.len()));
                    encoded.push(Encoded { label: file, bytes: EncodedBytes::File(bytes) });
                }
                Err(e) if e.is_skippable_texture_error() => {
                    ctx.warn(format!("{}; the material has no such texture", e.message()));
                }
                Err(e) => return Err(e),
            }
        }
        ctx.check_time("reading OBJ textures")?;
    }
    if materials.iter().any(|m| m.normal_texture.is_some()) {
        ctx.warn("OBJ bump maps (map_Bump/bump) are height maps and are not imported");
    }
    let mut decoded = Vec::with_capacity(encoded.len());
    for result in images::decode_all(ctx, &encoded, stats)? {
        match result {
            Ok(image) => decoded.push(Some(image)),
            Err(e) if e.is_skippable_texture_error() => {
                ctx.warn(format!("{}; the material has no such texture", e.message()));
                decoded.push(None);
            }
            Err(e) => return Err(e),
        }
    }
    let mut textures = Vec::new();
    // Every map statement has an image of its own (files named twice are read once).
    for (material, slot, color_space, transform, image_slot) in pending {
        let (Some(image), Some(m)) = (decoded.get_mut(image_slot).and_then(Option::take), out.get_mut(material)) else {
            continue;
        };
        let label = encoded.get(image_slot).map_or_else(String::new, |e| e.label.clone());
        let reference = ImportedTextureRef { texture: textures.len(), tex_coord: 0, transform };
        textures.push(TextureData {
            label,
            width: image.width,
            height: image.height,
            rgba8: image.rgba8,
            color_space,
            sampler: SamplerDesc::default(),
            compressed: None,
        });
        match slot {
            Slot::BaseColor => m.base_color_texture = Some(reference),
            Slot::Emissive => m.emissive_texture = Some(reference),
            Slot::Normal => m.normal_texture = Some(reference),
        }
    }
    Ok((out, textures))
}

#[derive(Clone, Copy)]
enum Slot {
    BaseColor,
    Emissive,
    Normal,
}

/// Splits an MTL map statement into file name and UV transform (`-o`, `-s`); other options
/// are skipped with their arguments. File names may contain spaces.
fn parse_map(value: &str) -> Option<(String, UvTransform)> {
    let tokens: Vec<&str> = value.split_whitespace().collect();
    let mut transform = UvTransform::default();
    let mut i = 0;
    while let Some(&token) = tokens.get(i) {
        let args = match token {
            "-o" | "-s" | "-t" => {
                let numbers: Vec<f32> = tokens.iter().skip(i + 1).take(3).map_while(|t| t.parse().ok()).collect();
                let uv = Vec2::new(numbers.first().copied().unwrap_or(0.0), numbers.get(1).copied().unwrap_or(0.0));
                match token {
                    "-o" if uv.is_finite() => transform.offset = uv,
                    "-s" if uv.is_finite() => {
                        transform.scale = Vec2::new(uv.x, numbers.get(1).copied().unwrap_or(uv.x));
                    }
                    _ => {}
                }
                numbers.len()
            }
            "-mm" => 2,
            "-blendu" | "-blendv" | "-bm" | "-boost" | "-cc" | "-clamp" | "-imfchan" | "-texres" | "-type" => 1,
            _ => break,
        };
        i += 1 + args;
    }
    let file = tokens.get(i..).map(|rest| rest.join(" ")).filter(|f| !f.is_empty())?;
    Some((file, transform))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn short_colour_lines_are_completed() {
        let mtl = b"newmtl a\nKd 0.5\nKa 1 0\nKs\nKe 1 2 3\nNs 10";
        let completed = complete_colour_lines(mtl);
        assert_eq!(completed.as_ref(), b"newmtl a\nKd 0.5 0.5 0.5\nKa 1 0 0\n\nKe 1 2 3\nNs 10\n");
        assert!(matches!(complete_colour_lines(b"Kd 1 1 1\n"), Cow::Borrowed(_)));
    }

    #[test]
    fn map_options_are_parsed() {
        let (file, t) = parse_map("-s 2 3 1 -clamp on -o 0.5 0.25 tex ture.png").expect("a file");
        assert_eq!(file, "tex ture.png");
        assert_eq!(t.scale, Vec2::new(2.0, 3.0));
        assert_eq!(t.offset, Vec2::new(0.5, 0.25));
        assert!(parse_map("-bm 1").is_none());
    }
}
