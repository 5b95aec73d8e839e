//! Projects and files: the recent-projects list (in the user's config folder), the path dialog
//! (with the in-app browser where no native dialog is available), queued imports, autosave to
//! a recovery file every minute and the offer to restore it, and the unsaved-changes question.

use std::collections::VecDeque;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant, SystemTime};

use super::file_browser::FileBrowser;
use crate::core::Editor;

/// Model files File > Import takes: every format the importers read.
pub use ecs_bridge::import::MODEL_EXTENSIONS;

/// How often unsaved changes go to the recovery file.
pub const AUTOSAVE_EVERY: Duration = Duration::from_secs(60);
const MAX_RECENT: usize = 10;

/// What a path dialog is for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PathAction {
    NewProject,
    OpenProject,
    SaveAs,
    Import,
    /// Where the recorded script goes (Tools > Stop recording).
    SaveScript,
}

impl PathAction {
    pub fn title(self) -> &'static str {
        match self {
            Self::NewProject => "New project (an empty folder)",
            Self::OpenProject => "Open project (a folder with project.ron)",
            Self::SaveAs => "Save project as (an empty folder)",
            Self::Import => "Import a model (.gltf, .glb, .obj, .fbx)",
            Self::SaveScript => "Save the recorded script (.ron)",
        }
    }

    /// The path box's placeholder: a file where the action wants one.
    pub fn hint(self) -> &'static str {
        match self {
            Self::Import => "/path/to/model.glb",
            Self::SaveScript => "/path/to/session.script.ron",
            Self::NewProject | Self::OpenProject | Self::SaveAs => "/path/to/folder",
        }
    }

    /// The in-app browser for this action, starting in `dir`.
    pub fn browser(self, dir: &Path) -> FileBrowser {
        match self {
            Self::Import => FileBrowser::open_file(dir, &MODEL_EXTENSIONS, "Import"),
            Self::SaveScript => FileBrowser::save_file(dir, "session.script.ron", "ron", "Save"),
            Self::NewProject | Self::OpenProject | Self::SaveAs => FileBrowser::folder(dir, "Choose folder"),
        }
    }
}

/// A text-field path dialog with a Browse button for the native one.
#[derive(Clone, Debug)]
pub struct PathDialog {
    pub action: PathAction,
    pub text: String,
    /// The in-app browser, while it is open.
    pub browser: Option<FileBrowser>,
}

impl PathDialog {
    pub fn new(action: PathAction, text: String) -> Self {
        Self { action, text, browser: None }
    }
}

/// What the close question answered.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CloseState {
    Open,
    Asking,
    Quit,
}

/// Files, projects and their dialogs.
#[derive(Debug)]
pub struct FilesState {
    pub recent: Vec<PathBuf>,
    /// Where `recent.ron` lives (None: do not store).
    pub config_dir: Option<PathBuf>,
    pub dialog: Option<PathDialog>,
    /// Imports waiting to run: (file, position), one at a time on a worker thread.
    pub imports: VecDeque<(PathBuf, Option<[f32; 3]>)>,
    /// The import reading and decoding on its worker thread now.
    pub running: Option<RunningImport>,
    pub last_autosave: Instant,
    /// A recovery file newer than the scene, offered for restore.
    pub recovery_offer: Option<PathBuf>,
    pub close: CloseState,
    /// Whether Browse… may open the system's dialog (the window shell checks at start-up;
    /// otherwise, and in tests, the in-app browser opens).
    pub native_dialogs: bool,
    /// A stopped recording waiting for the path it is saved to.
    pub pending_script: Option<crate::script::Script>,
}

impl Default for FilesState {
    fn default() -> Self {
        Self {
            recent: Vec::new(),
            config_dir: None,
            dialog: None,
            imports: VecDeque::new(),
            running: None,
            last_autosave: Instant::now(),
            recovery_offer: None,
            close: CloseState::Open,
            native_dialogs: false,
            pending_script: None,
        }
    }
}

/// An import whose slow half ([`crate::core::ImportJob::run`]) runs on a worker thread while
/// the editor stays responsive; the window shows its progress.
#[derive(Debug)]
pub struct RunningImport {
    pub file: PathBuf,
    pub position: Option<[f32; 3]>,
    pub started: Instant,
    /// Size of the model file itself (its buffers and images add to it).
    pub file_bytes: u64,
    pub handle: std::thread::JoinHandle<anyhow::Result<ecs_bridge::instantiate::PreparedImport>>,
}

/// The user's config folder for the editor (`$XDG_CONFIG_HOME/scene-editor`).
pub fn user_config_dir() -> Option<PathBuf> {
    let base = std::env::var_os("XDG_CONFIG_HOME")
        .map(PathBuf::from)
        .filter(|p| p.is_absolute())
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".config")))
        .or_else(|| std::env::var_os("APPDATA").map(PathBuf::from))?;
    Some(base.join("scene-editor"))
}

/// The recovery file, relative to the project folder.
pub const RECOVERY_FILE: &str = ".editor/recovery.scene.ron";

/// The recovery file of a project.
pub fn recovery_path(project_root: &Path) -> PathBuf {
    project_root.join(RECOVERY_FILE)
}

fn modified(path: &Path) -> Option<SystemTime> {
    std::fs::metadata(path).and_then(|m| m.modified()).ok()
}

impl FilesState {
    /// Loads the recent list from `config_dir`.
    pub fn with_config_dir(config_dir: Option<PathBuf>) -> Self {
        let recent = config_dir
            .as_ref()
            .and_then(|d| std::fs::read_to_string(d.join("recent.ron")).ok())
            .and_then(|t| ron::from_str::<Vec<PathBuf>>(&t).ok())
            .unwrap_or_default();
        Self { recent, config_dir, ..Self::default() }
    }

