//! Parallel, bounded decoding of PNG, JPEG and WebP images to RGBA8 for the importers, and of
//! KTX2 images ([`super::ktx2_image`]), whose blocks glTF keeps as they are.
//!
//! The header is read first: the decoded size is reserved from the import's memory budget
//! and an image over `max_image_pixels` is refused before its pixels are allocated; the
//! decoder also runs with an allocation limit.

use std::io::Cursor;
use std::time::Instant;

use image::ImageDecoder as _;
use rayon::prelude::*;

use renderer::block_texture::{self, BlockTexture};

use super::{Ctx, ImportError, ImportStats, ktx2_image};

/// An encoded image and a name for messages.
#[derive(Clone)]
pub(super) struct Encoded<'a> {
    pub label: String,
    pub bytes: EncodedBytes<'a>,
}

/// Where an encoded image's bytes are: in a glTF buffer, or a file of their own.
#[derive(Clone)]
pub(super) enum EncodedBytes<'a> {
    Borrowed(&'a [u8]),
    File(std::sync::Arc<Vec<u8>>),
}

impl AsRef<[u8]> for EncodedBytes<'_> {
    fn as_ref(&self) -> &[u8] {
        match self {
            Self::Borrowed(bytes) => bytes,
            Self::File(bytes) => bytes,
        }
    }
}

#[derive(Clone)]
pub(super) struct Decoded {
    pub width: u32,
    pub height: u32,
    /// Empty when the image is `blocks`.
    pub rgba8: Vec<u8>,
    /// A KTX2 image's BC blocks with their mips, used as they are (glTF only: see
    /// [`decode_all_keeping_blocks`]).
    pub blocks: Option<BlockTexture>,
}

impl Decoded {
    /// Bytes of the pixels or blocks (what a copy costs).
    pub fn byte_len(&self) -> u64 {
        self.rgba8.len() as u64 + self.blocks.as_ref().map_or(0, BlockTexture::byte_len)
    }
}

/// Decodes all images in parallel, one result per input, in order.
/// Images that cannot be decoded are `Err`s among the results. The memory budget is checked
/// for all images together (from their headers) before any is decoded: the outer `Err`.
pub(super) fn decode_all(
    ctx: &Ctx,
    images: &[Encoded],
    stats: &mut ImportStats,
) -> Result<Vec<Result<Decoded, ImportError>>, ImportError> {
    let mut results = decode_all_keeping_blocks(ctx, images, stats)?;
    for decoded in results.iter_mut().flatten() {
        if let Some(blocks) = decoded.blocks.take() {
            let rgba = block_texture::cpu::decode_level(&blocks, 0);
            ctx.reserve(rgba.as_raw().len() as u64, || "decoding KTX2 blocks to pixels".to_owned())?;
            decoded.rgba8 = rgba.into_raw();
        }
    }
    Ok(results)
}

/// [`decode_all`], except that KTX2 images with BC blocks (or transcoded to BC7) keep them
/// in [`Decoded::blocks`] with no pixels.
pub(super) fn decode_all_keeping_blocks(
    ctx: &Ctx,
    images: &[Encoded],
    stats: &mut ImportStats,
) -> Result<Vec<Result<Decoded, ImportError>>, ImportError> {
    let started = Instant::now();
    let planned = images.par_iter().filter_map(|image| planned_bytes(ctx, image)).reduce(|| 0, u64::saturating_add);
    ctx.check_fits(planned, || format!("decoding {} images", images.len()))?;
    let results: Vec<_> = images.par_iter().map(|image| decode(ctx, image)).collect();
    stats.image_decode_time += started.elapsed();
    stats.images_decoded += results.iter().filter(|r| r.is_ok()).count();
    Ok(results)
}

/// The bytes decoding `image` reserves, from its header; `None` if the header is unreadable
/// or the image is over the pixel limit (an error of its own).
fn planned_bytes(ctx: &Ctx, image: &Encoded) -> Option<u64> {
    if ktx2_image::is_ktx2(image.bytes.as_ref()) {
        return ktx2_image::planned_bytes(image.bytes.as_ref());
    }
    let reader = image::ImageReader::new(Cursor::new(image.bytes.as_ref())).with_guessed_format().ok()?;
    let decoder = header(ctx, reader).ok()?;
    let (width, height) = decoder.dimensions();
    (u64::from(width) * u64::from(height) <= ctx.limits.max_image_pixels).then(|| decoded_bytes(&decoder))
}

/// A decoder that has read the image's header (and nothing more), with allocation limits.
fn header<'a>(
    ctx: &Ctx,
    mut reader: image::ImageReader<Cursor<&'a [u8]>>,
) -> image::ImageResult<impl image::ImageDecoder + 'a> {
    // The decoder's own allocations stay within what the pixel limit allows: 16-bit RGBA
    // plus the RGBA8 copy, and a little for its tables.
    let mut limits = image::Limits::default();
    limits.max_alloc = Some(ctx.limits.max_image_pixels.saturating_mul(12).saturating_add(1 << 20));
    reader.limits(limits);
    reader.into_decoder()
}

/// The decoded pixels in the file's own layout, then their RGBA8 copy unless they are RGBA8.
fn decoded_bytes(decoder: &impl image::ImageDecoder) -> u64 {
    let (width, height) = decoder.dimensions();
    let pixels = u64::from(width) * u64::from(height);
    let copy_bytes = if decoder.color_type() == image::ColorType::Rgba8 { 0 } else { pixels.saturating_mul(4) };
    decoder.total_bytes().saturating_add(copy_bytes)
}

fn decode(ctx: &Ctx, image: &Encoded) -> Result<Decoded, ImportError> {
    if ktx2_image::is_ktx2(image.bytes.as_ref()) {
        return ktx2_image::decode(ctx, &image.label, image.bytes.as_ref());
    }
    let fail = |message: String| ImportError::Image { path: ctx.path.to_owned(), image: image.label.clone(), message };
    let reader = image::ImageReader::new(Cursor::new(image.bytes.as_ref()))
        .with_guessed_format()
        .map_err(|e| fail(format!("cannot read: {e}")))?;
    let Some(format) = reader.format() else {
        return Err(fail("unknown image format (PNG, JPEG, WebP and KTX2 are supported)".into()));
    };
    if !matches!(format, image::ImageFormat::Png | image::ImageFormat::Jpeg | image::ImageFormat::WebP) {
        return Err(fail(format!("{format:?} images are not supported (PNG, JPEG and WebP are)")));
    }
    let decoder = header(ctx, reader).map_err(|e| fail(format!("invalid {format:?} header: {e}")))?;
    let (width, height) = decoder.dimensions();
    let pixels = u64::from(width) * u64::from(height);
    if pixels == 0 {
        return Err(fail(format!("image is empty ({width}x{height})")));
    }
    let max_pixels = ctx.limits.max_image_pixels;
    if pixels > max_pixels {
        return Err(ctx.limit(format!(
            "image {} is {width}x{height} = {pixels} pixels, the limit is {max_pixels} (max_image_pixels)",
            image.label
        )));
    }
    ctx.reserve(decoded_bytes(&decoder), || format!("decoding image {} ({width}x{height} pixels)", image.label))?;
    let decoded =
        image::DynamicImage::from_decoder(decoder).map_err(|e| fail(format!("cannot decode {format:?}: {e}")))?;
    let rgba = decoded.into_rgba8();
    Ok(Decoded { width: rgba.width(), height: rgba.height(), rgba8: rgba.into_raw(), blocks: None })
}
