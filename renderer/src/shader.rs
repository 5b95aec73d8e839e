//! WGSL sources: the embedded copies, the one `#import` mechanism, tier conditionals and
//! naga validation that reports file, line and column.
//!
//! Directives (each alone on its line): `#import "common/x.inc.wgsl"` pastes a file once per
//! shader (a cycle or a missing file is an error); `#if NAME` / `#else` / `#endif` keep lines by
//! whether `NAME` is defined (nesting allowed). The renderer defines `FULL_TIER` in the full tier.

use std::collections::HashSet;
use std::path::{Path, PathBuf};

use wgpu::naga;

/// Every WGSL file shipped with the renderer, embedded at build time.
pub const EMBEDDED: &[(&str, &str)] = &[
    ("common/camera.inc.wgsl", include_str!("../../shaders/common/camera.inc.wgsl")),
    ("common/scene.inc.wgsl", include_str!("../../shaders/common/scene.inc.wgsl")),
    ("common/material.inc.wgsl", include_str!("../../shaders/common/material.inc.wgsl")),
    ("common/brdf.inc.wgsl", include_str!("../../shaders/common/brdf.inc.wgsl")),
    ("common/layers.inc.wgsl", include_str!("../../shaders/common/layers.inc.wgsl")),
    ("common/gbuffer_layers.inc.wgsl", include_str!("../../shaders/common/gbuffer_layers.inc.wgsl")),
    ("common/fullscreen.inc.wgsl", include_str!("../../shaders/common/fullscreen.inc.wgsl")),
    ("common/shadow.inc.wgsl", include_str!("../../shaders/common/shadow.inc.wgsl")),
    ("common/atmosphere.inc.wgsl", include_str!("../../shaders/common/atmosphere.inc.wgsl")),
    ("common/ibl.inc.wgsl", include_str!("../../shaders/common/ibl.inc.wgsl")),
    ("common/geometry.inc.wgsl", include_str!("../../shaders/common/geometry.inc.wgsl")),
    ("common/tonemap.inc.wgsl", include_str!("../../shaders/common/tonemap.inc.wgsl")),
    ("cull.wgsl", include_str!("../../shaders/cull.wgsl")),
    ("depth_prepass.wgsl", include_str!("../../shaders/depth_prepass.wgsl")),
    ("gbuffer.wgsl", include_str!("../../shaders/gbuffer.wgsl")),
    ("lighting.wgsl", include_str!("../../shaders/lighting.wgsl")),
    ("tonemap.wgsl", include_str!("../../shaders/tonemap.wgsl")),
    ("transparent.wgsl", include_str!("../../shaders/transparent.wgsl")),
    ("sky_lut.wgsl", include_str!("../../shaders/sky_lut.wgsl")),
    ("ibl.wgsl", include_str!("../../shaders/ibl.wgsl")),
    ("picking.wgsl", include_str!("../../shaders/picking.wgsl")),
    ("overlay_grid.wgsl", include_str!("../../shaders/overlay_grid.wgsl")),
    ("gtao.wgsl", include_str!("../../shaders/gtao.wgsl")),
    ("hiz.wgsl", include_str!("../../shaders/hiz.wgsl")),
];

/// An error in a shader, located in its original file.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{file}:{line}:{column}: {message}")]
pub struct ShaderError {
    pub file: String,
    pub line: u32,
    pub column: u32,
    pub message: String,
}

/// Environment variable naming the shader folder to load (and hot-reload) WGSL from.
pub const SHADER_DIR_ENV: &str = "RENDERER_SHADER_DIR";

/// Preprocessed WGSL plus where each output line came from.
#[derive(Clone, Debug)]
pub struct Preprocessed {
    pub source: String,
    /// The shader and every file it imported, in import order.
    pub files: Vec<String>,
    origins: Vec<(String, u32)>,
}

impl Preprocessed {
    fn locate(&self, output_line: u32, column: u32, message: String) -> ShaderError {
        let (file, line) = self
            .origins
            .get(output_line.saturating_sub(1) as usize)
            .cloned()
            .unwrap_or_else(|| ("<generated>".into(), output_line));
        ShaderError { file, line, column, message }
    }
}

/// Where shader text comes from: a folder on disk when one is set, else the embedded copies.
#[derive(Clone, Debug, Default)]
pub struct ShaderSource {
    pub folder: Option<PathBuf>,
}

impl ShaderSource {
    /// The source tree's `shaders/` folder when it exists (running from a checkout).
    pub fn from_source_tree_or_embedded() -> Self {
        let dev = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shaders");
        Self { folder: dev.is_dir().then_some(dev) }
    }

    /// The folder named by `RENDERER_SHADER_DIR` when set, else [`Self::from_source_tree_or_embedded`].
    pub fn from_env_or_source_tree() -> Self {
        match std::env::var_os(SHADER_DIR_ENV) {
            Some(dir) if Path::new(&dir).is_dir() => Self::folder(dir),
            Some(dir) => {
                log::warn!("{SHADER_DIR_ENV}={} is not a folder; using the built-in shaders", dir.display());
                Self::from_source_tree_or_embedded()
            }
            None => Self::from_source_tree_or_embedded(),
        }
    }

