//! EXT_meshopt_compression: buffer views stored compressed by meshoptimizer are decoded once
//! per import, before any accessor reads them; `Doc::view_bytes` then returns the decoded bytes.
//!
//! The extension names its own source buffer; the view's plain `buffer` is a fallback that is
//! never loaded. Every decoded view reserves its size from the import budget before it is
//! allocated, and malformed data is an `ImportError` naming the view, never a panic (the C++
//! decoder's preconditions, which it asserts, are checked here first).

use gltf::json;
use rayon::prelude::*;

use super::gltf::Buffer;
use super::meshopt_filters::{self, Filter};
use super::{Ctx, ImportError};

/// The extension's name, as in `extensionsUsed` and on buffer views and buffers.
pub(super) const EXTENSION: &str = "EXT_meshopt_compression";

/// How the compressed bytes were encoded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Mode {
    /// Vertex data: `count` elements of `stride` bytes (a multiple of 4, at most 256).
    Attributes,
    /// A triangle list's indices (2 or 4 bytes each, a multiple of 3 of them).
    Triangles,
    /// Any index sequence (2 or 4 bytes each).
    Indices,
}

impl Mode {
    /// The name the extension uses, e.g. `ATTRIBUTES`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Attributes => "ATTRIBUTES",
            Self::Triangles => "TRIANGLES",
            Self::Indices => "INDICES",
        }
    }
}

/// The extension object of one buffer view.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) struct Compressed {
    pub buffer: usize,
    pub byte_offset: u64,
    pub byte_length: u64,
    pub byte_stride: usize,
    pub count: u64,
    pub mode: Mode,
    pub filter: Filter,
}

impl Compressed {
    /// Bytes of the decoded view (`None` on overflow).
    pub fn decoded_bytes(&self) -> Option<u64> {
        self.count.checked_mul(self.byte_stride as u64)
    }
}

/// A decoded view: its bytes and, for vertex data, its stride.
pub(super) struct DecodedView {
    pub bytes: Vec<u8>,
    pub byte_stride: Option<usize>,
}

/// The extension's buffer index of `view`, if it has a readable one (for `used_buffers`).
pub(super) fn source_buffer(view: &json::buffer::View) -> Option<Option<usize>> {
    let object = extension_object(view)?;
    Some(object.get("buffer").and_then(json::Value::as_u64).and_then(|b| usize::try_from(b).ok()))
}

fn extension_object(view: &json::buffer::View) -> Option<&json::Value> {
    view.extensions.as_ref()?.others.get(EXTENSION)
}

/// Reads the extension object of `view`: `None` without one, `Err` with a message when it is
/// malformed (missing or out-of-range fields, a stride or filter its mode does not allow).
pub(super) fn parse(view: &json::buffer::View) -> Option<Result<Compressed, String>> {
    extension_object(view).map(parse_object)
}

fn parse_object(value: &json::Value) -> Result<Compressed, String> {
    let object = value.as_object().ok_or("is not an object")?;
    let uint = |key: &str| -> Result<Option<u64>, String> {
        match object.get(key) {
            None => Ok(None),
            Some(v) => v.as_u64().map(Some).ok_or_else(|| format!("has a {key} that is not a non-negative integer")),
        }
    };
    let required = |key: &str| uint(key)?.ok_or_else(|| format!("lacks {key}"));
    let buffer = usize::try_from(required("buffer")?).map_err(|_| "has a buffer index that is too large")?;
    let byte_stride = usize::try_from(required("byteStride")?).map_err(|_| "has a byteStride that is too large")?;
    let mode = match object.get("mode").and_then(json::Value::as_str) {
        Some("ATTRIBUTES") => Mode::Attributes,
        Some("TRIANGLES") => Mode::Triangles,
        Some("INDICES") => Mode::Indices,
        Some(other) => return Err(format!("has an unknown mode '{other}'")),
        None => return Err("lacks mode".into()),
    };
    let filter = match object.get("filter").map(|f| f.as_str().ok_or("has a filter that is not a string")) {
        None | Some(Ok("NONE")) => Filter::None,
        Some(Ok("OCTAHEDRAL")) => Filter::Octahedral,
        Some(Ok("QUATERNION")) => Filter::Quaternion,
        Some(Ok("EXPONENTIAL")) => Filter::Exponential,
        Some(Ok(other)) => return Err(format!("has an unknown filter '{other}'")),
        Some(Err(e)) => return Err(e.into()),
    };
    let compressed = Compressed {
        buffer,
        byte_offset: uint("byteOffset")?.unwrap_or(0),
        byte_length: required("byteLength")?,
        byte_stride,
        count: required("count")?,
        mode,
        filter,
    };
    check_layout(&compressed)?;
    Ok(compressed)
}

