//! Shader hot reload, the watching side: a `notify` watcher on the shader folder and a worker
//! thread that debounces its events, then preprocesses and validates (naga) every shader a
//! change touches, the changed file itself or anything importing it. The render thread only
//! takes finished results ([`ShaderWatch::try_results`]); it never waits for the disk or naga.
//! Only writes, creations, removals and renames count: the worker's own reads raise open
//! events, which must not trigger another round.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::mpsc::{self, Receiver, Sender};
use std::time::{Duration, Instant};

use notify::Watcher as _;

use crate::shader::{ShaderError, ShaderSource};

/// Quiet time after the last file event before a change is validated (editors write a file in
/// several steps).
pub const DEBOUNCE: Duration = Duration::from_millis(120);

/// Called by the worker after it queued results, e.g. to wake a window's event loop.
pub type Waker = Arc<dyn Fn() + Send + Sync>;

/// A shader error together with the text of the line it points at.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ShaderDiagnostic {
    pub error: ShaderError,
    /// The offending line of `error.file`, when the error has a line.
    pub line_text: Option<String>,
}

impl std::fmt::Display for ShaderDiagnostic {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.error)?;
        if let Some(line) = &self.line_text {
            write!(f, " | {}", line.trim())?;
        }
        Ok(())
    }
}

/// The outcome of validating one top-level shader.
#[derive(Clone, Debug)]
pub struct Validated {
    pub name: String,
    /// The shader and every file it imports (empty when preprocessing failed).
    pub files: Vec<String>,
    /// The preprocessed, naga-validated WGSL, or what is wrong with it.
    pub result: Result<String, ShaderDiagnostic>,
    /// When the file event that caused this validation arrived (`None`: a forced reload).
    pub saved_at: Option<Instant>,
}

/// Preprocesses and validates `name`; an error carries its offending line.
pub fn validate(source: &ShaderSource, name: &str, defines: &[&str]) -> Validated {
    match source.validated(name, defines) {
        Ok(pre) => Validated { name: name.to_owned(), files: pre.files, result: Ok(pre.source), saved_at: None },
        Err(error) => {
            let line_text = source.line_text(&error.file, error.line);
            let result = Err(ShaderDiagnostic { error, line_text });
            Validated { name: name.to_owned(), files: Vec::new(), result, saved_at: None }
        }
    }
}

/// The top-level shaders a change of `changed` files touches: each changed shader itself and
/// every shader whose imports include a changed file.
pub fn affected(
    names: &[String],
    deps: &BTreeMap<String, BTreeSet<String>>,
    changed: &BTreeSet<String>,
) -> Vec<String> {
    names
        .iter()
        .filter(|name| changed.contains(*name) || deps.get(*name).is_some_and(|files| !files.is_disjoint(changed)))
        .cloned()
        .collect()
}

enum Job {
    /// Files changed on disk, as names relative to the shader folder.
    Changed(BTreeSet<String>),
    ReloadAll,
    Stop,
}

/// The worker thread (and, with a folder, the file watcher feeding it).
pub struct ShaderWatch {
    jobs: Sender<Job>,
    results: Receiver<Validated>,
    folder: Option<PathBuf>,
    _watcher: Option<notify::RecommendedWatcher>,
}

