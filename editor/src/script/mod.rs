//! Editor scripts: a RON list of steps (editor commands, frames, screenshots, assertions) run
//! against a windowless [`crate::core::Editor`]. Entities are named by outliner path
//! (`"Props/Crate"`), never by internal id. See `docs/scripting.md` for every step.
//!
//! Parsing keeps the line of each step so that an error or a failed assertion reads like a
//! compiler message: `scene.ron:12:5: step 4 (AssertField): ...`.

mod record;
mod run;

use std::path::{Path, PathBuf};

use ecs_bridge::{EntityRecord, MaterialDef};
use serde::{Deserialize, Serialize};

use crate::core::CreateKind;
pub use record::{merge_steps, step_from_command};
pub use run::{Outcome, run_script};

/// Components an entity-count assertion can filter by.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Component {
    Mesh,
    Light,
    Camera,
}

/// One step of a script.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Step {
    /// Creates a project folder and opens it. A folder that holds a project already is an
    /// error, unless `overwrite` (then it is deleted first; a non-project folder never is).
    NewProject {
        path: String,
        #[serde(default)]
        overwrite: bool,
    },
    /// A new project that starts from the default environment (File > New).
    NewStarterProject {
        path: String,
        #[serde(default)]
        overwrite: bool,
    },
    OpenProject(String),
    OpenScene(String),
    Save,
    SaveAs(String),
    Import {
        file: String,
        parent: Option<String>,
        at: Option<[f32; 3]>,
    },
    Select(Vec<String>),
    SelectAdd(Vec<String>),
    Create {
        kind: CreateKind,
        name: Option<String>,
        parent: Option<String>,
        at: Option<[f32; 3]>,
    },
    Delete(Vec<String>),
    Duplicate(Vec<String>),
    Reparent {
        entity: String,
        parent: Option<String>,
    },
    Rename {
        entity: String,
        name: String,
    },
    /// Sets a field by path to a RON value, e.g. `Set(entity: "Crate", field: "translation.1", value: "2.0")`.
    Set {
        entity: String,
        field: String,
        value: String,
    },
    /// Replaces every component of an entity (its id and parent are kept).
    SetRecord {
        entity: String,
        record: Box<EntityRecord>,
    },
    SetMaterial {
        key: String,
        material: Box<MaterialDef>,
    },
    SetGroups {
        entities: Vec<String>,
        groups: u64,
    },
    SetVisible {
        entities: Vec<String>,
        visible: bool,
    },
    /// Sets the hidden-groups mask (bit i hides group i).
    HideGroups(u64),
    /// Solos the groups of the mask (0 ends the solo): only their members are drawn.
    SoloGroups(u64),
    /// Names, recolours or locks group `bit` (None forgets its name).
    SetGroup {
        bit: u8,
        def: Option<ecs_bridge::GroupDef>,
    },
    /// Sets the scene's render settings (fields left out take defaults; None clears them).
    RenderSettings(Option<Box<ecs_bridge::RenderSettingsDef>>),
    /// Sets the scene's render settings to a named preset (`default`, `reference`).
    Preset(String),
    Undo,
    Redo,
    /// Undoes every step on the undo stack.
    UndoAll,
    RedoAll,
    /// Renders n frames at the script's size.
    Frames(u32),
    Screenshot(String),
    AssertCount {
        count: usize,
        with: Option<Component>,
    },
    AssertExists(String),
    AssertMissing(String),
    /// A field equals a RON value; numbers (and lists of numbers) within `tolerance`.
    AssertField {
        entity: String,
        field: String,
        equals: String,
        tolerance: Option<f32>,
    },
    /// The next frame matches a golden PNG (written when `UPDATE_GOLDENS` is set).
    AssertImage {
        golden: String,
        max_differing: Option<f32>,
        max_mean_delta_e: Option<f32>,
    },
    /// Bounds on the last frame's statistics.
    AssertStats {
        visible_min: Option<u32>,
        visible_max: Option<u32>,
        bytes_uploaded_max: Option<u64>,
    },
    /// Two files have the same bytes (e.g. a saved scene and a reference).
    AssertFilesEqual {
        file: String,
        reference: String,
    },
}

impl Step {
    /// The step's name as written in scripts.
    pub fn name(&self) -> String {
        let debug = format!("{self:?}");
        debug.split(['(', ' ', '{']).next().unwrap_or_default().to_owned()
    }
}

fn default_size() -> (u32, u32) {
    (256, 256)
}

/// A whole script file.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Script {
    /// Frame size for `Frames`, `Screenshot` and `AssertImage`.
    #[serde(default = "default_size")]
    pub size: (u32, u32),
    pub steps: Vec<Step>,
}

