//! `editor bench-import`: import throughput. Generates a large glTF deterministically (many
//! meshes in an external `.bin`, PNG and JPEG textures) in a temporary folder, imports it
//! through the real importer a few times and reports MB/s of file for the geometry and for
//! the (parallel) image decoding separately, as JSON and as one human line.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{Context, bail};
use clap::Args;
use ecs_bridge::import::{ImportLimits, ImportStats, import_file};
use serde::Serialize;
use serde_json::{Value, json};

#[derive(Debug, Args)]
pub struct BenchImportArgs {
    /// Megabytes of vertex and index data in the generated `.bin`.
    #[arg(long, default_value_t = 200.0)]
    pub geometry_mb: f64,
    /// Number of textures (a third each base colour PNG, normal PNG, occlusion-roughness-metal JPEG).
    #[arg(long, default_value_t = 24)]
    pub textures: u32,
    /// Width and height of every texture, pixels.
    #[arg(long, default_value_t = 1024)]
    pub texture_size: u32,
    /// Leave TANGENT out of the file, so that the importer generates MikkTSpace tangents.
    #[arg(long)]
    pub without_tangents: bool,
    /// Imports measured (the report gives medians).
    #[arg(long, default_value_t = 3)]
    pub runs: u32,
    /// Folder for the generated model (default: a fresh folder under the system temp dir,
    /// removed afterwards).
    #[arg(long)]
    pub dir: Option<PathBuf>,
    /// Write the report as JSON to this file.
    #[arg(long)]
    pub json: Option<PathBuf>,
}

/// What one bench run measured (times are medians over the runs, in seconds).
#[derive(Clone, Debug, Serialize)]
pub struct ImportBenchReport {
    pub file_mb: f64,
    pub geometry_file_mb: f64,
    pub image_file_mb: f64,
    pub meshes: usize,
    pub vertices: u64,
    pub triangles: u64,
    pub textures: usize,
    pub texture_size: u32,
    pub tangents_in_file: bool,
    pub threads: usize,
    pub runs: u32,
    pub generate_s: f64,
    /// Reading the `.bin` file.
    pub buffer_load_s: f64,
    /// Decoding accessors into meshes (parallel across meshes).
    pub geometry_decode_s: f64,
    /// Reading plus decoding: the geometry's share of the import.
    pub geometry_s: f64,
    /// Geometry file bytes over `geometry_s`.
    pub geometry_mb_per_s: f64,
    pub image_decode_s: f64,
    /// Encoded image bytes over `image_decode_s`.
    pub image_mb_per_s: f64,
    /// Decoded megapixels over `image_decode_s`.
    pub image_mpixels_per_s: f64,
    pub total_s: f64,
    /// All file bytes over `total_s`.
    pub total_mb_per_s: f64,
    pub warnings: Vec<String>,
}

const MB: f64 = 1024.0 * 1024.0;

/// A small deterministic generator (64-bit LCG), so every run writes the same file.
struct Lcg(u64);

impl Lcg {
    fn next_f32(&mut self) -> f32 {
        self.0 = self.0.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
        (self.0 >> 40) as f32 / (1u64 << 24) as f32
    }
}

/// What the generator wrote, for checking the import against it.
struct Generated {
    gltf: PathBuf,
    geometry_bytes: u64,
    image_bytes: u64,
    json_bytes: u64,
    meshes: usize,
    vertices: u64,
    triangles: u64,
}

/// Appends `bytes` to the buffer (4-byte aligned) and returns its buffer view index.
fn push_view(bin: &mut Vec<u8>, views: &mut Vec<Value>, bytes: &[u8], stride: Option<usize>) -> usize {
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let mut view = json!({ "buffer": 0, "byteOffset": bin.len(), "byteLength": bytes.len() });
    if let Some(stride) = stride {
        view["byteStride"] = json!(stride);
    }
    bin.extend_from_slice(bytes);
    views.push(view);
    views.len() - 1
}

fn le_bytes(values: &[f32]) -> Vec<u8> {
    values.iter().flat_map(|v| v.to_le_bytes()).collect()
}

