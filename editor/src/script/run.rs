//! Running a script: each step becomes editor commands, renders or checks. Problems with the
//! script (a missing entity, a bad value, a failing command) stop it as script errors; a
//! failed assertion stops it as a failure. Both name the file, line and step.

use std::path::Path;

use anyhow::anyhow;
use renderer::image_diff::{Tolerance, compare};

use super::{Component, LoadedScript, Step};
use crate::core::{Editor, EditorCommand, SelectMode};

/// How a script run ended.
#[derive(Debug)]
pub enum Outcome {
    Passed {
        steps: usize,
    },
    /// An assertion failed (exit code 1).
    Failed {
        message: String,
    },
    /// The script could not run (exit code 2).
    Error {
        message: String,
    },
}

impl Outcome {
    pub fn exit_code(&self) -> u8 {
        match self {
            Self::Passed { .. } => 0,
            Self::Failed { .. } => 1,
            Self::Error { .. } => 2,
        }
    }
}

enum StepError {
    Failed(String),
    Script(String),
}

impl From<anyhow::Error> for StepError {
    fn from(e: anyhow::Error) -> Self {
        Self::Script(format!("{e:#}"))
    }
}

fn id(editor: &Editor, path: &str) -> Result<u64, StepError> {
    editor.find_path(path).ok_or_else(|| StepError::Script(format!("no entity at path '{path}'")))
}

fn ids(editor: &Editor, paths: &[String]) -> Result<Vec<u64>, StepError> {
    paths.iter().map(|p| id(editor, p)).collect()
}

fn parent_id(editor: &Editor, parent: Option<&String>) -> Result<Option<u64>, StepError> {
    parent.map(|p| id(editor, p)).transpose()
}

/// Runs every step, printing one line per step to `out`.
pub fn run_script(editor: &mut Editor, script: &LoadedScript, out: &mut dyn std::io::Write) -> Outcome {
    let file = script.path.display().to_string();
    for (index, step) in script.script.steps.iter().enumerate() {
        let (line, column) = script.location(index);
        let _ = writeln!(out, "[{:>3}] {file}:{line}: {}", index + 1, describe(step));
        if let Err(e) = run_step(editor, script, step) {
            let at = format!("{file}:{line}:{column}: step {} ({})", index + 1, step.name());
            return match e {
                StepError::Failed(m) => Outcome::Failed { message: format!("{at}: assertion failed: {m}") },
                StepError::Script(m) => Outcome::Error { message: format!("{at}: {m}") },
            };
        }
    }
    Outcome::Passed { steps: script.script.steps.len() }
}

fn describe(step: &Step) -> String {
    let text = ron::to_string(step).unwrap_or_else(|_| step.name());
    if text.len() > 110 {
        format!("{}...", &text[..text.char_indices().nth(107).map_or(text.len(), |(i, _)| i)])
    } else {
        text
    }
}