/// A parsed script with where it came from and the line of each step.
#[derive(Clone, Debug)]
pub struct LoadedScript {
    pub path: PathBuf,
    pub script: Script,
    /// (line, column) of each step, 1-based.
    pub step_positions: Vec<(usize, usize)>,
}

/// A problem with the script itself (exit code 2).
#[derive(Debug, thiserror::Error)]
#[error("{file}:{line}:{column}: {message}")]
pub struct ScriptError {
    pub file: String,
    pub line: usize,
    pub column: usize,
    pub message: String,
}

impl LoadedScript {
    pub fn load(path: &Path) -> Result<Self, ScriptError> {
        let text = std::fs::read_to_string(path).map_err(|e| ScriptError {
            file: path.display().to_string(),
            line: 0,
            column: 0,
            message: format!("cannot read the script: {e}"),
        })?;
        Self::parse(path, &text)
    }

    pub fn parse(path: &Path, text: &str) -> Result<Self, ScriptError> {
        let script: Script = ron::from_str(text).map_err(|e| {
            let line = text.lines().nth(e.span.start.line.saturating_sub(1)).unwrap_or_default();
            let hint = if line.contains("NewProject(\"") || line.contains("NewStarterProject(\"") {
                "; NewProject and NewStarterProject take named fields: `NewProject(path: \"dir\", overwrite: true)`"
            } else {
                "; expected a script like `(steps: [OpenProject(\"dir\"), Frames(1)])`"
            };
            ScriptError {
                file: path.display().to_string(),
                line: e.span.start.line,
                column: e.span.start.col,
                message: format!("{}{hint}", e.code),
            }
        })?;
        let step_positions = step_positions(text);
        Ok(Self { path: path.to_owned(), script, step_positions })
    }

    /// `file:line:col` of step `index`.
    pub fn location(&self, index: usize) -> (usize, usize) {
        self.step_positions.get(index).copied().unwrap_or((0, 0))
    }

    /// Resolves a path written in the script relative to the script's folder.
    pub fn resolve(&self, path: &str) -> PathBuf {
        let p = Path::new(path);
        if p.is_absolute() {
            return p.to_owned();
        }
        self.path.parent().map_or_else(|| p.to_owned(), |dir| dir.join(p))
    }
}

/// Finds where each element of the `steps: [...]` list starts, skipping strings and comments.
fn step_positions(text: &str) -> Vec<(usize, usize)> {
    let Some(start) = text.find("steps") else { return Vec::new() };
    let Some(open) = text[start..].find('[').map(|i| start + i) else { return Vec::new() };
    let mut positions = Vec::new();
    let (mut depth, mut expecting) = (0usize, true);
    let (mut in_string, mut escaped, mut in_comment) = (false, false, false);
    let mut chars = text[open + 1..].char_indices().peekable();
    while let Some((i, c)) = chars.next() {
        if in_comment {
            in_comment = c != '\n';
            continue;
        }
        if in_string {
            if escaped {
                escaped = false;
            } else if c == '\\' {
                escaped = true;
            } else if c == '"' {
                in_string = false;
            }
            continue;
        }
        match c {
            '/' if chars.peek().is_some_and(|(_, n)| *n == '/') => in_comment = true,
            c if c.is_whitespace() => {}
            '"' => {
                in_string = true;
                if depth == 0 && expecting {
                    positions.push(open + 1 + i);
                    expecting = false;
                }
            }
            '(' | '[' | '{' => {
                depth += 1;
            }
            ')' | ']' | '}' if depth == 0 => break,
            ')' | ']' | '}' => depth -= 1,
            ',' if depth == 0 => expecting = true,
            _ => {
                if depth == 0 && expecting {
                    positions.push(open + 1 + i);
                    expecting = false;
                }
            }
        }
    }
    positions
        .into_iter()
        .map(|offset| {
            let before = &text[..offset];
            let line = before.matches('\n').count() + 1;
            let column = offset - before.rfind('\n').map_or(0, |n| n + 1) + 1;
            (line, column)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_parse_with_their_lines() {
        let text = "(\n  size: (64, 64),\n  steps: [\n    Frames(1), // one frame\n    Set(entity: \"A, B\", field: \"x\", value: \"(1, 2)\"),\n    Undo,\n  ],\n)\n";
        let s = LoadedScript::parse(Path::new("t.ron"), text).expect("parses");
        assert_eq!(s.script.steps.len(), 3);
        assert_eq!(s.step_positions, vec![(4, 5), (5, 5), (6, 5)]);
        assert_eq!(s.script.steps[1].name(), "Set");
        let err = LoadedScript::parse(Path::new("t.ron"), "(steps: [Frobnicate])").expect_err("unknown step");
        assert_eq!((err.line, err.file.as_str()), (1, "t.ron"));
        assert!(err.message.contains("Frobnicate"), "{}", err.message);
    }
}
