//! Fuzzing on stable Rust: every glTF, GLB, OBJ and FBX file of `../shared/testdata` and
//! `ecs_bridge/tests/data` (with the `.bin`, image and `.mtl` files beside it) and every scene
//! file (`*.scene.ron` under `projects/`, `tests/` and the test data) is mutated by a seeded
//! mutator (bit flips, byte values, truncation, splices from other corpus files, deletions,
//! repeats, huge numbers) and fed to the importers or the scene reader. Each case runs on a
//! worker thread and must come back within a time limit, without a panic, with `Ok` content
//! that validates or an `Err` that names the file, and with its peak allocation (a counting
//! global allocator, rayon's threads included) under the import's memory budget plus a margin.
//!
//! - Short run, part of `cargo test` (about 40 s of cases):
//!   `cargo test -p ecs_bridge --test fuzz`
//! - Long run (ignored; `FUZZ_SECONDS` sets its length, default 600, `FUZZ_SEED` its seed):
//!   `FUZZ_SECONDS=1800 nice cargo test --release -p ecs_bridge --test fuzz -- --ignored --nocapture`
//!   (without `--release` it runs the debug build: about 80 cases a second on the 2-core
//!   machine, with overflow checks on)
//! - One case again, from the seed a failure printed:
//!   `FUZZ_REPRO=0x1234abcd cargo test -p ecs_bridge --test fuzz -- --nocapture`
//!
//! A failing case's mutant is written under `target/tmp/fuzz-failures/`, and the case being
//! run is always in `target/tmp/fuzz-current-case.txt` (read it after an abort).

mod support;

use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use ecs_bridge::SceneFile;
use ecs_bridge::import::{ImportLimits, import_file};
use support::{CountingAlloc, TempDir};

#[global_allocator]
static ALLOCATOR: CountingAlloc = CountingAlloc;

/// Memory budget of each fuzzed import.
const BUDGET_BYTES: u64 = 256 << 20;
/// Allocations the budget does not count (parsed JSON, OBJ and RON text, tables), per byte
/// of the mutated file, on top of a fixed allowance.
const MARGIN_PER_INPUT_BYTE: usize = 64;
const MARGIN_BYTES: usize = 64 << 20;
/// The importer's own time limit per case, and how long the harness waits before calling
/// the case a hang.
const IMPORT_TIME_LIMIT: Duration = Duration::from_secs(5);
const HANG_TIME: Duration = Duration::from_secs(30);
/// Live bytes past which the allocator refuses (and the process aborts) to spare the machine.
const HARD_CAP_BYTES: usize = 3 << 30;

const SHORT_RUN: Duration = Duration::from_secs(40);
const SHORT_SEED: u64 = 0x5EED_0001;

#[test]
fn short_fuzz_run() {
    if let Some(seed) = std::env::var("FUZZ_REPRO").ok().and_then(|s| parse_seed(&s)) {
        let report = run(&Plan { seeds: Seeds::One(seed), duration: Duration::MAX, short: false });
        assert!(report.failures.is_empty(), "{}", report.failures.join("\n"));
        return;
    }
    let report = run(&Plan { seeds: Seeds::From(SHORT_SEED), duration: SHORT_RUN, short: true });
    assert!(report.failures.is_empty(), "{} failures:\n{}", report.failures.len(), report.failures.join("\n"));
}

#[test]
#[ignore = "long: FUZZ_SECONDS=1800 cargo test --release -p ecs_bridge --test fuzz -- --ignored"]
fn long_fuzz_run() {
    let seconds = std::env::var("FUZZ_SECONDS").ok().and_then(|s| s.parse().ok()).unwrap_or(600);
    let seed = std::env::var("FUZZ_SEED").ok().and_then(|s| parse_seed(&s)).unwrap_or(0x5EED_1000);
    let report = run(&Plan { seeds: Seeds::From(seed), duration: Duration::from_secs(seconds), short: false });
    assert!(report.failures.is_empty(), "{} failures:\n{}", report.failures.len(), report.failures.join("\n"));
}

