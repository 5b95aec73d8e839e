//! Encode/decode quality of each format on a synthetic image with smooth gradients, edges
//! and fine detail, and the layout of padded small mips.

use image::RgbaImage;

use super::cpu::{decode_all, decode_level, encode};
use super::{BlockFormat, compare_channels};

/// Gradients, a hard diagonal edge, a fine sine pattern and an alpha ramp.
pub(crate) fn test_image(size: u32) -> RgbaImage {
    RgbaImage::from_fn(size, size, |x, y| {
        let (u, v) = (x as f32 / size as f32, y as f32 / size as f32);
        let edge = if x > y { 60.0 } else { 0.0 };
        let fine = ((x as f32 * 0.7).sin() * (y as f32 * 0.45).cos()) * 25.0;
        let c = |base: f32| (base + edge + fine).clamp(0.0, 255.0) as u8;
        image::Rgba([c(u * 180.0), c(v * 180.0), c((1.0 - u) * 150.0), 255])
    })
}

/// A normal map: a bumpy surface's unit normals, xy in rg, z in b.
pub(crate) fn normal_image(size: u32) -> RgbaImage {
    RgbaImage::from_fn(size, size, |x, y| {
        let (dx, dy) = ((x as f32 * 0.2).cos() * 0.5, (y as f32 * 0.13).sin() * 0.5);
        let n = glam::Vec3::new(-dx, -dy, 1.0).normalize();
        let e = |c: f32| ((c * 0.5 + 0.5) * 255.0).round() as u8;
        image::Rgba([e(n.x), e(n.y), e(n.z), 255])
    })
}

#[test]
fn every_format_decodes_close_to_its_source() {
    let colour = test_image(64);
    let normal = normal_image(64);
    // (format, source, channels compared, least PSNR in dB, largest mean error)
    let cases = [
        (BlockFormat::Bc7Srgb, &colour, &[0, 1, 2][..], 38.0, 3.0),
        (BlockFormat::Bc7, &colour, &[0, 1, 2], 38.0, 3.0),
        (BlockFormat::Bc5, &normal, &[0, 1], 40.0, 3.0),
        (BlockFormat::Bc4, &colour, &[0], 40.0, 3.0),
        // Read from KTX2 files, not chosen by the importer: BC1/BC3 colour is 565.
        (BlockFormat::Bc1Srgb, &colour, &[0, 1, 2], 33.0, 4.5),
        (BlockFormat::Bc3, &colour, &[0, 1, 2, 3], 33.0, 4.5),
    ];
    for (format, source, channels, least_psnr, most_error) in cases {
        let blocks = encode(source.clone(), format, true);
        blocks.validate().expect("a valid chain");
        assert_eq!(blocks.levels.len(), 7, "{format:?}: 64 down to 1");
        let decoded = decode_level(&blocks, 0);
        let (mean_error, psnr) = compare_channels(source.as_raw(), decoded.as_raw(), channels);
        println!("{format:?}: mean error {mean_error:.2}, PSNR {psnr:.1} dB");
        assert!(psnr >= least_psnr, "{format:?}: PSNR {psnr:.1} dB under {least_psnr}");
        assert!(mean_error < most_error, "{format:?}: mean error {mean_error:.2}");
    }
}

#[test]
fn alpha_survives_bc7() {
    let mut image = test_image(32);
    image.pixels_mut().enumerate().for_each(|(i, p)| p.0[3] = (i % 256) as u8);
    let decoded = decode_level(&encode(image.clone(), BlockFormat::Bc7, false), 0);
    let (mean_error, _) = compare_channels(image.as_raw(), decoded.as_raw(), &[3]);
    assert!(mean_error < 4.0, "alpha mean error {mean_error}");
}

#[test]
fn small_mips_are_padded_blocks_and_decode_to_their_size() {
    let blocks = encode(test_image(12), BlockFormat::Bc4, true);
    let sizes: Vec<_> = blocks.levels.iter().map(Vec::len).collect();
    // 12x12 = 9 blocks, 6x6 = 4, 3x3 = 1, 1x1 = 1; 8 bytes each.
    assert_eq!(sizes, [72, 32, 8, 8]);
    let decoded = decode_all(&blocks);
    let dims: Vec<_> = decoded.iter().map(RgbaImage::dimensions).collect();
    assert_eq!(dims, [(12, 12), (6, 6), (3, 3), (1, 1)]);
    assert!(decoded.iter().all(|l| l.pixels().all(|p| p.0[1] == 0 && p.0[3] == 255)), "BC4 reads (r, 0, 0, 1)");
}

#[test]
fn a_damaged_chain_is_refused() {
    let mut blocks = encode(test_image(8), BlockFormat::Bc7, true);
    blocks.levels[1].pop();
    assert!(blocks.validate().is_err());
    blocks.levels.truncate(0);
    assert!(blocks.validate().is_err());
}

#[test]
fn formats_have_distinct_codes_and_switch_colour_space_only_where_they_can() {
    use crate::assets::ColorSpace;
    for format in BlockFormat::ALL {
        assert_eq!(BlockFormat::from_code(format.code()), Some(format));
        let srgb = format.in_color_space(ColorSpace::Srgb);
        let linear = format.in_color_space(ColorSpace::Linear);
        assert_eq!((srgb.block_bytes(), linear.block_bytes()), (format.block_bytes(), format.block_bytes()));
        assert_eq!(linear.color_space(), ColorSpace::Linear, "{format:?}");
    }
    assert_eq!(BlockFormat::Bc1.in_color_space(ColorSpace::Srgb), BlockFormat::Bc1Srgb);
    assert_eq!(BlockFormat::Bc7Srgb.in_color_space(ColorSpace::Linear), BlockFormat::Bc7);
    assert_eq!(BlockFormat::Bc5.in_color_space(ColorSpace::Srgb), BlockFormat::Bc5, "BC5 has no sRGB flavour");
    assert_eq!(BlockFormat::Bc1.block_bytes(), 8);
    assert_eq!(BlockFormat::Bc3Srgb.block_bytes(), 16);
}
