//! KHR_draco_mesh_compression: a primitive whose vertex attributes and indices are one Draco
//! stream in a buffer view, decoded with the pure-Rust `draco-oxide-decoder` crate. The
//! extension's `attributes` map names the Draco attribute (by unique id) of each glTF semantic;
//! the primitive's own accessors give the counts and types the decoded data must match.
//!
//! [`decode`] returns the decoded values keyed by the primitive's accessor indices, which
//! `gltf.rs` reads instead of the accessors' (absent) buffer views. A stream that does not
//! decode, or does not match its accessors, is a malformed-file error naming the primitive.

use std::collections::HashMap;
use std::panic::{AssertUnwindSafe, catch_unwind};

use draco_oxide_core::attribute::{Attribute, ComponentDataType};
use gltf::json;

use super::ImportError;
use super::gltf::Doc;

/// The extension's name.
pub(super) const EXTENSION: &str = "KHR_draco_mesh_compression";

/// A decoded primitive: per accessor index, its components per element and flat values; and
/// the triangle list.
pub(super) struct Decoded {
    floats: HashMap<usize, (usize, Vec<f32>)>,
    pub indices: Vec<u32>,
}

impl Decoded {
    /// The decoded values of `accessor`, when the Draco stream holds them.
    pub fn floats(&self, accessor: usize) -> Option<(usize, Vec<f32>)> {
        self.floats.get(&accessor).cloned()
    }
}

/// The extension object of `prim`: its buffer view and attribute map.
struct Extension {
    buffer_view: usize,
    /// glTF semantic name -> Draco attribute unique id.
    attributes: Vec<(String, u64)>,
}

fn extension(prim: &json::mesh::Primitive) -> Option<Result<Extension, String>> {
    let value = prim.extensions.as_ref()?.others.get(EXTENSION)?;
    let read = || -> Result<Extension, String> {
        let object = value.as_object().ok_or("the extension is not an object")?;
        let buffer_view = object
            .get("bufferView")
            .and_then(json::Value::as_u64)
            .and_then(|v| usize::try_from(v).ok())
            .ok_or("the extension has no bufferView")?;
        let map = object.get("attributes").and_then(json::Value::as_object).ok_or("the extension has no attributes")?;
        let attributes = map
            .iter()
            .map(|(name, id)| Ok((name.clone(), id.as_u64().ok_or(format!("attribute {name} has no Draco id"))?)))
            .collect::<Result<_, String>>()?;
        Ok(Extension { buffer_view, attributes })
    };
    Some(read())
}

/// The buffer view holding `prim`'s Draco stream, if it has one (read like any used view).
pub(super) fn buffer_view(prim: &json::mesh::Primitive) -> Option<usize> {
    extension(prim)?.ok().map(|e| e.buffer_view)
}