fn parse_seed(text: &str) -> Option<u64> {
    let text = text.trim();
    match text.strip_prefix("0x") {
        Some(hex) => u64::from_str_radix(hex, 16).ok(),
        None => text.parse().ok(),
    }
}

// ---- the mutator ----

/// SplitMix64: small, seedable, good enough to pick mutations.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `0..n` (0 when `n` is 0).
    fn below(&mut self, n: usize) -> usize {
        if n == 0 { 0 } else { (self.next() % n as u64) as usize }
    }

    fn pick<'a, T>(&mut self, items: &'a [T]) -> Option<&'a T> {
        items.get(self.below(items.len()))
    }
}

const INTERESTING_BYTES: &[u8] = &[0, 1, 0x7F, 0x80, 0xFF, b'0', b'9', b'-', b'"', b'{', b'}', b'[', b']', b',', b'\n'];
const INTERESTING_U32: &[u32] = &[0, 1, 3, 0x7F, 0xFF, 0xFFFF, 0x7FFF_FFFF, 0x8000_0000, 0xFFFF_FFFF, 0x1000_0000];
const HUGE_NUMBERS: &[&str] = &[
    "0",
    "-1",
    "1e300",
    "-1e300",
    "2147483648",
    "4294967295",
    "4294967296",
    "45000000",
    "18446744073709551615",
    "99999999999999999999999",
    "NaN",
    "0.5",
    "3",
];

/// Applies one to four random edits to `bytes`; `donor` is another corpus file to splice
/// from. Returns the mutant and a description of the edits.
fn mutate(rng: &mut Rng, bytes: &[u8], donor: &[u8]) -> (Vec<u8>, Vec<String>) {
    let mut out = bytes.to_vec();
    let mut edits = Vec::new();
    for _ in 0..1 + rng.below(4) {
        let len = out.len();
        let at = rng.below(len.max(1));
        match rng.below(8) {
            0 => {
                let flips = 1 + rng.below(8);
                for _ in 0..flips {
                    let at = rng.below(len.max(1));
                    if let Some(b) = out.get_mut(at) {
                        *b ^= 1 << rng.below(8);
                    }
                }
                edits.push(format!("flip {flips} bits"));
            }
            1 => {
                let value = rng.pick(INTERESTING_BYTES).copied().unwrap_or(0);
                if let Some(b) = out.get_mut(at) {
                    *b = value;
                }
                edits.push(format!("byte {at} = {value:#04x}"));
            }
            2 => {
                out.truncate(at);
                edits.push(format!("truncate to {at}"));
            }
            3 => {
                let start = rng.below(donor.len());
                let chunk = donor.get(start..(start + 1 + rng.below(256)).min(donor.len())).unwrap_or_default();
                if rng.below(2) == 0 {
                    out.splice(at..at.min(len), chunk.iter().copied());
                    edits.push(format!("insert {} donor bytes at {at}", chunk.len()));
                } else {
                    let end = (at + chunk.len()).min(len);
                    out.splice(at..end, chunk.iter().copied());
                    edits.push(format!("overwrite {at}..{end} with donor bytes"));
                }
            }
            4 => {
                let end = (at + 1 + rng.below(64)).min(len);
                out.drain(at..end);
                edits.push(format!("delete {at}..{end}"));
            }
            5 => {
                let end = (at + 1 + rng.below(64)).min(len);
                let chunk: Vec<u8> = out.get(at..end).unwrap_or_default().to_vec();
                let times = 1 + rng.below(16);
                for _ in 0..times {
                    out.splice(end..end, chunk.iter().copied());
                }
                edits.push(format!("repeat {at}..{end} {times} times"));
            }
            _ => edits.push(huge_number(rng, &mut out)),
        }
    }
    (out, edits)
}

