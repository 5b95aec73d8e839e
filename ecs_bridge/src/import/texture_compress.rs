//! Block compression of imported textures, cached in the project.
//!
//! Each texture use gets a role from the material slots that use it ([`use_roles`]: only a
//! normal map -> BC5, only occlusion -> BC4, anything else -> BC7, sRGB for colour). Before any
//! image is decoded, each use looks its key up in the cache ([`crate::texture_cache`]); an image
//! whose uses all hit is never decoded. Misses are decoded as before, then encoded on the CPU
//! in parallel (rayon; the importer has no GPU device) and written to the cache. A compressed
//! texture keeps no RGBA8 pixels: the renderer uploads the blocks, or decodes them where the
//! device cannot sample BC. Images whose sides are not multiples of 4 stay RGBA8, as do the
//! inputs of specular-glossiness bakes (which read texels) and the bakes' outputs.
//!
//! Compression needs a cache folder ([`TextureCompression::cache_dir`]; the editor passes its
//! project's): without one every import would encode again, so textures stay RGBA8. It is on
//! by default; `EDITOR_TEXTURE_COMPRESSION=off` (or `enabled: false`) turns it off.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use image::RgbaImage;
use rayon::prelude::*;
use renderer::block_texture::{self, BlockFormat, BlockTexture, TextureRole};
use renderer::{ColorSpace, TextureData};

use super::{Ctx, ImportStats, ImportedMaterial};
use crate::texture_cache::{self, CacheKey};

/// Environment variable: `off` (or `0`, `false`) turns texture compression off by default.
pub const COMPRESSION_ENV: &str = "EDITOR_TEXTURE_COMPRESSION";

/// Whether and where imports block-compress textures.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TextureCompression {
    /// On unless [`COMPRESSION_ENV`] says `off`.
    pub enabled: bool,
    /// The cache folder (a project's `.editor/cache/textures`); `None`: no compression.
    pub cache_dir: Option<PathBuf>,
}

impl Default for TextureCompression {
    fn default() -> Self {
        let off = std::env::var(COMPRESSION_ENV)
            .is_ok_and(|v| matches!(v.to_ascii_lowercase().as_str(), "off" | "0" | "false" | "no"));
        Self { enabled: !off, cache_dir: None }
    }
}

impl TextureCompression {
    /// The cache folder when compression is on.
    pub fn active_dir(&self) -> Option<&Path> {
        if self.enabled { self.cache_dir.as_deref() } else { None }
    }
}

/// The role of each texture use (by use index), from the slots of `materials` (whose texture
/// fields are still use indices); `None` for uses that must keep their pixels (`keep`).
pub(super) fn use_roles(materials: &[ImportedMaterial], uses: usize, keep: &[usize]) -> Vec<Option<TextureRole>> {
    // Per use: (used as normal map, as occlusion, as anything else).
    let mut seen = vec![(false, false, false); uses];
    for m in materials {
        // The layers' textures read several channels (clear coat red, its roughness green,
        // specular and sheen roughness alpha) except the coat's normal map.
        let [specular, specular_color, clearcoat, clearcoat_roughness, clearcoat_normal, sheen_color, sheen_roughness] =
            m.layer_textures;
        let slots = [
            (m.base_color_texture, 2),
            (m.metallic_roughness_texture, 2),
            (m.emissive_texture, 2),
            (m.normal_texture, 0),
            (m.occlusion_texture, 1),
            (specular, 2),
            (specular_color, 2),
            (clearcoat, 2),
            (clearcoat_roughness, 2),
            (clearcoat_normal, 0),
            (sheen_color, 2),
            (sheen_roughness, 2),
        ];
        for (slot, kind) in slots {
            if let Some(entry) = slot.and_then(|r| seen.get_mut(r.texture)) {
                match kind {
                    0 => entry.0 = true,
                    1 => entry.1 = true,
                    _ => entry.2 = true,
                }
            }
        }
    }
    let mut roles: Vec<_> = seen
        .into_iter()
        .map(|use_kinds| {
            Some(match use_kinds {
                (true, false, false) => TextureRole::Normal,
                (false, true, false) => TextureRole::Occlusion,
                _ => TextureRole::General,
            })
        })
        .collect();
    for &k in keep {
        if let Some(role) = roles.get_mut(k) {
            *role = None;
        }
    }
    roles
}

