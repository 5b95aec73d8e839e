//! Shader hot reload, the render-thread side: the validated WGSL of every shader the passes
//! use (a failed reload keeps the last good text), each shader's state for the Shaders panel,
//! and the serial that tells [`crate::reloadable::Reloadable`] pipelines when to rebuild.
//! Results come from the [`ShaderWatch`] worker; [`ShaderLibrary::poll`] takes them without
//! blocking at the start of a frame.

use std::cell::RefCell;
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;
use std::time::SystemTime;

use crate::shader::{ShaderError, ShaderSource};
use crate::shader_watch::{ShaderDiagnostic, ShaderWatch, Waker, validate};

/// Whether a shader's current text built.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ShaderState {
    Ok,
    /// The last edit failed (preprocessing, naga or pipeline creation); the pipelines keep
    /// the last good version.
    Error(ShaderDiagnostic),
}

/// One top-level shader as the Shaders panel shows it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ShaderStatus {
    pub name: String,
    /// The shader and its imports, from the last successful preprocessing.
    pub files: Vec<String>,
    pub state: ShaderState,
    /// When a changed version was last taken in (`None`: as loaded at start-up).
    pub reloaded_at: Option<SystemTime>,
    pub reloads: u32,
}

struct Entry {
    text: String,
    /// The text before the last reload, restored when the new one fails to build a pipeline.
    previous: Option<String>,
    /// Library serial at which `text` last changed.
    changed_at: u64,
}

#[derive(Default)]
struct Inner {
    entries: BTreeMap<String, Entry>,
    statuses: BTreeMap<String, ShaderStatus>,
    serial: u64,
    /// Shaders loaded since [`ShaderLibrary::begin_recording`].
    recording: Option<BTreeSet<String>>,
}

impl Inner {
    fn status(&mut self, name: &str) -> &mut ShaderStatus {
        self.statuses.entry(name.to_owned()).or_insert_with(|| ShaderStatus {
            name: name.to_owned(),
            files: vec![name.to_owned()],
            state: ShaderState::Ok,
            reloaded_at: None,
            reloads: 0,
        })
    }
}

/// The shaders of one renderer (one tier).
pub struct ShaderLibrary {
    source: ShaderSource,
    defines: &'static [&'static str],
    inner: RefCell<Inner>,
    watch: Option<ShaderWatch>,
    waker: Option<Waker>,
}