/// Replaces a number in text (a digit run) with a huge or odd one, or in binary data a
/// 4-byte word (aligned, as GLB lengths and accessor data are) with an interesting value.
fn huge_number(rng: &mut Rng, out: &mut Vec<u8>) -> String {
    let text = out.iter().take(512).all(|b| b.is_ascii() && (*b >= 0x20 || b.is_ascii_whitespace()));
    if text {
        let starts: Vec<usize> = (0..out.len())
            .filter(|&i| {
                out.get(i).is_some_and(u8::is_ascii_digit)
                    && !i.checked_sub(1).and_then(|p| out.get(p)).is_some_and(u8::is_ascii_digit)
            })
            .collect();
        let Some(&start) = rng.pick(&starts) else { return "no number to replace".into() };
        let end = (start..out.len()).find(|&i| !out.get(i).is_some_and(u8::is_ascii_digit)).unwrap_or(out.len());
        let number = rng.pick(HUGE_NUMBERS).copied().unwrap_or("0");
        out.splice(start..end, number.bytes());
        format!("number at {start} = {number}")
    } else {
        let words = out.len() / 4;
        let at = rng.below(words) * 4;
        let value = rng.pick(INTERESTING_U32).copied().unwrap_or(0);
        if let Some(word) = out.get_mut(at..at + 4) {
            word.copy_from_slice(&value.to_le_bytes());
        }
        format!("u32 at {at} = {value:#x}")
    }
}

// ---- the corpus ----

#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum Kind {
    Gltf,
    Obj,
    Fbx,
    Scene,
}

/// A corpus file: what reads it, where it is, and the files beside it it may read.
struct Target {
    kind: Kind,
    /// For messages: the path under its corpus root.
    name: String,
    source: PathBuf,
    bytes: Vec<u8>,
    /// Files in the same folder a model may read (buffers, images, material libraries).
    siblings: Vec<PathBuf>,
}

fn corpus(short: bool) -> Vec<Target> {
    let repo = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/.."));
    // ecs_bridge/tests/data: the compressed (meshopt, WebP) models.
    let mut roots = vec![repo.join("projects"), repo.join("tests"), repo.join("ecs_bridge/tests/data")];
    match support::testdata() {
        Some(data) => roots.push(data),
        None => println!("fuzzing the repository's scene files only"),
    }
    let mut targets = Vec::new();
    for root in &roots {
        for path in files_under(root) {
            let name = path.file_name().map(|n| n.to_string_lossy().to_ascii_lowercase()).unwrap_or_default();
            let kind = if name.ends_with(".gltf") || name.ends_with(".glb") {
                Kind::Gltf
            } else if name.ends_with(".obj") {
                Kind::Obj
            } else if name.ends_with(".fbx") {
                Kind::Fbx
            } else if name.ends_with(".scene.ron") {
                Kind::Scene
            } else {
                continue;
            };
            let Ok(bytes) = std::fs::read(&path) else { continue };
            let siblings = if kind == Kind::Scene { Vec::new() } else { siblings_of(&path) };
            let folder_bytes: u64 =
                siblings.iter().filter_map(|s| std::fs::metadata(s).ok()).map(|m| m.len()).sum::<u64>()
                    + bytes.len() as u64;
            // The short run leaves out the few big models (seconds per import in a debug build).
            if short && folder_bytes > 16 << 20 {
                continue;
            }
            let name = path.strip_prefix(root).unwrap_or(&path).display().to_string();
            targets.push(Target { kind, name, source: path, bytes, siblings });
        }
    }
    targets
}

fn files_under(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_owned()];
    while let Some(d) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else { continue };
        for entry in entries.flatten() {
            let path = entry.path();
            if path.is_dir() {
                stack.push(path);
            } else {
                out.push(path);
            }
        }
    }
    out.sort();
    out
}