impl ShaderWatch {
    /// Starts the worker for `source`; with `watch` and a folder, also the file watcher.
    pub fn spawn(
        source: ShaderSource,
        defines: &'static [&'static str],
        watch: bool,
        waker: Option<Waker>,
    ) -> Result<Self, notify::Error> {
        let (jobs, job_queue) = mpsc::channel();
        let (result_sink, results) = mpsc::channel();
        let folder = source.folder.as_ref().map(|f| f.canonicalize().unwrap_or_else(|_| f.clone()));
        let watcher = match (&folder, watch) {
            (Some(folder), true) => Some(watch_folder(folder, jobs.clone())?),
            _ => None,
        };
        std::thread::Builder::new()
            .name("shader-watch".into())
            .spawn(move || worker(&source, defines, &job_queue, &result_sink, waker.as_ref()))
            .map_err(|e| notify::Error::generic(&format!("cannot start the shader worker: {e}")))?;
        Ok(Self { jobs, results, folder: folder.filter(|_| watch), _watcher: watcher })
    }

    /// The folder being watched, if any.
    pub fn watched_folder(&self) -> Option<&Path> {
        self.folder.as_deref()
    }

    /// Asks the worker to validate every shader again.
    pub fn reload_all(&self) {
        let _ = self.jobs.send(Job::ReloadAll);
    }

    /// Results that arrived since the last call (never blocks).
    pub fn try_results(&self) -> Vec<Validated> {
        self.results.try_iter().collect()
    }
}

impl Drop for ShaderWatch {
    fn drop(&mut self) {
        let _ = self.jobs.send(Job::Stop);
    }
}

/// Whether an event changes a file's contents or existence (not an open, read or `atime`).
fn is_edit(kind: notify::EventKind) -> bool {
    use notify::EventKind;
    use notify::event::ModifyKind;
    match kind {
        EventKind::Create(_) | EventKind::Remove(_) => true,
        EventKind::Modify(modify) => !matches!(modify, ModifyKind::Metadata(_)),
        EventKind::Access(_) | EventKind::Any | EventKind::Other => false,
    }
}

fn watch_folder(folder: &Path, jobs: Sender<Job>) -> Result<notify::RecommendedWatcher, notify::Error> {
    let root = folder.to_path_buf();
    let mut watcher = notify::recommended_watcher(move |event: notify::Result<notify::Event>| match event {
        Ok(event) if is_edit(event.kind) => {
            let changed: BTreeSet<String> = event.paths.iter().filter_map(|p| relative_name(&root, p)).collect();
            if !changed.is_empty() {
                let _ = jobs.send(Job::Changed(changed));
            }
        }
        Ok(_) => {}
        Err(e) => log::warn!("shader watcher: {e}"),
    })?;
    watcher.watch(folder, notify::RecursiveMode::Recursive)?;
    log::info!("watching {} for shader changes", folder.display());
    Ok(watcher)
}

/// `common/x.inc.wgsl` for `<root>/common/x.inc.wgsl`; `None` for anything but WGSL.
fn relative_name(root: &Path, path: &Path) -> Option<String> {
    let relative = path.strip_prefix(root).ok()?;
    let parts: Vec<&str> = relative.components().filter_map(|c| c.as_os_str().to_str()).collect();
    let name = parts.join("/");
    name.ends_with(".wgsl").then_some(name)
}