/// One grid mesh of `side` x `side` quads with a wavy height field: its attribute arrays.
struct Grid {
    positions: Vec<f32>,
    normals: Vec<f32>,
    tangents: Vec<f32>,
    uvs: Vec<f32>,
    indices: Vec<u32>,
    min: [f32; 3],
    max: [f32; 3],
}

fn grid(side: u32, rng: &mut Lcg) -> Grid {
    let n = side + 1;
    let count = (n * n) as usize;
    let (mut positions, mut normals) = (Vec::with_capacity(count * 3), Vec::with_capacity(count * 3));
    let (mut tangents, mut uvs) = (Vec::with_capacity(count * 4), Vec::with_capacity(count * 2));
    let (phase, amplitude) = (rng.next_f32() * 6.0, 0.05 + 0.1 * rng.next_f32());
    let (mut min, mut max) = ([f32::MAX; 3], [f32::MIN; 3]);
    for z in 0..n {
        for x in 0..n {
            let (u, v) = (x as f32 / side as f32, z as f32 / side as f32);
            let (px, pz) = (u - 0.5, v - 0.5);
            let py = amplitude * (px * 9.0 + phase).sin() * (pz * 7.0).cos() + 0.002 * rng.next_f32();
            let (dx, dz) = (amplitude * 9.0 * (px * 9.0 + phase).cos() * (pz * 7.0).cos(), 0.0);
            let normal = glam::Vec3::new(-dx, 1.0, -dz).normalize();
            let tangent = glam::Vec3::X.reject_from(normal).normalize();
            for (axis, value) in [px, py, pz].into_iter().enumerate() {
                min[axis] = min[axis].min(value);
                max[axis] = max[axis].max(value);
            }
            positions.extend([px, py, pz]);
            normals.extend(normal.to_array());
            tangents.extend(tangent.extend(1.0).to_array());
            uvs.extend([u, v]);
        }
    }
    let mut indices = Vec::with_capacity((side * side * 6) as usize);
    for z in 0..side {
        for x in 0..side {
            let i = z * n + x;
            indices.extend([i, i + n, i + 1, i + 1, i + n, i + n + 1]);
        }
    }
    Grid { positions, normals, tangents, uvs, indices, min, max }
}

/// Side of mesh `i`: mostly small meshes with 16-bit indices, every tenth a large one with
/// 32-bit indices.
fn mesh_side(i: usize) -> u32 {
    if i % 10 == 9 { 256 } else { 40 + (i as u32 * 37) % 60 }
}

/// A texture with some structure and some noise, so that it does not compress to nothing.
fn texture_pixels(size: u32, seed: u32, rng: &mut Lcg) -> image::RgbImage {
    image::RgbImage::from_fn(size, size, |x, y| {
        let checker = ((x / 32 + y / 32 + seed) % 2) as f32;
        let wave = ((x as f32 * 0.05 + seed as f32).sin() * 0.5 + 0.5) * 255.0;
        let noise = rng.next_f32() * 40.0;
        image::Rgb([(checker * 120.0 + noise) as u8, wave as u8, ((x ^ y) & 0xff) as u8])
    })
}

/// Generates a small-geometry model with `textures` textures of `texture_size` pixels in `dir`
/// (`editor bench-textures`); returns the glTF's path.
pub(crate) fn generate_textured_model(dir: &Path, textures: u32, texture_size: u32) -> anyhow::Result<PathBuf> {
    let args = BenchImportArgs {
        geometry_mb: 0.2,
        textures,
        texture_size,
        without_tangents: false,
        runs: 1,
        dir: None,
        json: None,
    };
    Ok(generate(dir, &args)?.gltf)
}