/// The strides, counts and filters each mode allows (the spec's, which the decoder relies on).
fn check_layout(c: &Compressed) -> Result<(), String> {
    let stride = c.byte_stride;
    match c.mode {
        Mode::Attributes if stride == 0 || stride > 256 || !stride.is_multiple_of(4) => {
            return Err(format!("has byteStride {stride}; ATTRIBUTES needs a multiple of 4 from 4 to 256"));
        }
        Mode::Triangles | Mode::Indices if stride != 2 && stride != 4 => {
            return Err(format!("has byteStride {stride}; {} needs 2 or 4", c.mode.name()));
        }
        Mode::Triangles if !c.count.is_multiple_of(3) => {
            return Err(format!("has count {} for TRIANGLES, which is not a multiple of 3", c.count));
        }
        _ => {}
    }
    if c.mode != Mode::Attributes && c.filter != Filter::None {
        return Err(format!("uses filter {} with mode {} (filters need ATTRIBUTES)", c.filter.name(), c.mode.name()));
    }
    meshopt_filters::check_stride(c.filter, stride)
}

/// Decodes every compressed view among `views` (indices into the document's buffer views),
/// in parallel, from the loaded `buffers`. Returns one entry per buffer view of the document.
pub(super) fn decode_views(
    ctx: &Ctx,
    root: &json::Root,
    views: &[usize],
    buffers: &[Buffer],
) -> Result<Vec<Option<DecodedView>>, ImportError> {
    let mut jobs = Vec::new();
    for &index in views {
        let Some(view) = root.buffer_views.get(index) else { continue };
        let Some(parsed) = parse(view) else { continue };
        let compressed =
            parsed.map_err(|e| ctx.malformed(format!("buffer view {index}: its {EXTENSION} object {e}")))?;
        jobs.push((index, compressed));
    }
    jobs.sort_unstable_by_key(|(index, _)| *index);
    jobs.dedup_by_key(|(index, _)| *index);
    // The whole plan must fit before any view is decoded; each view reserves its share below.
    let mut planned: u64 = 0;
    for (index, c) in &jobs {
        if c.count > ctx.limits.max_accessor_elements {
            return Err(ctx.limit(format!(
                "buffer view {index} ({EXTENSION}) declares {} elements, the limit is {}",
                c.count, ctx.limits.max_accessor_elements
            )));
        }
        planned = planned.saturating_add(reserved_bytes(c));
    }
    ctx.check_fits(planned, || format!("decoding {} {EXTENSION} buffer views", jobs.len()))?;
    let decoded: Vec<_> = jobs
        .par_iter()
        .map(|(index, c)| {
            let source = buffers.get(c.buffer).map(Buffer::bytes).ok_or_else(|| {
                ctx.malformed(format!(
                    "buffer view {index}: {EXTENSION} names buffer {}, which does not exist",
                    c.buffer
                ))
            })?;
            decode_view(ctx, *index, c, source).map(|bytes| (*index, bytes))
        })
        .collect();
    let mut out: Vec<Option<DecodedView>> = std::iter::repeat_with(|| None).take(root.buffer_views.len()).collect();
    for result in decoded {
        let (index, view) = result?;
        if let Some(slot) = out.get_mut(index) {
            *slot = Some(view);
        }
    }
    Ok(out)
}