/// Decodes `prim`'s Draco stream, or `None` when it has no KHR_draco_mesh_compression.
pub(super) fn decode(doc: &Doc, prim: &json::mesh::Primitive, what: &str) -> Result<Option<Decoded>, ImportError> {
    let ctx = doc.ctx;
    let Some(extension) = extension(prim) else { return Ok(None) };
    let fail = |message: String| ctx.malformed(format!("{what}: {EXTENSION}: {message}"));
    let extension = extension.map_err(fail)?;
    let (bytes, _) = doc.view_bytes(extension.buffer_view)?;
    // What the accessors declare bounds what is kept; the decoder bounds its own allocations
    // by the stream's size (its AllocationTooLarge error).
    let declared = prim.attributes.values().map(|a| doc.accessor_count(a.value())).sum::<Result<u64, _>>()?;
    ctx.reserve(declared.saturating_mul(16).saturating_add(bytes.len() as u64 * 8), || {
        format!("{what}: decoding its Draco stream")
    })?;
    let decoded = catch_unwind(AssertUnwindSafe(|| draco_oxide_decoder::decode_mesh(bytes)))
        .map_err(|_| fail("the Draco decoder failed on malformed data".into()))?
        .map_err(|e| fail(format!("cannot decode the Draco stream: {e}")))?;
    let mut floats = HashMap::new();
    for (name, id) in &extension.attributes {
        let Some((_, accessor)) =
            prim.attributes.iter().find(|(semantic, _)| semantic_name(semantic).as_deref() == Some(name.as_str()))
        else {
            continue;
        };
        let attribute = decoded
            .attributes
            .iter()
            .find(|a| a.get_id().as_usize() as u64 == *id)
            .ok_or_else(|| fail(format!("attribute {name} names Draco attribute {id}, which the stream lacks")))?;
        let normalized = doc.root.accessors.get(accessor.value()).is_some_and(|a| a.normalized);
        let values = attribute_floats(attribute, normalized).map_err(|e| fail(format!("attribute {name}: {e}")))?;
        floats.insert(accessor.value(), values);
    }
    let points = decoded.attributes.first().map_or(0, Attribute::len);
    let mut indices = Vec::with_capacity(decoded.faces.len() * 3);
    for face in &decoded.faces {
        for &point in face {
            let index = usize::from(point);
            if index >= points {
                return Err(fail(format!("a face names point {index} of {points}")));
            }
            indices.push(u32::try_from(index).map_err(|_| fail("too many points".into()))?);
        }
    }
    Ok(Some(Decoded { floats, indices }))
}

/// The glTF name of an attribute semantic ("POSITION", "TEXCOORD_0"...).
fn semantic_name(semantic: &json::validation::Checked<json::mesh::Semantic>) -> Option<String> {
    match semantic {
        json::validation::Checked::Valid(s) => Some(s.to_string()),
        json::validation::Checked::Invalid => None,
    }
}

/// Reads one component from its little-endian bytes, normalized when the flag says so.
type ReadComponent = fn(&[u8], bool) -> f32;

/// One value per point (the attribute's point map applied), as floats; integer components are
/// normalized where the accessor says so.
fn attribute_floats(attribute: &Attribute, normalized: bool) -> Result<(usize, Vec<f32>), String> {
    let components = attribute.get_num_components();
    let bytes = attribute.get_data_as_bytes();
    let (size, read): (usize, ReadComponent) = match attribute.get_component_type() {
        ComponentDataType::F32 => (4, |b, _| f32::from_le_bytes([b[0], b[1], b[2], b[3]])),
        ComponentDataType::U8 => (1, |b, n| if n { f32::from(b[0]) / 255.0 } else { f32::from(b[0]) }),
        ComponentDataType::I8 => (1, |b, n| {
            let v = f32::from(b[0] as i8);
            if n { (v / 127.0).max(-1.0) } else { v }
        }),
        ComponentDataType::U16 => (2, |b, n| {
            let v = f32::from(u16::from_le_bytes([b[0], b[1]]));
            if n { v / 65535.0 } else { v }
        }),
        ComponentDataType::I16 => (2, |b, n| {
            let v = f32::from(i16::from_le_bytes([b[0], b[1]]));
            if n { (v / 32767.0).max(-1.0) } else { v }
        }),
        other => return Err(format!("component type {other:?} is not supported")),
    };
    let unique = attribute.num_unique_values();
    if bytes.len() != unique * components * size {
        return Err(format!("{} bytes for {unique} values of {components} components", bytes.len()));
    }
    let value = |index: usize| {
        let start = index * components * size;
        bytes[start..start + components * size].chunks_exact(size).map(|c| read(c, normalized))
    };
    let mut out = Vec::with_capacity(attribute.len() * components);
    match attribute.point_map_as_slice() {
        Some(map) => {
            for &value_index in map {
                let index = usize::from(value_index);
                if index >= unique {
                    return Err(format!("a point names value {index} of {unique}"));
                }
                out.extend(value(index));
            }
        }
        None => (0..unique).for_each(|i| out.extend(value(i))),
    }
    Ok((components, out))
}