fn generate(dir: &Path, args: &BenchImportArgs) -> anyhow::Result<Generated> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let mut rng = Lcg(0x5eed);
    let target = (args.geometry_mb * MB) as usize;
    let tangents = !args.without_tangents;
    let (mut bin, mut views, mut accessors) = (Vec::new(), Vec::new(), Vec::new());
    let (mut meshes, mut nodes) = (Vec::new(), Vec::new());
    let (mut vertices, mut triangles) = (0u64, 0u64);
    let materials = args.textures.div_ceil(3).max(1) as usize;
    while bin.len() < target {
        let i = meshes.len();
        let g = grid(mesh_side(i), &mut rng);
        let count = g.positions.len() / 3;
        let mut attributes = serde_json::Map::new();
        let mut accessor = |view: usize, offset: usize, ty: &str, extra: Value| {
            let mut a =
                json!({ "bufferView": view, "byteOffset": offset, "componentType": 5126, "count": count, "type": ty });
            if let (Value::Object(a), Value::Object(extra)) = (&mut a, extra) {
                a.extend(extra);
            }
            accessors.push(a);
            accessors.len() - 1
        };
        let bounds = json!({ "min": g.min, "max": g.max });
        if i % 4 == 3 {
            // Interleaved: one strided view for every attribute.
            let stride = if tangents { 48 } else { 32 };
            let mut interleaved = Vec::with_capacity(count * stride / 4);
            for v in 0..count {
                interleaved.extend_from_slice(&g.positions[v * 3..v * 3 + 3]);
                interleaved.extend_from_slice(&g.normals[v * 3..v * 3 + 3]);
                if tangents {
                    interleaved.extend_from_slice(&g.tangents[v * 4..v * 4 + 4]);
                }
                interleaved.extend_from_slice(&g.uvs[v * 2..v * 2 + 2]);
            }
            let view = push_view(&mut bin, &mut views, &le_bytes(&interleaved), Some(stride));
            attributes.insert("POSITION".into(), json!(accessor(view, 0, "VEC3", bounds)));
            attributes.insert("NORMAL".into(), json!(accessor(view, 12, "VEC3", json!({}))));
            if tangents {
                attributes.insert("TANGENT".into(), json!(accessor(view, 24, "VEC4", json!({}))));
            }
            attributes.insert("TEXCOORD_0".into(), json!(accessor(view, stride - 8, "VEC2", json!({}))));
        } else {
            let view = push_view(&mut bin, &mut views, &le_bytes(&g.positions), None);
            attributes.insert("POSITION".into(), json!(accessor(view, 0, "VEC3", bounds)));
            let view = push_view(&mut bin, &mut views, &le_bytes(&g.normals), None);
            attributes.insert("NORMAL".into(), json!(accessor(view, 0, "VEC3", json!({}))));
            if tangents {
                let view = push_view(&mut bin, &mut views, &le_bytes(&g.tangents), None);
                attributes.insert("TANGENT".into(), json!(accessor(view, 0, "VEC4", json!({}))));
            }
            let view = push_view(&mut bin, &mut views, &le_bytes(&g.uvs), None);
            attributes.insert("TEXCOORD_0".into(), json!(accessor(view, 0, "VEC2", json!({}))));
        }
        let (index_bytes, component): (Vec<u8>, u32) = if count <= 65_536 {
            (g.indices.iter().flat_map(|&i| (i as u16).to_le_bytes()).collect(), 5123)
        } else {
            (g.indices.iter().flat_map(|&i| i.to_le_bytes()).collect(), 5125)
        };
        let view = push_view(&mut bin, &mut views, &index_bytes, None);
        accessors.push(
            json!({ "bufferView": view, "componentType": component, "count": g.indices.len(), "type": "SCALAR" }),
        );
        let indices = accessors.len() - 1;
        meshes.push(json!({
            "name": format!("grid {i}"),
            "primitives": [{ "attributes": attributes, "indices": indices, "material": i % materials }],
        }));
        let (x, z) = ((i % 20) as f32 * 1.2, (i / 20) as f32 * 1.2);
        nodes.push(json!({ "name": format!("node {i}"), "mesh": i, "translation": [x, 0.0, z] }));
        vertices += count as u64;
        triangles += (g.indices.len() / 3) as u64;
    }
    let mut images = Vec::new();
    let mut image_bytes = 0u64;
    for t in 0..args.textures {
        let pixels = texture_pixels(args.texture_size, t, &mut rng);
        let (name, format) = if t % 3 == 2 {
            (format!("orm{t}.jpg"), image::ImageFormat::Jpeg)
        } else {
            (format!("tex{t}.png"), image::ImageFormat::Png)
        };
        let path = dir.join(&name);
        pixels.save_with_format(&path, format).with_context(|| format!("cannot write {}", path.display()))?;
        image_bytes += std::fs::metadata(&path)?.len();
        images.push(json!({ "uri": name }));
    }
    let texture = |t: u32| (t < args.textures).then(|| json!({ "index": t }));
    let materials: Vec<Value> = (0..materials as u32)
        .map(|m| {
            let mut pbr = json!({ "baseColorFactor": [1.0, 1.0, 1.0, 1.0], "roughnessFactor": 0.6 });
            let mut material = json!({ "name": format!("material {m}") });
            if let Some(t) = texture(m * 3) {
                pbr["baseColorTexture"] = t;
            }
            if let Some(t) = texture(m * 3 + 2) {
                pbr["metallicRoughnessTexture"] = t.clone();
                material["occlusionTexture"] = t;
            }
            if let Some(t) = texture(m * 3 + 1) {
                material["normalTexture"] = t;
            }
            material["pbrMetallicRoughness"] = pbr;
            material
        })
        .collect();
    let bin_name = "geometry.bin";
    std::fs::write(dir.join(bin_name), &bin).with_context(|| format!("cannot write {bin_name}"))?;
    let node_count = nodes.len();
    nodes.push(json!({ "name": "root", "children": (0..node_count).collect::<Vec<_>>() }));
    let document = json!({
        "asset": { "version": "2.0", "generator": "editor bench-import" },
        "scene": 0,
        "scenes": [{ "nodes": [node_count] }],
        "nodes": nodes,
        "meshes": meshes,
        "materials": materials,
        "textures": (0..args.textures).map(|t| json!({ "source": t, "sampler": 0 })).collect::<Vec<_>>(),
        "samplers": [{ "wrapS": 10497, "wrapT": 10497 }],
        "images": images,
        "accessors": accessors,
        "bufferViews": views,
        "buffers": [{ "uri": bin_name, "byteLength": bin.len() }],
    });
    let text = serde_json::to_vec(&document)?;
    let gltf = dir.join("bench.gltf");
    std::fs::write(&gltf, &text).with_context(|| format!("cannot write {}", gltf.display()))?;
    Ok(Generated {
        gltf,
        geometry_bytes: bin.len() as u64,
        image_bytes,
        json_bytes: text.len() as u64,
        meshes: node_count,
        vertices,
        triangles,
    })
}

