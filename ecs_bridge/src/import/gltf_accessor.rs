//! Bounds-checked reading of glTF buffer views and accessors (strided, normalized, sparse).
//!
//! Every count and offset is checked against the bytes that exist and against the limits
//! before any output is allocated.

use gltf::json;
use json::accessor::{ComponentType, GenericComponentType, IndexComponentType, Type};
use json::validation::Checked;

use super::ImportError;
use super::gltf::Doc;

impl Doc<'_> {
    /// The bytes of buffer view `index` and its declared stride.
    pub(super) fn view_bytes(&self, index: usize) -> Result<(&[u8], Option<usize>), ImportError> {
        let ctx = self.ctx;
        let view = self
            .root
            .buffer_views
            .get(index)
            .ok_or_else(|| ctx.malformed(format!("buffer view {index} does not exist")))?;
        let buffer_index = view.buffer.value();
        let buffer = self
            .buffers
            .get(buffer_index)
            .ok_or_else(|| ctx.malformed(format!("buffer view {index} refers to missing buffer {buffer_index}")))?;
        let offset = view.byte_offset.map_or(0, |o| o.0);
        let length = view.byte_length.0;
        let end = offset.saturating_add(length);
        let slice =
            usize::try_from(offset).ok().zip(usize::try_from(end).ok()).and_then(|(start, end)| buffer.get(start..end));
        let slice = slice.ok_or_else(|| {
            ctx.malformed(format!(
                "buffer view {index} spans bytes {offset}..{end} but buffer {buffer_index} holds {} bytes",
                buffer.len()
            ))
        })?;
        Ok((slice, view.byte_stride.map(|s| s.0)))
    }

    /// Reads a float attribute accessor of one of `types`, normalizing integer data when the
    /// accessor says so. Returns the component count per element and the flat values.
    pub(super) fn read_floats(
        &self,
        index: usize,
        what: &str,
        types: &[Type],
    ) -> Result<(usize, Vec<f32>), ImportError> {
        self.read_accessor(index, what, types, None, to_f32)
    }

    /// Reads a scalar index accessor (unsigned byte, short or int).
    pub(super) fn read_indices(&self, index: usize, what: &str) -> Result<Vec<u32>, ImportError> {
        use ComponentType::{U8, U16, U32};
        self.read_accessor(index, what, &[Type::Scalar], Some(&[U8, U16, U32]), to_u32).map(|(_, v)| v)
    }

    /// Number of elements accessor `index` declares (no data is read).
    pub(super) fn accessor_count(&self, index: usize) -> Result<u64, ImportError> {
        self.root
            .accessors
            .get(index)
            .map(|a| a.count.0)
            .ok_or_else(|| self.ctx.malformed(format!("accessor {index} does not exist")))
    }

    fn read_accessor<T: Copy + Default>(
        &self,
        index: usize,
        what: &str,
        types: &[Type],
        components: Option<&[ComponentType]>,
        convert: fn(&[u8], ComponentType, bool) -> T,
    ) -> Result<(usize, Vec<T>), ImportError> {
        let ctx = self.ctx;
        let bad = |message: String| ctx.malformed(format!("{what}: accessor {index} {message}"));
        let accessor = self
            .root
            .accessors
            .get(index)
            .ok_or_else(|| ctx.malformed(format!("{what}: accessor {index} does not exist")))?;
        let Checked::Valid(ty) = accessor.type_ else {
            return Err(bad("has an invalid type".into()));
        };
        if !types.contains(&ty) {
            return Err(bad(format!("is {ty:?}, expected one of {types:?}")));
        }
        let Checked::Valid(GenericComponentType(component)) = accessor.component_type else {
            return Err(bad("has an invalid componentType".into()));
        };
        if components.is_some_and(|allowed| !allowed.contains(&component)) {
            return Err(bad(format!("has component type {component:?}, which is not allowed here")));
        }
        let normalized = accessor.normalized;
        let count = accessor.count.0;
        if count > ctx.limits.max_accessor_elements {
            return Err(ctx.limit(format!(
                "{what}: accessor {index} declares {count} elements, the limit is {}",
                ctx.limits.max_accessor_elements
            )));
        }
        let comps = ty.multiplicity();
        let comp_size = component.size();
        let elem_size = comps * comp_size;
        let count = usize::try_from(count).map_err(|_| bad("is too large".into()))?;
        let total = count.checked_mul(comps).ok_or_else(|| bad("is too large".into()))?;

        let mut out = match accessor.buffer_view {
            Some(view) => {
                let (bytes, stride) = self.view_bytes(view.value())?;
                let stride = stride.unwrap_or(elem_size);
                if stride < elem_size {
                    return Err(bad(format!("has {elem_size}-byte elements but its buffer view's stride is {stride}")));
                }
                let offset = accessor.byte_offset.map_or(0, |o| o.0);
                let needed = span(offset, count, stride, elem_size);
                if needed.is_none_or(|n| n > bytes.len() as u64) {
                    return Err(bad(format!(
                        "declares {count} elements of {elem_size} bytes (stride {stride}, offset {offset}) \
                         but its buffer view {} holds {} bytes",
                        view.value(),
                        bytes.len()
                    )));
                }
                let offset = usize::try_from(offset).map_err(|_| bad("offset is too large".into()))?;
                let mut out = Vec::with_capacity(total);
                for element in 0..count {
                    let base = offset + element * stride;
                    for c in 0..comps {
                        let at = base + c * comp_size;
                        let raw = bytes.get(at..at + comp_size).ok_or_else(|| bad("reads past its data".into()))?;
                        out.push(convert(raw, component, normalized));
                    }
                }
                out
            }
            None => vec![T::default(); total],
        };

        if let Some(sparse) = &accessor.sparse {
            let n = sparse.count.0;
            if n > count as u64 {
                return Err(bad(format!("has {n} sparse values for {count} elements")));
            }
            let n = usize::try_from(n).map_err(|_| bad("sparse count is too large".into()))?;
            let Checked::Valid(IndexComponentType(index_type)) = sparse.indices.component_type else {
                return Err(bad("has an invalid sparse index component type".into()));
            };
            if !matches!(index_type, ComponentType::U8 | ComponentType::U16 | ComponentType::U32) {
                return Err(bad(format!("has sparse indices of type {index_type:?}")));
            }
            let (index_bytes, _) = self.view_bytes(sparse.indices.buffer_view.value())?;
            let (value_bytes, _) = self.view_bytes(sparse.values.buffer_view.value())?;
            let index_offset = sparse.indices.byte_offset.0;
            let value_offset = sparse.values.byte_offset.0;
            let index_size = index_type.size();
            let fits =
                |offset: u64, size: usize, len: usize| span(offset, n, size, size).is_some_and(|e| e <= len as u64);
            if !fits(index_offset, index_size, index_bytes.len()) || !fits(value_offset, elem_size, value_bytes.len()) {
                return Err(bad(format!("has {n} sparse values that do not fit their buffer views")));
            }
            let (index_offset, value_offset) =
                (usize::try_from(index_offset).unwrap_or(0), usize::try_from(value_offset).unwrap_or(0));
            for k in 0..n {
                let at = index_offset + k * index_size;
                let raw = index_bytes.get(at..at + index_size).ok_or_else(|| bad("sparse index out of data".into()))?;
                let target = to_u32(raw, index_type, false) as usize;
                if target >= count {
                    return Err(bad(format!("has sparse index {target} for {count} elements")));
                }
                for c in 0..comps {
                    let at = value_offset + k * elem_size + c * comp_size;
                    let raw =
                        value_bytes.get(at..at + comp_size).ok_or_else(|| bad("sparse value out of data".into()))?;
                    if let Some(slot) = out.get_mut(target * comps + c) {
                        *slot = convert(raw, component, normalized);
                    }
                }
            }
        }
        Ok((comps, out))
    }
}