    /// WGSL from `folder` (files missing there fall back to the embedded copies).
    pub fn folder(folder: impl Into<PathBuf>) -> Self {
        Self { folder: Some(folder.into()) }
    }

    pub fn embedded() -> Self {
        Self { folder: None }
    }

    /// Names of the top-level shaders (not `.inc.wgsl`): the embedded ones and any others in
    /// the folder, sorted.
    pub fn top_level_names(&self) -> Vec<String> {
        let mut names: Vec<String> = EMBEDDED.iter().map(|(n, _)| (*n).to_owned()).collect();
        if let Some(entries) = self.folder.as_ref().and_then(|f| std::fs::read_dir(f).ok()) {
            names.extend(entries.filter_map(|e| e.ok()?.file_name().into_string().ok()));
        }
        names.retain(|n| n.ends_with(".wgsl") && !n.ends_with(".inc.wgsl"));
        names.sort();
        names.dedup();
        names
    }

    /// Text of line `line` (1-based) of `file`, for error reports.
    pub fn line_text(&self, file: &str, line: u32) -> Option<String> {
        let index = usize::try_from(line.checked_sub(1)?).ok()?;
        self.read(file)?.lines().nth(index).map(str::to_owned)
    }

    pub fn read(&self, name: &str) -> Option<String> {
        if let Some(folder) = &self.folder
            && let Ok(text) = std::fs::read_to_string(folder.join(name))
        {
            return Some(text);
        }
        EMBEDDED.iter().find(|(n, _)| *n == name).map(|(_, text)| (*text).to_owned())
    }

    /// Resolves imports and conditionals of `name` with the given defines.
    pub fn preprocess(&self, name: &str, defines: &[&str]) -> Result<Preprocessed, ShaderError> {
        let mut body = Preprocessed { source: String::new(), files: Vec::new(), origins: Vec::new() };
        let mut included = HashSet::new();
        let defines: HashSet<&str> = defines.iter().copied().collect();
        self.expand(name, &defines, &mut Vec::new(), &mut included, &mut body, None)?;
        // WGSL wants `enable` directives before any declaration: hoist them, once each.
        let mut out = Preprocessed { source: String::new(), files: body.files, origins: Vec::new() };
        let mut rest = Preprocessed { source: String::new(), files: Vec::new(), origins: Vec::new() };
        let mut seen = HashSet::new();
        for (line, origin) in body.source.lines().zip(body.origins) {
            let is_enable = line.trim_start().starts_with("enable ");
            if is_enable && !seen.insert(line.trim().to_owned()) {
                continue;
            }
            let target = if is_enable { &mut out } else { &mut rest };
            target.source.push_str(line);
            target.source.push('\n');
            target.origins.push(origin);
        }
        out.source.push_str(&rest.source);
        out.origins.extend(rest.origins);
        Ok(out)
    }

    fn expand(
        &self,
        name: &str,
        defines: &HashSet<&str>,
        stack: &mut Vec<String>,
        included: &mut HashSet<String>,
        out: &mut Preprocessed,
        importer: Option<(&str, u32)>,
    ) -> Result<(), ShaderError> {
        let at = |message: String| {
            let (file, line) = importer.map_or((name.to_owned(), 0), |(f, l)| (f.to_owned(), l));
            ShaderError { file, line, column: 1, message }
        };
        if stack.iter().any(|s| s == name) {
            return Err(at(format!("import cycle: {} -> {name}", stack.join(" -> "))));
        }
        if !included.insert(name.to_owned()) {
            return Ok(());
        }
        let text = self.read(name).ok_or_else(|| at(format!("shader file '{name}' not found")))?;
        out.files.push(name.to_owned());
        stack.push(name.to_owned());
        // Each entry: (branch taken, some branch already taken).
        let mut conditions: Vec<(bool, bool)> = Vec::new();
        for (index, line) in text.lines().enumerate() {
            let line_no = index as u32 + 1;
            let trimmed = line.trim();
            let active = conditions.iter().all(|(taken, _)| *taken);
            let err = |message: String| ShaderError { file: name.to_owned(), line: line_no, column: 1, message };
            if let Some(rest) = trimmed.strip_prefix("#if ") {
                let on = defines.contains(rest.trim());
                conditions.push((on, on));
            } else if trimmed == "#else" {
                let (taken, any) = conditions.pop().ok_or_else(|| err("#else without #if".into()))?;
                let _ = taken;
                conditions.push((!any, true));
            } else if trimmed == "#endif" {
                conditions.pop().ok_or_else(|| err("#endif without #if".into()))?;
            } else if let Some(rest) = trimmed.strip_prefix("#import ") {
                if active {
                    let target = rest.trim().trim_matches('"');
                    self.expand(target, defines, stack, included, out, Some((name, line_no)))?;
                }
            } else if active {
                out.source.push_str(line);
                out.source.push('\n');
                out.origins.push((name.to_owned(), line_no));
            } else {
                // Keep line numbers of inactive code out of the output entirely.
            }
        }
        if !conditions.is_empty() {
            return Err(ShaderError {
                file: name.to_owned(),
                line: text.lines().count() as u32,
                column: 1,
                message: "#if without #endif".into(),
            });
        }
        stack.pop();
        Ok(())
    }

