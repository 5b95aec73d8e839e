//! KTX2 texture images (glTF's KHR_texture_basisu): BC1/BC3/BC4/BC5/BC7 payloads are kept as
//! the blocks they are, every mip level included (no re-encode); Basis Universal payloads
//! (ETC1S/BasisLZ, UASTC) are transcoded to BC7 with the pure-Rust `basisu` crate; RGBA8
//! payloads are read as pixels (encoded like any PNG afterwards). Zstandard-supercompressed
//! levels are inflated with `ruzstd`, each to exactly the length its index declares.
//!
//! The container is parsed by the `ktx2` crate; every size the file declares is checked against
//! the import's limits and reserved from its budget before anything is allocated, and a
//! malformed file is an [`ImportError::Image`] saying what is wrong, never a panic (the Basis
//! transcoder, the one piece that reads the payload's own tables, runs under `catch_unwind`).
//! An image whose sides are not multiples of 4 cannot be kept as blocks: its level 0 is decoded
//! to RGBA8 instead.

use std::io::Read as _;
use std::panic::{AssertUnwindSafe, catch_unwind};

use ktx2::{ColorModel, Format, SupercompressionScheme, TransferFunction};
use renderer::ColorSpace;
use renderer::block_texture::{self, BlockFormat, BlockTexture};

use super::images::Decoded;
use super::{Ctx, ImportError};

/// Whether `bytes` start with the KTX2 identifier.
pub(super) fn is_ktx2(bytes: &[u8]) -> bool {
    bytes.starts_with(&ktx2::MAGIC)
}

/// What the payload of a KTX2 file is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Payload {
    Blocks(BlockFormat),
    Rgba8,
    /// ETC1S (BasisLZ) or UASTC, transcoded to BC7.
    Basis,
}

/// The header facts decoding relies on, checked.
struct Layout {
    payload: Payload,
    width: u32,
    height: u32,
    levels: usize,
    zstd: bool,
    color_space: ColorSpace,
}

/// The bytes decoding `bytes` reserves (every level inflated plus the output), from its
/// header; `None` when the header is unreadable (an error of its own when decoded).
pub(super) fn planned_bytes(bytes: &[u8]) -> Option<u64> {
    let reader = ktx2::Reader::new(bytes).ok()?;
    let layout = layout(&reader).ok()?;
    Some(output_bytes(&layout).saturating_mul(2))
}

/// Whether `bytes` are a KTX2 image that [`decode`] keeps as blocks (a BC or Basis Universal
/// payload whose sides are multiples of 4). A malformed file is not: it fails when decoded.
pub(super) fn keeps_blocks(bytes: &[u8]) -> bool {
    is_ktx2(bytes)
        && ktx2::Reader::new(bytes)
            .ok()
            .and_then(|r| layout(&r).ok())
            .is_some_and(|l| l.payload != Payload::Rgba8 && block_texture::can_compress(l.width, l.height))
}

/// Decodes a KTX2 image: blocks (`Decoded::blocks`) where its payload is block-compressed or
/// Basis Universal and its sides are multiples of 4, else RGBA8 pixels of level 0.
pub(super) fn decode(ctx: &Ctx, label: &str, bytes: &[u8]) -> Result<Decoded, ImportError> {
    let fail = |message: String| ImportError::Image { path: ctx.path.to_owned(), image: label.to_owned(), message };
    let reader = ktx2::Reader::new(bytes).map_err(|e| fail(format!("not a valid KTX2 file: {e}")))?;
    let layout = layout(&reader).map_err(fail)?;
    let pixels = u64::from(layout.width) * u64::from(layout.height);
    if pixels > ctx.limits.max_image_pixels {
        return Err(ctx.limit(format!(
            "image {label} is {}x{} = {pixels} pixels, the limit is {} (max_image_pixels)",
            layout.width, layout.height, ctx.limits.max_image_pixels
        )));
    }
    ctx.reserve(output_bytes(&layout).saturating_mul(2), || {
        format!("decoding KTX2 image {label} ({}x{} pixels)", layout.width, layout.height)
    })?;
    let blocks = match layout.payload {
        Payload::Basis => transcode_basis(&reader, &layout).map_err(fail)?,
        Payload::Blocks(format) => read_blocks(&reader, &layout, format).map_err(fail)?,
        Payload::Rgba8 => {
            let level = level_bytes(&reader, &layout, 0, layout.width as usize * layout.height as usize * 4);
            return Ok(Decoded {
                width: layout.width,
                height: layout.height,
                rgba8: level.map_err(fail)?,
                blocks: None,
            });
        }
    };
    if block_texture::can_compress(blocks.width, blocks.height) {
        blocks.validate().map_err(|e| fail(format!("blocks do not match the header: {e}")))?;
        return Ok(Decoded { width: blocks.width, height: blocks.height, rgba8: Vec::new(), blocks: Some(blocks) });
    }
    let rgba = block_texture::cpu::decode_level(&blocks, 0);
    Ok(Decoded { width: rgba.width(), height: rgba.height(), rgba8: rgba.into_raw(), blocks: None })
}

