//! Block-compressed (BC4, BC5, BC7; BC1 and BC3 as read from KTX2 files) material textures:
//! formats, the encoded mip chain, and the CPU ([`cpu`]) and GPU ([`gpu`]) encoders of the
//! `block_compression` crate (a port of Intel's ISPC kernels).
//!
//! A texture's role picks its format ([`BlockFormat::for_role`]): a normal map keeps two
//! channels in BC5 (the shader rebuilds z, flag bit 9 of its texture slot), an occlusion map
//! one in BC4, everything else is BC7 (sRGB for colour). Only images whose sides are multiples
//! of 4 are encoded ([`can_compress`]); the others stay RGBA8. Mip levels below 4 texels are
//! encoded padded to one block (edge texels repeated), as the GPU stores them. Where the
//! device cannot sample BC formats the scene decodes the blocks to RGBA8 ([`cpu::decode_level`]).

pub mod cpu;
pub mod gpu;

use block_compression::{BC7Settings, CompressionVariant};

use crate::assets::ColorSpace;

/// Names what the encoder does, so cached blocks made by another version are not reused.
/// Change it whenever the encoder, its settings or the mip filter change.
pub const ENCODER_VERSION: &str = "block_compression 0.11.0, BC7 fast (opaque/alpha), triangle mips, v1";

/// What a material uses a texture for, as far as its compression cares.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TextureRole {
    /// Base colour, emissive, metallic-roughness, ORM packs, or several uses at once.
    General,
    /// Only ever a normal map: x and y kept, z rebuilt in the shader.
    Normal,
    /// Only ever an occlusion map: the red channel kept.
    Occlusion,
}

/// The block formats the editor encodes (BC7, BC5, BC4) or reads from KTX2 files (all).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BlockFormat {
    Bc7Srgb,
    Bc7,
    /// Two channels (normal maps).
    Bc5,
    /// One channel (occlusion).
    Bc4,
    /// BC1 (DXT1) colour with 1-bit alpha, sRGB.
    Bc1Srgb,
    Bc1,
    /// BC3 (DXT5) colour plus a BC4-style alpha block, sRGB.
    Bc3Srgb,
    Bc3,
}

impl BlockFormat {
    pub const ALL: [Self; 8] =
        [Self::Bc7Srgb, Self::Bc7, Self::Bc5, Self::Bc4, Self::Bc1Srgb, Self::Bc1, Self::Bc3Srgb, Self::Bc3];

    pub fn for_role(role: TextureRole, color_space: ColorSpace) -> Self {
        match (role, color_space) {
            (TextureRole::Normal, _) => Self::Bc5,
            (TextureRole::Occlusion, _) => Self::Bc4,
            (TextureRole::General, ColorSpace::Srgb) => Self::Bc7Srgb,
            (TextureRole::General, ColorSpace::Linear) => Self::Bc7,
        }
    }

    pub fn wgpu_format(self) -> wgpu::TextureFormat {
        match self {
            Self::Bc7Srgb => wgpu::TextureFormat::Bc7RgbaUnormSrgb,
            Self::Bc7 => wgpu::TextureFormat::Bc7RgbaUnorm,
            Self::Bc5 => wgpu::TextureFormat::Bc5RgUnorm,
            Self::Bc4 => wgpu::TextureFormat::Bc4RUnorm,
            Self::Bc1Srgb => wgpu::TextureFormat::Bc1RgbaUnormSrgb,
            Self::Bc1 => wgpu::TextureFormat::Bc1RgbaUnorm,
            Self::Bc3Srgb => wgpu::TextureFormat::Bc3RgbaUnormSrgb,
            Self::Bc3 => wgpu::TextureFormat::Bc3RgbaUnorm,
        }
    }

    /// The same blocks read in `color_space` where the format has both flavours (BC7, BC1,
    /// BC3; their bits are the same); BC4 and BC5 stay linear.
    pub fn in_color_space(self, color_space: ColorSpace) -> Self {
        let srgb = color_space == ColorSpace::Srgb;
        match self {
            Self::Bc7Srgb | Self::Bc7 => {
                if srgb {
                    Self::Bc7Srgb
                } else {
                    Self::Bc7
                }
            }
            Self::Bc1Srgb | Self::Bc1 => {
                if srgb {
                    Self::Bc1Srgb
                } else {
                    Self::Bc1
                }
            }
            Self::Bc3Srgb | Self::Bc3 => {
                if srgb {
                    Self::Bc3Srgb
                } else {
                    Self::Bc3
                }
            }
            Self::Bc5 | Self::Bc4 => self,
        }
    }

    /// The colour space an RGBA8 copy of the decoded blocks is sampled in.
    pub fn color_space(self) -> ColorSpace {
        if matches!(self, Self::Bc7Srgb | Self::Bc1Srgb | Self::Bc3Srgb) {
            ColorSpace::Srgb
        } else {
            ColorSpace::Linear
        }
    }