fn run_step(editor: &mut Editor, script: &LoadedScript, step: &Step) -> Result<(), StepError> {
    let size = script.script.size;
    let path = |p: &str| script.resolve(p);
    match step {
        Step::NewProject { path: p, overwrite } => {
            editor.execute(EditorCommand::NewProject { path: path(p), overwrite: *overwrite })?;
        }
        Step::NewStarterProject { path: p, overwrite } => {
            editor.execute(EditorCommand::NewStarterProject { path: path(p), overwrite: *overwrite })?;
        }
        Step::OpenProject(p) => editor.execute(EditorCommand::OpenProject { path: path(p), scene: None })?,
        Step::OpenScene(name) => {
            let root = editor.project.as_ref().map(|p| p.root.clone()).ok_or_else(|| anyhow!("no project is open"))?;
            editor.execute(EditorCommand::OpenProject { path: root, scene: Some(name.clone()) })?;
        }
        Step::Save => editor.execute(EditorCommand::Save)?,
        Step::SaveAs(p) => editor.execute(EditorCommand::SaveAs { path: path(p) })?,
        Step::Import { file, parent, at } => {
            let parent = parent_id(editor, parent.as_ref())?;
            editor.execute(EditorCommand::Import { file: path(file), parent, position: *at })?;
        }
        Step::Select(paths) => {
            editor.execute(EditorCommand::Select { ids: ids(editor, paths)?, mode: SelectMode::Replace })?
        }
        Step::SelectAdd(paths) => {
            editor.execute(EditorCommand::Select { ids: ids(editor, paths)?, mode: SelectMode::Add })?
        }
        Step::Create { kind, name, parent, at } => {
            let parent = parent_id(editor, parent.as_ref())?;
            editor.execute(EditorCommand::Create { kind: *kind, parent, position: *at })?;
            if let (Some(name), Some(&id)) = (name, editor.selection.first()) {
                editor.execute(EditorCommand::Rename { id, name: name.clone() })?;
            }
        }
        Step::Delete(paths) => editor.execute(EditorCommand::Delete { ids: ids(editor, paths)? })?,
        Step::Duplicate(paths) => editor.execute(EditorCommand::Duplicate { ids: ids(editor, paths)? })?,
        Step::Reparent { entity, parent } => {
            let (id, parent) = (id(editor, entity)?, parent_id(editor, parent.as_ref())?);
            editor.execute(EditorCommand::Reparent { id, parent, index: None })?;
        }
        Step::Rename { entity, name } => {
            editor.execute(EditorCommand::Rename { id: id(editor, entity)?, name: name.clone() })?
        }
        Step::Set { entity, field, value } => {
            editor.execute(EditorCommand::SetField {
                id: id(editor, entity)?,
                field: field.clone(),
                value: value.clone(),
            })?;
        }
        Step::SetRecord { entity, record } => {
            let target = id(editor, entity)?;
            let e = editor.world.entity(target).ok_or_else(|| StepError::Script(format!("'{entity}' vanished")))?;
            let current = editor.world.record_of(e).ok_or_else(|| StepError::Script(format!("'{entity}' vanished")))?;
            let record = ecs_bridge::EntityRecord { id: current.id, parent: current.parent, ..(**record).clone() };
            editor.execute(EditorCommand::Edit { records: vec![record], label: "Script edit".into(), merge: None })?;
        }
        Step::SetMaterial { key, material } => {
            editor.execute(EditorCommand::SetMaterial { key: key.clone(), def: material.clone(), merge: None })?;
        }
        Step::SetGroups { entities, groups } => {
            editor.execute(EditorCommand::SetGroups { ids: ids(editor, entities)?, groups: *groups })?;
        }
        Step::SetVisible { entities, visible } => {
            editor.execute(EditorCommand::SetVisible { ids: ids(editor, entities)?, visible: *visible })?;
        }
        Step::HideGroups(mask) => editor.execute(EditorCommand::SetHiddenGroups { mask: *mask })?,
        Step::SoloGroups(mask) => editor.execute(EditorCommand::SetSoloGroups { mask: *mask })?,
        Step::SetGroup { bit, def } => editor.execute(EditorCommand::SetGroupDef { bit: *bit, def: def.clone() })?,
        Step::RenderSettings(settings) => {
            editor.execute(EditorCommand::SetRenderSettings { settings: settings.clone(), merge: None })?;
        }
        Step::Preset(name) => editor.apply_preset(name)?,
        Step::Undo => editor.execute(EditorCommand::Undo)?,
        Step::Redo => editor.execute(EditorCommand::Redo)?,
        Step::UndoAll => {
            while editor.undo.undo_label().is_some() {
                editor.execute(EditorCommand::Undo)?;
            }
        }
        Step::RedoAll => {
            while editor.undo.redo_label().is_some() {
                editor.execute(EditorCommand::Redo)?;
            }
        }
        Step::Frames(n) => {
            for _ in 0..*n {
                editor.frame(size)?;
            }
            editor.ensure_renderer()?.wait_idle();
        }
        Step::Screenshot(p) => {
            let image = editor.screenshot(size)?;
            let target = path(p);
            image.save(&target).map_err(|e| StepError::Script(format!("cannot write {}: {e}", target.display())))?;
        }
        Step::AssertCount { count, with } => {
            let world = editor.world.world();
            let actual = match with {
                None => world.len() as usize,
                Some(Component::Mesh) => world.query::<&ecs_bridge::MeshRef>().iter().count(),
                Some(Component::Light) => world.query::<&ecs_bridge::Light>().iter().count(),
                Some(Component::Camera) => world.query::<&ecs_bridge::CameraComponent>().iter().count(),
            };
            if actual != *count {
                let what = with.map_or_else(|| "entities".to_owned(), |c| format!("entities with {c:?}"));
                return Err(StepError::Failed(format!("{actual} {what}, expected {count}")));
            }
        }
        Step::AssertExists(p) => {
            if editor.find_path(p).is_none() {
                return Err(StepError::Failed(format!("no entity at '{p}'")));
            }
        }
        Step::AssertMissing(p) => {
            if editor.find_path(p).is_some() {
                return Err(StepError::Failed(format!("'{p}' exists")));
            }
        }
        Step::AssertField { entity, field, equals, tolerance } => {
            let target = id(editor, entity)?;
            let e = editor.world.entity(target).ok_or_else(|| StepError::Script(format!("'{entity}' vanished")))?;
            let record = editor.world.record_of(e).ok_or_else(|| StepError::Script(format!("'{entity}' vanished")))?;
            let actual = crate::core::commands::get_record_field(&record, field).map_err(StepError::Script)?;
            let expected = crate::core::commands::ron_to_json(equals).map_err(StepError::Script)?;
            if !json_close(&actual, &expected, tolerance.unwrap_or(1e-4)) {
                return Err(StepError::Failed(format!("{entity} {field} is {actual}, expected {expected}")));
            }
        }
        Step::AssertImage { golden, max_differing, max_mean_delta_e } => {
            let image = editor.screenshot(size)?;
            check_image(&image, &path(golden), *max_differing, *max_mean_delta_e)?;
        }
        Step::AssertStats { visible_min, visible_max, bytes_uploaded_max } => {
            // Statistics are the renderer's: a script that asserts them needs one.
            let renderer = editor.ensure_renderer()?;
            renderer.wait_idle();
            let stats = renderer.stats();
            let v = stats.visible_instances;
            if visible_min.is_some_and(|m| v < m) || visible_max.is_some_and(|m| v > m) {
                return Err(StepError::Failed(format!(
                    "{v} visible instances, expected {visible_min:?}..={visible_max:?}"
                )));
            }
            if bytes_uploaded_max.is_some_and(|m| stats.bytes_uploaded > m) {
                return Err(StepError::Failed(format!(
                    "{} bytes uploaded in the last frame, expected at most {}",
                    stats.bytes_uploaded,
                    bytes_uploaded_max.unwrap_or_default()
                )));
            }
        }
        Step::AssertFilesEqual { file, reference } => {
            let (a, b) = (path(file), path(reference));
            let read =
                |p: &Path| std::fs::read(p).map_err(|e| StepError::Script(format!("cannot read {}: {e}", p.display())));
            let (left, right) = (read(&a)?, read(&b)?);
            if left != right {
                let line = String::from_utf8_lossy(&left)
                    .lines()
                    .zip(String::from_utf8_lossy(&right).lines())
                    .position(|(x, y)| x != y)
                    .map_or(0, |i| i + 1);
                return Err(StepError::Failed(format!(
                    "{} differs from {} (first at line {line})",
                    a.display(),
                    b.display()
                )));
            }
        }
    }
    Ok(())
}