/// The checked layout of a 2D texture this importer reads.
fn layout(reader: &ktx2::Reader<&[u8]>) -> Result<Layout, String> {
    let header = reader.header();
    let (width, height) = (header.pixel_width, header.pixel_height);
    if height == 0 || header.pixel_depth > 0 {
        return Err(format!("a {}D texture; only 2D textures are supported", if height == 0 { 1 } else { 3 }));
    }
    if header.layer_count > 1 || header.face_count != 1 {
        return Err(format!(
            "{} layers and {} faces; only single 2D images are supported (no arrays or cube maps)",
            header.layer_count, header.face_count
        ));
    }
    let full_chain = 32 - width.max(height).leading_zeros();
    let levels = header.level_count.max(1);
    if levels > full_chain {
        return Err(format!("{levels} mip levels for {width}x{height} (at most {full_chain})"));
    }
    let transfer = reader.transfer_function();
    let color_space = if transfer == Some(TransferFunction::SRGB) { ColorSpace::Srgb } else { ColorSpace::Linear };
    // (The `ktx2` crate's constants wrap `NonZero`s: compared with `==`, not matched.)
    let payload = match header.format {
        None => {
            let model = reader.color_model();
            if model != Some(ColorModel::ETC1S) && model != Some(ColorModel::UASTC) {
                return Err(format!(
                    "vkFormat UNDEFINED with colour model {model:?}: not Basis Universal (ETC1S or UASTC)"
                ));
            }
            Payload::Basis
        }
        Some(format) => match block_format(format) {
            Some(block) => Payload::Blocks(block),
            None if format == Format::R8G8B8A8_UNORM || format == Format::R8G8B8A8_SRGB => Payload::Rgba8,
            None => {
                return Err(format!(
                    "vkFormat {format:?} is not supported (BC1, BC3, BC4, BC5, BC7, R8G8B8A8 or Basis Universal are)"
                ));
            }
        },
    };
    let zstd = match header.supercompression_scheme {
        None => false,
        Some(scheme) if scheme == SupercompressionScheme::Zstandard => true,
        Some(scheme) if scheme == SupercompressionScheme::BasisLZ && payload == Payload::Basis => false,
        Some(other) => {
            return Err(format!("supercompression {other:?} is not supported here (none or Zstandard are)"));
        }
    };
    if reader.levels().len() != levels as usize {
        return Err(format!("the level index has {} entries for {levels} levels", reader.levels().len()));
    }
    Ok(Layout { payload, width, height, levels: levels as usize, zstd, color_space })
}

/// The block format of a vkFormat this importer keeps as blocks (BC1 RGB and RGBA alike:
/// both are sampled as BC1 RGBA).
fn block_format(format: Format) -> Option<BlockFormat> {
    let table = [
        (Format::BC1_RGB_UNORM_BLOCK, BlockFormat::Bc1),
        (Format::BC1_RGBA_UNORM_BLOCK, BlockFormat::Bc1),
        (Format::BC1_RGB_SRGB_BLOCK, BlockFormat::Bc1Srgb),
        (Format::BC1_RGBA_SRGB_BLOCK, BlockFormat::Bc1Srgb),
        (Format::BC3_UNORM_BLOCK, BlockFormat::Bc3),
        (Format::BC3_SRGB_BLOCK, BlockFormat::Bc3Srgb),
        (Format::BC4_UNORM_BLOCK, BlockFormat::Bc4),
        (Format::BC5_UNORM_BLOCK, BlockFormat::Bc5),
        (Format::BC7_UNORM_BLOCK, BlockFormat::Bc7),
        (Format::BC7_SRGB_BLOCK, BlockFormat::Bc7Srgb),
    ];
    table.into_iter().find(|(f, _)| *f == format).map(|(_, block)| block)
}

/// Bytes of the decoded output: every level's blocks (16 bytes a block at most), or RGBA8
/// level 0.
fn output_bytes(layout: &Layout) -> u64 {
    let level_size = |i: usize| ((layout.width >> i).max(1), (layout.height >> i).max(1));
    match layout.payload {
        Payload::Rgba8 => u64::from(layout.width) * u64::from(layout.height) * 4,
        Payload::Blocks(format) => (0..layout.levels)
            .map(level_size)
            .map(|(w, h)| format.level_bytes(w, h) as u64)
            .fold(0, u64::saturating_add),
        Payload::Basis => (0..layout.levels)
            .map(level_size)
            .map(|(w, h)| BlockFormat::Bc7.level_bytes(w, h) as u64)
            .fold(0, u64::saturating_add),
    }
}