/// Bytes needed for `count` elements of `elem_size` bytes, `stride` apart, from `offset`.
fn span(offset: u64, count: usize, stride: usize, elem_size: usize) -> Option<u64> {
    if count == 0 {
        return Some(offset);
    }
    let last = (count as u64 - 1).checked_mul(stride as u64)?;
    offset.checked_add(last)?.checked_add(elem_size as u64)
}

fn le<const N: usize>(raw: &[u8]) -> [u8; N] {
    let mut bytes = [0u8; N];
    for (d, s) in bytes.iter_mut().zip(raw) {
        *d = *s;
    }
    bytes
}

fn to_f32(raw: &[u8], component: ComponentType, normalized: bool) -> f32 {
    let (value, scale) = match component {
        ComponentType::F32 => return f32::from_le_bytes(le(raw)),
        ComponentType::I8 => (f32::from(i8::from_le_bytes(le(raw))), 127.0),
        ComponentType::U8 => (f32::from(u8::from_le_bytes(le(raw))), 255.0),
        ComponentType::I16 => (f32::from(i16::from_le_bytes(le(raw))), 32767.0),
        ComponentType::U16 => (f32::from(u16::from_le_bytes(le(raw))), 65535.0),
        #[allow(clippy::cast_precision_loss, reason = "u32 vertex data is rare and approximate")]
        ComponentType::U32 => (u32::from_le_bytes(le(raw)) as f32, u32::MAX as f32),
    };
    if normalized { (value / scale).max(-1.0) } else { value }
}

fn to_u32(raw: &[u8], component: ComponentType, _normalized: bool) -> u32 {
    match component {
        ComponentType::U8 => u32::from(u8::from_le_bytes(le(raw))),
        ComponentType::U16 => u32::from(u16::from_le_bytes(le(raw))),
        _ => u32::from_le_bytes(le(raw)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spans_are_checked() {
        assert_eq!(span(0, 0, 12, 12), Some(0));
        assert_eq!(span(4, 2, 16, 12), Some(32));
        assert_eq!(span(u64::MAX, 2, 16, 12), None);
    }

    #[test]
    fn normalization() {
        assert_eq!(to_f32(&[255], ComponentType::U8, true), 1.0);
        assert_eq!(to_f32(&[0x80], ComponentType::I8, true), -1.0);
        assert_eq!(to_f32(&[7, 0], ComponentType::U16, false), 7.0);
        assert_eq!(to_u32(&[1, 1], ComponentType::U16, false), 257);
    }
}