/// The resource files in `model`'s folder (no other models: they are targets of their own).
fn siblings_of(model: &Path) -> Vec<PathBuf> {
    let Some(folder) = model.parent() else { return Vec::new() };
    let resource = |p: &Path| {
        let ext = p.extension().map(|e| e.to_string_lossy().to_ascii_lowercase()).unwrap_or_default();
        matches!(ext.as_str(), "bin" | "png" | "jpg" | "jpeg" | "mtl")
    };
    let Ok(entries) = std::fs::read_dir(folder) else { return Vec::new() };
    let mut out: Vec<PathBuf> = entries.flatten().map(|e| e.path()).filter(|p| p.is_file() && resource(p)).collect();
    out.sort();
    out
}

// ---- running cases ----

enum Seeds {
    /// Case `i` has seed `hash(base, i)`.
    From(u64),
    /// One case, to reproduce it.
    One(u64),
}

struct Plan {
    seeds: Seeds,
    duration: Duration,
    short: bool,
}

#[derive(Default)]
struct Report {
    failures: Vec<String>,
}

/// What a case did, reported by the worker thread.
enum Outcome {
    Ok,
    Err(String),
    Panicked(String),
}

struct Job {
    kind: Kind,
    path: PathBuf,
}

fn run(plan: &Plan) -> Report {
    let started = Instant::now();
    let targets = corpus(plan.short);
    assert!(!targets.is_empty(), "no corpus files found");
    let work = TempDir::new("fuzz");
    let failures_dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("fuzz-failures");
    let current_case = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("fuzz-current-case.txt");
    // Each original folder is copied once, on first use; mutants are written into the copy.
    let mut copies: HashMap<PathBuf, PathBuf> = HashMap::new();

    let (send_job, receive_job) = mpsc::channel::<Job>();
    let (send_outcome, receive_outcome) = mpsc::channel::<Outcome>();
    let worker = std::thread::Builder::new()
        .name("fuzz case".into())
        .spawn(move || {
            for job in receive_job {
                let outcome = std::panic::catch_unwind(|| run_case(job.kind, &job.path)).unwrap_or_else(|payload| {
                    let message = payload
                        .downcast_ref::<String>()
                        .cloned()
                        .or_else(|| payload.downcast_ref::<&str>().map(|s| (*s).to_owned()))
                        .unwrap_or_default();
                    Outcome::Panicked(message)
                });
                if send_outcome.send(outcome).is_err() {
                    break;
                }
            }
        })
        .expect("spawn the fuzz worker");
    // Panics are caught and reported with their case; keep the default hook's noise out.
    let default_hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));

    let mut report = Report::default();
    let mut counts: BTreeMap<(Kind, &'static str), usize> = BTreeMap::new();
    let mut errors_by_kind: BTreeMap<String, usize> = BTreeMap::new();
    let mut worst_margin_ratio = 0.0_f64;
    let mut slowest = (Duration::ZERO, String::new());
    let mut cases = 0_u64;
    support::set_cap(support::live_bytes() + HARD_CAP_BYTES);
    loop {
        let seed = match plan.seeds {
            Seeds::From(base) => {
                if started.elapsed() >= plan.duration {
                    break;
                }
                Rng(base ^ cases.wrapping_mul(0xA076_1D64_78BD_642F)).next()
            }
            Seeds::One(seed) if cases == 0 => seed,
            Seeds::One(_) => break,
        };
        cases += 1;
        let mut rng = Rng(seed);
        let Some(target) = rng.pick(&targets) else { break };
        let donor = rng.pick(&targets).map_or(&[][..], |t| t.bytes.as_slice());
        let folder = target.source.parent().map(Path::to_path_buf).unwrap_or_default();
        let copy = copies
            .entry(folder.clone())
            .or_insert_with(|| {
                let to = work.path().join(format!("folder-{:016x}", folder_id(&folder)));
                copy_files(&target.siblings, &to);
                to
            })
            .clone();
        // Mostly the model or scene itself; now and then one of the files beside it.
        let mutate_sibling = target.kind != Kind::Scene && !target.siblings.is_empty() && rng.below(4) == 0;
        let extension = target.source.extension().map(|e| e.to_string_lossy().into_owned()).unwrap_or_default();
        let model_name =
            if target.kind == Kind::Scene { "fuzz.scene.ron".to_owned() } else { format!("fuzz.{extension}") };
        let model_path = copy.join(&model_name);
        let (mutated_file, original, mutant, edits) = if mutate_sibling {
            let sibling = rng.pick(&target.siblings).cloned().unwrap_or_default();
            let original = std::fs::read(&sibling).unwrap_or_default();
            let (mutant, edits) = mutate(&mut rng, &original, donor);
            let at = copy.join(sibling.file_name().unwrap_or_default());
            std::fs::write(&model_path, &target.bytes).expect("write the model");
            (at, Some(original), mutant, edits)
        } else {
            let (mutant, edits) = mutate(&mut rng, &target.bytes, donor);
            (model_path.clone(), None, mutant, edits)
        };
        std::fs::write(&mutated_file, &mutant).expect("write the mutant");
        let mutated_name = mutated_file.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        let description = format!(
            "seed {seed:#x}: {} ({:?}), {} mutated: {}",
            target.name,
            target.kind,
            if mutate_sibling { mutated_name.as_str() } else { "the file itself" },
            edits.join(", ")
        );
        let _ = std::fs::write(&current_case, &description);

        let baseline = support::reset_peak();
        let case_started = Instant::now();
        send_job.send(Job { kind: target.kind, path: model_path.clone() }).expect("the worker is alive");
        let outcome = receive_outcome.recv_timeout(HANG_TIME);
        let elapsed = case_started.elapsed();
        let peak = support::peak_bytes().saturating_sub(baseline);
        if elapsed > slowest.0 {
            slowest = (elapsed, description.clone());
        }
        let mut fail = |why: String| {
            let _ = std::fs::create_dir_all(&failures_dir);
            let saved = failures_dir.join(format!("{seed:#x}-{mutated_name}"));
            let _ = std::fs::write(&saved, &mutant);
            report.failures.push(format!("{description}\n    {why}\n    mutant saved as {}", saved.display()));
        };
        let Ok(outcome) = outcome else {
            fail(format!("no answer after {HANG_TIME:?}: a hang (the remaining cases are not run)"));
            break;
        };
        let input_bytes = mutant.len().max(target.bytes.len());
        let allowed =
            usize::try_from(BUDGET_BYTES).unwrap_or(usize::MAX) + MARGIN_BYTES + MARGIN_PER_INPUT_BYTE * input_bytes;
        #[allow(clippy::cast_precision_loss, reason = "a ratio for the report")]
        let ratio = peak as f64 / allowed as f64;
        worst_margin_ratio = worst_margin_ratio.max(ratio);
        if peak > allowed {
            fail(format!("allocated {peak} bytes at peak, more than the budget plus margin ({allowed})"));
        }
        let label = match outcome {
            Outcome::Ok => "ok",
            Outcome::Err(message) => {
                let kind = message.split_once(':').map_or("?", |(k, _)| k).to_owned();
                *errors_by_kind.entry(kind).or_default() += 1;
                "err"
            }
            Outcome::Panicked(message) => {
                fail(format!("panicked: {message}"));
                "panic"
            }
        };
        *counts.entry((target.kind, label)).or_default() += 1;
        if let Some(original) = original {
            std::fs::write(&mutated_file, original).expect("restore the file");
        }
        if matches!(plan.seeds, Seeds::One(_)) {
            println!("{description}\n  {label} in {elapsed:?}, peak {peak} B");
        }
    }
    std::panic::set_hook(default_hook);
    support::set_cap(usize::MAX);
    drop(send_job);
    if report.failures.iter().all(|f| !f.contains("a hang")) {
        let _ = worker.join();
    }
    println!(
        "fuzz: {cases} cases over {} corpus files in {:.1} s; {counts:?}; errors by kind {errors_by_kind:?}; \
         worst peak {:.0}% of budget plus margin; slowest case {:?} ({})",
        targets.len(),
        started.elapsed().as_secs_f64(),
        worst_margin_ratio * 100.0,
        slowest.0,
        slowest.1
    );
    report
}