    /// Puts a project at the top of the recent list and stores the list.
    pub fn add_recent(&mut self, root: &Path) {
        let root = root.canonicalize().unwrap_or_else(|_| root.to_path_buf());
        self.recent.retain(|p| *p != root);
        self.recent.insert(0, root);
        self.recent.truncate(MAX_RECENT);
        if let Some(dir) = &self.config_dir {
            let text = ron::ser::to_string_pretty(&self.recent, ron::ser::PrettyConfig::default());
            let written = std::fs::create_dir_all(dir)
                .map_err(anyhow::Error::from)
                .and_then(|()| Ok(std::fs::write(dir.join("recent.ron"), text?)?));
            if let Err(e) = written {
                log::warn!("cannot store the recent projects in {}: {e}", dir.display());
            }
        }
    }

    /// Queues an import; it starts on a worker thread when the one before it is done.
    pub fn request_import(&mut self, file: PathBuf, position: Option<[f32; 3]>) {
        self.imports.push_back((file, position));
    }

    /// Writes the recovery file when there are unsaved changes and a minute has passed.
    pub fn autosave_tick(&mut self, editor: &Editor) {
        if !editor.dirty || self.last_autosave.elapsed() < AUTOSAVE_EVERY {
            return;
        }
        self.last_autosave = Instant::now();
        if let Err(e) = write_recovery(editor) {
            log::warn!("autosave failed: {e:#}");
        }
    }

    /// After opening a project: offers its recovery file when it is newer than the scene.
    pub fn check_recovery(&mut self, editor: &Editor) {
        self.recovery_offer = None;
        let (Some(project), Some(scene)) = (&editor.project, editor.scene_path()) else {
            return;
        };
        let recovery = recovery_path(&project.root);
        let Some(rec_time) = modified(&recovery) else {
            return;
        };
        if modified(&scene).is_none_or(|s| rec_time > s) {
            self.recovery_offer = Some(recovery);
        }
    }
}

/// Writes the world to the project's recovery file.
pub fn write_recovery(editor: &Editor) -> anyhow::Result<PathBuf> {
    let project = editor.project.as_ref().ok_or_else(|| anyhow::anyhow!("no project is open"))?;
    // Resolved like every project path, so a `.editor` linking out of the project is refused;
    // the atomic write makes the folder, and a kill mid-write leaves the previous file.
    let path = project.resolve(RECOVERY_FILE)?;
    ecs_bridge::SceneFile::from_world(&editor.world).save(&path)?;
    Ok(path)
}

/// Removes the recovery file (after a save or a deliberate discard).
pub fn remove_recovery(editor: &Editor) {
    if let Some(project) = &editor.project {
        let _ = std::fs::remove_file(recovery_path(&project.root));
    }
}

/// Loads the recovery file in place of the scene, keeping the scene's name (unsaved).
pub fn restore_recovery(editor: &mut Editor) -> anyhow::Result<()> {
    let project = editor.project.as_ref().ok_or_else(|| anyhow::anyhow!("no project is open"))?;
    let recovery = recovery_path(&project.root);
    editor.restore_scene_from(&recovery)
}

/// Opens the native folder / file picker for a dialog; `None` when cancelled.
pub fn browse(action: PathAction) -> Option<PathBuf> {
    let dialog = rfd::FileDialog::new();
    match action {
        PathAction::Import => dialog.add_filter("Models", &MODEL_EXTENSIONS).pick_file(),
        PathAction::SaveScript => {
            dialog.add_filter("Scripts", &["ron"]).set_file_name("session.script.ron").save_file()
        }
        PathAction::NewProject | PathAction::OpenProject | PathAction::SaveAs => dialog.pick_folder(),
    }
}

/// Whether a native file dialog can answer: on Linux the desktop portal (a session bus and
/// the portal's D-Bus service) or zenity on the `PATH`; elsewhere the system always has one.
pub fn native_dialog_available() -> bool {
    if !cfg!(all(unix, not(target_os = "macos"))) {
        return true;
    }
    let on_path = |name: &str| {
        std::env::var_os("PATH").is_some_and(|paths| std::env::split_paths(&paths).any(|d| d.join(name).is_file()))
    };
    let session_bus = std::env::var_os("DBUS_SESSION_BUS_ADDRESS").is_some();
    let data_dirs = std::env::var("XDG_DATA_DIRS").unwrap_or_else(|_| "/usr/local/share:/usr/share".into());
    let portal = data_dirs
        .split(':')
        .any(|d| Path::new(d).join("dbus-1/services/org.freedesktop.portal.Desktop.service").is_file());
    (session_bus && portal) || on_path("zenity")
}

/// Where a browser starts: the project's folder, else the working folder.
pub fn browse_start(editor: &Editor) -> PathBuf {
    editor
        .project
        .as_ref()
        .map(|p| p.root.clone())
        .or_else(|| std::env::current_dir().ok())
        .unwrap_or_else(|| PathBuf::from("."))
}

/// The default path of a recorded script: `<project>/.editor/recorded-<unix time>.script.ron`.
pub fn default_script_path(editor: &Editor) -> PathBuf {
    let dir = editor.project.as_ref().map_or_else(std::env::temp_dir, |p| p.root.join(".editor"));
    let stamp = SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_secs());
    dir.join(format!("recorded-{stamp}.script.ron"))
}

/// Writes a recorded script to `path` (making its folder).
pub fn write_script(script: &crate::script::Script, path: &Path) -> anyhow::Result<()> {
    let text = ron::ser::to_string_pretty(script, ron::ser::PrettyConfig::new())?;
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)?;
    }
    std::fs::write(path, text)?;
    Ok(())
}
