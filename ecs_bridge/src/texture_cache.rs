//! The project's cache of block-compressed textures (`PROJECT/.editor/cache/textures/`): one
//! file per encoded texture, named by a 128-bit key of the source image's bytes and every
//! setting that shaped the blocks (format, colour space, mips, encoder version), so a second
//! import or a reopen reads the blocks and decodes no image.
//!
//! File: a 52-byte header (magic, file version, key, format, size, level count, payload length,
//! CRC-32 of the payload) and the levels' blocks back to back. Files are written atomically
//! ([`crate::atomic_file`]); one that is short, damaged or for another key is reported as
//! [`CacheError`] (the importer warns and encodes again, overwriting it). Deleting the folder is
//! always safe.

use std::path::{Path, PathBuf};

use renderer::ColorSpace;
use renderer::block_texture::{BlockFormat, BlockTexture, ENCODER_VERSION};

/// Where a project keeps its texture cache, relative to the project folder.
pub const CACHE_DIR: &str = ".editor/cache/textures";
const MAGIC: &[u8; 4] = b"EBCT";
const FILE_VERSION: u32 = 1;
const HEADER_BYTES: usize = 52;

/// The project's texture cache folder.
pub fn cache_dir_of_project(project_root: &Path) -> PathBuf {
    project_root.join(CACHE_DIR)
}

/// A cached texture's identity.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct CacheKey(pub [u8; 16]);

impl CacheKey {
    /// The key of `source` (the encoded image file's bytes) encoded as `format` in
    /// `color_space`, with or without mips, by this [`ENCODER_VERSION`].
    pub fn new(source: &[u8], format: BlockFormat, color_space: ColorSpace, mipmaps: bool) -> Self {
        let settings = [format.code(), u8::from(color_space == ColorSpace::Srgb), u8::from(mipmaps)];
        Self(hash128(&[source, &settings, ENCODER_VERSION.as_bytes()]))
    }

    fn file_name(self) -> String {
        let hex: String = self.0.iter().map(|b| format!("{b:02x}")).collect();
        format!("{hex}.bctex")
    }
}

/// Why a cache file was not used.
#[derive(Debug, thiserror::Error)]
pub enum CacheError {
    #[error("cannot read {path}: {error}")]
    Io { path: PathBuf, error: std::io::Error },
    #[error("{path} is damaged ({reason})")]
    Damaged { path: PathBuf, reason: String },
}

/// The cached blocks of `key` in `dir`: `Ok(None)` when there are none.
pub fn load(dir: &Path, key: CacheKey) -> Result<Option<BlockTexture>, CacheError> {
    let path = dir.join(key.file_name());
    let bytes = match std::fs::read(&path) {
        Ok(bytes) => bytes,
        Err(error) if error.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(error) => return Err(CacheError::Io { path, error }),
    };
    parse(&bytes, key).map(Some).map_err(|reason| CacheError::Damaged { path, reason })
}

/// Writes `blocks` as the cache entry of `key` (atomically); returns the file's path.
pub fn store(dir: &Path, key: CacheKey, blocks: &BlockTexture) -> Result<PathBuf, crate::scene_file::FileError> {
    let path = dir.join(key.file_name());
    crate::atomic_file::write_atomic(&path, &serialize(key, blocks))?;
    Ok(path)
}

/// The file's bytes: header, then every level's blocks.
pub fn serialize(key: CacheKey, blocks: &BlockTexture) -> Vec<u8> {
    let payload_len = blocks.byte_len();
    let mut out = Vec::with_capacity(HEADER_BYTES + payload_len as usize);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&FILE_VERSION.to_le_bytes());
    out.extend_from_slice(&key.0);
    out.extend_from_slice(&[blocks.format.code(), 0, 0, 0]);
    out.extend_from_slice(&blocks.width.to_le_bytes());
    out.extend_from_slice(&blocks.height.to_le_bytes());
    out.extend_from_slice(&(blocks.levels.len() as u32).to_le_bytes());
    out.extend_from_slice(&payload_len.to_le_bytes());
    let mut crc = crc32fast::Hasher::new();
    blocks.levels.iter().for_each(|l| crc.update(l));
    out.extend_from_slice(&crc.finalize().to_le_bytes());
    debug_assert_eq!(out.len(), HEADER_BYTES);
    blocks.levels.iter().for_each(|l| out.extend_from_slice(l));
    out
}

