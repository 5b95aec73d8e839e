//! Runs every script in `tests/scripts/`. A script must pass, unless its header says
//! `// expect-fail: step N (Name)` (an assertion must fail there, exit code 1) or
//! `// expect-error: step N (Name)` (a script error there, exit code 2). Scripts that use the
//! shared test data are skipped with a printed reason when it is absent (a failure under CI).

use std::path::{Path, PathBuf};

use editor::core::Editor;
use editor::script::{LoadedScript, Outcome, run_script};

fn scripts_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/scripts")
}

/// A headless editor on the CPU adapter (see `renderer::headless::test_renderer`).
fn editor() -> Option<Editor> {
    renderer::headless::test_renderer(false).map(Editor::new)
}

fn expectation(text: &str, key: &str) -> Option<String> {
    text.lines().find_map(|l| l.trim().strip_prefix(&format!("// {key}: ")).map(str::to_owned))
}

#[test]
fn every_script_behaves_as_its_header_says() {
    let shared = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/testdata");
    let mut entries: Vec<PathBuf> = std::fs::read_dir(scripts_dir())
        .expect("tests/scripts exists")
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "ron") && !p.to_string_lossy().ends_with(".scene.ron"))
        .collect();
    entries.sort();
    assert!(entries.len() >= 4, "the scripts folder has its scripts");
    // Scripts create their projects under target/scripts; start from a clean slate.
    let _ = std::fs::remove_dir_all(Path::new(env!("CARGO_MANIFEST_DIR")).join("../target/scripts"));
    let mut problems = Vec::new();
    for path in entries {
        let text = std::fs::read_to_string(&path).expect("read script");
        if text.contains("shared/testdata") && !renderer::headless::test_data_present(&shared) {
            println!("skipping {}", path.display());
            continue;
        }
        let Some(mut ed) = editor() else { return };
        let script = LoadedScript::parse(&path, &text).expect("script parses");
        let mut log = Vec::new();
        let outcome = run_script(&mut ed, &script, &mut log);
        println!("{}", String::from_utf8_lossy(&log));
        let fail = expectation(&text, "expect-fail");
        let error = expectation(&text, "expect-error");
        let ok = match (&outcome, &fail, &error) {
            (Outcome::Passed { .. }, None, None) => true,
            (Outcome::Failed { message }, Some(at), None) | (Outcome::Error { message }, None, Some(at)) => {
                message.contains(at.as_str()) && message.starts_with(&path.display().to_string())
            }
            _ => false,
        };
        if !ok {
            problems.push(format!("{}: {outcome:?} (expected fail {fail:?}, error {error:?})", path.display()));
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

#[test]
fn cli_exit_codes_follow_the_outcome() {
    if editor().is_none() {
        return;
    }
    // Copies of the scripts in a private folder, so their projects do not race the other test.
    let private = std::env::temp_dir().join(format!("editor-script-cli-{}/tests/scripts", std::process::id()));
    std::fs::create_dir_all(&private).expect("temp dir");
    for name in ["failing_assertion.fail.ron", "bad_entity.fail.ron"] {
        std::fs::copy(scripts_dir().join(name), private.join(name)).expect("copy script");
    }
    let run = |name: &str| {
        std::process::Command::new(env!("CARGO_BIN_EXE_editor"))
            .args(["script"])
            .arg(private.join(name))
            .env("RENDERER_ADAPTER", "cpu")
            .env("RUST_LOG", "error")
            .output()
            .expect("run editor")
    };
    let failed = run("failing_assertion.fail.ron");
    assert_eq!(failed.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&failed.stderr);
    assert!(
        stderr
            .contains("failing_assertion.fail.ron:7:5: step 3 (AssertCount): assertion failed: 1 entities, expected 5"),
        "{stderr}"
    );
    let bad = run("bad_entity.fail.ron");
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("no entity at path 'Nowhere/Thing'"));
    let missing = run("no-such-script.ron");
    assert_eq!(missing.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&missing.stderr).contains("cannot read the script"));
}

#[test]
fn a_script_that_creates_its_project_runs_twice() {
    if editor().is_none() {
        return;
    }
    // A private copy (its project lands beside it, not in the shared target/scripts).
    let root = std::env::temp_dir().join(format!("editor-script-twice-{}", std::process::id()));
    let private = root.join("tests/scripts");
    std::fs::create_dir_all(&private).expect("temp dir");
    for name in ["edit_session.ron", "edit_session.reference.scene.ron"] {
        std::fs::copy(scripts_dir().join(name), private.join(name)).expect("copy script");
    }
    for run in 1..=2 {
        let output = std::process::Command::new(env!("CARGO_BIN_EXE_editor"))
            .arg("script")
            .arg(private.join("edit_session.ron"))
            .env("RENDERER_ADAPTER", "cpu")
            .env("RUST_LOG", "error")
            .output()
            .expect("run editor");
        assert!(output.status.success(), "run {run}: {}", String::from_utf8_lossy(&output.stderr));
    }
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn overwrite_deletes_only_a_project_or_an_empty_folder() {
    let root = std::env::temp_dir().join(format!("editor-script-overwrite-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    let not_a_project = root.join("photos");
    std::fs::create_dir_all(&not_a_project).expect("dir");
    std::fs::write(not_a_project.join("holiday.jpg"), "precious").expect("file");
    let mut ed = Editor::new_headless();
    let err = ed
        .execute(editor::core::EditorCommand::NewProject { path: not_a_project.clone(), overwrite: true })
        .expect_err("a folder that is not a project is refused");
    assert!(format!("{err:#}").contains("not a project"), "{err:#}");
    assert!(not_a_project.join("holiday.jpg").exists(), "and left alone");

    let project = root.join("p");
    ed.execute(editor::core::EditorCommand::NewProject { path: project.clone(), overwrite: false }).expect("new");
    std::fs::write(project.join("assets/old.txt"), "old").expect("file");
    let again = ed.execute(editor::core::EditorCommand::NewProject { path: project.clone(), overwrite: false });
    assert!(format!("{:#}", again.expect_err("exists")).contains("already exists"));
    ed.execute(editor::core::EditorCommand::NewStarterProject { path: project.clone(), overwrite: true })
        .expect("overwrite a project");
    assert!(!project.join("assets/old.txt").exists(), "the old project is gone");
    assert!(project.join(ecs_bridge::project::PROJECT_FILE).exists(), "a fresh one is there");
    let _ = std::fs::remove_dir_all(&root);
}
