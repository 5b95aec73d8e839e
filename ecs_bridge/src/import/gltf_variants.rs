//! KHR_materials_variants: named material sets of a glTF (a shoe in three colours). The root
//! names the variants; each primitive's `mappings` say which material it takes in which
//! variant, and a primitive a variant does not map keeps its own material. The importer keeps
//! every variant's material per mesh section beside the section's own material
//! ([`SectionMaterials`]); the editor switches between them as one undoable edit.

use gltf::json;

use super::ImportError;
use super::gltf::Doc;

pub(super) const EXTENSION: &str = "KHR_materials_variants";

/// The materials of a mesh's sections: the glTF material of each, and per variant the one it
/// takes there (`None`: glTF's default material, resolved later like the sections' own).
#[derive(Clone, Debug, Default, PartialEq)]
pub(super) struct SectionMaterials {
    pub base: Vec<Option<usize>>,
    /// Per variant (in the root's order), per section; empty when no primitive of the mesh
    /// maps a variant.
    pub variants: Vec<Vec<Option<usize>>>,
}

impl SectionMaterials {
    /// Every material slot, the sections' own and the variants'.
    pub fn slots_mut(&mut self) -> impl Iterator<Item = &mut Option<usize>> {
        self.base.iter_mut().chain(self.variants.iter_mut().flatten())
    }
}

/// The variant names of the document, in order (empty without the extension). A variant
/// without a name is called by its number.
pub(super) fn names(doc: &Doc) -> Vec<String> {
    let Some(variants) = doc
        .root
        .extensions
        .as_ref()
        .and_then(|e| e.others.get(EXTENSION))
        .and_then(|v| v.get("variants"))
        .and_then(json::Value::as_array)
    else {
        return Vec::new();
    };
    variants
        .iter()
        .enumerate()
        .map(|(i, v)| v.get("name").and_then(json::Value::as_str).map_or_else(|| format!("variant {i}"), str::to_owned))
        .collect()
}

/// The material of `prim` in each of `variant_count` variants, or `None` when it maps none
/// (it keeps `own` everywhere). A mapping naming a material or variant that does not exist
/// is an error.
pub(super) fn primitive_materials(
    doc: &Doc,
    prim: &json::mesh::Primitive,
    own: Option<usize>,
    variant_count: usize,
    what: &str,
) -> Result<Option<Vec<Option<usize>>>, ImportError> {
    let Some(mappings) = prim
        .extensions
        .as_ref()
        .and_then(|e| e.others.get(EXTENSION))
        .and_then(|v| v.get("mappings"))
        .and_then(json::Value::as_array)
    else {
        return Ok(None);
    };
    let malformed = |detail: String| doc.ctx.malformed(format!("{what}: {EXTENSION} {detail}"));
    let mut materials = vec![own; variant_count];
    for mapping in mappings {
        let material = mapping
            .get("material")
            .and_then(json::Value::as_u64)
            .and_then(|m| usize::try_from(m).ok())
            .filter(|&m| m < doc.root.materials.len())
            .ok_or_else(|| {
                malformed(format!("maps to material {:?}, which does not exist", mapping.get("material")))
            })?;
        let variants = mapping.get("variants").and_then(json::Value::as_array).map_or(&[][..], Vec::as_slice);
        for variant in variants {
            let slot = variant
                .as_u64()
                .and_then(|v| usize::try_from(v).ok())
                .and_then(|v| materials.get_mut(v))
                .ok_or_else(|| malformed(format!("names variant {variant}, which does not exist")))?;
            *slot = Some(material);
        }
    }
    Ok(Some(materials))
}

/// Per variant, per section, from each section's [`primitive_materials`] (`None` sections
/// keep their own material); empty when no section maps a variant.
pub(super) fn by_variant(
    base: &[Option<usize>],
    sections: &[Option<Vec<Option<usize>>>],
    variant_count: usize,
) -> Vec<Vec<Option<usize>>> {
    if sections.iter().all(Option::is_none) {
        return Vec::new();
    }
    (0..variant_count)
        .map(|v| {
            sections
                .iter()
                .zip(base)
                .map(|(mapped, &own)| mapped.as_ref().and_then(|m| m.get(v).copied()).unwrap_or(own))
                .collect()
        })
        .collect()
}