/// What decoding `c` reserves: the decoded bytes, twice where the decoder's typed output is
/// copied into bytes (vertex data and triangle indices).
fn reserved_bytes(c: &Compressed) -> u64 {
    let decoded = c.decoded_bytes().unwrap_or(u64::MAX);
    match c.mode {
        Mode::Attributes | Mode::Triangles => decoded.saturating_mul(2),
        Mode::Indices => decoded,
    }
}

fn decode_view(ctx: &Ctx, index: usize, c: &Compressed, buffer: &[u8]) -> Result<DecodedView, ImportError> {
    let bad =
        |message: String| ctx.malformed(format!("buffer view {index} ({EXTENSION}, {}): {message}", c.mode.name()));
    let end = c.byte_offset.checked_add(c.byte_length);
    let range = usize::try_from(c.byte_offset).ok().zip(end.and_then(|e| usize::try_from(e).ok()));
    let source = range.and_then(|(start, end)| buffer.get(start..end)).ok_or_else(|| {
        bad(format!(
            "compressed bytes {}..{} lie outside buffer {}, which holds {} bytes",
            c.byte_offset,
            c.byte_offset.saturating_add(c.byte_length),
            c.buffer,
            buffer.len()
        ))
    })?;
    let count = usize::try_from(c.count).map_err(|_| bad("count is too large".into()))?;
    let decoded_bytes = c.decoded_bytes().ok_or_else(|| bad("count * byteStride overflows".into()))?;
    ctx.reserve(reserved_bytes(c), || format!("decoding buffer view {index} ({decoded_bytes} bytes, {EXTENSION})"))?;
    let corrupt = |e: String| bad(format!("the compressed data is corrupt ({e})"));
    let mut bytes = match c.mode {
        Mode::Attributes => decode_attributes(source, count, c.byte_stride).map_err(corrupt)?,
        Mode::Triangles if c.byte_stride == 2 => {
            let indices = meshopt::decode_index_buffer::<u16>(source, count).map_err(|e| corrupt(e.to_string()))?;
            indices.iter().flat_map(|i| i.to_le_bytes()).collect()
        }
        Mode::Triangles => {
            let indices = meshopt::decode_index_buffer::<u32>(source, count).map_err(|e| corrupt(e.to_string()))?;
            indices.iter().flat_map(|i| i.to_le_bytes()).collect()
        }
        Mode::Indices => decode_index_sequence(source, count, c.byte_stride).map_err(corrupt)?,
    };
    meshopt_filters::apply(c.filter, &mut bytes, c.byte_stride);
    let byte_stride = (c.mode == Mode::Attributes).then_some(c.byte_stride);
    Ok(DecodedView { bytes, byte_stride })
}

/// One vertex of `N` bytes, the element type meshoptimizer's decoder writes.
#[derive(Clone, Copy)]
struct Element<const N: usize>([u8; N]);

impl<const N: usize> Default for Element<N> {
    fn default() -> Self {
        Self([0; N])
    }
}

fn decode_elements<const N: usize>(source: &[u8], count: usize) -> Result<Vec<u8>, String> {
    let elements = meshopt::decode_vertex_buffer::<Element<N>>(source, count).map_err(|e| e.to_string())?;
    let mut bytes = Vec::with_capacity(count.saturating_mul(N));
    for element in &elements {
        bytes.extend_from_slice(&element.0);
    }
    Ok(bytes)
}