    /// Preprocesses and validates with naga; errors point into the original files.
    pub fn load_validated(&self, name: &str, defines: &[&str]) -> Result<String, ShaderError> {
        Ok(self.validated(name, defines)?.source)
    }

    /// [`Self::load_validated`] keeping the list of files the shader was made of.
    pub fn validated(&self, name: &str, defines: &[&str]) -> Result<Preprocessed, ShaderError> {
        let pre = self.preprocess(name, defines)?;
        validate_wgsl(&pre)?;
        Ok(pre)
    }
}

/// Parses and validates preprocessed WGSL with naga.
pub fn validate_wgsl(pre: &Preprocessed) -> Result<(), ShaderError> {
    let module = naga::front::wgsl::parse_str(&pre.source).map_err(|e| {
        let (line, column) = e.location(&pre.source).map_or((0, 0), |l| (l.line_number, l.line_position));
        pre.locate(line, column, e.message().to_owned())
    })?;
    let mut validator =
        naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::all());
    validator.validate(&module).map_err(|e| {
        let location = e.location(&pre.source);
        let (line, column) = location.map_or((0, 0), |l| (l.line_number, l.line_position));
        pre.locate(line, column, format!("{}", e.as_inner()))
    })?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_shader_validates_in_both_tiers() {
        let source = ShaderSource::embedded();
        for (name, _) in EMBEDDED.iter().filter(|(n, _)| !n.ends_with(".inc.wgsl")) {
            for defines in [&["FULL_TIER"][..], &[][..]] {
                if let Err(e) = source.load_validated(name, defines) {
                    panic!("{name} with {defines:?}: {e}");
                }
            }
        }
    }

    #[test]
    fn embedded_names_are_unique_and_listed() {
        let mut names: Vec<&str> = EMBEDDED.iter().map(|(n, _)| *n).collect();
        names.sort_unstable();
        let count = names.len();
        names.dedup();
        assert_eq!(names.len(), count, "duplicated EMBEDDED entry");
        let top = ShaderSource::embedded().top_level_names();
        assert!(top.contains(&"lighting.wgsl".to_owned()) && !top.iter().any(|n| n.ends_with(".inc.wgsl")));
    }

    #[test]
    fn preprocessing_lists_the_imported_files() {
        let pre = ShaderSource::embedded().preprocess("lighting.wgsl", &[]).expect("lighting");
        assert_eq!(pre.files.first().map(String::as_str), Some("lighting.wgsl"));
        assert!(pre.files.iter().any(|f| f == "common/brdf.inc.wgsl"), "{:?}", pre.files);
    }

    fn folder_with(files: &[(&str, &str)]) -> ShaderSource {
        let dir = std::env::temp_dir().join(format!(
            "renderer-shader-test-{}-{}",
            std::process::id(),
            files.len() + files.first().map_or(0, |f| f.1.len())
        ));
        std::fs::create_dir_all(&dir).expect("temp dir");
        for (name, text) in files {
            std::fs::write(dir.join(name), text).expect("write shader");
        }
        ShaderSource { folder: Some(dir) }
    }

    #[test]
    fn errors_name_file_line_and_column() {
        let source = folder_with(&[
            ("broken_inc.inc.wgsl", "fn ok() -> f32 { return 1.0; }\nfn bad() -> f32 { return x; }\n"),
            ("broken_main.wgsl", "#import \"broken_inc.inc.wgsl\"\n@compute @workgroup_size(1) fn main() {}\n"),
        ]);
        let err = source.load_validated("broken_main.wgsl", &[]).expect_err("must fail");
        assert_eq!(err.file, "broken_inc.inc.wgsl");
        assert_eq!(err.line, 2);
        assert!(err.column > 1, "column {}", err.column);
    }

    #[test]
    fn cycles_and_missing_imports_are_errors() {
        let source = folder_with(&[
            ("cyc_a.inc.wgsl", "#import \"cyc_b.inc.wgsl\"\n"),
            ("cyc_b.inc.wgsl", "#import \"cyc_a.inc.wgsl\"\n"),
            ("missing.wgsl", "\n#import \"nope.inc.wgsl\"\n"),
        ]);
        let err = source.preprocess("cyc_a.inc.wgsl", &[]).expect_err("must fail");
        assert!(err.message.contains("cycle"), "{err}");
        let err = source.preprocess("missing.wgsl", &[]).expect_err("must fail");
        assert_eq!((err.file.as_str(), err.line), ("missing.wgsl", 2));
        assert!(err.message.contains("not found"));
    }

    #[test]
    fn conditionals_follow_defines() {
        let source = folder_with(&[("cond.wgsl", "#if A\na\n#else\nb\n#endif\nc\n")]);
        assert_eq!(source.preprocess("cond.wgsl", &["A"]).expect("ok").source, "a\nc\n");
        assert_eq!(source.preprocess("cond.wgsl", &[]).expect("ok").source, "b\nc\n");
    }
}
