//! Parallel, bounded decoding of PNG/JPEG images to RGBA8 for both importers.
//!
//! The header is read first so that an image over `max_image_pixels` is refused before its
//! pixels are allocated; the decoder also runs with an allocation limit.

use std::borrow::Cow;
use std::io::Cursor;
use std::time::Instant;

use rayon::prelude::*;

use super::{Ctx, ImportError, ImportStats};

/// An encoded image and a name for messages.
pub(super) struct Encoded<'a> {
    pub label: String,
    pub bytes: Cow<'a, [u8]>,
}

#[derive(Clone)]
pub(super) struct Decoded {
    pub width: u32,
    pub height: u32,
    pub rgba8: Vec<u8>,
}

/// Decodes all images in parallel, one result per input, in order.
pub(super) fn decode_all(ctx: &Ctx, images: &[Encoded], stats: &mut ImportStats) -> Vec<Result<Decoded, ImportError>> {
    let started = Instant::now();
    let results: Vec<_> = images.par_iter().map(|image| decode(ctx, image)).collect();
    stats.image_decode_time += started.elapsed();
    stats.images_decoded += results.iter().filter(|r| r.is_ok()).count();
    results
}

fn decode(ctx: &Ctx, image: &Encoded) -> Result<Decoded, ImportError> {
    let fail = |message: String| ImportError::Image { path: ctx.path.to_owned(), image: image.label.clone(), message };
    let reader = || {
        image::ImageReader::new(Cursor::new(&image.bytes[..]))
            .with_guessed_format()
            .map_err(|e| fail(format!("cannot read: {e}")))
    };
    let probe = reader()?;
    let Some(format) = probe.format() else {
        return Err(fail("unknown image format (PNG and JPEG are supported)".into()));
    };
    if !matches!(format, image::ImageFormat::Png | image::ImageFormat::Jpeg) {
        return Err(fail(format!("{format:?} images are not supported (PNG and JPEG are)")));
    }
    let (width, height) = probe.into_dimensions().map_err(|e| fail(format!("invalid {format:?} header: {e}")))?;
    let pixels = u64::from(width) * u64::from(height);
    if pixels == 0 {
        return Err(fail(format!("image is empty ({width}x{height})")));
    }
    if pixels > ctx.limits.max_image_pixels {
        return Err(ctx.limit(format!(
            "image {} is {width}x{height} = {pixels} pixels, the limit is {}",
            image.label, ctx.limits.max_image_pixels
        )));
    }
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(width);
    limits.max_image_height = Some(height);
    // Enough for 16-bit RGBA plus the RGBA8 copy.
    limits.max_alloc = Some(pixels.saturating_mul(12).saturating_add(1 << 20));
    let mut decoder = reader()?;
    decoder.limits(limits);
    let decoded = decoder.decode().map_err(|e| fail(format!("cannot decode {format:?}: {e}")))?;
    let rgba = decoded.into_rgba8();
    Ok(Decoded { width: rgba.width(), height: rgba.height(), rgba8: rgba.into_raw() })
}