impl ShaderLibrary {
    pub fn new(source: ShaderSource, defines: &'static [&'static str]) -> Self {
        Self { source, defines, inner: RefCell::default(), watch: None, waker: None }
    }

    pub fn source(&self) -> &ShaderSource {
        &self.source
    }

    /// The folder shaders are read from (`None`: the embedded copies).
    pub fn folder(&self) -> Option<&Path> {
        self.source.folder.as_deref()
    }

    /// Whether a file watcher reloads shaders when they are saved.
    pub fn is_watching(&self) -> bool {
        self.watch.as_ref().is_some_and(|w| w.watched_folder().is_some())
    }

    /// Starts watching the shader folder; `waker` is called whenever results are ready.
    pub fn enable_hot_reload(&mut self, waker: Option<Waker>) -> Result<(), String> {
        if self.folder().is_none() {
            return Err("the shaders are the embedded copies: there is no folder to watch".into());
        }
        if self.is_watching() {
            return Ok(());
        }
        self.waker = waker.clone();
        let watch = ShaderWatch::spawn(self.source.clone(), self.defines, true, waker)
            .map_err(|e| format!("cannot watch the shader folder: {e}"))?;
        self.watch = Some(watch);
        Ok(())
    }

    /// Validates every shader again on the worker; the results arrive through [`Self::poll`].
    pub fn force_reload(&mut self) {
        if self.watch.is_none() {
            match ShaderWatch::spawn(self.source.clone(), self.defines, false, self.waker.clone()) {
                Ok(watch) => self.watch = Some(watch),
                Err(e) => log::error!("shader reload: {e}"),
            }
        }
        if let Some(watch) = &self.watch {
            watch.reload_all();
        }
    }

    /// Every shader loaded so far with its state, by name.
    pub fn statuses(&self) -> Vec<ShaderStatus> {
        self.inner.borrow().statuses.values().cloned().collect()
    }

    /// The status of one shader.
    pub fn status(&self, name: &str) -> Option<ShaderStatus> {
        self.inner.borrow().statuses.get(name).cloned()
    }

    /// Takes in the worker's finished results; true when any shader changed or failed.
    pub fn poll(&mut self) -> bool {
        let Some(watch) = &self.watch else { return false };
        let results = watch.try_results();
        let inner = self.inner.get_mut();
        let mut reported = BTreeSet::new();
        for validated in &results {
            match &validated.result {
                Ok(text) => {
                    inner.serial += 1;
                    let serial = inner.serial;
                    let previous = inner.entries.remove(&validated.name).map(|e| e.text);
                    inner
                        .entries
                        .insert(validated.name.clone(), Entry { text: text.clone(), previous, changed_at: serial });
                    let status = inner.status(&validated.name);
                    status.files.clone_from(&validated.files);
                    status.state = ShaderState::Ok;
                    status.reloaded_at = Some(SystemTime::now());
                    status.reloads += 1;
                    match validated.saved_at {
                        Some(at) => {
                            log::info!(
                                "shader {} reloaded ({} ms after the save)",
                                validated.name,
                                at.elapsed().as_millis()
                            );
                        }
                        None => log::info!("shader {} reloaded", validated.name),
                    }
                }
                Err(diagnostic) => {
                    // One include error breaks all its importers: report it once.
                    if reported.insert(diagnostic.to_string()) {
                        log::error!("shader {}: {diagnostic}", validated.name);
                    }
                    inner.status(&validated.name).state = ShaderState::Error(diagnostic.clone());
                }
            }
        }
        !results.is_empty()
    }

    /// The validated text of `name`: the last good version, validated now on first use.
    /// Same signature as [`ShaderSource::load_validated`], so passes call either alike.
    pub fn load_validated(&self, name: &str, defines: &[&str]) -> Result<String, ShaderError> {
        if defines != self.defines {
            return self.source.load_validated(name, defines);
        }
        let mut inner = self.inner.borrow_mut();
        if let Some(recording) = &mut inner.recording {
            recording.insert(name.to_owned());
        }
        if let Some(entry) = inner.entries.get(name) {
            return Ok(entry.text.clone());
        }
        let validated = validate(&self.source, name, defines);
        let files = validated.files;
        match validated.result {
            Ok(text) => {
                inner.entries.insert(name.to_owned(), Entry { text: text.clone(), previous: None, changed_at: 0 });
                let status = inner.status(name);
                status.files = files;
                status.state = ShaderState::Ok;
                Ok(text)
            }
            Err(diagnostic) => {
                let error = diagnostic.error.clone();
                inner.status(name).state = ShaderState::Error(diagnostic);
                Err(error)
            }
        }
    }

    /// The serial of the newest change taken in.
    pub fn serial(&self) -> u64 {
        self.inner.borrow().serial
    }

    /// Whether any of `names` changed after serial `since`.
    pub fn changed_since(&self, names: &[String], since: u64) -> bool {
        let inner = self.inner.borrow();
        names.iter().any(|n| inner.entries.get(n).is_some_and(|e| e.changed_at > since))
    }

    /// Starts noting which shaders are loaded (a pipeline build is about to run).
    pub fn begin_recording(&self) {
        self.inner.borrow_mut().recording = Some(BTreeSet::new());
    }

    /// The shaders loaded since [`Self::begin_recording`].
    pub fn end_recording(&self) -> Vec<String> {
        self.inner.borrow_mut().recording.take().map(|s| s.into_iter().collect()).unwrap_or_default()
    }

    /// A pipeline built from `names` failed in wgpu: mark them failed and go back to the
    /// previous text, so a later rebuild (a new graph) still gets a working shader.
    pub fn pipeline_failed(&self, names: &[String], message: &str) {
        let mut inner = self.inner.borrow_mut();
        for name in names {
            if let Some(entry) = inner.entries.get_mut(name)
                && let Some(previous) = entry.previous.take()
            {
                entry.text = previous;
            }
            let error = ShaderError { file: name.clone(), line: 0, column: 0, message: message.to_owned() };
            log::error!("shader {name}: pipeline creation failed: {message}");
            inner.status(name).state = ShaderState::Error(ShaderDiagnostic { error, line_text: None });
        }
    }
}