/// The vertex codec with a stride known only at run time: one instance per allowed stride.
fn decode_attributes(source: &[u8], count: usize, stride: usize) -> Result<Vec<u8>, String> {
    macro_rules! by_stride {
        ($($n:literal)*) => {
            match stride {
                $($n => decode_elements::<$n>(source, count),)*
                _ => Err(format!("byteStride {stride} is not supported")),
            }
        };
    }
    by_stride!(
        4 8 12 16 20 24 28 32 36 40 44 48 52 56 60 64 68 72 76 80 84 88 92 96 100 104 108 112 116 120 124 128
        132 136 140 144 148 152 156 160 164 168 172 176 180 184 188 192 196 200 204 208 212 216 220 224 228 232
        236 240 244 248 252 256
    )
}

/// The INDICES codec (meshoptimizer's `decodeIndexSequence`, which the `meshopt` crate does
/// not wrap): a header byte, one zigzag varint delta per index against one of two baselines,
/// and a 4-byte tail.
fn decode_index_sequence(source: &[u8], count: usize, stride: usize) -> Result<Vec<u8>, String> {
    const HEADER: u8 = 0xd0;
    const MAX_VERSION: u8 = 1;
    if (source.len() as u64) < 1 + count as u64 + 4 {
        return Err(format!("{} bytes cannot hold {count} indices", source.len()));
    }
    let header = source.first().copied().unwrap_or(0);
    if header & 0xf0 != HEADER || header & 0x0f > MAX_VERSION {
        return Err(format!("header byte {header:#04x} is not an index sequence's"));
    }
    let data_end = source.len() - 4;
    let mut at = 1;
    let mut last = [0_u32; 2];
    let mut out = Vec::with_capacity(count.saturating_mul(stride));
    for _ in 0..count {
        if at >= data_end {
            return Err("the data ends before the last index".into());
        }
        let mut v = read_vbyte(source, &mut at);
        let baseline = usize::from(v & 1 == 1);
        v >>= 1;
        let delta = (v >> 1) ^ (v & 1).wrapping_neg();
        let index = last[baseline].wrapping_add(delta);
        last[baseline] = index;
        if stride == 2 {
            #[allow(clippy::cast_possible_truncation, reason = "16-bit indices keep the low bits, as the codec does")]
            out.extend_from_slice(&(index as u16).to_le_bytes());
        } else {
            out.extend_from_slice(&index.to_le_bytes());
        }
    }
    if at != data_end {
        return Err(format!("{} bytes are left between the indices and the tail", data_end.abs_diff(at)));
    }
    Ok(out)
}

/// A little-endian base-128 varint of at most 5 bytes; bytes past the end read as 0.
fn read_vbyte(source: &[u8], at: &mut usize) -> u32 {
    let mut next = || {
        let byte = source.get(*at).copied().unwrap_or(0);
        *at += 1;
        byte
    };
    let lead = next();
    if lead < 128 {
        return u32::from(lead);
    }
    let mut result = u32::from(lead & 127);
    let mut shift = 7;
    for _ in 0..4 {
        let group = next();
        result |= u32::from(group & 127).wrapping_shl(shift);
        shift += 7;
        if group < 128 {
            break;
        }
    }
    result
}

#[cfg(test)]
mod tests {
    use super::*;

    /// meshoptimizer's `encodeIndexSequence`, simplified to always use baseline 0.
    fn encode_index_sequence(indices: &[u32]) -> Vec<u8> {
        let mut out = vec![0xd1];
        let mut last = 0_u32;
        for &index in indices {
            let d = index.wrapping_sub(last);
            let zigzag = (d << 1) ^ ((d as i32 >> 31) as u32);
            let mut v = zigzag << 1; // baseline 0
            last = index;
            while v >= 128 {
                out.push((v & 127) as u8 | 128);
                v >>= 7;
            }
            out.push(v as u8);
        }
        out.extend([0; 4]);
        out
    }