fn worker(
    source: &ShaderSource,
    defines: &[&str],
    jobs: &Receiver<Job>,
    results: &Sender<Validated>,
    waker: Option<&Waker>,
) {
    // Which files each shader is made of, so a change to an include finds its importers.
    let mut deps: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for name in source.top_level_names() {
        if let Ok(pre) = source.preprocess(&name, defines) {
            deps.insert(name, pre.files.into_iter().collect());
        }
    }
    while let Ok(first) = jobs.recv() {
        let saved_at = matches!(first, Job::Changed(_)).then(Instant::now);
        let mut batch = vec![first];
        // Debounce: an editor saves in several writes; wait until the folder is quiet (a
        // second at most, so a steady stream of writes still gets through).
        let deadline = Instant::now() + Duration::from_secs(1);
        while Instant::now() < deadline
            && let Ok(job) = jobs.recv_timeout(DEBOUNCE)
        {
            batch.push(job);
        }
        let mut all = false;
        let mut changed = BTreeSet::new();
        for job in batch {
            match job {
                Job::Changed(files) => changed.extend(files),
                Job::ReloadAll => all = true,
                Job::Stop => return,
            }
        }
        let names = source.top_level_names();
        let todo = if all { names } else { affected(&names, &deps, &changed) };
        if todo.is_empty() {
            continue;
        }
        for name in todo {
            let validated = Validated { saved_at, ..validate(source, &name, defines) };
            if !validated.files.is_empty() {
                deps.insert(name.clone(), validated.files.iter().cloned().collect());
            } else if let Err(d) = &validated.result {
                // Keep the old imports and add the file the error is in.
                deps.entry(name.clone()).or_default().insert(d.error.file.clone());
            }
            if results.send(validated).is_err() {
                return;
            }
        }
        if let Some(wake) = waker {
            wake();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn set(items: &[&str]) -> BTreeSet<String> {
        items.iter().map(|s| (*s).to_owned()).collect()
    }

    #[test]
    fn an_include_change_affects_every_importer() {
        let names: Vec<String> = ["a.wgsl", "b.wgsl", "c.wgsl"].map(str::to_owned).to_vec();
        let mut deps = BTreeMap::new();
        deps.insert("a.wgsl".to_owned(), set(&["a.wgsl", "common/x.inc.wgsl"]));
        deps.insert("b.wgsl".to_owned(), set(&["b.wgsl", "common/y.inc.wgsl", "common/x.inc.wgsl"]));
        deps.insert("c.wgsl".to_owned(), set(&["c.wgsl", "common/y.inc.wgsl"]));
        assert_eq!(affected(&names, &deps, &set(&["common/x.inc.wgsl"])), ["a.wgsl", "b.wgsl"]);
        assert_eq!(affected(&names, &deps, &set(&["c.wgsl"])), ["c.wgsl"]);
        assert!(affected(&names, &deps, &set(&["other.inc.wgsl"])).is_empty());
        assert_eq!(
            relative_name(Path::new("/s"), Path::new("/s/common/x.inc.wgsl")).as_deref(),
            Some("common/x.inc.wgsl")
        );
        assert_eq!(relative_name(Path::new("/s"), Path::new("/s/.x.wgsl.swp")), None);
    }

    /// Saving an include in a watched folder revalidates exactly the shaders importing it, and
    /// a broken line comes back with its file, line and text.
    #[test]
    fn the_watcher_revalidates_importers_of_a_saved_include() {
        let dir = std::env::temp_dir().join(format!("renderer-shader-watch-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("common")).expect("temp dir");
        let write = |name: &str, text: &str| std::fs::write(dir.join(name), text).expect("write");
        write("common/x.inc.wgsl", "fn x() -> f32 { return 1.0; }\n");
        write("one.wgsl", "#import \"common/x.inc.wgsl\"\n@compute @workgroup_size(1) fn main() { _ = x(); }\n");
        write("two.wgsl", "#import \"common/x.inc.wgsl\"\n@compute @workgroup_size(1) fn main() { _ = x(); }\n");
        write("three.wgsl", "@compute @workgroup_size(1) fn main() {}\n");
        let watch = ShaderWatch::spawn(ShaderSource::folder(&dir), &[], true, None).expect("watch");
        // Let the worker read the imports before the change.
        std::thread::sleep(Duration::from_millis(300));
        write("common/x.inc.wgsl", "fn x() -> f32 {\n    return 1.0 +;\n}\n");
        let mut got: Vec<Validated> = Vec::new();
        let start = Instant::now();
        while got.len() < 2 && start.elapsed() < Duration::from_secs(10) {
            got.extend(watch.try_results());
            std::thread::sleep(Duration::from_millis(20));
        }
        std::thread::sleep(DEBOUNCE * 3);
        got.extend(watch.try_results());
        let mut names: Vec<&str> = got.iter().map(|v| v.name.as_str()).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names, ["one.wgsl", "two.wgsl"], "three.wgsl does not import the include");
        let diagnostic = got[0].result.as_ref().expect_err("the include is broken");
        assert_eq!((diagnostic.error.file.as_str(), diagnostic.error.line), ("common/x.inc.wgsl", 2));
        assert_eq!(diagnostic.line_text.as_deref(), Some("    return 1.0 +;"));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
