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
    /// The bytes of buffer view `index` and its declared stride; for a view compressed with
    /// EXT_meshopt_compression, its decoded bytes.
    pub(super) fn view_bytes(&self, index: usize) -> Result<(&[u8], Option<usize>), ImportError> {
        let ctx = self.ctx;
        if let Some(Some(decoded)) = self.decoded_views.get(index) {
            return Ok((&decoded.bytes, decoded.byte_stride));
        }
        let view = self
            .root
            .buffer_views
            .get(index)
            .ok_or_else(|| ctx.malformed(format!("buffer view {index} does not exist")))?;
        let buffer_index = view.buffer.value();
        let buffer = self
            .buffers
            .get(buffer_index)
            .ok_or_else(|| ctx.malformed(format!("buffer view {index} refers to missing buffer {buffer_index}")))?
            .bytes();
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
        self.read_accessor(index, what, types, None)
    }

    /// Reads a scalar index accessor (unsigned byte, short or int).
    pub(super) fn read_indices(&self, index: usize, what: &str) -> Result<Vec<u32>, ImportError> {
        use ComponentType::{U8, U16, U32};
        self.read_accessor(index, what, &[Type::Scalar], Some(&[U8, U16, U32])).map(|(_, v)| v)
    }

    /// Number of elements accessor `index` declares (no data is read).
    pub(super) fn accessor_count(&self, index: usize) -> Result<u64, ImportError> {
        self.root
            .accessors
            .get(index)
            .map(|a| a.count.0)
            .ok_or_else(|| self.ctx.malformed(format!("accessor {index} does not exist")))
    }

    fn read_accessor<T: Decode>(
        &self,
        index: usize,
        what: &str,
        types: &[Type],
        components: Option<&[ComponentType]>,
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
        // Checked against the data below where there is a buffer view; without one the
        // values are zeros (plus sparse ones) that only the budget bounds.
        if accessor.buffer_view.is_none() {
            ctx.reserve_array::<T>(total, || {
                format!("{what} (accessor {index}, {count} elements without a buffer view)")
            })?;
        }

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
                ctx.reserve_array::<T>(total, || format!("{what} (accessor {index}, {count} elements)"))?;
                let data = bytes.get(offset..).unwrap_or_default();
                let out = T::dense(data, count, stride, elem_size, component, normalized);
                if out.len() != total {
                    return Err(bad("reads past its data".into()));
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
                        *slot = T::decode(raw, component, normalized);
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

/// A value type accessors decode to, with a bulk path per component type so that the
/// compiler specializes the inner loop (no per-value match or function pointer).
pub(super) trait Decode: Copy + Default {
    /// One value from its little-endian bytes.
    fn decode(raw: &[u8], component: ComponentType, normalized: bool) -> Self;
    /// `count` elements of `elem_size` bytes, `stride` apart from the start of `data`; stops
    /// early (returns fewer values) when `data` is too short.
    fn dense(
        data: &[u8],
        count: usize,
        stride: usize,
        elem_size: usize,
        component: ComponentType,
        normalized: bool,
    ) -> Vec<Self>;
}

impl Decode for f32 {
    fn decode(raw: &[u8], component: ComponentType, normalized: bool) -> Self {
        to_f32(raw, component, normalized)
    }

    fn dense(
        data: &[u8],
        count: usize,
        stride: usize,
        elem_size: usize,
        component: ComponentType,
        normalized: bool,
    ) -> Vec<Self> {
        let scaled = |value: f32, scale: f32| if normalized { (value / scale).max(-1.0) } else { value };
        let run = Run { data, count, stride, elem_size };
        match component {
            ComponentType::F32 => run.gather(f32::from_le_bytes),
            ComponentType::I8 => run.gather(|b| scaled(f32::from(i8::from_le_bytes(b)), 127.0)),
            ComponentType::U8 => run.gather(|b| scaled(f32::from(u8::from_le_bytes(b)), 255.0)),
            ComponentType::I16 => run.gather(|b| scaled(f32::from(i16::from_le_bytes(b)), 32767.0)),
            ComponentType::U16 => run.gather(|b| scaled(f32::from(u16::from_le_bytes(b)), 65535.0)),
            #[allow(clippy::cast_precision_loss, reason = "u32 vertex data is rare and approximate")]
            ComponentType::U32 => run.gather(|b| scaled(u32::from_le_bytes(b) as f32, u32::MAX as f32)),
        }
    }
}

impl Decode for u32 {
    fn decode(raw: &[u8], component: ComponentType, normalized: bool) -> Self {
        to_u32(raw, component, normalized)
    }

    fn dense(
        data: &[u8],
        count: usize,
        stride: usize,
        elem_size: usize,
        component: ComponentType,
        _normalized: bool,
    ) -> Vec<Self> {
        let run = Run { data, count, stride, elem_size };
        match component {
            ComponentType::U8 => run.gather(|b: [u8; 1]| u32::from(b[0])),
            ComponentType::U16 => run.gather(|b| u32::from(u16::from_le_bytes(b))),
            _ => run.gather(u32::from_le_bytes),
        }
    }
}

/// `count` elements of `elem_size` bytes, `stride` apart, at the start of `data`.
struct Run<'a> {
    data: &'a [u8],
    count: usize,
    stride: usize,
    elem_size: usize,
}

impl Run<'_> {
    /// Decodes every `N`-byte component with `f`; tightly packed data is one flat loop.
    fn gather<const N: usize, T>(&self, f: impl Fn([u8; N]) -> T) -> Vec<T> {
        let component = |c: &[u8]| f(c.try_into().unwrap_or([0; N]));
        let mut out = Vec::with_capacity(self.count.saturating_mul(self.elem_size) / N);
        if self.stride == self.elem_size {
            let bytes = self.count.saturating_mul(self.elem_size);
            if let Some(dense) = self.data.get(..bytes) {
                out.extend(dense.chunks_exact(N).map(component));
            }
        } else {
            for element in self.data.chunks(self.stride.max(1)).take(self.count) {
                let Some(element) = element.get(..self.elem_size) else {
                    break;
                };
                out.extend(element.chunks_exact(N).map(component));
            }
        }
        out
    }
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
    fn bulk_decoding_matches_one_by_one() {
        // Three elements of two u16 each, 6 bytes apart (2 bytes of padding), normalized.
        let data: Vec<u8> = (0u8..18).map(|b| b.wrapping_mul(37)).collect();
        let bulk = f32::dense(&data, 3, 6, 4, ComponentType::U16, true);
        let single: Vec<f32> = (0..3)
            .flat_map(|e| (0..2).map(move |c| e * 6 + c * 2))
            .map(|at| to_f32(&data[at..at + 2], ComponentType::U16, true))
            .collect();
        assert_eq!(bulk, single);
        let packed = u32::dense(&data, 9, 2, 2, ComponentType::U16, false);
        assert_eq!(packed[4], u32::from(u16::from_le_bytes([data[8], data[9]])));
        // Data that is too short gives fewer values (the caller reports it), never a panic.
        assert!(u32::dense(&data[..5], 3, 2, 2, ComponentType::U16, false).len() < 3);
        assert!(f32::dense(&data[..7], 2, 6, 4, ComponentType::U16, false).len() < 4);
    }

    #[test]
    fn normalization() {
        assert_eq!(to_f32(&[255], ComponentType::U8, true), 1.0);
        assert_eq!(to_f32(&[0x80], ComponentType::I8, true), -1.0);
        assert_eq!(to_f32(&[7, 0], ComponentType::U16, false), 7.0);
        assert_eq!(to_u32(&[1, 1], ComponentType::U16, false), 257);
    }
}