/// A use's cache entry: its key and format, and the blocks when the cache had them.
pub(super) struct Lookup {
    pub key: CacheKey,
    pub format: BlockFormat,
    pub hit: Option<Arc<BlockTexture>>,
}

/// The import's texture cache, when compression is on.
pub(super) struct Cache<'a> {
    ctx: &'a Ctx<'a>,
    dir: &'a Path,
}

impl<'a> Cache<'a> {
    pub fn new(ctx: &'a Ctx<'a>) -> Option<Self> {
        Some(Self { ctx, dir: ctx.limits.textures.active_dir()? })
    }

    /// Looks a use up; a damaged entry is a warning (and a miss: it is encoded again). `None`
    /// for a KTX2 image that is blocks already ([`super::ktx2_image::keeps_blocks`]): those are
    /// used as they are, never encoded or cached.
    pub fn lookup(
        &self,
        source: &[u8],
        role: TextureRole,
        space: ColorSpace,
        mipmaps: bool,
        label: &str,
    ) -> Option<Lookup> {
        if super::ktx2_image::keeps_blocks(source) {
            return None;
        }
        let format = BlockFormat::for_role(role, space);
        let key = CacheKey::new(source, format, space, mipmaps);
        let hit = match texture_cache::load(self.dir, key) {
            Ok(hit) => hit.map(Arc::new),
            Err(e) => {
                self.ctx.warn(format!("texture cache: {e}; texture '{label}' is encoded again"));
                None
            }
        };
        Some(Lookup { key, format, hit })
    }

    /// The texture of a cache hit: blocks, no pixels.
    pub fn hit_texture(
        &self,
        blocks: Arc<BlockTexture>,
        template: TextureData,
    ) -> Result<TextureData, super::ImportError> {
        self.ctx.reserve(blocks.byte_len(), || format!("cached blocks of texture '{}'", template.label))?;
        Ok(TextureData {
            width: blocks.width,
            height: blocks.height,
            rgba8: Vec::new(),
            compressed: Some(blocks),
            ..template
        })
    }

    /// Encodes `jobs` (texture index, key, format) in parallel, stores each in the cache and
    /// swaps the texture's pixels for its blocks; textures not a multiple of 4 are left as they are.
    pub fn encode_all(
        &self,
        textures: &mut [TextureData],
        jobs: Vec<(usize, CacheKey, BlockFormat)>,
        stats: &mut ImportStats,
    ) -> Result<(), super::ImportError> {
        let started = Instant::now();
        let mut job_of: Vec<Option<(CacheKey, BlockFormat)>> = vec![None; textures.len()];
        for (index, key, format) in jobs {
            if let Some(t) = textures.get(index)
                && block_texture::can_compress(t.width, t.height)
            {
                // The mip chain (a third more than the pixels) and the blocks.
                let bytes = t.rgba8.len() as u64 / 3 + format.level_bytes(t.width, t.height) as u64 * 4 / 3;
                self.ctx.reserve(bytes, || format!("block-compressing texture '{}'", t.label))?;
                job_of[index] = Some((key, format));
            }
        }
        let encoded = job_of.iter().flatten().count();
        textures.par_iter_mut().zip(job_of).filter_map(|(t, job)| Some((t, job?))).for_each(|(t, (key, format))| {
            let Some(image) = RgbaImage::from_raw(t.width, t.height, std::mem::take(&mut t.rgba8)) else { return };
            let blocks = block_texture::cpu::encode(image, format, t.sampler.mipmaps);
            if let Err(e) = texture_cache::store(self.dir, key, &blocks) {
                self.ctx.warn(format!("texture cache: cannot write '{}': {e}", t.label));
            }
            t.compressed = Some(Arc::new(blocks));
        });
        stats.textures_encoded += encoded;
        stats.texture_encode_time += started.elapsed();
        // Encoding costs what the pixels cost (bounded by the limits); a first import of large
        // textures must not time out for it.
        self.ctx.exclude_from_time_limit(started.elapsed());
        Ok(())
    }
}
