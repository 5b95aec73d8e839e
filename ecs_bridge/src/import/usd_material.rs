//! `UsdPreviewSurface` materials of a USD stage as [`MaterialDesc`]s.
//!
//! A mesh's material is the target of its `material:binding` (or its nearest ancestor's);
//! the material's `outputs:surface` connects to a `UsdPreviewSurface` shader whose
//! `diffuseColor`, `metallic`, `roughness`, `emissiveColor` and `opacity` inputs (authored
//! values, linear) are read. Each material prim is imported once. Inputs connected to
//! textures (`UsdUVTexture`) are not read yet: a warning says so and the authored or
//! default value is used.

use std::collections::HashMap;

use glam::Vec3;
use openusd::sdf::{self, Value};
use openusd::usd::{Prim, Stage};
use renderer::{AlphaMode, MaterialDesc, TextureData};

use super::usd::{float, text, usd_error, vec3};
use super::{Ctx, ImportError, ImportStats, ImportedMaterial};

/// The materials found so far, by material prim path.
pub(super) struct Materials<'a> {
    ctx: &'a Ctx<'a>,
    stage: &'a Stage,
    by_path: HashMap<String, Option<usize>>,
    materials: Vec<ImportedMaterial>,
}

impl<'a> Materials<'a> {
    pub fn new(ctx: &'a Ctx<'a>, stage: &'a Stage) -> Self {
        Self { ctx, stage, by_path: HashMap::new(), materials: Vec::new() }
    }

    /// The material bound to `prim` (or its nearest ancestor), imported on first use.
    pub fn bound(&mut self, prim: &Prim) -> Result<Option<usize>, ImportError> {
        let mut path = Some(prim.path().clone());
        while let Some(p) = path {
            if p == sdf::Path::abs_root() {
                break;
            }
            let targets = self.stage.prim(p.clone()).relationship("material:binding").targets().unwrap_or_default();
            if let Some(target) = targets.into_iter().next() {
                return self.material(&target);
            }
            path = p.parent();
        }
        Ok(None)
    }

    fn material(&mut self, path: &sdf::Path) -> Result<Option<usize>, ImportError> {
        let key = path.as_str().to_owned();
        if let Some(&known) = self.by_path.get(&key) {
            return Ok(known);
        }
        let material = self.stage.prim(path.clone());
        let surface = material.attribute("outputs:surface").connections().map_err(|e| usd_error(self.ctx, &e))?;
        let shader = surface.first().map(|p| self.stage.prim(p.prim_path()));
        let is_preview = shader.as_ref().is_some_and(|s| {
            s.attribute("info:id").get::<Value>().ok().flatten().and_then(|v| text(&v)).as_deref()
                == Some("UsdPreviewSurface")
        });
        let index = match shader.filter(|_| is_preview) {
            Some(shader) => {
                let desc = self.preview_surface(&key, &shader)?;
                self.materials.push(ImportedMaterial::from_desc(desc));
                Some(self.materials.len() - 1)
            }
            None => {
                self.ctx.warn(format!("material {key} has no UsdPreviewSurface shader; the default material is used"));
                None
            }
        };
        self.by_path.insert(key, index);
        Ok(index)
    }

    fn preview_surface(&self, label: &str, shader: &Prim) -> Result<MaterialDesc, ImportError> {
        let input = |name: &str| -> Result<Option<Value>, ImportError> {
            let attr = shader.attribute(format!("inputs:{name}").as_str());
            if !attr.connections().unwrap_or_default().is_empty() {
                self.ctx.warn(format!(
                    "material {label}: inputs:{name} is connected to a texture or node, which is not imported yet"
                ));
            }
            attr.get::<Value>().map_err(|e| usd_error(self.ctx, &e))
        };
        let finite01 = |v: f64| if v.is_finite() { v.clamp(0.0, 1.0) as f32 } else { 0.0 };
        let mut desc = MaterialDesc { label: label.to_owned(), ..MaterialDesc::default() };
        // UsdPreviewSurface's own defaults: diffuse 0.18 grey, roughness 0.5, metallic 0.
        let diffuse = input("diffuseColor")?.as_ref().and_then(vec3).unwrap_or(Vec3::splat(0.18));
        let diffuse = if diffuse.is_finite() { diffuse.clamp(Vec3::ZERO, Vec3::ONE) } else { Vec3::splat(0.18) };
        let opacity = input("opacity")?.as_ref().and_then(float).map_or(1.0, finite01);
        desc.base_color = diffuse.extend(opacity);
        desc.metallic = input("metallic")?.as_ref().and_then(float).map_or(0.0, finite01);
        desc.roughness = input("roughness")?.as_ref().and_then(float).map_or(0.5, finite01);
        let emissive = input("emissiveColor")?.as_ref().and_then(vec3).unwrap_or(Vec3::ZERO);
        desc.emissive = if emissive.is_finite() { emissive.max(Vec3::ZERO) } else { Vec3::ZERO };
        let threshold = input("opacityThreshold")?.as_ref().and_then(float).map_or(0.0, finite01);
        desc.alpha_mode = if threshold > 0.0 {
            AlphaMode::Mask { cutoff: threshold }
        } else if opacity < 1.0 {
            AlphaMode::Blend
        } else {
            AlphaMode::Opaque
        };
        Ok(desc)
    }

    /// The materials and (none yet) textures, in index order.
    pub fn finish(self, _stats: &mut ImportStats) -> (Vec<ImportedMaterial>, Vec<TextureData>) {
        (self.materials, Vec::new())
    }
}