fn parse(bytes: &[u8], key: CacheKey) -> Result<BlockTexture, String> {
    if bytes.len() < HEADER_BYTES {
        return Err(format!("{} bytes, shorter than the header", bytes.len()));
    }
    let u32_at = |at: usize| u32::from_le_bytes([bytes[at], bytes[at + 1], bytes[at + 2], bytes[at + 3]]);
    if &bytes[0..4] != MAGIC {
        return Err("not a texture cache file".into());
    }
    if u32_at(4) != FILE_VERSION {
        return Err(format!("file version {}, this editor reads {FILE_VERSION}", u32_at(4)));
    }
    if bytes[8..24] != key.0 {
        return Err("the key in the file is not its name's".into());
    }
    let format = BlockFormat::from_code(bytes[24]).ok_or_else(|| format!("unknown format {}", bytes[24]))?;
    let (width, height, level_count) = (u32_at(28), u32_at(32), u32_at(36));
    let mut len_bytes = [0_u8; 8];
    len_bytes.copy_from_slice(&bytes[40..48]);
    let payload_len = u64::from_le_bytes(len_bytes);
    let payload = &bytes[HEADER_BYTES..];
    if payload.len() as u64 != payload_len {
        return Err(format!("{} bytes of blocks, the header says {payload_len}", payload.len()));
    }
    if crc32fast::hash(payload) != u32_at(48) {
        return Err("checksum mismatch".into());
    }
    let mut texture = BlockTexture { format, width, height, levels: Vec::new() };
    if level_count == 0 || level_count > 32 || !renderer::block_texture::can_compress(width, height) {
        return Err(format!("{width}x{height} with {level_count} levels"));
    }
    let mut rest = payload;
    for level in 0..level_count as usize {
        let (w, h) = texture.level_size(level);
        let size = format.level_bytes(w, h);
        if rest.len() < size {
            return Err(format!("mip {level} is cut short"));
        }
        let (this, next) = rest.split_at(size);
        texture.levels.push(this.to_vec());
        rest = next;
    }
    if !rest.is_empty() {
        return Err(format!("{} bytes after the last level", rest.len()));
    }
    texture.validate()?;
    Ok(texture)
}

/// A 128-bit hash of `parts` (each length-prefixed): two 64-bit multiply-xorshift lanes over
/// 8-byte words, then a final avalanche. Stable across builds and platforms (unlike std's
/// hasher), fast on large images; not cryptographic, which a cache key does not need.
fn hash128(parts: &[&[u8]]) -> [u8; 16] {
    const P1: u64 = 0x9E37_79B9_7F4A_7C15;
    const P2: u64 = 0xC2B2_AE3D_27D4_EB4F;
    let (mut a, mut b) = (0x243F_6A88_85A3_08D3_u64, 0x1319_8A2E_0370_7344_u64);
    let mut mix = |w: u64| {
        a = (a ^ w).wrapping_mul(P1);
        a ^= a >> 29;
        b = (b ^ w.rotate_left(23)).wrapping_mul(P2);
        b ^= b >> 32;
    };
    for part in parts {
        mix(part.len() as u64);
        let mut words = part.chunks_exact(8);
        for w in &mut words {
            let mut word = [0_u8; 8];
            word.copy_from_slice(w);
            mix(u64::from_le_bytes(word));
        }
        let mut tail = [0_u8; 8];
        tail[..words.remainder().len()].copy_from_slice(words.remainder());
        mix(u64::from_le_bytes(tail) ^ 0xFF);
    }
    let fin = |mut x: u64, y: u64| {
        x ^= y.rotate_left(17);
        x ^= x >> 33;
        x = x.wrapping_mul(0xFF51_AFD7_ED55_8CCD);
        x ^= x >> 33;
        x = x.wrapping_mul(0xC4CE_B9FE_1A85_EC53);
        x ^ (x >> 33)
    };
    let (ha, hb) = (fin(a, b), fin(b, a));
    let mut out = [0_u8; 16];
    out[..8].copy_from_slice(&ha.to_le_bytes());
    out[8..].copy_from_slice(&hb.to_le_bytes());
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> BlockTexture {
        let image = image::RgbaImage::from_fn(8, 8, |x, y| image::Rgba([x as u8 * 30, y as u8 * 30, 7, 255]));
        renderer::block_texture::cpu::encode(image, BlockFormat::Bc7Srgb, true)
    }

    #[test]
    fn keys_differ_with_source_and_every_setting() {
        let key = |src: &[u8], f, s, m| CacheKey::new(src, f, s, m);
        let base = key(b"png bytes", BlockFormat::Bc7Srgb, ColorSpace::Srgb, true);
        assert_eq!(base, key(b"png bytes", BlockFormat::Bc7Srgb, ColorSpace::Srgb, true));
        assert_ne!(base, key(b"png bytez", BlockFormat::Bc7Srgb, ColorSpace::Srgb, true));
        assert_ne!(base, key(b"png bytes", BlockFormat::Bc7, ColorSpace::Srgb, true));
        assert_ne!(base, key(b"png bytes", BlockFormat::Bc7Srgb, ColorSpace::Linear, true));
        assert_ne!(base, key(b"png bytes", BlockFormat::Bc7Srgb, ColorSpace::Srgb, false));
    }

    #[test]
    fn a_file_reads_back_and_every_damage_is_caught() {
        let key = CacheKey::new(b"x", BlockFormat::Bc7Srgb, ColorSpace::Srgb, true);
        let blocks = sample();
        let bytes = serialize(key, &blocks);
        assert_eq!(parse(&bytes, key).expect("reads back"), blocks);
        for cut in [0, 10, HEADER_BYTES, bytes.len() - 1] {
            assert!(parse(&bytes[..cut], key).is_err(), "truncated to {cut}");
        }
        let mut flipped = bytes.clone();
        let last = flipped.len() - 1;
        flipped[last] ^= 1;
        assert!(parse(&flipped, key).expect_err("a flipped byte").contains("checksum"));
        let other = CacheKey::new(b"y", BlockFormat::Bc7Srgb, ColorSpace::Srgb, true);
        assert!(parse(&bytes, other).is_err(), "another key's file");
        let mut grown = bytes;
        grown.push(0);
        assert!(parse(&grown, key).is_err(), "trailing bytes");
    }
}