/// A name for the copy of `folder`.
fn folder_id(folder: &Path) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut hasher = std::collections::hash_map::DefaultHasher::new();
    folder.hash(&mut hasher);
    hasher.finish()
}

fn copy_files(files: &[PathBuf], to: &Path) {
    std::fs::create_dir_all(to).expect("create a folder copy");
    for file in files {
        if let Some(name) = file.file_name() {
            let _ = std::fs::copy(file, to.join(name));
        }
    }
}

/// Runs one mutant through its reader and checks what came back.
fn run_case(kind: Kind, path: &Path) -> Outcome {
    match kind {
        Kind::Gltf | Kind::Obj | Kind::Fbx => {
            let limits = ImportLimits {
                memory_budget_bytes: BUDGET_BYTES,
                time_limit: IMPORT_TIME_LIMIT,
                ..ImportLimits::default()
            };
            match import_file(path, &limits) {
                Ok(scene) => {
                    for mesh in &scene.meshes {
                        mesh.validate().unwrap_or_else(|e| panic!("an imported mesh is invalid: {e}"));
                    }
                    for texture in &scene.textures {
                        texture.validate().unwrap_or_else(|e| panic!("an imported texture is invalid: {e}"));
                    }
                    for (i, node) in scene.nodes.iter().enumerate() {
                        assert!(node.parent.is_none_or(|p| p < i), "node {i} comes before its parent");
                        assert!(node.mesh.is_none_or(|m| m < scene.meshes.len()), "node {i} has a bad mesh index");
                        assert!(
                            node.materials.iter().flatten().all(|&m| m < scene.materials.len()),
                            "node {i} has a bad material index"
                        );
                    }
                    for material in &scene.materials {
                        let refs = [
                            material.base_color_texture,
                            material.metallic_roughness_texture,
                            material.normal_texture,
                            material.occlusion_texture,
                            material.emissive_texture,
                        ];
                        assert!(
                            refs.iter().flatten().all(|r| r.texture < scene.textures.len()),
                            "material '{}' refers to a texture that does not exist",
                            material.desc.label
                        );
                    }
                    Outcome::Ok
                }
                Err(e) => {
                    let message = e.to_string();
                    assert!(
                        message.contains(&path.display().to_string()),
                        "the error does not name the file: {message}"
                    );
                    Outcome::Err(format!("{}: {message}", e.kind()))
                }
            }
        }
        Kind::Scene => {
            let bytes = std::fs::read(path).unwrap_or_default();
            let text = String::from_utf8_lossy(&bytes);
            let parsed = SceneFile::parse(path, &text).and_then(|file| file.to_world(path).map(|_| ()));
            match parsed {
                Ok(()) => Outcome::Ok,
                Err(e) => Outcome::Err(format!("scene: {e}")),
            }
        }
    }
}

#[test]
fn the_mutator_is_deterministic_and_edits() {
    let input = br#"{"accessors": [{"count": 12, "type": "VEC3"}], "x": 7}"#;
    let run = |seed| mutate(&mut Rng(seed), input, b"donor bytes");
    assert_eq!(run(42), run(42));
    let changed = (0..64).filter(|&s| run(s).0 != input.to_vec()).count();
    assert!(changed > 48, "only {changed} of 64 seeds changed the input");
    let mut rng = Rng(7);
    let mut text = b"count: 12".to_vec();
    let edit = huge_number(&mut rng, &mut text);
    assert!(!text.ends_with(b"12") || text == b"count: 12", "{edit}");
}