    /// Bytes of one 4x4 block.
    pub fn block_bytes(self) -> u32 {
        if matches!(self, Self::Bc4 | Self::Bc1 | Self::Bc1Srgb) { 8 } else { 16 }
    }

    /// A stable number for files.
    pub fn code(self) -> u8 {
        match self {
            Self::Bc7Srgb => 1,
            Self::Bc7 => 2,
            Self::Bc5 => 3,
            Self::Bc4 => 4,
            Self::Bc1Srgb => 5,
            Self::Bc1 => 6,
            Self::Bc3Srgb => 7,
            Self::Bc3 => 8,
        }
    }

    pub fn from_code(code: u8) -> Option<Self> {
        Self::ALL.into_iter().find(|f| f.code() == code)
    }

    /// Whether the texture keeps only x and y of a normal (flag bit 9 of its slots).
    pub fn is_two_channel_normal(self) -> bool {
        self == Self::Bc5
    }

    /// The encoder's variant; BC7 keeps alpha only where the image has some.
    pub(crate) fn variant(self, has_alpha: bool) -> CompressionVariant {
        match self {
            Self::Bc7Srgb | Self::Bc7 if has_alpha => CompressionVariant::BC7(BC7Settings::alpha_fast()),
            Self::Bc7Srgb | Self::Bc7 => CompressionVariant::BC7(BC7Settings::opaque_fast()),
            Self::Bc5 => CompressionVariant::BC5,
            Self::Bc4 => CompressionVariant::BC4,
            Self::Bc1Srgb | Self::Bc1 => CompressionVariant::BC1,
            Self::Bc3Srgb | Self::Bc3 => CompressionVariant::BC3,
        }
    }

    /// Bytes of the blocks covering `width` x `height` texels.
    pub fn level_bytes(self, width: u32, height: u32) -> usize {
        width.div_ceil(4) as usize * height.div_ceil(4) as usize * self.block_bytes() as usize
    }
}

/// Whether an image of this size can be block-compressed (both sides multiples of 4).
pub fn can_compress(width: u32, height: u32) -> bool {
    width > 0 && height > 0 && width.is_multiple_of(4) && height.is_multiple_of(4)
}

/// An encoded mip chain: level `i` covers `max(1, width >> i)` x `max(1, height >> i)` texels
/// in whole 4x4 blocks, rows of blocks top first.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct BlockTexture {
    pub format: BlockFormat,
    pub width: u32,
    pub height: u32,
    pub levels: Vec<Vec<u8>>,
}

impl BlockTexture {
    /// Texels of mip level `level` (its blocks may cover more).
    pub fn level_size(&self, level: usize) -> (u32, u32) {
        let shift = u32::try_from(level).unwrap_or(u32::MAX).min(31);
        ((self.width >> shift).max(1), (self.height >> shift).max(1))
    }

    /// Bytes of all levels' blocks.
    pub fn byte_len(&self) -> u64 {
        self.levels.iter().map(|l| l.len() as u64).sum()
    }

    /// Checks the sizes the upload and the decoder rely on.
    pub fn validate(&self) -> Result<(), String> {
        if !can_compress(self.width, self.height) {
            return Err(format!("{}x{} is not a multiple of 4", self.width, self.height));
        }
        let full_chain = 32 - self.width.max(self.height).leading_zeros();
        if self.levels.is_empty() || self.levels.len() > full_chain as usize {
            return Err(format!("{} mip levels for {}x{}", self.levels.len(), self.width, self.height));
        }
        for (i, level) in self.levels.iter().enumerate() {
            let (w, h) = self.level_size(i);
            let expected = self.format.level_bytes(w, h);
            if level.len() != expected {
                return Err(format!("mip {i} has {} bytes, {w}x{h} {:?} needs {expected}", level.len(), self.format));
            }
        }
        Ok(())
    }
}

/// Mean absolute error and PSNR (dB) between two RGBA8 images over the given channels.
pub fn compare_channels(a: &[u8], b: &[u8], channels: &[usize]) -> (f64, f64) {
    let (mut abs, mut sq, mut n) = (0.0_f64, 0.0_f64, 0.0_f64);
    for (pa, pb) in a.chunks_exact(4).zip(b.chunks_exact(4)) {
        for &c in channels {
            let d = f64::from(pa[c]) - f64::from(pb[c]);
            abs += d.abs();
            sq += d * d;
            n += 1.0;
        }
    }
    let mse = sq / n.max(1.0);
    let psnr = if mse == 0.0 { f64::INFINITY } else { 10.0 * (255.0 * 255.0 / mse).log10() };
    (abs / n.max(1.0), psnr)
}

#[cfg(test)]
mod tests;
