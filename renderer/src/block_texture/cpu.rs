//! The CPU block encoder and decoder: each mip level is split into strips of block rows that
//! rayon encodes in parallel (the block layout is row-major, so a strip is a contiguous run of
//! blocks).

use block_compression::{decode::decompress_blocks_as_rgba8, encode::compress_rgba8};
use image::RgbaImage;
use rayon::prelude::*;

use super::{BlockFormat, BlockTexture};
use crate::mips::mip_chain;

/// Block rows per parallel task.
const STRIP_BLOCK_ROWS: usize = 8;

/// Encodes `base` (its sides multiples of 4, see [`super::can_compress`]) and, when
/// `mipmaps`, its whole mip chain ([`mip_chain`]) into `format`.
pub fn encode(base: RgbaImage, format: BlockFormat, mipmaps: bool) -> BlockTexture {
    let (width, height) = base.dimensions();
    let has_alpha = base.pixels().any(|p| p.0[3] != 255);
    let levels = mip_chain(base, mipmaps).iter().map(|level| encode_level(level, format, has_alpha)).collect();
    BlockTexture { format, width, height, levels }
}

/// One level's blocks; a level whose sides are not multiples of 4 is padded by repeating its
/// last row and column.
pub fn encode_level(level: &RgbaImage, format: BlockFormat, has_alpha: bool) -> Vec<u8> {
    let padded = padded_to_blocks(level);
    let image = padded.as_ref().unwrap_or(level);
    let (width, height) = image.dimensions();
    let variant = format.variant(has_alpha);
    let row_bytes = format.level_bytes(width, 4);
    let mut blocks = vec![0_u8; format.level_bytes(width, height)];
    let stride = width as usize * 4;
    let texels = image.as_raw();
    blocks.par_chunks_mut(row_bytes * STRIP_BLOCK_ROWS).enumerate().for_each(|(strip, out)| {
        let rows = out.len() / row_bytes;
        let start = strip * STRIP_BLOCK_ROWS * 4 * stride;
        let input = &texels[start..start + rows * 4 * stride];
        compress_rgba8(variant, input, out, width, rows as u32 * 4, stride as u32);
    });
    blocks
}

/// `level` grown to whole blocks (edge texels repeated), or `None` when it already is.
pub(crate) fn padded_to_blocks(level: &RgbaImage) -> Option<RgbaImage> {
    let (w, h) = level.dimensions();
    let (pw, ph) = (w.div_ceil(4) * 4, h.div_ceil(4) * 4);
    ((pw, ph) != (w, h)).then(|| RgbaImage::from_fn(pw, ph, |x, y| *level.get_pixel(x.min(w - 1), y.min(h - 1))))
}

/// Mip level `level` decoded to RGBA8 at its texel size (BC4 and BC5 read as `(r, 0, 0, 1)`
/// and `(r, g, 0, 1)`, as the GPU samples them).
pub fn decode_level(texture: &BlockTexture, level: usize) -> RgbaImage {
    let (w, h) = texture.level_size(level);
    let (pw, ph) = (w.div_ceil(4) * 4, h.div_ceil(4) * 4);
    let mut rgba = vec![0_u8; pw as usize * ph as usize * 4];
    if let Some(blocks) = texture.levels.get(level)
        && blocks.len() == texture.format.level_bytes(w, h)
    {
        decompress_blocks_as_rgba8(texture.format.variant(true), pw, ph, blocks, &mut rgba);
    }
    if matches!(texture.format, BlockFormat::Bc4 | BlockFormat::Bc5) {
        rgba.chunks_exact_mut(4).for_each(|p| p[3] = 255);
    }
    let full = RgbaImage::from_raw(pw, ph, rgba).unwrap_or_else(|| RgbaImage::new(pw, ph));
    if (pw, ph) == (w, h) { full } else { image::imageops::crop_imm(&full, 0, 0, w, h).to_image() }
}

/// Every level decoded ([`decode_level`]).
pub fn decode_all(texture: &BlockTexture) -> Vec<RgbaImage> {
    (0..texture.levels.len()).map(|level| decode_level(texture, level)).collect()
}
