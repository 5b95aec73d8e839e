//! `editor script FILE.ron [--project DIR]`: runs a script headlessly. Exit code 0 when every
//! assertion holds, 1 with the failing step and why, 2 on a script error.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;

use crate::core::{Editor, EditorCommand};
use crate::script::{LoadedScript, Outcome, run_script};

#[derive(Debug, Args)]
pub struct ScriptArgs {
    /// The script (RON; see docs/scripting.md).
    pub file: PathBuf,
    /// Open this project before the first step.
    #[arg(long)]
    pub project: Option<PathBuf>,
}

/// Runs the script; the exit code says how it ended.
pub fn run(args: &ScriptArgs) -> ExitCode {
    let script = match LoadedScript::load(&args.file) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    // The renderer comes with the first step that renders: a script that only edits runs
    // on a machine without a GPU.
    let mut editor = Editor::new_headless();
    if let Some(project) = &args.project
        && let Err(e) = editor.execute(EditorCommand::OpenProject { path: project.clone(), scene: None })
    {
        eprintln!("error: {e:#}");
        return ExitCode::from(2);
    }
    let outcome = run_script(&mut editor, &script, &mut std::io::stdout());
    match &outcome {
        Outcome::Passed { steps } => println!("ok: {steps} steps, every assertion held"),
        Outcome::Failed { message } | Outcome::Error { message } => eprintln!("error: {message}"),
    }
    ExitCode::from(outcome.exit_code())
}