    #[test]
    fn index_sequences_round_trip() {
        let indices = [0_u32, 1, 2, 2, 1, 3, 70_000, 5, 0, 123_456_789];
        let encoded = encode_index_sequence(&indices);
        let decoded = decode_index_sequence(&encoded, indices.len(), 4).expect("decodes");
        let back: Vec<u32> =
            decoded.chunks_exact(4).map(|b| u32::from_le_bytes(b.try_into().expect("4 bytes"))).collect();
        assert_eq!(back, indices);
        let short = decode_index_sequence(&encoded, 6, 2).expect_err("count does not match the data");
        assert!(short.contains("left"), "{short}");
        let small = encode_index_sequence(&indices[..6]);
        let decoded = decode_index_sequence(&small, 6, 2).expect("decodes");
        assert_eq!(decoded, [0, 0, 1, 0, 2, 0, 2, 0, 1, 0, 3, 0]);
    }

    #[test]
    fn malformed_index_sequences_are_errors() {
        assert!(decode_index_sequence(&[], 0, 2).is_err());
        assert!(decode_index_sequence(&[0xa0, 0, 0, 0, 0, 0], 1, 2).is_err(), "wrong header");
        assert!(decode_index_sequence(&[0xd1, 0xff, 0xff, 0, 0, 0, 0], 5, 4).is_err(), "too short");
        // Varints that run into the tail: no panic, an error.
        assert!(decode_index_sequence(&[0xd1, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff], 2, 4).is_err());
    }

    #[test]
    fn extension_objects_are_checked() {
        let parse = |text: &str| parse_object(&json::deserialize::from_str(text).expect("JSON"));
        let good = parse(r#"{"buffer": 0, "byteLength": 10, "byteStride": 8, "count": 4, "mode": "ATTRIBUTES"}"#);
        assert_eq!(
            good,
            Ok(Compressed {
                buffer: 0,
                byte_offset: 0,
                byte_length: 10,
                byte_stride: 8,
                count: 4,
                mode: Mode::Attributes,
                filter: Filter::None
            })
        );
        for (text, needle) in [
            (r#"{"buffer": 0, "byteLength": 1, "byteStride": 6, "count": 1, "mode": "ATTRIBUTES"}"#, "byteStride 6"),
            (r#"{"buffer": 0, "byteLength": 1, "byteStride": 2, "count": 4, "mode": "TRIANGLES"}"#, "multiple of 3"),
            (r#"{"buffer": 0, "byteLength": 1, "byteStride": 2, "count": 3, "mode": "LINES"}"#, "LINES"),
            (r#"{"buffer": 0, "byteLength": 1, "byteStride": 4, "count": 3}"#, "lacks mode"),
            (r#"{"buffer": -1, "byteLength": 1, "byteStride": 4, "count": 3, "mode": "INDICES"}"#, "buffer"),
            (
                r#"{"buffer": 0, "byteLength": 1, "byteStride": 4, "count": 3, "mode": "INDICES", "filter": "EXPONENTIAL"}"#,
                "filters need ATTRIBUTES",
            ),
            (
                r#"{"buffer": 0, "byteLength": 1, "byteStride": 12, "count": 3, "mode": "ATTRIBUTES", "filter": "OCTAHEDRAL"}"#,
                "OCTAHEDRAL",
            ),
        ] {
            let error = parse(text).expect_err(text);
            assert!(error.contains(needle), "{text}: '{error}' lacks '{needle}'");
        }
    }

    #[test]
    fn vertex_data_round_trips_through_the_codec() {
        let vertices: Vec<[u8; 12]> = (0..100_u8).map(|i| [i, 2, 3, 4, i, 0, 0, 1, 255 - i, 9, 9, 9]).collect();
        let encoded = meshopt::encode_vertex_buffer(&vertices).expect("encodes");
        let decoded = decode_attributes(&encoded, vertices.len(), 12).expect("decodes");
        assert_eq!(decoded, vertices.concat());
        let mut corrupt = encoded.clone();
        corrupt.truncate(encoded.len() / 2);
        assert!(decode_attributes(&corrupt, vertices.len(), 12).is_err());
    }
}