fn json_close(a: &serde_json::Value, b: &serde_json::Value, tolerance: f32) -> bool {
    use serde_json::Value;
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => {
            (x.as_f64().unwrap_or(f64::NAN) - y.as_f64().unwrap_or(f64::NAN)).abs() <= f64::from(tolerance)
        }
        (Value::Array(x), Value::Array(y)) => {
            x.len() == y.len() && x.iter().zip(y).all(|(p, q)| json_close(p, q, tolerance))
        }
        (Value::Object(x), Value::Object(y)) => {
            x.len() == y.len() && x.iter().all(|(k, v)| y.get(k).is_some_and(|w| json_close(v, w, tolerance)))
        }
        _ => a == b,
    }
}

fn check_image(
    image: &image::RgbaImage,
    golden: &Path,
    max_differing: Option<f32>,
    max_mean_delta_e: Option<f32>,
) -> Result<(), StepError> {
    if std::env::var_os("UPDATE_GOLDENS").is_some() {
        image.save(golden).map_err(|e| StepError::Script(format!("cannot write {}: {e}", golden.display())))?;
        return Ok(());
    }
    let expected = image::open(golden)
        .map_err(|e| {
            StepError::Script(format!("golden {} unreadable ({e}); run with UPDATE_GOLDENS=1", golden.display()))
        })?
        .to_rgba8();
    if expected.dimensions() != image.dimensions() {
        return Err(StepError::Failed(format!(
            "image is {:?}, golden is {:?}",
            image.dimensions(),
            expected.dimensions()
        )));
    }
    let defaults = Tolerance::default();
    let tolerance = Tolerance {
        max_differing: max_differing.unwrap_or(defaults.max_differing),
        max_mean_delta_e: max_mean_delta_e.unwrap_or(defaults.max_mean_delta_e),
        ..defaults
    };
    let (cmp, diff) = compare(image, &expected, &tolerance);
    if cmp.within(&tolerance) {
        return Ok(());
    }
    let actual_path = golden.with_extension("actual.png");
    let _ = image.save(&actual_path);
    let _ = diff.save(golden.with_extension("diff.png"));
    Err(StepError::Failed(format!(
        "image differs from {}: {:.2}% of pixels, mean ΔE {:.2} (actual written to {})",
        golden.display(),
        cmp.differing * 100.0,
        cmp.mean_delta_e,
        actual_path.display()
    )))
}