fn median(mut values: Vec<Duration>) -> f64 {
    values.sort_unstable();
    values.get(values.len() / 2).map_or(0.0, Duration::as_secs_f64)
}

/// Generates the model, imports it `runs` times and checks every import against what was written.
pub fn measure(args: &BenchImportArgs) -> anyhow::Result<ImportBenchReport> {
    if args.runs == 0 {
        bail!("--runs must be at least 1");
    }
    let (dir, temporary) = match &args.dir {
        Some(d) => (d.clone(), false),
        None => (std::env::temp_dir().join(format!("editor-bench-import-{}", std::process::id())), true),
    };
    let started = Instant::now();
    let generated = generate(&dir, args);
    let generate_s = started.elapsed().as_secs_f64();
    let result = generated.and_then(|g| import_runs(&g, args).map(|r| (g, r)));
    if temporary {
        let _ = std::fs::remove_dir_all(&dir);
    }
    let (g, (runs, scene)) = result?;
    let pick = |f: fn(&ImportStats) -> Duration| median(runs.iter().map(f).collect());
    let (geometry_s, image_decode_s, total_s) =
        (pick(|s| s.buffer_load_time + s.geometry_time), pick(|s| s.image_decode_time), pick(|s| s.total_time));
    let pixels = scene.textures.iter().map(|t| u64::from(t.width) * u64::from(t.height)).sum::<u64>() as f64;
    let file_bytes = (g.geometry_bytes + g.image_bytes + g.json_bytes) as f64;
    let rate = |bytes: f64, s: f64| if s > 0.0 { bytes / MB / s } else { 0.0 };
    Ok(ImportBenchReport {
        file_mb: file_bytes / MB,
        geometry_file_mb: g.geometry_bytes as f64 / MB,
        image_file_mb: g.image_bytes as f64 / MB,
        meshes: scene.meshes.len(),
        vertices: g.vertices,
        triangles: g.triangles,
        textures: scene.textures.len(),
        texture_size: args.texture_size,
        tangents_in_file: !args.without_tangents,
        threads: scene.stats.threads,
        runs: args.runs,
        generate_s,
        buffer_load_s: pick(|s| s.buffer_load_time),
        geometry_decode_s: pick(|s| s.geometry_time),
        geometry_s,
        geometry_mb_per_s: rate(g.geometry_bytes as f64, geometry_s),
        image_decode_s,
        image_mb_per_s: rate(g.image_bytes as f64, image_decode_s),
        image_mpixels_per_s: if image_decode_s > 0.0 { pixels / 1e6 / image_decode_s } else { 0.0 },
        total_s,
        total_mb_per_s: rate(file_bytes, total_s),
        warnings: scene.warnings,
    })
}