/// Level `level`'s bytes, inflated when Zstandard-supercompressed; they must be exactly `expected`.
fn level_bytes(
    reader: &ktx2::Reader<&[u8]>,
    layout: &Layout,
    level: usize,
    expected: usize,
) -> Result<Vec<u8>, String> {
    let Some(data) = reader.levels().nth(level) else { return Err(format!("mip {level} is missing")) };
    if !layout.zstd {
        if data.data.len() != expected {
            return Err(format!("mip {level} has {} bytes, its size needs {expected}", data.data.len()));
        }
        return Ok(data.data.to_vec());
    }
    if data.uncompressed_byte_length != expected as u64 {
        return Err(format!(
            "mip {level} declares {} bytes uncompressed, its size needs {expected}",
            data.uncompressed_byte_length
        ));
    }
    let mut decoder =
        ruzstd::StreamingDecoder::new(data.data).map_err(|e| format!("mip {level}: invalid Zstandard data: {e}"))?;
    let mut out = Vec::with_capacity(expected);
    // One byte more than expected is read, so a longer stream is caught.
    (&mut decoder)
        .take(expected as u64 + 1)
        .read_to_end(&mut out)
        .map_err(|e| format!("mip {level}: invalid Zstandard data: {e}"))?;
    if out.len() != expected {
        return Err(format!("mip {level} inflates to {} bytes, its size needs {expected}", out.len()));
    }
    Ok(out)
}

/// Every level of a BC payload, as stored.
fn read_blocks(reader: &ktx2::Reader<&[u8]>, layout: &Layout, format: BlockFormat) -> Result<BlockTexture, String> {
    let mut texture = BlockTexture { format, width: layout.width, height: layout.height, levels: Vec::new() };
    for level in 0..layout.levels {
        let (w, h) = texture.level_size(level);
        texture.levels.push(level_bytes(reader, layout, level, format.level_bytes(w, h))?);
    }
    Ok(texture)
}

/// Every level of an ETC1S or UASTC payload transcoded to BC7 (sRGB where the file's
/// transfer function says so).
fn transcode_basis(reader: &ktx2::Reader<&[u8]>, layout: &Layout) -> Result<BlockTexture, String> {
    // UASTC levels are 16 bytes a block (as BC7): the transcoder allocates what a level
    // declares, so the declarations are checked first. ETC1S levels (BasisLZ) declare none.
    if reader.color_model() == Some(ColorModel::UASTC) {
        for (level, data) in reader.levels().enumerate() {
            let (w, h) = ((layout.width >> level).max(1), (layout.height >> level).max(1));
            let expected = BlockFormat::Bc7.level_bytes(w, h) as u64;
            let declared = if layout.zstd { data.uncompressed_byte_length } else { data.data.len() as u64 };
            if declared != expected {
                return Err(format!("UASTC mip {level} declares {declared} bytes, its size needs {expected}"));
            }
        }
    }
    let bytes = reader.data();
    let format = if layout.color_space == ColorSpace::Srgb { BlockFormat::Bc7Srgb } else { BlockFormat::Bc7 };
    let transcode = || -> Result<Vec<Vec<u8>>, String> {
        let transcoder = basisu::Transcoder::new(bytes).map_err(|e| format!("invalid Basis Universal data: {e:?}"))?;
        if transcoder.base_dimensions() != (layout.width, layout.height) || transcoder.is_video() {
            return Err("the Basis Universal payload does not match the KTX2 header".into());
        }
        (0..layout.levels as u32)
            .map(|level| {
                transcoder
                    .transcode(level, basisu::TargetFormat::Bc7Rgba, basisu::DecodeFlags::NONE)
                    .map_err(|e| format!("mip {level}: cannot transcode Basis Universal data to BC7: {e:?}"))
            })
            .collect()
    };
    // basisu reads the payload's own tables; a malformed one must not take the import down.
    let levels = catch_unwind(AssertUnwindSafe(transcode))
        .unwrap_or_else(|_| Err("the Basis Universal transcoder failed on malformed data".into()))?;
    Ok(BlockTexture { format, width: layout.width, height: layout.height, levels })
}

/// A KTX2 texture's blocks read in the colour space of the material slot using them (BC7, BC1
/// and BC3 bits mean the same in both).
pub(super) fn in_color_space(blocks: BlockTexture, color_space: ColorSpace) -> BlockTexture {
    BlockTexture { format: blocks.format.in_color_space(color_space), ..blocks }
}
