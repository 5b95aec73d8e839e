//! CPU mip chains: each level halves the previous one (at least 1 texel) with a triangle
//! filter. The one mip generator of the crate: the RGBA8 upload path (`scene::textures`) and
//! the block encoders ([`crate::block_texture`]) both call it.

use image::{RgbaImage, imageops::FilterType};

/// `base` followed, when `mipmaps`, by every smaller level down to 1x1.
pub fn mip_chain(base: RgbaImage, mipmaps: bool) -> Vec<RgbaImage> {
    let mut levels = vec![base];
    if mipmaps {
        loop {
            let last = &levels[levels.len() - 1];
            if last.width() == 1 && last.height() == 1 {
                break;
            }
            let (w, h) = ((last.width() / 2).max(1), (last.height() / 2).max(1));
            let next = image::imageops::resize(last, w, h, FilterType::Triangle);
            levels.push(next);
        }
    }
    levels
}

/// `image` resampled to `size` x `size` (triangle filter) unless it already is.
pub fn resized_square(image: RgbaImage, size: u32) -> RgbaImage {
    if image.width() == size && image.height() == size {
        image
    } else {
        image::imageops::resize(&image, size, size, FilterType::Triangle)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_chain_halves_down_to_one_texel() {
        let sizes: Vec<_> = mip_chain(RgbaImage::new(12, 5), true).iter().map(|l| (l.width(), l.height())).collect();
        assert_eq!(sizes, [(12, 5), (6, 2), (3, 1), (1, 1)]);
        assert_eq!(mip_chain(RgbaImage::new(8, 8), false).len(), 1);
    }
}