fn import_runs(
    g: &Generated,
    args: &BenchImportArgs,
) -> anyhow::Result<(Vec<ImportStats>, ecs_bridge::import::ImportedScene)> {
    let limits = ImportLimits { time_limit: Duration::from_secs(600), ..ImportLimits::default() };
    let mut runs = Vec::new();
    let mut last = None;
    for _ in 0..args.runs {
        // Drop the previous import first, so that runs do not compete for memory.
        drop(last.take());
        let scene = import_file(&g.gltf, &limits).with_context(|| format!("importing {}", g.gltf.display()))?;
        runs.push(scene.stats.clone());
        last = Some(scene);
    }
    let scene = last.context("no import ran")?;
    let vertices: u64 = scene.meshes.iter().map(|m| m.positions.len() as u64).sum();
    let triangles: u64 = scene.meshes.iter().map(|m| m.indices.len() as u64 / 3).sum();
    if scene.meshes.len() != g.meshes || vertices != g.vertices || triangles != g.triangles {
        bail!(
            "the import does not match the file: {} meshes, {vertices} vertices, {triangles} triangles imported; \
             {} meshes, {} vertices, {} triangles written",
            scene.meshes.len(),
            g.meshes,
            g.vertices,
            g.triangles
        );
    }
    if scene.textures.len() != args.textures as usize {
        bail!("{} of {} textures were imported", scene.textures.len(), args.textures);
    }
    Ok((runs, scene))
}

pub fn run(args: &BenchImportArgs) -> anyhow::Result<()> {
    let r = measure(args)?;
    println!(
        "import {:.1} MB ({} meshes, {:.2} M vertices, tangents {}): geometry {:.1} MB in {:.3} s = {:.0} MB/s (read {:.3} s, decode {:.3} s); \
         images {:.1} MB ({} of {}x{}) on {} threads in {:.3} s = {:.0} MB/s ({:.0} Mpixel/s); total {:.3} s = {:.0} MB/s",
        r.file_mb,
        r.meshes,
        r.vertices as f64 / 1e6,
        if r.tangents_in_file { "in the file" } else { "generated" },
        r.geometry_file_mb,
        r.geometry_s,
        r.geometry_mb_per_s,
        r.buffer_load_s,
        r.geometry_decode_s,
        r.image_file_mb,
        r.textures,
        r.texture_size,
        r.texture_size,
        r.threads,
        r.image_decode_s,
        r.image_mb_per_s,
        r.image_mpixels_per_s,
        r.total_s,
        r.total_mb_per_s
    );
    for w in &r.warnings {
        println!("warning: {w}");
    }
    if let Some(path) = &args.json {
        std::fs::write(path, serde_json::to_string_pretty(&r)?)
            .with_context(|| format!("cannot write {}", path.display()))?;
        println!("wrote {}", path.display());
    }
    Ok(())
}
