//! The docking layout: the panel tabs, the default arrangement, the tab viewer that draws each
//! panel, and saving / loading the layout per project (`<project>/.editor/layout.ron`).

use std::path::{Path, PathBuf};

use egui_dock::{DockState, NodeIndex, TabViewer};
use serde::{Deserialize, Serialize};

use super::Panels;
use crate::core::Editor;

/// The panels.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Tab {
    Viewport,
    Outliner,
    Inspector,
    Groups,
    Console,
    Assets,
    Profiler,
    Shaders,
    RenderSettings,
}

impl Tab {
    pub const ALL: [Self; 9] = [
        Self::Viewport,
        Self::Outliner,
        Self::Inspector,
        Self::Groups,
        Self::Console,
        Self::Assets,
        Self::Profiler,
        Self::Shaders,
        Self::RenderSettings,
    ];

    pub fn title(self) -> &'static str {
        match self {
            Self::Viewport => "Viewport",
            Self::Outliner => "Outliner",
            Self::Inspector => "Inspector",
            Self::Groups => "Visibility Groups",
            Self::Console => "Console",
            Self::Assets => "Assets",
            Self::Profiler => "Profiler",
            Self::Shaders => "Shaders",
            Self::RenderSettings => "Render Settings",
        }
    }
}

/// Viewport in the middle, outliner left, inspector right, console and assets below.
pub fn default_layout() -> DockState<Tab> {
    let mut state = DockState::new(vec![Tab::Viewport]);
    let tree = state.main_surface_mut();
    let [centre, _left] = tree.split_left(NodeIndex::root(), 0.18, vec![Tab::Outliner, Tab::Groups]);
    let [centre, _right] = tree.split_right(centre, 0.74, vec![Tab::Inspector, Tab::RenderSettings]);
    let [_centre, _bottom] =
        tree.split_below(centre, 0.74, vec![Tab::Console, Tab::Assets, Tab::Profiler, Tab::Shaders]);
    state
}

/// Where a project keeps its layout.
pub fn layout_path(project_root: &Path) -> PathBuf {
    project_root.join(".editor").join("layout.ron")
}

/// The saved layout of a project, or the default; a layout missing a panel gets the default.
pub fn load_layout(project_root: &Path) -> DockState<Tab> {
    let text = std::fs::read_to_string(layout_path(project_root)).ok();
    let parsed: Option<DockState<Tab>> = text.and_then(|t| ron::from_str(&t).ok());
    match parsed {
        Some(state) if Tab::ALL.iter().all(|t| state.find_tab(t).is_some()) => state,
        _ => default_layout(),
    }
}

/// Writes the layout into the project.
pub fn save_layout(project_root: &Path, state: &DockState<Tab>) -> anyhow::Result<()> {
    let path = layout_path(project_root);
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir)?;
    }
    let text = ron::ser::to_string_pretty(state, ron::ser::PrettyConfig::default())?;
    std::fs::write(&path, text)?;
    Ok(())
}

/// Draws each tab's panel.
pub struct Viewer<'a> {
    pub editor: &'a mut Editor,
    pub panels: &'a mut Panels,
}

impl TabViewer for Viewer<'_> {
    type Tab = Tab;

    fn id(&mut self, tab: &mut Tab) -> egui::Id {
        egui::Id::unique(("tab", *tab))
    }

    fn title(&mut self, tab: &mut Tab) -> egui::WidgetText {
        tab.title().into()
    }

    fn ui(&mut self, ui: &mut egui::Ui, tab: &mut Tab) {
        let p = &mut *self.panels;
        let editor = &mut *self.editor;
        match tab {
            Tab::Viewport => super::viewport::viewport_ui(ui, editor, &mut p.viewport),
            Tab::Outliner => super::outliner::outliner_ui(ui, editor, &mut p.outliner),
            Tab::Inspector => super::inspector::inspector_ui(ui, editor, &mut p.inspector),
            Tab::Groups => super::groups::groups_ui(ui, editor, &mut p.groups),
            Tab::Profiler => {
                if super::profiler::profiler_ui(ui, editor, &mut p.profiler) {
                    p.viewport.rendered_camera = None;
                }
            }
            Tab::RenderSettings => {
                if super::render_settings::render_settings_ui(ui, editor) {
                    p.viewport.rendered_camera = None;
                }
            }
            Tab::Console => super::console::console_ui(ui, &mut p.console),
            Tab::Shaders => super::shaders::shaders_ui(ui, editor, &mut p.shaders),
            Tab::Assets => {
                if let Some(file) = super::assets_panel::assets_ui(ui, editor) {
                    p.files.request_import(file, None);
                }
            }
        }
    }

    fn is_closeable(&self, _tab: &Tab) -> bool {
        false
    }

    fn clear_background(&self, tab: &Tab) -> bool {
        *tab != Tab::Viewport
    }

    fn scroll_bars(&self, tab: &Tab) -> [bool; 2] {
        let _ = tab;
        [false, false]
    }
}
